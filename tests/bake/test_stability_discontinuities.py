"""Stability catalogue, discontinuities (docs/stability.md §1): every jump the node set has
(Checker, floor/fract/modulo, compare/step, Color Ramp Constant, Brick mortar, Voronoi
borders and ties, Gradient's radial seam, Wave saw) built in bpy on a plane.

For each: aa/raa/ia bounds over 16 × 16 and 15 × 15 UV boxes hold 9 × 9 dense point samples
per box (box edges included), no bound is NaN, AA is never wider than IA, Cycles' 1-spp
samples lie inside the bounds, and one bounds call stays well under a time limit.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from affine_bake.tests.support import stability_cases as sc
from affine_bake.tests.support import stability_util as su

pytestmark = pytest.mark.bpy

TIME_LIMIT = 10.0  # s per bounds call of ≤ 256 boxes (measured ≤ 0.25 s)


@pytest.fixture(params=sorted(sc.DISCONTINUITIES))
def case(request):
    obj = su.fresh_plane()
    su.emit_material(obj, sc.DISCONTINUITIES[request.param])
    return request.param, obj, su.sampler(obj)


def test_bounds_hold_dense_samples(case):
    name, obj, s = case
    for n in (16, 15):  # box edges on the jumps (16: many jumps sit at k/16) and across them
        meas = su.measure(s, *su.grid_boxes(n), k=9)
        su.assert_sound(meas)
        assert meas.point_nan == 0
        for m, st in meas.methods.items():
            assert st.seconds < TIME_LIMIT, (m, st.seconds)
            assert st.unbounded == 0, f"{name} {m}: a bounded texture gave an infinite bound"
        assert meas.methods["aa"].width <= meas.methods["ia"].width * (1 + 1e-9) + 1e-12


@pytest.mark.cycles
@pytest.mark.parametrize("method", su.METHODS)
def test_cycles_samples_inside(case, method):
    name, obj, _ = case
    bad, widths = su.cycles_violations(obj, method, regions=8, per_region=4)
    assert bad == 0, f"{name}: {bad} Cycles samples outside the {method} bounds"
    assert np.isfinite(widths).all()


def test_exact_away_from_jumps():
    """Where a box avoids the jump the bound is exact up to the outward rounding (2^-21
    relative): floor(7.3 u) over boxes between integers of 7.3 u is {k}; a box across one
    is [k - 1, k]."""
    obj = su.fresh_plane()
    su.emit_material(obj, sc.floor_)
    s = su.sampler(obj)
    edges = np.arange(1, 8) / 7.3
    lo = np.stack([edges[:-1] + 0.01, np.full(6, 0.2)], 1)
    hi = np.stack([edges[1:] - 0.01, np.full(6, 0.3)], 1)
    across_lo = np.stack([edges[:-1] - 0.01, np.full(6, 0.2)], 1)
    across_hi = across_lo + [0.02, 0.1]
    for m in su.METHODS:
        blo, bhi = s.bounds(lo, hi, m)
        np.testing.assert_allclose(blo[:, 0], np.arange(1, 7), rtol=2**-20, atol=0)
        np.testing.assert_allclose(bhi[:, 0], np.arange(1, 7), rtol=2**-20, atol=0)
        alo, ahi = s.bounds(across_lo, across_hi, m)
        np.testing.assert_allclose(alo[:, 0], np.arange(0, 6), rtol=2**-20, atol=1e-12)
        np.testing.assert_allclose(ahi[:, 0], np.arange(1, 7), rtol=2**-20, atol=0)


CHECKER_INSIDE = np.array([[0.02, 0.02], [0.22, 0.02], [0.42, 0.62], [0.62, 0.22]])  # + 0.15


def _checker_inside_widths():
    obj = su.fresh_plane()
    su.emit_material(obj, sc.checker)
    s = su.sampler(obj)
    lo, hi = CHECKER_INSIDE, CHECKER_INSIDE + 0.15
    pts = s.points(0.5 * (lo + hi))
    out = {}
    for m in su.METHODS:
        blo, bhi = s.bounds(lo, hi, m)
        assert np.all((blo <= pts) & (pts <= bhi))
        out[m] = (bhi - blo).max(axis=1)
    return out


def test_checker_interior_boxes_exact():
    """Checker: every box inside one square bounds to that square's colour exactly."""
    w = _checker_inside_widths()
    for m in su.METHODS:
        assert np.all(w[m] <= 1e-6), (m, w[m])


