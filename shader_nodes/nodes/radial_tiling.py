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
A non-whole Sides leaves one narrower last segment, whose corners share one circle with
the neighbouring segments' corners.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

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


class Bevel(NamedTuple):
    """A rounded corner's float32 constants: where the bevel starts (angle from the divider),
    its angle to the bisector, the spline's share and the normalisation's constant term."""

    start: float
    to_bisector: float
    spline: float
    rest: float

    @property
    def floor(self) -> float:
        """The least normalisation divisor (its other terms are non-negative)."""
        return 0.5 * self.spline + self.rest

    def width(self) -> float:
        return float(np.tan(F32(self.to_bisector))) + self.spline + self.rest


def _bevel(centre_angle, roundness: float) -> Bevel:
    """The bevel of a corner whose bisector is `centre_angle` (float32) from the divider."""
    r = F32(roundness)
    start = centre_angle - np.arctan((F32(1.0) - r) * np.tan(centre_angle))
    return Bevel(float(start), float(centre_angle - start), float((F32(1.0) - r) * start),
                 float(r * start))


def _straight_param(ar, l, off, bv: Bevel, normalize: bool):
    """|parameter| on a straight edge `off` radians from its bisector: along · tan(off),
    normalised by the edge's extent at that distance along the bisector."""
    magnitude = l * ar.sin(off)  # l cos(off) · tan(off)
    if not normalize:
        return magnitude
    along = l * ar.cos(off)
    scale = along * float(np.tan(F32(bv.to_bisector))) + (along * 0.5 + 0.5) * bv.spline \
        + bv.rest
    return magnitude / _at_least(ar, scale, bv.floor)


def _bevel_param(ar, l, along, near, bv: Bevel, normalize: bool):
    """|parameter| on a rounded corner, `near` radians (≥ 0) from the segment divider: the arc
    from the bevel start, then a quadratic spline to it; normalised by a blend of the extents
    by `along` and by l."""
    from_bevel = bv.start - near
    cos_b, sin_b = float(np.cos(F32(bv.to_bisector))), float(np.sin(F32(bv.to_bisector)))
    lc = l * cos_b
    line = (lc * 0.5 - 0.5) * bv.spline + from_bevel
    if bv.spline > 0.0:
        arc = lc * from_bevel + (1.0 - lc) * 0.5 * (from_bevel * from_bevel) / bv.spline
        line = ar.select(ar.lt(from_bevel, bv.spline), arc, line)
    magnitude = l * sin_b + line
    if not normalize:
        return magnitude
    by_along = along * float(np.tan(F32(bv.to_bisector))) + (along * 0.5 + 0.5) * bv.spline \
        + bv.rest
    by_l = l * sin_b + (lc * 0.5 + 0.5) * bv.spline + bv.rest
    # the blend is in [0, 1] inside the bevel, where this part is taken
    blend = ar.mix(by_along, by_l, ar.clamp(from_bevel / bv.start, -SLACK, 1.0 + SLACK))
    return magnitude / _at_least(ar, blend, bv.floor)


def _circle_ratio(ar, c, radius: float, centre: float):
    """l / along on a corner's circle (radius, centre at distance `centre` from the origin):
    the far root c + sqrt(c² + r² − centre²), c the centre's projection on the point's
    direction. Where the corner is taken the direction meets the circle, so the root is real
    and at least the circle's least distance from the origin (K / (r + centre) with the
    origin inside, centre − r outside): ranges keep it there."""
    k = radius * radius - centre * centre
    ratio = c + ar.safe_sqrt(c * c + k)
    floor = k / (radius + centre) if k > 0.0 else centre - radius
    return _at_least(ar, ratio, floor) if floor > 0.0 else ratio


def _regular(ar, l, a, sides: float, roundness: float, normalize: bool):
    """A regular segment of whole-Sides polygons: (along, parameter, width)."""
    half32 = PI_F / F32(sides)
    half = float(half32)
    below_bisector = ar.lt(a, half)
    if roundness == 0.0:
        along, param = _sharp(ar, l, a, half, normalize, sides != 2.0)
        width = float(np.tan(half32)) if sides != 2.0 else 0.0
        return along, param, width
    if roundness == 1.0:
        param = _signed(ar, ar.abs(half - a), below_bisector)
        return l, (param / half if normalize else param), half
    bv = _bevel(half32, roundness)
    near = _nearest_divider(ar, a, half)
    centre = float((F32(1.0) - F32(roundness)) / np.cos(half32))
    round_along = l / _circle_ratio(ar, ar.cos(near) * centre, roundness, centre)
    rounded = _bevel_param(ar, l, round_along, ar.abs(near), bv, normalize)
    straight = _straight_param(ar, l, ar.abs(half - a), bv, normalize)
    in_bevel = ar.logical_or(ar.ge(a, 2.0 * half - bv.start), ar.lt(a, bv.start))
    along = ar.select(in_bevel, round_along, l * ar.cos(half - a))
    param = _signed(ar, ar.select(in_bevel, rounded, straight), below_bisector)
    return along, param, bv.width()


def _nearest_divider(ar, a, half: float):
    """The signed angle from the nearer of the segment's two dividers, in [−half, half]."""
    n = _n(ar, a)
    shift = ar.select(ar.gt(a, half), ar.const(2.0 * half, n), ar.const(0.0, n))
    return ar.intersect(a - shift, -half - SLACK, half + SLACK)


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


