"""Radial Tiling (Cycles kernel/svm/radial_tiling_shared.h, Blender 5.0+).

The plane around the origin is cut into Sides angular segments; each point gets its
segment's id and rotation (the angle of the segment's bisector), the segment's width
and coordinates inside a regular polygon whose corners are rounded by Roundness: along
the bisector the distance to the polygon's outline level (1 on the outline), across it
a signed parameter (−1 … 1 over the segment when normalised, mapped to 0 … 1).

Everything is written once against the arithmetic `ar`: the angle of the point and its
segment come from `ar.atan2` and `ar.floor`, the polygon's straight and rounded parts
are joined by `ar.select` (a union where a region straddles the border between them).
Sides and Roundness fix the polygon's shape, so they must be one number for the batch.
A non-whole Sides leaves one narrower last segment: supported with sharp corners
(Roundness 0); rounded, that last segment's outline is refused.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import UnsupportedOptionError
from ..registry import node
from ._constants import F32, PI_F, TAU_F
from .noise import _scalar

# Cycles' float32 angle and in-segment angle may leave [0, 2π] and [0, segment] by an ulp
SLACK = 1e-5


def _angles(ar, x, y, sides: float):
    """(angle in [0, 2π), segment index, angle inside the segment) of the point (x, y)."""
    below = ar.lt(y, 0.0)
    raw = ar.atan2(y, x)
    angle = ar.intersect(ar.select(below, raw + TAU_F, raw), -SLACK, TAU_F + SLACK)
    half = float(PI_F / F32(sides))
    segment = ar.floor(angle / (2.0 * half))
    inside = ar.intersect(angle - segment * (2.0 * half), -SLACK, 2.0 * half + SLACK)
    return angle, segment, inside


def _signed(ar, value, negative):
    return ar.select(negative, -value, value)


def _sharp(ar, l, a, half: float, normalize: bool, divide: bool):
    """A straight part of the outline: (distance along the bisector, parameter)."""
    along = l * ar.cos(half - a)
    off = ar.abs(half - a)
    if normalize and divide:  # along · tan(off) / (along · tan(half)), along > 0 off the origin
        return along, _signed(ar, ar.tan(off) * (1.0 / float(np.tan(F32(half)))), ar.lt(a, half))
    return along, _signed(ar, l * ar.sin(off), ar.lt(a, half))  # l cos(off) tan(off)


def _regular(ar, l, a, sides: float, roundness: float, normalize: bool):
    """A regular segment of whole-Sides polygons: (along, parameter, width)."""
    half32 = PI_F / F32(sides)
    half = float(half32)
    if roundness == 0.0:
        along, param = _sharp(ar, l, a, half, normalize, sides != 2.0)
        width = float(np.tan(half32)) if sides != 2.0 else 0.0
        return along, param, width
    if roundness == 1.0:
        param = _signed(ar, ar.abs(half - a), ar.lt(a, half))
        return l, (param / half if normalize else param), half
    r = F32(roundness)
    bevel32 = half32 - np.arctan((F32(1.0) - r) * np.tan(half32))
    bevel = float(bevel32)
    to_bisector = float(half32 - bevel32)
    spline = float((F32(1.0) - r) * bevel32)
    width = float(np.tan(F32(to_bisector))) + spline + roundness * bevel
    rounded = _rounded(ar, l, a, half, bevel, to_bisector, spline, roundness, normalize)
    straight = _straight(ar, l, a, half, bevel, to_bisector, spline, roundness, normalize)
    in_bevel = ar.logical_or(ar.ge(a, 2.0 * half - bevel), ar.lt(a, bevel))
    along = ar.select(in_bevel, rounded[0], straight[0])
    param = ar.select(in_bevel, rounded[1], straight[1])
    return along, param, width


def _straight(ar, l, a, half, bevel, to_bisector, spline, roundness, normalize):
    """The straight part of a rounded polygon's segment."""
    along = l * ar.cos(half - a)
    param = _signed(ar, l * ar.sin(ar.abs(half - a)), ar.lt(a, half))  # along · tan(off)
    if normalize:
        scale = along * float(np.tan(F32(to_bisector))) + (along * 0.5 + 0.5) * spline \
            + roundness * bevel
        param = param / _at_least(ar, scale, 0.5 * spline + roundness * bevel)
    return along, param


def _rounded(ar, l, a, half, bevel, to_bisector, spline, roundness, normalize):
    """The rounded corner of a polygon's segment (a circular arc, then a spline)."""
    near = ar.intersect(a - ar.select(ar.gt(a, half), ar.const(2.0 * half, _n(ar, a)),
                                      ar.const(0.0, _n(ar, a))), -half - SLACK, half + SLACK)
    centre = float((F32(1.0) - F32(roundness)) / np.cos(F32(half)))
    c = ar.cos(near) * centre
    ratio = c + ar.safe_sqrt(c * c + (roundness * roundness - centre * centre))
    along = l / ratio
    from_bevel = bevel - ar.abs(near)
    cos_b, sin_b = float(np.cos(F32(to_bisector))), float(np.sin(F32(to_bisector)))
    lc = l * cos_b
    arc = lc * from_bevel + (1.0 - lc) * 0.5 * (from_bevel * from_bevel) / spline \
        if spline > 0.0 else None
    line = (lc * 0.5 - 0.5) * spline + from_bevel
    tail = line if arc is None else ar.select(ar.lt(from_bevel, spline), arc, line)
    param = _signed(ar, l * sin_b + tail, ar.lt(a, half))
    if normalize:
        by_along = along * float(np.tan(F32(to_bisector))) + (along * 0.5 + 0.5) * spline \
            + roundness * bevel
        by_l = l * sin_b + (lc * 0.5 + 0.5) * spline + roundness * bevel
        # the blend is in [0, 1] inside the bevel, where this part is taken
        blend = ar.mix(by_along, by_l, ar.clamp(from_bevel / bevel, -SLACK, 1.0 + SLACK))
        param = param / _at_least(ar, blend, 0.5 * spline + roundness * bevel)
    return along, param