@pytest.mark.parametrize("method", su.METHODS)
def test_mod_floored_of_exact_multiple(method):
    from affine_bake.aa_core import arithmetic

    ar = arithmetic(method)
    for a in (0.0, 2.0, 6.0):
        lo, hi = ar.bounds(ar.mod_floored(ar.from_range(np.array([a]), np.array([a])), 2.0))
        assert lo[0] >= -1e-6 and hi[0] <= 1e-6, (a, lo, hi)


@pytest.mark.parametrize("method", su.METHODS)
def test_mod_floored_from_exact_multiple_tight_and_sound(method):
    """A range starting at an exact multiple bounds tightly ([2, 3] mod 2 in [0, 1], not
    [0, 2)); a quotient that is an integer only in real arithmetic (3 mod -0.6: the float
    quotient rounds to -5, the real one is just below) keeps both float outcomes."""
    from affine_bake.aa_core import arithmetic

    ar, pa = arithmetic(method), arithmetic("point")
    cases = [(2.0, 3.0, 2.0), (-4.0, -3.5, 2.0), (2.0, 3.0, -2.0), (3.0, 3.0, -0.6),
             (0.5, 0.5, 0.25), (6.0, 6.0, 3.0)]
    for alo, ahi, b in cases:
        lo, hi = ar.bounds(ar.mod_floored(ar.from_range(np.array([alo]), np.array([ahi])), b))
        xs = np.linspace(alo, ahi, 1001)
        ys = pa.mod_floored(xs, b)
        assert (ys >= lo[0]).all() and (ys <= hi[0]).all(), (alo, ahi, b, lo, hi)
        if (alo, ahi, b) == (2.0, 3.0, 2.0):
            assert hi[0] <= 1.0 + 1e-5, (lo, hi)


def test_point_sampling_misses_jumps():
    """The catalogue's point-sampling column: a 2 × 2 sample per box misses (sees less than
    half of) the jump in a large share of the boxes that straddle one; the range methods
    never do. Voronoi ties (randomness 0) put cell borders exactly between samples."""
    obj = su.fresh_plane()
    su.emit_material(obj, sc.voronoi_ties)
    meas = su.measure(su.sampler(obj), *su.grid_boxes(16), k=9)
    assert meas.straddle > 0.3
    assert meas.point_miss > 0.9  # measured 1.00: the 2 × 2 samples sit inside one cell
    su.assert_sound(meas)


@pytest.mark.parametrize("name", ["checker", "wave_saw"])
def test_bake_reports_jumps(name):
    """The baker refines a jump to the default depth (1/8 texel), then deeper only where
    the tolerance needs it (stats.deepened, at most 1/64 texel), keeps the straddling
    leaves it cannot certify (flag LIMIT) and counts their texels in
    pixels_over_tolerance; texels hold the sampled texel mean, nothing is NaN, and the
    bake stays within its region budget."""
    from affine_bake.bake import bake_texture

    obj = su.fresh_plane()
    su.emit_material(obj, sc.DISCONTINUITIES[name])
    s = su.sampler(obj)
    t = time.perf_counter()
    r = bake_texture(s, resolution=16, method="aa", margin=0)
    assert time.perf_counter() - t < 60
    st = r.stats
    assert st["max_depth_reached"] <= 4 + 6  # log2(16) + DEEPEST_SUBTEXEL
    deeper = st["deepened"]
    assert deeper and st["max_depth_reached"] == max(d["level"] for d in deeper)
    over = st["pixels_over_tolerance"]
    if over:  # what stays over is at the limit, and said so
        assert st["certified_max_error"] > st["tolerance"]
        assert any(f"level {st['max_depth_reached']}" in w for w in st["warnings"])
    assert st["area_samples"] <= 4 * 16 * 16 * 64  # below 1/8-texel leaves everywhere
    chk = su.check_bake(s, r)
    assert chk["nan_value"] == 0 and chk["nan_bounds"] == 0
    assert chk["outside"] == 0


