"""Self-shadowing against Cycles: a non-convex mesh (an open box on a floor, flat shaded)
under the rig's oblique Sun, light-field views against Cycles' per-view bakes (which trace
shadow rays): values, the shadowed texels, and bounds that contain every Cycles sample."""

from __future__ import annotations

import warnings

import bpy
import numpy as np
import pytest

from affine_bake.jobs.lightfield import light_field_sampler
from affine_bake.lightfield import refine4d
from affine_bake.tests.support import oracle, scenes

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 16


def diffuse(nt):
    n = nt.nodes.new("ShaderNodeBsdfDiffuse")
    n.inputs["Color"].default_value = (0.8, 0.6, 0.4, 1.0)
    return n


def _sampler(obj, sc, grid):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return light_field_sampler(obj, sc, grid=grid)


def add_suzanne():
    """Suzanne, flat shaded, unwrapped by Smart UV Project."""
    bpy.ops.mesh.primitive_monkey_add(size=2.0)
    obj = bpy.context.active_object
    bpy.ops.object.mode_set(mode="EDIT")
    bpy.ops.mesh.select_all(action="SELECT")
    bpy.ops.uv.smart_project(island_margin=0.02)
    bpy.ops.object.mode_set(mode="OBJECT")
    return obj


@pytest.mark.parametrize("scene, res, views", [(scenes.shadow_scene, RES, None),
                                               (None, 2 * RES, [0, 4, 8])],
                         ids=["box_on_floor", "suzanne"])
def test_refined_views_match_cycles_with_shadows(scene, res, views):
    sc, obj, mat, grid = (scenes.shadow_scene(diffuse) if scene else
                          scenes.light_field_scene(diffuse, mesh=add_suzanne))
    s = _sampler(obj, sc, grid)
    leaves = refine4d.refine(s, res, tolerance=1e-3)
    lf = refine4d.regular(leaves, s, res)
    views = list(range(grid.views)) if views is None else views
    refs = oracle.bake_views(sc, obj, mat, grid, res, views)[1]
    cov = lf.coverage
    assert leaves.stats["certified_max_error"] <= 1e-3
    for view, ref in zip(views, refs, strict=True):
        ref = ref.astype(np.float64)
        ours = lf.values[view].astype(np.float64)
        dark = ref.max(axis=-1) < 1e-6
        assert np.count_nonzero(dark & cov) >= 40  # the box's shadow and its shaded sides
        assert np.array_equal(dark & cov, (ours.max(axis=-1) < 1e-6) & cov)
        assert np.abs(ours - ref)[cov].max() < 1e-5
        lo, hi = lf.lo[view].astype(np.float64), lf.hi[view].astype(np.float64)
        assert not np.any(((ref < lo - 1e-6) | (ref > hi + 1e-6))[cov])


def principled(nt):
    n = nt.nodes.new("ShaderNodeBsdfPrincipled")
    n.inputs["Base Color"].default_value = (0.8, 0.3, 0.2, 1.0)
    n.inputs["Roughness"].default_value = 0.4
    n.inputs["Metallic"].default_value = 0.5
    return n


@pytest.mark.parametrize("make, grid_n, baseline", [(scenes.glossy, 3, 0.3),
                                                    (principled, 4, 0.1)],
                         ids=["glossy_3x3", "principled_4x4"])
def test_floor_bounds_contain_cycles_in_and_out_of_the_shadow(make, grid_n, baseline):
    """GGX Glossy and Principled (Multiscatter GGX) over the floor's texels, each texel's
    box at three views; the floor faces the camera (the box's sides are seen at grazing
    angles, where Cycles bends the normal)."""
    sc, obj, mat, grid = scenes.shadow_scene(make, grid_n, baseline)
    s = _sampler(obj, sc, grid)
    res = 2 * RES
    uv = oracle.bake_sample_uvs(res)
    floor = (uv[:, 0] > 0.05 / 3) & (uv[:, 0] < 0.95 / 3) & (uv[:, 1] > 0.025) & (uv[:, 1] < 0.475)
    for view in (0, grid.views // 2, grid.views - 1):
        ref = oracle.bake_views(sc, obj, mat, grid, res, [view])[1][0].reshape(-1, 3)[floor]
        st = np.tile(grid.grid_coords()[view], (int(floor.sum()), 1))
        x = np.concatenate([uv[floor], st], axis=1)
        ours = s.points(x)
        assert np.count_nonzero(ref.max(axis=1) < 1e-6) >= 10  # the box's shadow
        assert np.abs(ours - ref).max() < 5e-5
        lo4 = np.concatenate([uv[floor] - 0.5 / res, st], axis=1)
        hi4 = np.concatenate([uv[floor] + 0.5 / res, st], axis=1)
        b = s.bounds(lo4, hi4)
        slack = 1e-6 * np.maximum(np.abs(ref), 1.0)
        assert not np.any((ref < b.lo - slack) | (ref > b.hi + slack))


def test_point_light_shadow_falls_where_cycles_puts_it():
    sc, obj, mat, grid = scenes.shadow_scene(diffuse)
    light = next(o for o in sc.objects if o.type == "LIGHT")
    light.data.type = "POINT"
    light.data.energy, light.data.shadow_soft_size = 200.0, 0.0
    light.location = (1.5, -1.0, 2.0)
    s = _sampler(obj, sc, grid)
    ref = oracle.bake_views(sc, obj, mat, grid, RES, [4])[1][0].astype(np.float64)
    ours = s.view_texture(4, RES)
    cov = np.isfinite(ours[..., 0])
    dark = ref.max(axis=-1) < 1e-6
    assert np.count_nonzero(dark & cov) >= 40
    assert np.array_equal(dark & cov, (ours.max(axis=-1) < 1e-6) & cov)
    rel = np.abs(ours - ref)[cov] / np.maximum(ref[cov], 1e-3)
    assert rel.max() < 1e-3  # Cycles' point light is 3e-4 brighter (not a shadow matter)
