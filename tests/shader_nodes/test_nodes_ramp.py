"""Colour Ramp (every interpolation, colour mode and hue interpolation, 2-5 random stops,
Color and Alpha), RGB Curves, Vector Curves and Float Curve (several points, every handle
type, extended and extrapolated ends) against Cycles on a plane and a UV sphere, pointwise
and with bounds (aa, raa, ia) that contain every Cycles sample."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.shader_nodes.nodes import ramp
from affine_bake.tests.support.cycles_check import assert_matches
from affine_bake.tests.support.scenes import node_scene as scene
from affine_bake.tests.support.scenes import shaped

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

INTERPOLATIONS = ["CONSTANT", "LINEAR", "EASE", "CARDINAL", "B_SPLINE"]
COLOR_MODES = [("RGB", "NEAR"), ("HSV", "NEAR"), ("HSV", "FAR"), ("HSV", "CW"), ("HSV", "CCW"),
               ("HSL", "NEAR"), ("HSL", "FAR"), ("HSL", "CW"), ("HSL", "CCW")]


def fill_ramp(color_ramp, seed: int) -> None:
    """2-5 stops at random positions with random colours and alphas."""
    rng = np.random.default_rng(seed)
    count = int(rng.integers(2, 6))
    elements = color_ramp.elements
    while len(elements) < count:
        elements.new(0.5)
    positions = np.sort(rng.uniform(0.0, 1.0, count))
    for el, pos in zip(elements, positions, strict=True):
        el.position = float(pos)
        el.color = tuple(float(c) for c in rng.uniform(0.0, 1.0, 4))


def ramp_scene(shape, interpolation, color_mode, hue, seed, output="Color"):
    obj, nt, tc, out = scene(shape)
    fac = shaped(nt, tc.outputs["Object"], loc=(0.5, 0.5, 0.5), rot=(0.0, 0.0, 0.4),
                 scale=(0.65, 0.5, 0.5))
    node = nt.nodes.new("ShaderNodeValToRGB")
    node.color_ramp.interpolation = interpolation
    node.color_ramp.color_mode = color_mode
    node.color_ramp.hue_interpolation = hue
    fill_ramp(node.color_ramp, seed)
    nt.links.new(fac, node.inputs["Fac"])
    nt.links.new(node.outputs[output], out)
    return obj


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("color_mode,hue", COLOR_MODES)
def test_color_ramp_matches_cycles_on_plane(interpolation, color_mode, hue):
    seed = INTERPOLATIONS.index(interpolation) * 31 + COLOR_MODES.index((color_mode, hue))
    assert_matches(ramp_scene("plane", interpolation, color_mode, hue, seed))


@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("color_mode,hue", [("RGB", "NEAR"), ("HSV", "FAR"), ("HSL", "CCW")])
@pytest.mark.parametrize("output", ["Color", "Alpha"])
def test_color_ramp_matches_cycles_on_sphere(interpolation, color_mode, hue, output):
    seed = 1000 + INTERPOLATIONS.index(interpolation)
    assert_matches(ramp_scene("sphere", interpolation, color_mode, hue, seed, output))


def fill_curve(curve, points, handle: str) -> None:
    """Replace a curve's points by `points` [(x, y)], all with one handle type."""
    pts = curve.points
    pts[0].location = points[0]
    pts[1].location = points[-1]
    for x, y in points[1:-1]:
        pts.new(x, y)
    for p in pts:
        p.handle_type = handle


CURVE_SHAPES = [
    [(0.0, 0.1), (0.3, 0.6), (0.7, 0.4), (1.0, 0.95)],
    [(0.05, 0.9), (0.5, 0.2), (0.95, 0.7)],
    [(0.1, 0.0), (0.25, 0.8), (0.6, 0.3), (0.8, 0.9), (0.9, 0.5)],
    [(0.2, 0.3), (0.8, 0.6)],
]


