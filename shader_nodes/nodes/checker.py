"""Checker Texture (Cycles kernel/svm/checker.h): the parity of the integer cell of p · scale.

Bounds come from `ar.floor`: exact per cell where a region stays inside one cell (the
result is a constant there), the union {0, 1} where it straddles a cell edge. A channel
that is constant up to rounding on a cell edge (a cube face's object or generated
coordinate times an integer scale) is decided as Cycles decides it: `_float32_cells`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...aa_core import Truth
from ..registry import node

F32 = np.float32
NUDGE_ADD, NUDGE_MUL = F32(1e-6), F32(0.999999)


def _nudge(c):
    """Cycles' (p + 1e-6) · 0.999999, which keeps unit coordinates off cell edges."""
    return (c + 1e-6) * 0.999999


def _cycles_cell(x: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """floor((x · scale + 1e-6) · 0.999999), each step rounded to float32 as Cycles does."""
    p = (x * scale).astype(F32)
    return np.floor(((p + NUDGE_ADD).astype(F32) * NUDGE_MUL).astype(F32)).astype(np.float64)


def _float32_cells(ar, c, scale) -> np.ndarray | None:
    """Per row, the cell of the nudged c · scale where it is one integer over c's bounds
    (NaN elsewhere), for a constant scale: Cycles' c is a float32 inside the bounds, and
    every float32 step is monotone, so the cells of the extreme float32 values there bound
    the cell of any. The nudge moves an integer p by (|p| - 1) 1e-6, a few float32 ulps,
    which the outward rounding of the range arithmetics would blur."""
    if ar.name == "point":
        return None
    slo, shi = (np.asarray(b, dtype=np.float64) for b in ar.bounds(scale))
    lo, hi = (np.asarray(b, dtype=np.float64) for b in ar.bounds(c))
    if lo.ndim == 0 or not np.all((slo == shi) & np.isfinite(slo)):
        return None  # a varying scale: the generic bound
    scale32 = np.broadcast_to(slo, lo.shape).astype(F32)
    with np.errstate(invalid="ignore", over="ignore"):
        lo32, hi32 = lo.astype(F32), hi.astype(F32)
        lo32 = np.where(lo32 < lo, np.nextafter(lo32, F32(np.inf)), lo32)
        hi32 = np.where(hi32 > hi, np.nextafter(hi32, F32(-np.inf)), hi32)
        a, b = _cycles_cell(lo32, scale32), _cycles_cell(hi32, scale32)
    one = (a == b) & np.isfinite(a) & (lo32 <= hi32)
    return np.where(one, a, np.nan)


def _parity(ar, c, cell: np.ndarray | None = None):
    """floor(c) mod 2, in {0, 1} (abs() in Cycles does not change the parity); exact in
    every region that stays inside one cell, and where `cell` (per row, NaN where not
    known) gives it."""
    known = None if cell is None else np.isfinite(cell)
    if known is not None and known.any():
        decided = Truth(known, ~known)
        n = len(known)
        c = ar.select(decided, ar.const(0.5, n), c)  # no edge where the cell is known
        exact = ar.const(np.mod(np.where(known, cell, 0.0), 2.0), n)
        return ar.select(decided, exact, _parity(ar, c))
    return ar.clamp(ar.mod_integer(ar.floor(c), 2.0), 0.0, 1.0)


def checker_fac(ar, p, cells=(None, None, None)):
    """1 where (xi % 2 == yi % 2) == zi % 2, else 0, for the nudged p (with the cells
    known per channel, `_float32_cells`)."""
    px, py, pz = (_parity(ar, _nudge(c), k) for c, k in zip(p, cells, strict=True))
    same_xy = 1.0 - ar.abs(px - py)
    return ar.clamp(1.0 - ar.abs(same_xy - pz), 0.0, 1.0)


@node("ShaderNodeTexChecker")
def checker_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Fac = checker(p · scale); Color = Color1 where Fac is 1, else Color2."""
    scale = inp["Scale"]
    vector = inp["Vector"]
    cells = tuple(_float32_cells(ar, c, scale) for c in vector)
    f = checker_fac(ar, tuple(c * scale for c in vector), cells)
    is_one = ar.gt(f, 0.5)
    pairs = zip(inp["Color1"], inp["Color2"], strict=True)
    color = tuple(ar.select(is_one, a, b) for a, b in pairs)
    return {"Fac": f, "Color": color}
