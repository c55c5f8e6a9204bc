"""Edges on texel boundaries: a UV checker at a power-of-two scale blended with a Magic
texture (a new user's material), and a checker on the object coordinates of a flat plane,
are certified in every texel at the default settings.

Three things each left thousands of texels over before: the jump probe's boxes sat on a
dyadic grid and never crossed such edges (so it split nothing); the rounding of
floor(x) / 2 inside the checker's parity looked like a jump and took the split meant for
the edge; trunc() of a box across 0 (Magic's fmod at the UV border) bounded as
[-1, 1] where it is 0; and the plane's object z, exactly 0 in Cycles, was widened by the
rounding of the other channels, so the checker's z cell was undecided in every texel.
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


def _checker_object(nt):
    return su.texture(nt, "ShaderNodeTexChecker", su.uv_vector(nt, "Object"),
                      values={"Scale": 5.0}, out="Color")


@pytest.mark.bpy
def test_a_checker_on_object_coordinates_of_a_flat_plane_is_certified():
    """z is 0 at every corner of a plane at the origin and Cycles' object coordinates
    keep it 0 (no other channel mixes into it), so the checker's nudge (z + 1e-6) keeps
    every texel inside cell 0 of z: decided, not a jump in every texel."""
    obj = su.fresh_plane()
    su.emit_material(obj, _checker_object)
    s = su.sampler(obj)
    result = bake_texture(s, RES, tolerance=TOL, margin=0, jobs=1)
    assert result.stats["pixels_over_tolerance"] == 0
    assert su.check_bake(s, result, k=8)["outside"] == 0
    violations, _ = su.cycles_violations(obj, "aa", regions=RES, per_region=1)
    assert violations == 0


def _cube(rotated: bool = False):
    import bpy

    from affine_bake.tests.support import oracle

    oracle.reset_scene()
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.active_object
    if rotated:
        obj.rotation_euler = (0.3, 0.2, 0.1)
        obj.location = (0.25, 0.0, 0.0)
        bpy.context.view_layer.update()
    return obj


def _checker(coords: str | None, scale: float):
    def build(nt):
        vector = None if coords is None else su.uv_vector(nt, coords)
        return su.texture(nt, "ShaderNodeTexChecker", vector, values={"Scale": scale},
                          out="Color")
    return build


@pytest.mark.bpy
@pytest.mark.parametrize("coords, scale", [("Object", 5.0), (None, 5.0), (None, 4.0)])
def test_a_checker_on_the_faces_of_a_cube_is_certified(coords, scale):
    """A cube face holds one object (and generated) coordinate constant at the face's
    value, on a cell edge of the checker for an integer scale. Cycles' nudge decides the
    cell, by a few float32 ulps: `checker._float32_cells` decides it alike, from that
    channel's exact constant (`mesh.exact_channels`). Every texel but the corners of
    squares smaller than two texels is certified (before: all texels on Object, half on
    Generated, the default coordinates, were over), and Cycles' texel centres lie inside
    the texel bounds."""
    obj = _cube()
    su.emit_material(obj, _checker(coords, scale))
    s = su.sampler(obj)
    result = bake_texture(s, RES, tolerance=TOL, margin=0, jobs=1)
    covered = int((result.coverage > 0).sum())
    assert result.stats["pixels_over_tolerance"] <= 0.06 * covered
    assert su.check_bake(s, result, k=8)["outside"] == 0
    violations, _ = su.cycles_violations(obj, "aa", regions=RES, per_region=1)
    assert violations == 0


@pytest.mark.bpy
def test_a_moved_and_rotated_cube_keeps_its_coordinates_rounding():
    """No channel of a rotated object is exact: the generic rounding radius, still sound
    against Cycles at every texel centre."""
    from affine_bake.shader_nodes.mesh import exact_channels

    obj = _cube(rotated=True)
    su.emit_material(obj, _checker("Object", 5.0))
    m = np.array(obj.matrix_world)
    assert not exact_channels("object", m).any() and not exact_channels("P", m).any()
    violations, _ = su.cycles_violations(obj, "aa", regions=RES, per_region=1)
    assert violations == 0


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
