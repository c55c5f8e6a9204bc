"""Edges on texel boundaries: a UV checker at a power-of-two scale blended with a Magic
texture (a new user's material) is certified in every texel at the default settings.

Three things each left thousands of texels over before: the jump probe's boxes sat on a
dyadic grid and never crossed such edges (so it split nothing); the rounding of
floor(x) / 2 inside the checker's parity looked like a jump and took the split meant for
the edge; and trunc() of a box across 0 (Magic's fmod at the UV border) bounded as
[-1, 1] where it is 0.
"""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.aa_core import arithmetic
from affine_bake.bake import bake_texture
from affine_bake.shader_nodes.contract import JUMP_ANY
from affine_bake.shader_nodes.jumps import JumpRecorder
from affine_bake.shader_nodes.sampler import probe_points
from affine_bake.tests.support import stability_util as su

RES = 64
TOL = 1 / 256


def _checker_magic(nt):
    checker = su.texture(nt, "ShaderNodeTexChecker", su.uv_vector(nt),
                         values={"Scale": 8.0, "Color1": (0.9, 0.9, 0.9, 1.0),
                                 "Color2": (0.1, 0.1, 0.1, 1.0)}, out="Color")
    magic = su.texture(nt, "ShaderNodeTexMagic", su.uv_vector(nt), props={"turbulence_depth": 2},
                       values={"Scale": 2.0, "Distortion": 1.0}, out="Color")
    mix = nt.nodes.new("ShaderNodeMixRGB")
    mix.inputs["Fac"].default_value = 0.5
    nt.links.new(checker, mix.inputs["Color1"])
    nt.links.new(magic, mix.inputs["Color2"])
    return mix.outputs["Color"]


@pytest.mark.bpy
def test_a_checker_on_texel_edges_is_certified_everywhere():
    obj = su.fresh_plane()
    su.emit_material(obj, _checker_magic)
    s = su.sampler(obj)
    result = bake_texture(s, RES, tolerance=TOL, margin=0, jobs=1)
    assert s.split_kinds() == JUMP_ANY  # the probe sees the aligned edges
    assert result.stats["pixels_over_tolerance"] == 0
    assert result.stats["certified_max_error"] <= TOL
    checked = su.check_bake(s, result, k=8)
    assert checked["outside"] == 0 and checked["nan_bounds"] == 0


@pytest.mark.parametrize("method", ["aa", "raa", "ia"])
def test_trunc_across_zero_is_zero(method):
    ar = arithmetic(method)
    x = ar.from_range(np.array([-1e-6, -0.7, 0.3]), np.array([0.25, 0.2, 1.6]))
    lo, hi = ar.bounds(ar.trunc(x))
    # across 0 inside (-1, 1): 0 (to the engine's outward rounding of 0 + 0); a jump
    np.testing.assert_allclose(np.stack([lo, hi]), [[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                               rtol=1e-6, atol=1e-290)
    tau = 2.0 * np.pi
    lo, hi = ar.bounds(ar.fmod(x, tau))  # fmod through trunc stays x across 0
    xl, xh = ar.bounds(x)
    slack = 1e-6 * (1.0 + np.abs(np.stack([xl, xh])))  # float32 rounding of x - 0 b
    assert np.all(lo >= xl - slack[0]) and np.all(hi <= xh + slack[1])


def test_a_rounding_tie_at_an_integer_is_no_jump():
    ar = arithmetic("aa")
    k = ar.from_range(np.array([2.0, 1.5]), np.array([2.0, 2.5]))
    recorder = JumpRecorder(ar, 2)
    try:
        ar.floor(k / 2.0)  # 2 / 2, rounded outward in float32 style, straddles 1
        ar.floor(k * 1.0)  # a real jump in the second row only
    finally:
        recorder.remove()
    assert recorder.jumped.tolist() == [False, True]


def test_probe_points_do_not_align_with_dyadic_edges():
    pts = probe_points(1024)
    assert pts.min() > 0.0 and pts.max() < 1.0
    for n in (8, 16, 64, 256):  # distance to the nearest multiple of 1/n, in cells
        off = np.abs(pts * n - np.round(pts * n))
        assert np.percentile(off, 10) > 0.03, n  # spread over the cell, not on its edges
