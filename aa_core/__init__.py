"""Batched range arithmetic: point, interval (IA), affine (AA) and reduced affine (RAA).

``arithmetic(name, **kw)`` returns an object implementing the interface described
in docs/design.md ("The arithmetic interface").
"""

from __future__ import annotations

from .composite import Truth
from .point import PointArithmetic
from .rounding import ROUND_ABS, ROUND_ABS_TRANS, ROUND_REL

NAMES = ("point", "ia", "aa", "raa")
RANGE_METHODS = ("aa", "raa", "ia")  # the arithmetics that bound a region (certified)
BAKE_METHODS = RANGE_METHODS + ("mc",)  # and Monte Carlo point samples (not certified)


def arithmetic(name: str, **kw):
    """Make an arithmetic: "point" | "ia" | "aa" | "raa" (kw e.g. symbol_cap=64)."""
    if name == "point":
        return PointArithmetic(**kw)
    if name == "ia":
        from .interval import IntervalArithmetic

        return IntervalArithmetic(**kw)
    if name in ("aa", "raa"):
        from .affine import AffineArithmetic

        return AffineArithmetic(reduced=(name == "raa"), **kw)
    raise ValueError(f"unknown arithmetic {name!r}; expected one of {NAMES}")


__all__ = [
    "NAMES", "ROUND_ABS", "ROUND_ABS_TRANS", "ROUND_REL", "PointArithmetic", "Truth", "arithmetic",
]