def curve_scene(shape, kind, handle, extend, fac=1.0):
    obj, nt, tc, out = scene(shape)
    value = shaped(nt, tc.outputs["Object"], loc=(0.5, 0.45, 0.5), rot=(0.2, 0.3, 0.6),
                   scale=(0.7, 0.75, 0.7))
    node = nt.nodes.new(kind)
    mapping = node.mapping
    mapping.extend = extend
    n_curves = {"ShaderNodeRGBCurve": 4, "ShaderNodeVectorCurve": 3, "ShaderNodeFloatCurve": 1}
    for i in range(n_curves[kind]):
        pts = CURVE_SHAPES[i % len(CURVE_SHAPES)]
        if kind == "ShaderNodeVectorCurve":  # its default range is [-1, 1]
            pts = [(2.0 * x - 1.0, 2.0 * y - 1.0) for x, y in pts]
        fill_curve(mapping.curves[i], pts, handle)
    mapping.update()
    fac_name = "Factor" if kind == "ShaderNodeFloatCurve" else "Fac"
    node.inputs[fac_name].default_value = fac
    in_name = {"ShaderNodeRGBCurve": "Color", "ShaderNodeVectorCurve": "Vector",
               "ShaderNodeFloatCurve": "Value"}[kind]
    nt.links.new(value, node.inputs[in_name])
    nt.links.new(node.outputs[0], out)
    return obj


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("kind", ["ShaderNodeRGBCurve", "ShaderNodeVectorCurve",
                                  "ShaderNodeFloatCurve"])
@pytest.mark.parametrize("handle", ["AUTO", "AUTO_CLAMPED", "VECTOR"])
@pytest.mark.parametrize("extend", ["EXTRAPOLATED", "HORIZONTAL"])
def test_curves_match_cycles(shape, kind, handle, extend):
    # extrapolated, the third vector curve falls from about -370 to -10000 between two
    # texels of the sphere: a jump at the float32 sample (measured 4e-4 relative, one texel)
    steep = kind == "ShaderNodeVectorCurve" and extend == "EXTRAPOLATED" and shape == "sphere"
    assert_matches(curve_scene(shape, kind, handle, extend), jumps=steep)


@pytest.mark.parametrize("kind", ["ShaderNodeRGBCurve", "ShaderNodeFloatCurve"])
def test_curves_with_partial_factor_match_cycles(kind):
    assert_matches(curve_scene("plane", kind, "AUTO", "EXTRAPOLATED", fac=0.6))


# --------------------------------------------------------------------------- the lookup
def test_lookup_range_is_exact_for_a_piecewise_linear_table():
    """Over random intervals the bounds contain, and are no wider than, the true range
    (sampled densely and at every table knot inside the interval)."""
    from affine_bake.aa_core import arithmetic

    rng = np.random.default_rng(7)
    size = ramp.RAMP_TABLE_SIZE
    table = np.cumsum(rng.normal(0.0, 0.05, (size + 1, 2)), axis=0)
    lo = rng.uniform(-0.3, 1.2, 400)
    hi = lo + rng.uniform(0.0, 0.2, 400) * rng.integers(0, 2, 400)
    xs = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, 201)[None, :]
    knots = np.arange(size + 1) / size
    inside = (knots[None, :] > lo[:, None]) & (knots[None, :] < hi[:, None])
    for extrapolate in (False, True):
        dense = ramp.lookup_points(table, xs.ravel(), True, extrapolate).reshape(400, 201, 2)
        for c in range(2):
            kv = np.broadcast_to(table[:, c], inside.shape)
            true_lo = np.minimum(dense[:, :, c].min(axis=1), np.where(inside, kv, np.inf).min(1))
            true_hi = np.maximum(dense[:, :, c].max(axis=1), np.where(inside, kv, -np.inf).max(1))
            for name in ("ia", "aa", "raa"):
                ar = arithmetic(name)
                (f,) = ar.inputs(lo[:, None], hi[:, None])
                blo, bhi = ar.bounds(ramp.lookup(ar, table, f, True, extrapolate)[c])
                assert np.all(blo <= true_lo) and np.all(bhi >= true_hi), name
                assert np.all(bhi - blo <= true_hi - true_lo + 1e-4), name


def test_lookup_is_affine_inside_one_segment():
    """A region inside one table segment gets a zero-error affine form in AA."""
    from affine_bake.aa_core import arithmetic

    table = np.linspace(0.0, 1.0, ramp.RAMP_TABLE_SIZE + 1)[:, None] ** 2
    ar = arithmetic("aa")
    lo = np.array([[10.2 / 256.0]])
    hi = np.array([[10.8 / 256.0]])
    (f,) = ar.inputs(lo, hi)
    (g,) = ramp.lookup(ar, table, f, True, False)
    d = g - (f * ((table[11, 0] - table[10, 0]) * 256.0))
    dlo, dhi = ar.bounds(d)
    assert dhi[0] - dlo[0] < 1e-5
