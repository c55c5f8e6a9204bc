"""Gradient Texture (Cycles kernel/svm/gradient.h): seven ramps of the coordinate, saturated.

Every type is continuous except Radial's seam on the −x axis, which `ar.atan2` bounds
as a union where a region straddles it; `ar.clamp` keeps the ramp affine where no
clipping happens.
"""

from __future__ import annotations

from typing import Any

from ..errors import UnsupportedOptionError
from ..registry import node
from ._constants import TAU_F


def _sphere_radius(ar, x, y, z):
    """max(0.999999 − |p|, 0): the biased distance used by the sphere types."""
    return ar.max(0.999999 - ar.sqrt(x * x + y * y + z * z), 0.0)


def _gradient(ar, kind: str, x, y, z):
    """The unsaturated gradient value of one type."""
    if kind == "LINEAR":
        return x
    if kind == "QUADRATIC":
        r = ar.max(x, 0.0)
        return r * r
    if kind == "EASING":
        r = ar.clamp(x, 0.0, 1.0)
        t = r * r
        return 3.0 * t - 2.0 * t * r
    if kind == "DIAGONAL":
        return (x + y) * 0.5
    if kind == "RADIAL":
        return ar.atan2(y, x) / TAU_F + 0.5
    if kind == "QUADRATIC_SPHERE":
        r = _sphere_radius(ar, x, y, z)
        return r * r
    if kind == "SPHERICAL":
        return _sphere_radius(ar, x, y, z)
    raise UnsupportedOptionError(f"gradient type {kind!r} is not supported")


@node("ShaderNodeTexGradient")
def gradient_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Fac = saturate(gradient(p)); Color = (Fac, Fac, Fac)."""
    x, y, z = inp["Vector"]
    f = ar.clamp(_gradient(ar, node.props.get("gradient_type", "LINEAR"), x, y, z), 0.0, 1.0)
    return {"Fac": f, "Color": (f, f, f)}
