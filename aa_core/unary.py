"""The non-affine unary methods of the affine engines (AA and RAA, fast and reference).

Each is one rigorous linear approximation (approx.py) and one interval hull
(interval.py), applied by the engine's `_lifted_unary`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from . import approx as ap
from . import interval as iv

UNARY: dict[str, tuple[Callable, Callable]] = {
    "abs": (ap.ap_abs, iv.iv_abs),
    "sqrt": (ap.ap_sqrt, iv.iv_sqrt),
    "exp": (ap.ap_exp, iv.iv_exp),
    "log": (ap.ap_log, iv.iv_log),
    "sin": (ap.ap_sin, iv.iv_sin),
    "cos": (ap.ap_cos, iv.iv_cos),
    "tan": (ap.ap_tan, iv.iv_tan),
    "asin": (ap.ap_asin, iv.iv_asin),
    "acos": (ap.ap_acos, iv.iv_acos),
    "atan": (ap.ap_atan, iv.iv_atan),
    "sinh": (ap.ap_sinh, iv.iv_sinh),
    "cosh": (ap.ap_cosh, iv.iv_cosh),
    "tanh": (ap.ap_tanh, iv.iv_tanh),
    "floor": (ap.ap_floor, iv.iv_floor),
    "_smooth_poly": (ap.ap_smooth_poly, iv.iv_smooth_poly),
    "_smoother_poly": (ap.ap_smoother_poly, iv.iv_smoother_poly),
}
"""name -> (approximation, interval hull) of each unary method."""


class UnaryMethods:
    """Mixin: one method per `UNARY` entry, and the constant power, on top of the
    engine's `_lifted_unary(x, approx, hull)`."""

    __slots__ = ()

    def _pow_const(self, x: Any, p: Any) -> Any:
        p = np.asarray(p, dtype=np.float64)
        return self._lifted_unary(x, lambda a, b: ap.ap_pow_const(a, b, p),
                                  lambda a, b: iv.iv_pow_const(a, b, p))


def _unary_method(name: str, approx: Callable, hull: Callable) -> Callable:
    def method(self, x):
        return self._lifted_unary(x, approx, hull)

    method.__name__ = name
    method.__qualname__ = f"UnaryMethods.{name}"
    return method


for _name, (_approx, _hull) in UNARY.items():
    setattr(UnaryMethods, _name, _unary_method(_name, _approx, _hull))
