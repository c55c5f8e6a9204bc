"""Stability catalogue, geometry (docs/stability.md §6): no UV map, overlapping UVs, zero-area
and degenerate triangles, UVs far outside [0, 1], n-gons, modifiers, big meshes and
objects with several materials.

Bounds stay conservative (dense samples and Cycles inside), NaN only where a box meets no
face of the material; a mesh of 100k triangles samples in bounded time and memory.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.shader_nodes.errors import BakeInputError
from affine_bake.tests.support import oracle
from affine_bake.tests.support import stability_cases as sc
from affine_bake.tests.support import stability_util as su
from affine_bake.tests.support.stability_util import math, texture, uv_components, uv_vector

pytestmark = pytest.mark.bpy


def noise_object(nt):
    """Noise on Object coordinates: differs between faces that share UVs."""
    return texture(nt, "ShaderNodeTexNoise", uv_vector(nt, "Object"),
                   values={"Scale": 2.0}, out="Color")


def checker_object(nt):
    """Checker on Object coordinates: cheap per region-triangle pair, on big meshes."""
    return texture(nt, "ShaderNodeTexChecker", uv_vector(nt, "Object"),
                   values={"Scale": 3.0}, out="Color")


def _covered_sound(s, blo, bhi, k=7):
    """Dense samples (NaN off faces) inside the bounds; NaN bounds only where no sample is
    on a face."""
    meas = su.measure(s, blo, bhi, k=k)
    vals = meas.values
    on_face = ~np.isnan(vals).all(axis=(1, 2))
    for m in su.METHODS:
        lo, hi = s.bounds(blo, bhi, m)
        assert not np.isnan(lo[on_face]).any() and not np.isnan(hi[on_face]).any(), m
        with np.errstate(invalid="ignore"):
            bad = (vals < lo[:, None] - 0.0) | (vals > hi[:, None])
        assert not bad[on_face].any(), (m, int(bad.sum()))
    return meas


def test_no_uv_map_refused():
    obj = su.fresh_plane()
    su.emit_material(obj, sc.checker)
    obj.data.uv_layers.remove(obj.data.uv_layers[0])
    with pytest.raises(BakeInputError, match="no UV map"):
        su.sampler(obj)


@pytest.mark.cycles
def test_overlapping_uvs():
    """Two quads at different places share one UV square: bounds hold both faces' values
    (points and Cycles take the last face)."""
    oracle.reset_scene()
    quad = [(0, 0), (1, 0), (1, 1), (0, 1)]
    verts = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0),
             (2, -1, 0.5), (4, -1, 0.5), (4, 1, 0.5), (2, 1, 0.5)]
    obj = su.mesh_object(verts, [(0, 1, 2, 3), (4, 5, 6, 7)], quad + quad)
    su.emit_material(obj, noise_object)
    s = su.sampler(obj)
    blo, bhi = su.grid_boxes(8)
    _covered_sound(s, blo, bhi)
    # each face alone (same UVs): its values must be inside the shared bounds too
    for face in range(2):
        oracle.reset_scene()
        one = su.mesh_object(verts[4 * face:4 * face + 4], [(0, 1, 2, 3)], quad, "One")
        su.emit_material(one, noise_object)
        vals = su.sample(su.sampler(one), su.dense_points(blo, bhi, 7))
        for m in su.METHODS:
            lo, hi = s.bounds(blo, bhi, m)
            assert np.all((vals >= lo[:, None]) & (vals <= hi[:, None])), (face, m)
    oracle.reset_scene()
    obj = su.mesh_object(verts, [(0, 1, 2, 3), (4, 5, 6, 7)], quad + quad)
    su.emit_material(obj, noise_object)
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=2)
    assert bad == 0


@pytest.mark.cycles
def test_degenerate_triangles():
    """A zero-area triangle in 3D (collapsed corner, UV area > 0), a zero-UV-area triangle
    (all corners on one UV point) and a sliver: no NaN, bounds hold the samples and Cycles."""
    oracle.reset_scene()
    verts = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0), (1, 1, 0), (0, 0, 0),
             (0.5, 0.5, 0), (0.6, 0.6, 0), (0.55, 0.5, 0)]
    faces = [(0, 1, 3), (1, 2, 4), (0, 5, 6), (6, 7, 8)]
    uvs = [(0, 0), (1, 0), (0, 1),  # a normal half square
           (1, 0), (1, 1), (0.5, 1.0),  # 3D-degenerate (corners 2 and 4 coincide)
           (0.3, 0.3), (0.3, 0.3), (0.3, 0.3),  # UV-degenerate: dropped from the domain
           (0.6, 0.6), (0.9, 0.9), (0.6000001, 0.6)]  # a near-sliver
    obj = su.mesh_object(verts, faces, uvs)
    su.emit_material(obj, noise_object)
    s = su.sampler(obj)
    assert s.domain.triangles == 3
    _covered_sound(s, *su.grid_boxes(8))
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=2)
    assert bad == 0


@pytest.mark.parametrize("offset,scale", [(0.0, 1000.0), (1e4, 1.0), (-37.0, 3.0)])
def test_uvs_far_outside_unit_square(offset, scale):
    """UV coordinates are plain coordinates: a plane mapped to offset + [0, scale]² samples
    there (and NaN on the unit square when it does not reach it)."""
    obj = su.fresh_plane()
    uv = obj.data.uv_layers[0].data
    flat = np.empty(len(uv) * 2, dtype=np.float32)
    uv.foreach_get("uv", flat)
    uv.foreach_set("uv", flat * scale + offset)
    su.emit_material(obj, lambda nt: math(nt, "SINE", uv_components(nt)[0]))
    s = su.sampler(obj)
    lo0 = np.array([offset, offset])
    blo, bhi = su.grid_boxes(8, lo0, lo0 + scale)
    meas = _covered_sound(s, blo, bhi)
    assert meas.point_nan == 0
    if offset > 1 or offset + scale < 0:
        lo, hi = s.bounds(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]), "aa")
        assert np.isnan(lo).all() and np.isnan(hi).all()


@pytest.mark.cycles
def test_ngon_circle():
    """A 32-gon (triangulated as a fan by Blender): bounds and Cycles."""
    oracle.reset_scene()
    bpy.ops.mesh.primitive_circle_add(vertices=32, fill_type="NGON", radius=1.0)
    obj = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.uv.cube_project(cube_size=2.0)
    bpy.ops.object.mode_set(mode="OBJECT")
    su.emit_material(obj, noise_object)
    s = su.sampler(obj)
    assert s.domain.triangles == 30
    _covered_sound(s, *su.grid_boxes(8))
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=2)
    assert bad == 0


@pytest.mark.cycles
def test_modifiers_subdivision_and_twist():
    """Subdivision (render level 2) and a Simple Deform twist on a UV sphere: bounds hold
    dense samples and Cycles (which bakes the render-level mesh). A cheap material: each
    box is evaluated once per triangle it meets (with Noise Color this test took 70 s)."""
    oracle.reset_scene()
    obj = oracle.add_uv_sphere()
    sub = obj.modifiers.new("Sub", "SUBSURF")
    sub.levels, sub.render_levels = 0, 2
    tw = obj.modifiers.new("Twist", "SIMPLE_DEFORM")
    tw.deform_method, tw.angle = "TWIST", 1.2
    su.emit_material(obj, checker_object)
    s = su.sampler(obj)
    assert s.domain.triangles > 16 * 8 * 2 * 4
    _covered_sound(s, *su.grid_boxes(8))
    bad, _ = su.cycles_violations(obj, "aa", regions=8, per_region=2)
    assert bad == 0


def test_several_materials():
    """A plane split into two halves with different materials: each material's sampler sees
    only its faces (NaN on the other half); bounds hold its samples."""
    oracle.reset_scene()
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=2, size=2)
    obj = bpy.context.active_object
    mat_a = su.emit_material(obj, sc.checker, "A")
    mat_b = su.emit_material(obj, noise_object, "B")
    for poly in obj.data.polygons:
        poly.material_index = 0 if poly.center.x < 0 else 1
    sa, sb = su.sampler(obj, material=mat_a), su.sampler(obj, material=mat_b)
    left = (np.array([[0.05, 0.1]]), np.array([[0.3, 0.9]]))
    right = (np.array([[0.7, 0.1]]), np.array([[0.95, 0.9]]))
    assert np.isnan(sa.bounds(*right, "aa").lo).all()
    assert np.isnan(sb.bounds(*left, "aa").lo).all()
    assert not np.isnan(sa.bounds(*left, "aa").lo).any()
    for s in (sa, sb):
        _covered_sound(s, *su.grid_boxes(8))
    with pytest.raises(BakeInputError, match="not in any material slot"):
        su.sampler(obj, material=bpy.data.materials.new("Unused"))


def test_hundred_thousand_triangles():
    """A 224 × 224 grid (100k triangles): Sampler construction, 65536 points and 64 boxes
    (107k region-triangle pairs) in bounded time and traced memory (measured on 2 loaded
    cores: 2.1 s / 149 MiB, 0.15 s / 32 MiB, 0.8 s / 44 MiB; 1M triangles: 11.8 s /
    1.46 GiB, 0.34 s, 7.0 s / 386 MiB)."""
    oracle.reset_scene()
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=225, y_subdivisions=225, size=2)
    obj = bpy.context.active_object
    su.emit_material(obj, lambda nt: math(nt, "SINE", math(nt, "MULTIPLY_ADD",
                                                         *uv_components(nt)[:1], 7.0,
                                                         uv_components(nt)[1])))
    s, dt, peak = su.peak_memory(su.sampler, obj)
    assert s.domain.triangles >= 100000
    assert dt < 30 and peak < 600, (dt, peak)
    uv = np.random.default_rng(0).random((65536, 2))
    vals, dt, peak = su.peak_memory(s.points, uv)
    assert dt < 10 and peak < 200 and not np.isnan(vals).any()
    blo, bhi = su.grid_boxes(8)
    (lo, hi), dt, peak = su.peak_memory(s.bounds, blo, bhi, "aa")
    assert dt < 30 and peak < 300, (dt, peak)
    pts = su.dense_points(blo, bhi, 5)
    dense = su.sample(s, pts)
    # Blender 4.x's grid primitive sums its UV steps in float32 and ends at 0.99999774:
    # samples at u or v = 1 are then off the surface (NaN), and only those may be
    uv_max = np.array([d.uv[:] for d in obj.data.uv_layers.active.data]).max(axis=0)
    off_surface = (pts > uv_max).any(axis=-1)
    assert not np.isnan(dense[~off_surface]).any()
    dense, lo, hi = dense[~off_surface], np.broadcast_to(lo[:, None], dense.shape)[~off_surface], \
        np.broadcast_to(hi[:, None], dense.shape)[~off_surface]
    assert np.all((dense >= lo) & (dense <= hi))
