"""Value conventions shared by node functions: socket type conversions exactly as Cycles'
ConvertNode does them, `Closure`, the value of SHADER sockets, and Cycles' rule for
non-finite samples (`cycles_finite`, `cycles_finite_bounds`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import UnsupportedOptionError
from .nodes.converter import RGB_TO_Y

CONVERT = "affine_bake.Convert"
TARGET = "affine_bake.Target"

# Cycles' colour -> float conversion: linear_rgb_to_gray with the film's rgb_to_y, derived
# from Blender's OCIO config as Cycles does (nodes/converter.py RGB_TO_Y; measured against
# a bake of pure R, G, B through an implicit conversion)
LUMINANCE = tuple(float(c) for c in RGB_TO_Y)

VECTOR_TYPES = ("VECTOR", "RGBA")
_SCALAR = ("VALUE", "INT", "BOOLEAN")


@dataclass
class Closure:
    """A SHADER socket value as far as an EMIT bake sees it: its emission (3 forms) or
    None for no emission (a BSDF, holdout, an unlinked shader socket)."""

    emission: tuple | None = None


@dataclass
class Unsupported:
    """An output value a node cannot produce (e.g. Texture Coordinate's Camera output):
    harmless until some input reads it, which raises UnsupportedOptionError."""

    reason: str


class Lazy:
    """An output computed only if some input reads it (input nodes have many outputs, and
    e.g. a normalised normal is costly in affine arithmetic)."""

    __slots__ = ("_fn", "_value", "_done")

    def __init__(self, fn: Callable[[], Any]):
        self._fn, self._value, self._done = fn, None, False

    def get(self) -> Any:
        if not self._done:
            self._value, self._done = self._fn(), True
        return self._value


def resolve(value: Any) -> Any:
    """A value with any Lazy forced."""
    return value.get() if isinstance(value, Lazy) else value


# --------------------------------------------------------------------------- conversion
def convert(ar: Any, value: Any, from_type: str, to_type: str, n: int) -> Any:
    """A value of socket type `from_type` as `to_type`, as Cycles' implicit conversion:
    colour -> float is luminance, vector -> float the mean of the components, float ->
    vector/colour a broadcast, colour <-> vector the components; colour/float -> shader
    an emission (Cycles inserts an Emission node, strength 1)."""
    if from_type == to_type or value is None and to_type != "SHADER":
        return value
    if to_type == "SHADER":
        return _to_closure(ar, value, from_type, n)
    if from_type == "SHADER":
        raise UnsupportedOptionError("a shader output cannot feed a non-shader input")
    if from_type in _SCALAR and to_type in VECTOR_TYPES:
        return (value, value, value)
    if from_type in VECTOR_TYPES and to_type in _SCALAR:
        x, y, z = value
        if from_type == "RGBA":
            out = x * LUMINANCE[0] + y * LUMINANCE[1] + z * LUMINANCE[2]
        else:
            out = (x + y + z) * (1.0 / 3.0)
        return ar.trunc(out) if to_type == "INT" else out
    if to_type == "INT" and from_type == "VALUE":
        return ar.trunc(value)
    return value  # VECTOR <-> RGBA, INT/BOOLEAN -> VALUE


def _to_closure(ar: Any, value: Any, from_type: str, n: int) -> Closure:
    if value is None:
        return Closure(None)
    if from_type in _SCALAR:
        return Closure((value, value, value))
    return Closure(tuple(value))


def convert_constant(value: Any, from_type: str, to_type: str) -> Any:
    """`convert` for plain constants (socket defaults), at translation time."""
    if value is None or from_type == to_type or to_type == "SHADER" or from_type == "SHADER":
        return value
    if from_type in _SCALAR and to_type in VECTOR_TYPES:
        v = float(value)
        return [v, v, v] + ([1.0] if to_type == "RGBA" else [])
    if from_type in VECTOR_TYPES and to_type in _SCALAR:
        x, y, z = (float(c) for c in list(value)[:3])
        if from_type == "RGBA":
            out = x * LUMINANCE[0] + y * LUMINANCE[1] + z * LUMINANCE[2]
        else:
            out = (x + y + z) / 3.0
        return int(out) if to_type == "INT" else out
    if from_type in VECTOR_TYPES and to_type in VECTOR_TYPES:
        v = [float(c) for c in list(value)[:3]]
        return v + ([1.0] if to_type == "RGBA" else [])
    return int(value) if to_type == "INT" else float(value)


def constant(ar: Any, value: Any, sock_type: str, n: int) -> Any:
    """A socket constant as a value of that socket type (colour alpha dropped)."""
    if sock_type == "SHADER" or value is None:
        return Closure(None) if sock_type == "SHADER" else None
    if sock_type in VECTOR_TYPES:
        vals = list(value)[:3] if isinstance(value, (list, tuple)) else [value] * 3
        return tuple(ar.const(float(v), n) for v in vals)
    if isinstance(value, (list, tuple)):  # a vector constant on a scalar socket
        return convert(ar, constant(ar, value, "VECTOR", n), "VECTOR", sock_type, n)
    return ar.const(float(value), n)


# --------------------------------------------------------------------------- non-finite values
FLT_MAX = float(np.finfo(np.float32).max)
# a float32 sum of |channels| can overflow only if the float64 sum of the magnitudes
# reaches this (each cast and each float32 addition rounds up by at most 2^-24)
_SUM_OVERFLOW = FLT_MAX * (1.0 - 2.0**-20)


def _grey(a: np.ndarray) -> np.ndarray:
    """A 1-channel target as the (x, x, x) colour it is baked as (an Emission colour)."""
    return np.repeat(a, 3, axis=1) if a.shape[1] == 1 else a


def cycles_finite(values: np.ndarray) -> np.ndarray:
    """Point values (N, C) as Cycles' film keeps a sample (film_clamp_light: the shader
    runs in float32, ensure_finite zeroes each NaN or inf channel, then the clamp scales
    the sample by FLT_MAX / (|r| + |g| + |b|), 0 where that float32 sum overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        v32 = values.astype(np.float32)
        v = np.where(np.isfinite(v32), values, 0.0)
        a = np.abs(_grey(np.where(np.isfinite(v32), v32, np.float32(0.0))))
        total = a[:, 0] if a.shape[1] else np.zeros(len(a), np.float32)
        for c in range(1, a.shape[1]):  # a loop over channels, in Cycles' order
            total = total + a[:, c]
    return np.where(np.isfinite(total)[:, None], v, 0.0)


def cycles_finite_bounds(lo: np.ndarray, hi: np.ndarray, rows: np.ndarray):
    """Bounds (N, C) of ``cycles_finite`` of the values in [lo, hi], for the selected
    rows: where a value may be non-finite (a NaN or infinite bound) or the sum of
    magnitudes may overflow float32, every channel may be 0, so the bound takes in 0
    (a NaN bound becomes infinite). Returns (lo, hi, the rows so widened)."""
    with np.errstate(over="ignore", invalid="ignore"):
        mag = _grey(np.maximum(np.abs(lo), np.abs(hi))).sum(axis=1)
    zeroed = rows & ~(mag < _SUM_OVERFLOW)  # NaN counts as may-overflow
    if zeroed.any():
        lo, hi = lo.copy(), hi.copy()
        lo[zeroed] = np.minimum(np.where(np.isnan(lo[zeroed]), -np.inf, lo[zeroed]), 0.0)
        hi[zeroed] = np.maximum(np.where(np.isnan(hi[zeroed]), np.inf, hi[zeroed]), 0.0)
    return lo, hi, zeroed
