"""An animated GIF of a light field's views in a sweep across the camera grid (serpentine:
the top row left to right, the next right to left, …), written with numpy alone.

Colours are quantised to a fixed 6 × 7 × 6 palette with a 4 × 4 ordered dither; the LZW
stream holds one literal code per pixel (9 bits, a clear code every `CLEAR_EVERY`
codes so the code width never grows), which every GIF decoder reads. docs/lightfield.md,
"Sweep".
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from pathlib import Path

import numpy as np

LEVELS = (6, 7, 6)  # palette levels of R, G, B: 252 colours
CLEAR_EVERY = 250   # literal codes between clear codes (< 254 keeps 9-bit codes)
MAX_SIDE = 512      # larger frames are block-averaged down to at most this
BAYER4 = np.array([[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]]) / 16.0 - 0.46875


def sweep_order(num_x: int, num_y: int) -> list[int]:
    """View indices (row-major from the top row) in serpentine order."""
    order = []
    for t in range(num_y):
        row = [t * num_x + s for s in range(num_x)]
        order += row if t % 2 == 0 else row[::-1]
    return order


def palette() -> np.ndarray:
    """(256, 3) uint8: the 252 colours of LEVELS, then black."""
    r, g, b = (np.round(np.linspace(0, 255, n)).astype(np.uint8) for n in LEVELS)
    grid = np.stack(np.meshgrid(r, g, b, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.concatenate([grid, np.zeros((256 - len(grid), 3), np.uint8)])


def quantise(frame: np.ndarray) -> np.ndarray:
    """(H, W, ≥3) floats in [0, 1] (display values) → (H, W) palette indices, dithered."""
    h, w = frame.shape[:2]
    dither = np.tile(BAYER4, (h // 4 + 1, w // 4 + 1))[:h, :w, None]
    levels = np.array(LEVELS) - 1
    q = np.clip(np.floor(np.clip(frame[..., :3], 0.0, 1.0) * levels + 0.5 + dither), 0, levels)
    q = q.astype(np.int64)
    return (q[..., 0] * LEVELS[1] + q[..., 1]) * LEVELS[2] + q[..., 2]


def _lzw(indices: np.ndarray) -> bytes:
    """The image data sub-blocks of one frame: literal 9-bit codes with periodic clears."""
    pix = indices.ravel().astype(np.uint16)
    n = len(pix)
    groups = -(-n // CLEAR_EVERY)
    codes = np.full(groups * (CLEAR_EVERY + 1), 256, dtype=np.uint16)  # 256: clear
    slots = (np.arange(n) // CLEAR_EVERY) * (CLEAR_EVERY + 1) + 1 + np.arange(n) % CLEAR_EVERY
    keep = np.zeros(len(codes), bool)
    keep[::CLEAR_EVERY + 1] = True
    keep[slots] = True
    codes[slots] = pix
    codes = np.concatenate([codes[keep], [257]])  # 257: end of information
    bits = ((codes[:, None] >> np.arange(9)) & 1).astype(np.uint8).ravel()
    data = np.packbits(bits, bitorder="little").tobytes()
    blocks = b"".join(bytes([len(data[i:i + 255])]) + data[i:i + 255]
                      for i in range(0, len(data), 255))
    return bytes([8]) + blocks + b"\x00"


def shrink(frame: np.ndarray, max_side: int = MAX_SIDE) -> np.ndarray:
    """Block-average by the smallest integer factor that fits `max_side`."""
    k = -(-max(frame.shape[:2]) // max_side)
    if k <= 1:
        return frame
    h, w = (frame.shape[0] // k) * k, (frame.shape[1] // k) * k
    f = frame[:h, :w]
    return f.reshape(h // k, k, w // k, k, -1).mean(axis=(1, 3))


def write_gif(frames: Iterable[np.ndarray], path: Path, fps: float = 8.0) -> int:
    """Frames (H, W, ≥3) in [0, 1], row 0 at the top, as a looping animated GIF, one frame
    in memory at a time (each shrunk to MAX_SIDE). Returns the number of frames."""
    delay = max(1, round(100.0 / fps))
    count, size = 0, None
    with open(path, "wb") as f:
        for frame in frames:
            frame = shrink(frame)
            if size is None:
                size = frame.shape[:2]
                f.write(b"GIF89a" + struct.pack("<HHBBB", size[1], size[0], 0xF7, 0, 0))
                f.write(palette().tobytes() + b"\x21\xff\x0bNETSCAPE2.0\x03\x01\x00\x00\x00")
            elif frame.shape[:2] != size:
                raise ValueError(f"frame of {frame.shape[1]}x{frame.shape[0]} in a "
                                 f"{size[1]}x{size[0]} sweep")
            f.write(b"\x21\xf9\x04\x00" + struct.pack("<H", delay) + b"\x00\x00")
            f.write(b"\x2c" + struct.pack("<HHHHB", 0, 0, size[1], size[0], 0))
            f.write(_lzw(quantise(frame)))
            count += 1
        if not count:
            raise ValueError("a sweep needs at least one frame")
        f.write(b"\x3b")
    return count