def _n(ar, x) -> int:
    return len(np.atleast_1d(ar.bounds(x)[0]))


def _at_least(ar, x, floor: float):
    """x, known to be at least `floor` > 0 where it is used (a sum of non-negative terms and
    `floor`): ranges keep the divisor away from 0 where their forms lose that."""
    return ar.max(x, floor * (1.0 - SLACK))


def _folded(ar, value: float, n: int):
    """A float32 constant of the polygon as an output: Cycles' tanf may round it an ulp
    away from numpy's, so ranges widen it by a few ulps."""
    if ar.name == "point":
        return ar.const(value, n)
    pad = abs(value) * 2.0**-20
    return ar.from_range(np.full(n, value - pad), np.full(n, value + pad))


def _irregular_sharp(ar, l, angle, a, sides: float, normalize: bool):
    """Sharp corners, fractional Sides: the last, narrower segment has its own bisector."""
    half32 = PI_F / F32(sides)
    half = float(half32)
    last32 = PI_F - np.floor(F32(sides)) * half32
    last = float(last32)
    regular = _sharp(ar, l, a, half, normalize, True)
    ratio = float(np.cos(half32) / np.cos(last32))
    along_last = l * ar.cos(last - a)
    off = ar.abs(last - a)
    if normalize:  # the along · ratio factor cancels as in _sharp
        param = _signed(ar, ar.tan(off) * (1.0 / float(np.tan(last32))), ar.lt(a, last))
    else:
        param = _signed(ar, l * ar.sin(off) * ratio, ar.lt(a, last))
    in_last = ar.ge(angle, float(TAU_F - F32(2.0) * last32))
    n = _n(ar, a)
    along = ar.select(in_last, along_last * ratio, regular[0])
    param = ar.select(in_last, param, regular[1])
    width = ar.select(in_last, _folded(ar, float(np.tan(last32)), n),
                      _folded(ar, float(np.tan(half32)), n))
    bisector = ar.select(in_last, ar.const(last, n), ar.const(half, n))
    return along, param, width, bisector


def radial_tiling(ar, x, y, sides: float, roundness: float, normalize: bool):
    """(parameter, along, segment id, width, rotation) as Cycles' svm_node_radial_tiling."""
    n = _n(ar, x)
    sides = float(max(F32(sides), F32(2.0)))
    roundness = float(np.clip(F32(roundness), F32(0.0), F32(1.0)))
    l = ar.sqrt(x * x + y * y)
    angle, segment, a = _angles(ar, x, y, sides)
    half = float(PI_F / F32(sides))
    if float(F32(sides)) == float(np.floor(F32(sides))):
        along, param, width = _regular(ar, l, a, sides, roundness, normalize)
        width = _folded(ar, width, n)
        bisector = half
    elif roundness == 0.0:
        along, param, width, bisector = _irregular_sharp(ar, l, angle, a, sides, normalize)
    else:
        raise UnsupportedOptionError(
            "Radial Tiling with a fractional Sides and a Roundness above 0 is not supported")
    rotation = segment * (2.0 * half) + bisector
    origin = ar.logical_and(ar.eq(x, 0.0), ar.eq(y, 0.0))
    param = ar.select(origin, ar.const(0.0, n), param)
    if normalize:
        param = param * 0.5 + 0.5
    else:
        along = along - 1.0
    ident = ar.floor((ar.atan2(y, x) / TAU_F + ar.select(ar.lt(y, 0.0), ar.const(1.0, n),
                                                        ar.const(0.0, n))) * sides)
    return param, along, ident, width, rotation


@node("ShaderNodeRadialTiling")
def radial_tiling_node(ar, nd, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Segment Coordinates (parameter, along, 0), Segment ID, Width and Rotation."""
    x, y = inp["Vector"][0], inp["Vector"][1]
    sides = _scalar(ar, inp["Sides"], "Sides")
    roundness = _scalar(ar, inp["Roundness"], "Roundness")
    normalize = bool(nd.props.get("normalize", False))
    param, along, ident, width, rotation = radial_tiling(ar, x, y, sides, roundness, normalize)
    zero = ar.const(0.0, _n(ar, x))
    return {"Segment Coordinates": (param, along, zero), "Segment ID": ident,
            "Segment Width": width, "Segment Rotation": rotation}


# Sides and Roundness fix the polygon: a varying one is refused at Sampler construction
radial_tiling_node.range_checked_inputs = ("Sides", "Roundness")
