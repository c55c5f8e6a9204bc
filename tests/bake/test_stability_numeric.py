"""Stability catalogue, numeric edge cases (docs/stability.md §3): coordinates near the noise
precision wrap (1e5, 1e6), tiny and zero-width regions, very large scale factors, values
beyond float32 and NaN / inf socket defaults.

Bounds must stay conservative (dense samples and Cycles inside) and NaN-free; non-finite
values follow Cycles (its film writes 0 for a non-finite sample: values.cycles_finite).
"""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.shader_nodes.nodes import perlin
from affine_bake.tests.support import stability_cases as sc
from affine_bake.tests.support import stability_util as su
from affine_bake.tests.support.stability_util import math, uv_components

pytestmark = pytest.mark.bpy

FLT_MAX = float(np.finfo(np.float32).max)


def _sampler(build):
    obj = su.fresh_plane()
    su.emit_material(obj, build)
    return obj, su.sampler(obj)


@pytest.mark.cycles
@pytest.mark.parametrize("name", sorted(sc.NEAR_WRAP))
def test_noise_near_precision_wrap(name):
    """Noise at 1e5 and 1e6 (Cycles wraps coordinates with fmod(p, 1e5), +0.5 from 1e6):
    8 × 8 boxes across the wrap; dense samples and Cycles inside, no NaN."""
    obj, s = _sampler(sc.NEAR_WRAP[name])
    boxes = su.grid_boxes(4) if name.endswith("4d") else su.grid_boxes(8)
    su.assert_sound(su.measure(s, *boxes, k=5))
    for m in ("aa", "ia"):
        bad, _ = su.cycles_violations(obj, m, regions=8, per_region=2)
        assert bad == 0, (name, m, bad)


# bound width floors over boxes of 1e-9 (measured: 2.92e-5, 3.16e-3, 0.362, 1.020003), 10 %
# above: every operation widens by 2^-21 relative, i.e. by ~0.05 per operation at 1e5. At
# 1e6 the bound is the Fac's global range, 0.5 ± 0.5·NOISE_BOUND[3] (width 1.02), and no wider
# than that plus its outward rounding.
WIDTH_FLOOR = {0.0: 3.2e-5, 1e3: 3.5e-3, 1e5 - 10.5: 0.4,
               1e6 + 10.5: perlin.NOISE_BOUND[3] + 1e-5}


@pytest.mark.parametrize("offset", sorted(WIDTH_FLOOR))
def test_tiny_boxes_far_from_origin(offset):
    """Noise over boxes of width 1e-1 .. 1e-9 at coordinate offsets 0 .. 1e6: conservative,
    and the bound width stops shrinking at a floor set by the offset (the outward rounding
    is relative), below the documented value."""
    _, s = _sampler(sc.noise_at(offset))
    c = np.array([[0.3, 0.3], [0.6, 0.4], [0.45, 0.7], [0.8, 0.8]])
    for w in (1e-1, 1e-4, 1e-9):
        meas = su.measure(s, c, c + w, k=3)
        su.assert_sound(meas)
        if w <= 1e-9:
            assert max(st.width for st in meas.methods.values()) <= WIDTH_FLOOR[offset]


ALL_CASES = {**sc.DISCONTINUITIES, **sc.SINGULAR}


@pytest.mark.parametrize("name", sorted(ALL_CASES))
def test_zero_width_boxes_on_jumps(name):
    """Degenerate boxes (lo == hi) at 17 × 17 points including u, v = k/16, 0.5, 0.2·k (the
    jumps and singular points of the catalogue's cases): each bound holds the point value,
    never NaN; and boxes of width 1e-9 around them too."""
    _, s = _sampler(ALL_CASES[name])
    t = np.unique(np.concatenate([np.linspace(0, 1, 17), np.arange(6) * 0.2,
                                  np.arange(1, 8) / 7.3]))
    t = t[(t > 0) & (t < 1)]
    uu, vv = np.meshgrid(t, [0.2, 0.5, 0.3125])
    pts = np.stack([uu.ravel(), vv.ravel()], axis=1)
    val = s.points(pts)
    for w in (0.0, 1e-9):
        for m in su.METHODS:
            lo, hi = s.bounds(pts - w, pts + w, m)
            assert not np.isnan(lo).any() and not np.isnan(hi).any(), (name, m, w)
            inside = (lo <= val) & (val <= hi)
            assert inside.all(), (name, m, w, pts[~inside.all(axis=1)][:3])


@pytest.mark.cycles
@pytest.mark.parametrize("name", sorted(sc.LARGE_SCALE))
def test_large_scale_factors(name):
    """Scale 1e6..1e8: far beyond the texel rate; bounds degrade to the full range of the
    texture but stay conservative against dense samples and Cycles."""
    obj, s = _sampler(sc.LARGE_SCALE[name])
    meas = su.measure(s, *su.grid_boxes(8), k=7)
    su.assert_sound(meas)
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=2)
    assert bad == 0


# --------------------------------------------------------------------------- non-finite
def _exp100(nt):
    u, _ = uv_components(nt)
    return math(nt, "EXPONENT", math(nt, "MULTIPLY", u, 100.0))


def _times_1e60(nt):
    u, _ = uv_components(nt)
    return math(nt, "MULTIPLY", math(nt, "MULTIPLY", u, 1e30), 1e30)


def _plus_default(value):
    def build(nt):
        u, _ = uv_components(nt)
        out = math(nt, "ADD", u, 0.0)
        out.node.inputs[1].default_value = value
        return out
    return build


