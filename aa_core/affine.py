"""Affine arithmetic (AA) and reduced affine arithmetic (RAA, Messine's AF1).

The engine is ``_affine_fast`` (symbol-major coefficients, raising-errstate fast
paths); ``_affine_ref`` is its non-finite repair path. See those modules and
docs/design.md for the semantics.
"""

from __future__ import annotations

from ._affine_fast import EPS64, RAD_SLACK, Affine, AffineArithmetic, Truth

__all__ = ["EPS64", "RAD_SLACK", "Affine", "AffineArithmetic", "Truth"]
