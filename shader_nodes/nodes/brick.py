"""Brick Texture (Cycles kernel/svm/brick.h): rows of offset, squashed bricks with a
per-brick integer-hash tint and a smoothstep mortar.

The tint is a lattice function: each region's bounds are the exact hash values of
every (row, brick) cell it touches, joined (a region wider than a few cells falls
back to the hash's full range). The brick-local coordinates are `width · fract(...)`,
affine inside a cell and [0, width] across an edge, so mortar bounds hold and stay
correlated where a region avoids the joints.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..registry import node

MAX_ROWS = 4  # cells enumerated per region for the tint, per axis
MAX_BRICKS = 4
_PAD_REL = 1e-6  # widen coordinate bounds so Cycles' float32 floors stay inside
# Cycles' floor_to_int of an infinite or NaN quotient (a zero Row Height or Brick Width):
# x86's float -> int conversion gives INT_MIN, and the width × INT_MIN it subtracts is 0
INT_MIN = -2147483648.0


def _floor_range(a_lo, a_hi, d):
    """(floor(min q), floor(max q)) of q = a / d over a in [a_lo, a_hi], for d of either
    sign (a negative Row Height or Brick Width reverses the order)."""
    q0, q1 = a_lo / d, a_hi / d
    return np.floor(np.minimum(q0, q1)), np.floor(np.maximum(q0, q1))


def brick_noise(n: np.ndarray) -> np.ndarray:
    """Cycles' fast integer noise of a uint32 key, in [0, 1)."""
    with np.errstate(over="ignore"):
        n = (np.asarray(n, dtype=np.uint32) + np.uint32(1013)) & np.uint32(0x7FFFFFFF)
        n = (n >> np.uint32(13)) ^ n
        nn = (n * (n * n * np.uint32(60493) + np.uint32(19990303)) + np.uint32(1376312589))
        nn = nn & np.uint32(0x7FFFFFFF)
    return 0.5 * (nn.astype(np.float32) / np.float32(1073741824.0)).astype(np.float64)


def _cell_noise(row: np.ndarray, brick: np.ndarray) -> np.ndarray:
    """brick_noise((row << 16) + (brick & 0xFFFF)) for integer-valued float arrays."""
    key = (row.astype(np.int64) << 16) + (brick.astype(np.int64) & 0xFFFF)
    return brick_noise((key & 0xFFFFFFFF).astype(np.uint32))


def _row_layout(row, width, offset_amount, offset_freq: int, squash_amount, squash_freq: int):
    """(brick width, x offset) of a row: every squash_freq-th squashed, offset_freq-th shifted."""
    if not (offset_freq and squash_freq):
        return width, np.zeros_like(row)
    width = np.where(np.mod(row, squash_freq) != 0, width, width * squash_amount)
    offset = np.where(np.mod(row, offset_freq) != 0, 0.0, width * offset_amount)
    return width, offset


def _padded(ar, x):
    lo, hi = ar.bounds(x)
    pad = _PAD_REL * np.maximum(np.abs(lo), np.abs(hi)) + 1e-12
    return lo - pad, hi + pad


def _tint_noise_range(ar, px, py, width, height, layout):
    """(lo, hi) of the brick hash over every cell each region touches."""
    x_lo, x_hi = _padded(ar, px)
    y_lo, y_hi = _padded(ar, py)
    w, w_hi = ar.bounds(width)
    h, h_hi = ar.bounds(height)
    if ar.name == "point":
        x_lo = x_hi = ar.bounds(px)[0]
        y_lo = y_hi = ar.bounds(py)[0]
    with np.errstate(all="ignore"):
        r0, r1 = _floor_range(y_lo, y_hi, h)
        zero_h = (h == 0) & (h_hi == 0)  # Cycles: every row is INT_MIN
        r0, r1 = np.where(zero_h, INT_MIN, r0), np.where(zero_h, INT_MIN, r1)
        lo = np.full(r0.shape, np.inf)
        hi = np.full(r0.shape, -np.inf)
        too_wide = ~np.isfinite(r0) | ~np.isfinite(r1) | (r1 - r0 >= MAX_ROWS)
        too_wide |= (w != w_hi) | (h != h_hi)  # a varying layout: use the full hash range
        for dr in range(MAX_ROWS):
            row = r0 + dr
            row_ok = (row <= r1) & ~too_wide
            bw, off = _row_layout(np.where(row_ok, row, 0.0), w, *layout)
            b0, b1 = _floor_range(x_lo + off, x_hi + off, bw)
            zero_bw = bw == 0  # Cycles: the brick is INT_MIN (the row's tint shows)
            b0, b1 = np.where(zero_bw, INT_MIN, b0), np.where(zero_bw, INT_MIN, b1)
            too_wide |= row_ok & (~np.isfinite(b0) | ~np.isfinite(b1) | (b1 - b0 >= MAX_BRICKS))
            for db in range(MAX_BRICKS):
                ok = row_ok & (b0 + db <= b1) & ~too_wide
                noise = _cell_noise(np.where(ok, row, 0.0), np.where(ok, b0 + db, 0.0))
                lo = np.where(ok, np.minimum(lo, noise), lo)
                hi = np.where(ok, np.maximum(hi, noise), hi)
    lo = np.where(too_wide | ~np.isfinite(lo), 0.0, lo)
    hi = np.where(too_wide | ~np.isfinite(hi), 1.0, hi)
    return lo, hi