def test_inf_default_is_clamped_by_blender():
    """Blender stores an inf socket default as ±FLT_MAX (the socket's hard range); NaN is
    stored as NaN."""
    obj = su.fresh_plane()
    stored = {}

    def build(nt):
        out = math(nt, "ADD", 0.0, 0.0)
        for i, v in enumerate((float("inf"), float("nan"))):
            out.node.inputs[i].default_value = v
            stored[i] = out.node.inputs[i].default_value
        return out

    su.emit_material(obj, build)
    assert stored[0] == FLT_MAX and np.isnan(stored[1])


@pytest.mark.cycles
@pytest.mark.parametrize("build", [_exp100, _times_1e60, _plus_default(float("inf"))],
                         ids=["exp100u", "u*1e60", "u+inf_default"])
def test_float32_overflow_matches_cycles(build):
    obj, _ = _sampler(build)
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=2)
    assert bad == 0


@pytest.mark.cycles
def test_nan_default_refused_or_matched():
    import bpy

    from affine_bake.shader_nodes.errors import BakeInputError
    from affine_bake.tests.support import cycles_check, oracle

    obj = su.fresh_plane()
    su.emit_material(obj, _plus_default(float("nan")))
    cycles = oracle.bake_emit(obj, resolution=4)
    if bpy.app.version >= (5, 2, 0):  # Cycles 5.2 reads the NaN value as 0: u + 0
        u = oracle.bake_sample_uvs(4)[:, 0].reshape(4, 4)
        assert np.allclose(cycles[..., 0], u, atol=1e-6)
        ours, cyc, covered = cycles_check.point_errors(obj, resolution=4)
        assert np.abs(ours - cyc)[covered].max() < 1e-6
        return
    assert np.all(cycles == 0.0)  # Cycles' answer: the sample is discarded
    try:
        s = su.sampler(obj)
    except BakeInputError as exc:
        assert "Math" in str(exc) and "nan" in str(exc).lower()
        return
    uv = np.array([[0.3, 0.4]])
    assert not np.isnan(s.points(uv)).any()
    lo, hi = s.bounds(uv - 0.1, uv + 0.1, "aa")
    assert not np.isnan(lo).any() and not np.isnan(hi).any()
    assert (lo <= 0).all() and (hi >= 0).all()


def _duplicate_point_curve(nt):
    """RGB Curves with two R points at x = 0, the combined curve holding 0 up to x = 0.5,
    extrapolated: Blender's own table (CurveMapping.evaluate) is NaN below x = 0."""
    c = nt.nodes.new("ShaderNodeRGBCurve")
    c.mapping.curves[0].points.new(0.0, 0.0)
    c.mapping.curves[3].points.new(0.5, 0.0)
    c.mapping.extend = "EXTRAPOLATED"
    c.mapping.update()
    nt.links.new(su.uv_vector(nt), c.inputs["Color"])
    return c.outputs[0]


@pytest.mark.cycles
def test_nan_curve_table_refused_or_matched():

    from affine_bake.shader_nodes.errors import BakeInputError
    from affine_bake.tests.support import oracle

    obj = su.fresh_plane()
    su.emit_material(obj, _duplicate_point_curve)
    cycles = oracle.bake_emit(obj, resolution=8)
    assert np.isfinite(cycles).all() and (cycles[:, :4, 0] == 0).all()
    try:
        s = su.sampler(obj)
    except BakeInputError as exc:
        assert "RGB Curves" in str(exc)
        return
    assert not np.isnan(s.points(oracle.bake_sample_uvs(8))).any()
    for m in su.METHODS:
        bad, _ = su.cycles_violations(obj, m, regions=8, per_region=1)
        assert bad == 0, m


def test_cycles_finite_rule():
    """values.cycles_finite is Cycles' film_clamp_light: each NaN / inf / beyond-float32
    channel becomes 0, then the whole sample is 0 where the float32 sum of |channels|
    overflows; a 1-channel target counts as grey. cycles_finite_bounds joins 0 into the
    boxes that may produce such values and turns NaN bounds infinite."""
    from affine_bake.shader_nodes.values import cycles_finite, cycles_finite_bounds

    big = 1.2e38  # finite in float32; three of them overflow the sum
    v = np.array([[np.nan, 1.0, -2.0], [big, big, -big], [4e38, 1.0, 1.0], [1e38, 1e38, 1.0]])
    assert np.array_equal(cycles_finite(v), [[0, 1, -2], [0, 0, 0], [0, 1, 1],
                                             [1e38, 1e38, 1.0]])
    assert np.array_equal(cycles_finite(np.array([[big], [1e38], [np.inf]])), [[0], [1e38], [0]])
    lo = np.array([[1.0, 1.0, 1.0], [np.nan, 1.0, 1.0], [1.0, 1.0, 1.0], [np.inf, 1.0, 1.0]])
    hi = np.array([[2.0, 2.0, 2.0], [np.nan, 2.0, 2.0], [big, big, big], [-np.inf, 1.0, 1.0]])
    rows = np.array([True, True, True, False])
    blo, bhi, zeroed = cycles_finite_bounds(lo, hi, rows)
    assert zeroed.tolist() == [False, True, True, False]
    assert np.array_equal(blo[:3], [[1, 1, 1], [-np.inf, 0, 0], [0, 0, 0]])
    assert np.array_equal(bhi[:3], [[2, 2, 2], [np.inf, 2, 2], [big, big, big]])
    _, _, zeroed = cycles_finite_bounds(lo[2:3], np.array([[big, big, 1.0]]), rows[:1])
    assert not zeroed.any()  # 2.4e38 + 1: the sum cannot overflow
    assert np.isinf(blo[3, 0]) and np.isinf(bhi[3, 0])  # rows not selected: untouched
