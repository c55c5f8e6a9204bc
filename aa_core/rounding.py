"""Outward rounding constants and helpers shared by the range arithmetics.

numpy cannot switch the FPU rounding mode, so every new interval end and every
new error term is widened outward instead: by ``ROUND_REL`` of the result
magnitude (2**-21, enough to cover Cycles evaluating the same op in float32)
plus a tiny absolute amount.
"""

from __future__ import annotations

import numpy as np

ROUND_REL = 2.0**-21
"""Relative outward widening of every result (covers float32 evaluation)."""
ROUND_ABS = 1e-300
"""Absolute widening for exact-zero-preserving ops (add, sub, mul)."""
ROUND_ABS_TRANS = 1e-12
"""Absolute widening for transcendental functions and approximations."""
FLT_EPSILON = float(np.finfo(np.float32).eps)
BIG = float(np.finfo(np.float64).max)
INF = np.inf
PI = np.pi
TAU = 2.0 * np.pi
HALF_PI = 0.5 * np.pi


def down(x: np.ndarray, abs_: float = ROUND_ABS) -> np.ndarray:
    """Lower interval end moved outward (towards -inf); never NaN, never +inf."""
    with np.errstate(invalid="ignore", over="ignore"):
        r = x - (np.abs(x) * ROUND_REL + abs_)
    r = np.where(np.isnan(r), np.where(x == INF, BIG, -INF), r)
    return np.minimum(r, BIG)


def up(x: np.ndarray, abs_: float = ROUND_ABS) -> np.ndarray:
    """Upper interval end moved outward (towards +inf); never NaN, never -inf."""
    with np.errstate(invalid="ignore", over="ignore"):
        r = x + (np.abs(x) * ROUND_REL + abs_)
    r = np.where(np.isnan(r), np.where(x == -INF, -BIG, INF), r)
    return np.maximum(r, -BIG)


def outward(lo: np.ndarray, hi: np.ndarray, abs_: float = ROUND_ABS):
    """Both ends of an interval widened outward."""
    return down(lo, abs_), up(hi, abs_)


def exact(lo: np.ndarray, hi: np.ndarray):
    """Interval ends of an exactly computed result: only NaN/overflow repaired."""
    lo = np.where(np.isnan(lo), -INF, lo)
    hi = np.where(np.isnan(hi), INF, hi)
    return np.minimum(lo, BIG), np.maximum(hi, -BIG)


# Fast versions (bit-identical results, one reduction instead of np.where repairs
# in the common all-finite case); the reference versions stay available.
ref_down, ref_up, ref_outward, ref_exact = down, up, outward, exact
from ._fastround import down, exact, outward, up  # noqa: E402,F811