def _brick_squashed_to_zero(nt, out="Fac"):
    t = nt.nodes.new("ShaderNodeTexBrick")
    t.offset_frequency, t.squash_frequency, t.offset, t.squash = 1, 1, 0.0, 0.0
    nt.links.new(su.uv_vector(nt), t.inputs["Vector"])
    return t.outputs[out]


@pytest.mark.cycles
@pytest.mark.parametrize("out", ["Fac", "Color"])
def test_brick_zero_width_matches_cycles(out):
    """Brick width 0 (squash 0): Blender 5.0 keeps x = px + offset and bakes mortar (Fac 1);
    5.1+ makes x NaN, which Cycles' min drops, so Fac is the row's mortar and Color the
    row's tint (brick INT_MIN). Points match and Cycles' samples lie in the bounds (found
    by test_random_graphs)."""
    from affine_bake.tests.support import cycles_check

    obj = su.fresh_plane()
    su.emit_material(obj, lambda nt: _brick_squashed_to_zero(nt, out))
    ours, cycles, covered = cycles_check.point_errors(obj, resolution=32)
    assert np.abs(ours - cycles)[covered].max() < 1e-4
    for m in su.METHODS:
        assert su.cycles_violations(obj, m, regions=4, per_region=2)[0] == 0, m


def _brick_zero_row_height(nt):
    t = nt.nodes.new("ShaderNodeTexBrick")
    nt.links.new(su.uv_vector(nt), t.inputs["Vector"])
    t.inputs["Row Height"].default_value = 0.0
    return t.outputs["Fac"]


@pytest.mark.cycles
def test_brick_zero_row_height_matches_cycles():
    """Row Height 0: Cycles' row is int(floor(py / 0)) = INT_MIN and y = py - 0 · row = py,
    so everything is mortar (Fac 1); points match Cycles and every method's bounds hold
    both the points and Cycles' samples (found by test_random_graphs, IR-direct)."""
    from affine_bake.tests.support import cycles_check

    obj = su.fresh_plane()
    su.emit_material(obj, _brick_zero_row_height)
    ours, cycles, covered = cycles_check.point_errors(obj, resolution=8)
    assert np.abs(ours - cycles)[covered].max() < 1e-4
    s = su.sampler(obj)
    su.assert_sound(su.measure(s, *su.grid_boxes(8), k=5))
    for m in su.METHODS:
        assert su.cycles_violations(obj, m, regions=4, per_region=2)[0] == 0, m


def test_brick_zero_row_height_refused_from_blender_5_1():
    """5.1+ computes NaN for a Brick with Row Height 0 (0 x infinity): refused up front,
    naming the node; older Blenders bake it (test above)."""
    import bpy

    from affine_bake import api
    from affine_bake.shader_nodes import translate
    from affine_bake.shader_nodes.errors import UnsupportedVersionError

    assert "Row Height 0" in translate.version_gap(
        "ShaderNodeTexBrick", {}, (5, 1, 2), values={"Row Height": 0.0})
    assert translate.version_gap("ShaderNodeTexBrick", {}, (5, 0, 1),
                                 values={"Row Height": 0.0}) is None
    assert translate.version_gap("ShaderNodeTexBrick", {}, (5, 2, 4),
                                 values={"Row Height": 0.25}) is None
    obj = su.fresh_plane()
    su.emit_material(obj, _brick_zero_row_height)
    if bpy.app.version < translate.BRICK_FLOAT_CELLS:
        api.Sampler(obj)
        return
    with pytest.raises(UnsupportedVersionError, match="'Brick Texture'.*Row Height 0"):
        api.Sampler(obj)