def _irregular_round(ar, x, y, l, angle, a, sides: float, roundness: float, normalize: bool):
    """Rounded corners, fractional Sides: the regular segments as for whole Sides, except that
    the corners next to the last, narrower segment are rounded onto one circle shared with
    it, and the last segment's straight edge has bevels of its own."""
    n = _n(ar, a)
    r = F32(roundness)
    half32 = PI_F / F32(sides)
    half = float(half32)
    last32 = PI_F - np.floor(F32(sides)) * half32
    last, tau = float(last32), float(TAU_F)
    regular_bv = _bevel(half32, roundness)
    inner_bv = _bevel(last32, roundness)  # the last segment's own bevel
    inner_start32 = F32(inner_bv.start)
    radius32 = r * np.tan(last32) / np.tan(F32(0.5) * (half32 + last32))
    skew = np.cos(last32 - inner_start32)
    centre32 = (np.cos(inner_start32) / skew - radius32 * np.cos(last32),
                radius32 * np.sin(last32) - np.sin(inner_start32) / skew)
    bevel_end = (centre32[0] + radius32 * np.cos(half32), centre32[1] + radius32 * np.sin(half32))
    outer32 = np.arctan(bevel_end[1] / bevel_end[0])  # where the shared circle meets the edge
    outer = float(outer32)
    effective32 = F32(1.0) - np.tan(half32 - outer32) / np.tan(half32)
    outer_bv = Bevel(outer, float(half32 - outer32), float((F32(1.0) - effective32) * outer32),
                     float(effective32 * outer32))
    ratio = float(np.cos(half32) / np.cos(last32))
    below_bisector = ar.lt(a, half)
    last_divider = tau - 2.0 * last

    # regular segments, away from the last one's corners
    near = _nearest_divider(ar, a, half)
    centre = float((F32(1.0) - r) / np.cos(half32))
    round_along = l / _circle_ratio(ar, ar.cos(near) * centre, roundness, centre)
    rounded = _bevel_param(ar, l, round_along, ar.abs(near), regular_bv, normalize)
    next_to_last = ar.logical_or(ar.ge(angle, last_divider - half), ar.lt(angle, half))
    off = ar.abs(half - a)
    straight = _straight_param(ar, l, off, regular_bv, normalize)
    if normalize:  # next to the last segment an edge is normalised by the shared circle
        straight = ar.select(next_to_last, _straight_param(ar, l, off, outer_bv, True), straight)
    in_straight = ar.logical_or(
        ar.logical_or(ar.logical_and(ar.ge(a, regular_bv.start),
                                     ar.lt(a, 2.0 * half - regular_bv.start)),
                      ar.ge(angle, last_divider - regular_bv.start)),
        ar.lt(angle, regular_bv.start))
    regular = (ar.select(in_straight, l * ar.cos(half - a), round_along),
               _signed(ar, ar.select(in_straight, straight, rounded), below_bisector))

    # the last segment's straight edge
    along_last = l * ar.cos(last - a)
    edge = _straight_param(ar, l, ar.abs(last - a), inner_bv, normalize)
    edge = edge if normalize else edge * ratio
    last_width = float(np.tan(F32(inner_bv.to_bisector))) + ratio * (
        inner_bv.spline * (0.5 / ratio + 0.5) + inner_bv.rest)
    last_edge = (along_last * ratio, _signed(ar, edge, ar.lt(a, last)))

    # the shared circle: angles mirrored about the last bisector onto one side of it
    raw = ar.atan2(y, x)
    mirrored = ar.logical_and(ar.ge(angle, last_divider - outer), ar.lt(angle, tau - last))
    m = ar.select(mirrored, -(raw + 2.0 * last), raw)
    q = ar.sin(m) * float(centre32[1]) + ar.cos(m) * float(centre32[0])
    along_circle = l / _circle_ratio(ar, q, float(radius32),
                                     float(np.hypot(centre32[0], centre32[1])))
    inner = _bevel_param(ar, l, along_circle, ar.abs(m), inner_bv, normalize)
    inner = inner if normalize else inner * ratio
    outer_part = _bevel_param(ar, l, along_circle * ratio, ar.abs(m), outer_bv, normalize)
    inside = ar.lt(m, 0.0)
    circle = (along_circle * ratio,
              ar.select(inside, _signed(ar, inner, ar.lt(a, last)),
                        _signed(ar, outer_part, below_bisector)))

    in_regular = ar.logical_and(ar.ge(angle, outer), ar.lt(angle, last_divider - outer))
    in_edge = ar.logical_and(ar.ge(angle, last_divider + inner_bv.start),
                             ar.lt(angle, tau - inner_bv.start))
    along = ar.select(in_regular, regular[0], ar.select(in_edge, last_edge[0], circle[0]))
    param = ar.select(in_regular, regular[1], ar.select(in_edge, last_edge[1], circle[1]))
    width_regular = _folded(ar, regular_bv.width(), n)
    width_last = _folded(ar, last_width, n)
    on_last = ar.logical_and(ar.logical_not(in_regular), ar.logical_or(in_edge, inside))
    width = ar.select(on_last, width_last, width_regular)
    bisector = ar.select(on_last, ar.const(last, n), ar.const(half, n))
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
        along, param, width, bisector = _irregular_round(ar, x, y, l, angle, a, sides,
                                                         roundness, normalize)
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