def _row_form(ar, row, width, offset_amount, offset_freq: int, squash_amount, squash_freq: int):
    """The row's brick width and offset as forms (selects on the row's parity classes)."""
    if not (offset_freq and squash_freq):
        return width, 0.0
    squashed = ar.eq(ar.mod_integer(row, float(squash_freq)), 0.0)
    width = ar.select(squashed, width * squash_amount, width)
    shifted = ar.eq(ar.mod_integer(row, float(offset_freq)), 0.0)
    offset = ar.select(shifted, width * offset_amount, ar.const(0.0, _batch(ar, row)))
    return width, offset


def _batch(ar, x) -> int:
    return ar.bounds(x)[0].shape[0]


def _mortar(ar, min_dist, size, smooth):
    """0 outside the mortar, 1 inside (smooth 0), else smoothstep(1 − d / size) / smooth)."""
    one = ar.const(1.0, _batch(ar, min_dist))
    ramp = ar.smoothstep(0.0, 1.0, ar.safe_divide(1.0 - ar.safe_divide(min_dist, size), smooth))
    inside = ar.select(ar.eq(smooth, 0.0), one, ramp)
    return ar.select(ar.lt(min_dist, size), inside, ar.const(0.0, _batch(ar, min_dist)))


@node("ShaderNodeTexBrick")
def brick_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Fac = mortar(p · scale); Color = mix(mix(Color1, Color2, tint), Mortar, Fac)."""
    props = node.props
    layout_f = (float(props.get("offset", 0.5)), int(props.get("offset_frequency", 2)),
                float(props.get("squash", 1.0)), int(props.get("squash_frequency", 2)))
    scale = inp["Scale"]
    px, py = inp["Vector"][0] * scale, inp["Vector"][1] * scale
    width, height = inp["Brick Width"], inp["Row Height"]
    # Cycles: row = int(floor(py / height)), y = py - height · row; with height = 0 the row
    # is INT_MIN (its parity sets the layout) and y stays py; likewise x with bw = 0
    h_ok = ar.ne(height, 0.0)
    n = _batch(ar, py)
    row = ar.select(h_ok, ar.floor(ar.safe_divide(py, height)), ar.const(INT_MIN, n))
    bw, offset = _row_form(ar, row, width, *layout_f)
    x = ar.select(ar.ne(bw, 0.0), bw * ar.fract(ar.safe_divide(px + offset, bw)), px + offset)
    y = ar.select(h_ok, height * ar.fract(ar.safe_divide(py, height)), py)
    min_dist = ar.min(ar.min(x, y), ar.min(bw - x, height - y))
    if props.get("nan_brick_x", False):
        # Blender 5.1+ keeps the brick number a float: with bw = 0, x = px - 0 · inf is
        # NaN and Cycles' min (a < b ? a : b) drops it, leaving the row's own mortar
        min_dist = ar.select(ar.ne(bw, 0.0), min_dist, ar.min(y, height - y))
    f = _mortar(ar, min_dist, inp["Mortar Size"], inp["Mortar Smooth"])
    n_lo, n_hi = _tint_noise_range(ar, px, py, width, height, layout_f)
    b_lo, b_hi = ar.bounds(inp["Bias"])
    tint = ar.from_range(np.clip(n_lo + b_lo, 0.0, 1.0), np.clip(n_hi + b_hi, 0.0, 1.0))
    if ar.name == "point":
        tint = ar.clamp(n_lo + inp["Bias"], 0.0, 1.0)
    color = tuple(
        ((1.0 - tint) * c1 + tint * c2) * (1.0 - f) + m * f
        for c1, c2, m in zip(inp["Color1"], inp["Color2"], inp["Mortar"], strict=True)
    )
    if props.get("nan_brick_x", False):
        return _nan_where_no_rows(ar, height, n, ctx, {"Fac": f, "Color": color})
    return {"Fac": f, "Color": color}


def _nan_where_no_rows(ar, height, n: int, ctx, out: dict[str, Any]) -> dict[str, Any]:
    """Blender 5.1+ keeps the row number a float: a zero Row Height makes Fac and Color
    NaN (0 x inf). Points get NaN there; ranges mark the rows where it may be 0."""
    lo, hi = (np.broadcast_to(b, (n,)) for b in ar.bounds(height))
    zero = (lo <= 0.0) & (hi >= 0.0)
    if not zero.any():
        return out
    if ar.name == "point":
        return {"Fac": np.where(zero, np.nan, out["Fac"]),
                "Color": tuple(np.where(zero, np.nan, c) for c in out["Color"])}
    ctx.mark_non_finite(zero)
    return out
