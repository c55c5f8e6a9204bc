"""A small PNG writer (numpy + zlib) and the sRGB transfer function.

Writes 8- or 16-bit grey, grey+alpha, RGB or RGBA, filter type 0, one IDAT.
Arrays come in with row 0 at v = 0 (Blender's convention) and are written top
row first, as PNG stores them.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

_COLOR_TYPE = {1: 0, 2: 4, 3: 2, 4: 6}  # channels -> PNG colour type


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear [0, 1] -> sRGB-encoded [0, 1] (IEC 61966-2-1 piecewise curve)."""
    x = np.clip(np.nan_to_num(linear, nan=0.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """sRGB-encoded [0, 1] -> linear [0, 1]."""
    x = np.clip(encoded, 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def quantize(x: np.ndarray, bits: int) -> np.ndarray:
    """[0, 1] floats -> uint8 or uint16 (round to nearest)."""
    if bits not in (8, 16):
        raise ValueError(f"PNG bit depth must be 8 or 16, not {bits}")
    top = 2**bits - 1
    q = np.rint(np.clip(np.nan_to_num(x, nan=0.0), 0.0, 1.0) * top)
    return q.astype(np.uint8 if bits == 8 else np.uint16)


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


ROWS_PER_BLOCK = 256  # rows quantised / compressed at a time: memory stays O(width)


def encode_png(pixels: np.ndarray, srgb: bool = False, level: int = 6) -> bytes:
    """PNG bytes of a (H, W[, C]) uint8/uint16 array, row 0 = bottom of the image.

    ``srgb`` adds an sRGB chunk (the values are sRGB-encoded colour). Rows are
    filtered and compressed a block at a time, so an 8192² image needs no
    full-size copy besides ``pixels``.
    """
    a = np.asarray(pixels)
    if a.ndim == 2:
        a = a[..., None]
    if a.dtype not in (np.uint8, np.uint16) or a.shape[2] not in _COLOR_TYPE:
        raise ValueError(f"need (H, W, 1..4) uint8/uint16 pixels, got {a.dtype} {a.shape}")
    h, w, c = a.shape
    bits = 8 * a.dtype.itemsize
    header = struct.pack(">IIBBBBB", w, h, bits, _COLOR_TYPE[c], 0, 0, 0)
    colour = _chunk(b"sRGB", b"\x00") if srgb else b""
    idat = _compress_rows(a[::-1], bits, level)  # PNG stores the top row first
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", header) + colour
            + _chunk(b"IDAT", idat) + _chunk(b"IEND", b""))


def _compress_rows(top_first: np.ndarray, bits: int, level: int) -> bytes:
    """zlib stream of filter-0 scanlines (big-endian samples), a block of rows at a time."""
    h, w, c = top_first.shape
    z = zlib.compressobj(level)
    parts = []
    for r0 in range(0, h, ROWS_PER_BLOCK):  # a loop over row blocks
        rows = np.ascontiguousarray(top_first[r0:r0 + ROWS_PER_BLOCK],
                                    dtype=">u2" if bits == 16 else np.uint8)
        scan = np.zeros((len(rows), 1 + rows[0].nbytes), np.uint8)  # column 0: filter 0
        scan[:, 1:] = rows.reshape(len(rows), -1).view(np.uint8)
        parts.append(z.compress(scan))
    parts.append(z.flush())
    return b"".join(parts)