def _brick_linked_row_height(nt):
    """Row Height = 0.25 where U > 0.5, else 0 (a linked Math node)."""
    t = nt.nodes.new("ShaderNodeTexBrick")
    uv = su.uv_vector(nt)
    nt.links.new(uv, t.inputs["Vector"])
    xyz = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(uv, xyz.inputs["Vector"])
    right = nt.nodes.new("ShaderNodeMath")
    right.operation = "GREATER_THAN"
    nt.links.new(xyz.outputs["X"], right.inputs[0])
    right.inputs[1].default_value = 0.5
    height = nt.nodes.new("ShaderNodeMath")
    height.operation = "MULTIPLY"
    nt.links.new(right.outputs["Value"], height.inputs[0])
    height.inputs[1].default_value = 0.25
    nt.links.new(height.outputs["Value"], t.inputs["Row Height"])
    return t.outputs["Color"]


@pytest.mark.cycles
def test_brick_linked_row_height_reaching_zero_matches_cycles():
    """A linked Row Height that is 0 on part of the surface: Blender 5.1+ computes NaN there
    (baked 0), older ones mortar; points match Cycles, bounds hold Cycles' samples, and
    from 5.1 the boxes where it may be 0 are unbounded while the others stay bounded."""
    import bpy

    from affine_bake.shader_nodes import translate
    from affine_bake.tests.support import cycles_check

    obj = su.fresh_plane()
    su.emit_material(obj, _brick_linked_row_height)
    ours, cycles, covered = cycles_check.point_errors(obj, resolution=8)
    assert np.abs(ours - cycles)[covered].max() < 1e-4
    regions = 4
    for m in su.METHODS:
        bad, _ = su.cycles_violations(obj, m, regions=regions, per_region=2,
                                      unbounded=regions * regions * 3)
        assert bad == 0, m
    lo, hi = su.grid_boxes(regions)
    bounds = su.sampler(obj).bounds(lo, hi, method="aa")
    finite = np.isfinite(bounds.lo).all(axis=1) & np.isfinite(bounds.hi).all(axis=1)
    right = lo[:, 0] > 0.5  # a box reaching U = 0.5 sees Row Height 0 (0.5 > 0.5 is false)
    assert finite[right].all()
    assert finite[~right].all() == (bpy.app.version < translate.BRICK_FLOAT_CELLS)


def _brick_negative(nt):
    t = nt.nodes.new("ShaderNodeTexBrick")
    t.offset_frequency, t.squash_frequency, t.offset, t.squash = 1, 2, 0.0, 0.5
    nt.links.new(su.uv_vector(nt), t.inputs["Vector"])
    t.inputs["Brick Width"].default_value = -1.0
    t.inputs["Mortar Smooth"].default_value = -1.0
    return t.outputs["Color"]


@pytest.mark.cycles
@pytest.mark.parametrize("method", su.METHODS)
def test_brick_negative_width_and_smooth_bounds(method):
    """Brick Width -1 with Mortar Smooth -1 (Fac 0 everywhere, so the tint shows): a
    negative width reverses floor((x + offset) / width) over a box, and the tint's cell
    range must take both ends' floors in order (it missed 63 of 256 Cycles samples when
    it enumerated none); dense points and Cycles' samples inside (found by
    test_random_graphs)."""
    obj = su.fresh_plane()
    su.emit_material(obj, _brick_negative)
    bad, _ = su.cycles_violations(obj, method, regions=8, per_region=2)
    assert bad == 0
    meas = su.measure(su.sampler(obj), *su.grid_boxes(8), k=5, methods=(method,))
    su.assert_sound(meas, methods=(method,))
