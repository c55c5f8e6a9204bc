"""Stability catalogue, frequency beyond the texel rate (docs/stability.md §5): Noise,
Voronoi, Magic and White Noise at scales where one texel holds hundreds of cells.

Bounds stay wide but correct (dense samples and Cycles inside). The baker does not
refine forever: it stops at max_depth (or the region budget), reports the texels over
tolerance and the certified error, and keeps NaN out.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from affine_bake.tests.support import stability_cases as sc
from affine_bake.tests.support import stability_util as su
from affine_bake.tests.support.stability_util import texture, uv_vector

pytestmark = pytest.mark.bpy

HIGH = {
    "noise_5000": sc.texture_scaled("ShaderNodeTexNoise", 5000.0, "Color"),
    "voronoi_5000": sc.texture_scaled("ShaderNodeTexVoronoi", 5000.0, "Color"),
    "magic_5000": sc.texture_scaled("ShaderNodeTexMagic", 5000.0, "Color"),
    "wave_5000": sc.texture_scaled("ShaderNodeTexWave", 5000.0, "Color"),
    "white_noise": lambda nt: texture(nt, "ShaderNodeTexWhiteNoise", uv_vector(nt),
                                      out="Color"),
}


def _sampler(build):
    obj = su.fresh_plane()
    su.emit_material(obj, build)
    return obj, su.sampler(obj)


@pytest.mark.cycles
@pytest.mark.parametrize("name", sorted(HIGH))
def test_wide_but_correct(name):
    obj, s = _sampler(HIGH[name])
    meas = su.measure(s, *su.grid_boxes(8), k=9)
    su.assert_sound(meas)
    for st in meas.methods.values():
        assert st.unbounded == 0
        assert st.width >= 0.5 * meas.true  # wide: the whole local range
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=4)
    assert bad == 0


@pytest.mark.parametrize("max_depth", [5, 6])
def test_bake_stops_at_max_depth_and_reports(max_depth):
    """Noise scale 5000 baked at 16²: every texel stays over tolerance; the bake ends at
    max_depth with at most 4^max_depth leaves (+ the coarser levels), reports all covered
    texels in pixels_over_tolerance and a certified max error ≈ the noise's half range."""
    from affine_bake.bake import bake_texture

    _, s = _sampler(HIGH["noise_5000"])
    t = time.perf_counter()
    r = bake_texture(s, resolution=16, method="aa", margin=0, max_depth=max_depth)
    dt = time.perf_counter() - t
    st = r.stats
    assert dt < 60
    assert st["max_depth_reached"] == max_depth
    assert st["leaves"] == 4 ** max_depth
    # the refinement proper, and at most one boundary-band try per texel beside it
    assert st["area_samples"] - st["band_samples"] < 2 * 4 ** max_depth
    assert st["band_samples"] <= 256
    assert st["pixels_over_tolerance"] == st["covered_texels"] == 256
    assert 0.3 < st["certified_max_error"] < 0.6
    chk = su.check_bake(s, r)
    assert chk["nan_value"] == chk["nan_bounds"] == chk["outside"] == 0


def test_bake_region_budget():
    """max_regions caps the work: the refinement keeps the parents as leaves (BUDGET flag)
    and says so in stats["detail"]["budget_leaves"]."""
    from affine_bake.bake import bake_texture

    _, s = _sampler(HIGH["voronoi_5000"])
    r = bake_texture(s, resolution=16, method="aa", margin=0, max_regions=500)
    st = r.stats
    assert st["area_samples"] <= 500 + 64
    assert st["detail"]["budget_leaves"] > 0
    assert st["pixels_over_tolerance"] == 256
    chk = su.check_bake(s, r)
    assert chk["nan_value"] == chk["nan_bounds"] == chk["outside"] == 0


def test_white_noise_is_full_range_on_meshes():
    """White Noise changes between any two floats, and on a mesh even a zero-width UV box
    has an interpolated coordinate known only to INTERP_REL (2e-6 relative, Cycles'
    float32 interpolation): [0, 1] over every box, holding the point value."""
    _, s = _sampler(HIGH["white_noise"])
    pts = np.array([[0.25, 0.5], [0.7, 0.1]])
    val = s.points(pts)
    for m in su.METHODS:
        lo, hi = s.bounds(pts, pts + 1e-3, m)
        assert (lo <= 1e-6).all() and (hi >= 1 - 1e-6).all()
        lo, hi = s.bounds(pts, pts, m)
        assert np.all((lo <= val) & (val <= hi))
        assert (lo <= 1e-6).all() and (hi >= 1 - 1e-6).all()


def test_bake_ia_with_api_sampler():
    """bake_texture(api.Sampler, method="ia") runs (it raised ValueError while
    Sampler.bounds returned w = None for IA and refine reshaped it)."""
    from affine_bake.bake import bake_texture

    _, s = _sampler(sc.checker)
    r = bake_texture(s, resolution=16, method="ia", margin=0)
    assert r.stats["pixels_over_tolerance"] > 0
