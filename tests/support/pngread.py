"""An independent minimal PNG decoder for the project's writer (one zlib stream, filter 0),
for tests that read 16-bit colour PNGs back (PIL keeps 16 bits only for grey)."""

from __future__ import annotations

import zlib

import numpy as np


def decode_png(data: bytes, h: int, w: int, c: int, bits: int) -> np.ndarray:
    """(H, W, C) samples, row 0 = bottom (the writer's convention)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat = 8, b""
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind = data[pos + 4:pos + 8]
        if kind == b"IDAT":
            idat += data[pos + 8:pos + 8 + n]
        pos += 12 + n
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, -1)
    assert (raw[:, 0] == 0).all()
    return raw[:, 1:].copy().view(">u2" if bits == 16 else np.uint8).reshape(h, w, c)[::-1]
