"""Light fields against Cycles: per-view textures (bake from each grid camera, direct light
only, black world, a Sun of angle 0: deterministic 1-spp texel centres), bounds containing
every Cycles sample, and the adaptive 4D refinement's savings over a regular grid."""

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


def cycles_view(sc, obj, mat, grid, view, res=RES):
    """Cycles' COMBINED bake (direct only) seen from the grid camera `view`."""
    return oracle.bake_views(sc, obj, mat, grid, res, [view])[1][0].astype(np.float64)


def _compare(sc, obj, mat, grid, views=(0, 4, 8)):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = light_field_sampler(obj, sc, grid=grid)
    uv = oracle.bake_sample_uvs(RES)
    errs, viol = [], 0
    for view in views:
        ref = cycles_view(sc, obj, mat, grid, view)
        st = grid.grid_coords()[view]
        x = np.concatenate([uv, np.tile(st, (len(uv), 1))], axis=1)
        ours = s.points(x).reshape(RES, RES, 3)
        errs.append(np.abs(ours - ref).max())
        # bounds over each texel's 4D box (the texel × the view point) contain Cycles
        lo4 = np.concatenate([uv - 0.5 / RES, np.tile(st, (len(uv), 1))], axis=1)
        hi4 = np.concatenate([uv + 0.5 / RES, np.tile(st, (len(uv), 1))], axis=1)
        lo, hi = s.bounds(lo4, hi4)
        r = ref.reshape(-1, 3)
        slack = 1e-6 * np.maximum(np.abs(r), 1.0)  # Cycles' float32
        viol += int(np.count_nonzero((r < lo - slack) | (r > hi + slack)))
    return max(errs), viol, s


def diffuse(nt):
    n = nt.nodes.new("ShaderNodeBsdfDiffuse")
    n.inputs["Color"].default_value = (0.8, 0.6, 0.4, 1.0)
    return n


def beckmann(nt):
    n = scenes.glossy(nt)
    n.distribution = "BECKMANN"
    n.inputs["Roughness"].default_value = 0.5
    return n


def principled(nt):
    n = nt.nodes.new("ShaderNodeBsdfPrincipled")
    n.distribution = "GGX"
    n.inputs["Base Color"].default_value = (0.8, 0.3, 0.2, 1.0)
    n.inputs["Roughness"].default_value = 0.3
    n.inputs["Metallic"].default_value = 0.5
    return n


def principled_dielectric(nt):
    """Metallic 0, IOR Level and a coloured Specular Tint: the layering under the
    dielectric specular lobe (Cycles' albedo lookup table) carries the whole diffuse."""
    n = principled(nt)
    n.inputs["Metallic"].default_value = 0.0
    n.inputs["Specular IOR Level"].default_value = 0.8
    n.inputs["Specular Tint"].default_value = (1.0, 0.5, 0.3, 1.0)
    return n


def glossy_multi(nt):
    """Multiscatter GGX (the Glossy default): Cycles' energy compensation, Fss = colour."""
    n = scenes.glossy(nt)
    n.distribution = "MULTI_GGX"
    n.inputs["Roughness"].default_value = 0.6
    return n


def principled_multi(nt):
    """Multiscatter GGX Principled (the default): both lobes and the layering compensated."""
    n = principled(nt)
    n.distribution = "MULTI_GGX"
    n.inputs["Roughness"].default_value = 0.5
    return n


def principled_multi_dielectric(nt):
    n = principled_dielectric(nt)
    n.distribution = "MULTI_GGX"
    n.inputs["Roughness"].default_value = 0.7
    return n


def principled_multi_metal(nt):
    n = principled_multi(nt)
    n.inputs["Metallic"].default_value = 1.0
    n.inputs["Specular Tint"].default_value = (0.9, 0.7, 0.5, 1.0)
    return n


@pytest.mark.parametrize("make, limit", [(diffuse, 1e-5), (scenes.glossy, 1e-5), (beckmann, 1e-5),
                                         (principled, 5e-5), (principled_dielectric, 5e-5),
                                         (glossy_multi, 5e-5), (principled_multi, 5e-5),
                                         (principled_multi_dielectric, 5e-5),
                                         (principled_multi_metal, 5e-5)])
def test_views_match_cycles(make, limit):
    sc, obj, mat, grid = scenes.light_field_scene(make)
    err, viol, _ = _compare(sc, obj, mat, grid)
    print(f"{make.__name__}: max |ours - Cycles| = {err:.3g}, bound violations = {viol}")
    assert err < limit
    assert viol == 0


@pytest.mark.parametrize("make", [glossy_multi, principled_multi])
def test_multiscatter_bounds_over_all_views_contain_cycles(make):
    """One 4D box per texel spanning the whole 3 × 3 camera grid: its bound (the energy
    compensation tables enclosed over the N·V range) holds Cycles' value at every view."""
    sc, obj, mat, grid = scenes.light_field_scene(make)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = light_field_sampler(obj, sc, grid=grid)
    uv = oracle.bake_sample_uvs(RES)
    n = len(uv)
    lo4 = np.concatenate([uv - 0.5 / RES, np.zeros((n, 2))], axis=1)
    hi4 = np.concatenate([uv + 0.5 / RES, np.full((n, 2), float(grid.num_x - 1))], axis=1)
    lo, hi = s.bounds(lo4, hi4)
    assert np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))
    for view in (0, 2, 4, 6, 8):
        r = cycles_view(sc, obj, mat, grid, view).reshape(-1, 3)
        slack = 1e-6 * np.maximum(np.abs(r), 1.0)
        assert np.all(r >= lo - slack) and np.all(r <= hi + slack)


masked = oracle.glossy_patch_shader  # mostly diffuse; Glossy where u, v > 0.75


def test_adaptive_saves_evaluations():
    sc, obj, mat, grid = scenes.light_field_scene(masked, grid_n=9, baseline=0.05)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = light_field_sampler(obj, sc, grid=grid)
    res, tol = 32, 1e-3
    leaves = refine4d.refine(s, res, tolerance=tol)
    lf = refine4d.regular(leaves, s, res)
    adaptive = leaves.stats["area_samples"] + lf.point_samples
    regular = refine4d.regular_evaluations(grid, lf.coverage)
    st = leaves.stats
    print(f"adaptive {adaptive} vs regular {regular} ({regular / adaptive:.1f}x), "
          f"view-dependent fraction {st['view_dependent_fraction']:.3f}, leaves {st['leaves']}")
    assert regular >= 10 * adaptive
    assert 0.0 <= st["view_dependent_fraction"] < 0.2
    # the regular array is within tolerance of point evaluation and inside its bounds
    uv = oracle.pixel_centres(res)
    for view in (0, 40, 80):
        x = np.concatenate([uv, np.tile(grid.grid_coords()[view], (len(uv), 1))], axis=1)
        ref = s.points(x).reshape(res, res, 3)
        got = lf.values[view]
        ok = lf.coverage
        assert np.nanmax(np.abs(got[ok] - ref[ok])) <= 2 * tol
        assert np.all(lf.lo[view][ok] <= ref[ok] + 1e-7)
        assert np.all(lf.hi[view][ok] >= ref[ok] - 1e-7)
    # and matches Cycles on one view
    ref = cycles_view(sc, obj, mat, grid, 80, res)
    print("regular vs Cycles view 80:", np.abs(lf.values[80] - ref).max())
    assert np.abs(lf.values[80] - ref).max() < 2e-3


def test_sampled_texel_views_are_bounded_at_their_point_and_contain_cycles():
    """A tolerance the glossy lobe cannot meet at a texel: its leaves stop unconverged,
    their texel-views are sampled, and each is bounded at its point (refine4d.POINT_BOUNDS),
    far tighter than its leaf; such a point bound holds Cycles' value at Cycles' own
    sample point, and the regular array's bounds hold our values at the texel centres."""
    sc, obj, mat, grid = scenes.light_field_scene(scenes.glossy)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = light_field_sampler(obj, sc, grid=grid)
    leaves = refine4d.refine(s, RES, tolerance=1e-4)
    limit = (leaves.flags & refine4d.LIMIT) != 0
    leaf_half = 0.5 * (leaves.hi[limit] - leaves.lo[limit]).max()
    lf = refine4d.regular(leaves, s, RES)
    _, over, largest = refine4d.bound_halfwidths(lf, 1e-4)
    print(f"{lf.point_samples} texel-views sampled; widest leaf {leaf_half:.3g}, widest "
          f"texel-view {largest:.3g}; {over} over 1e-4")
    assert lf.point_samples > RES * RES and largest < 0.1 * leaf_half
    uv = oracle.pixel_centres(RES)
    for view in (0, 4, 8):
        x = np.concatenate([uv, np.tile(grid.grid_coords()[view], (len(uv), 1))], axis=1)
        ours = s.points(x).reshape(RES, RES, 3)
        assert np.all(lf.lo[view] <= ours) and np.all(ours <= lf.hi[view])
        ref = cycles_view(sc, obj, mat, grid, view).reshape(-1, 3)
        at = np.concatenate([oracle.bake_sample_uvs(RES), x[:, 2:]], axis=1)
        near = s.bounds(at, at, refine4d.POINT_BOUNDS)
        slack = 1e-6 * np.maximum(np.abs(ref), 1.0)  # Cycles' float32
        assert np.all(near.lo <= ref + slack) and np.all(ref - slack <= near.hi)
        assert (near.hi - near.lo).max() < 0.1 * leaf_half


def test_view_dependence_of_a_diffuse_box_at_wide_baseline():
    """A box where the Mix factor is exactly 0 (diffuse only) is view-independent even when
    the masked-out glossy lobe's affine form is unbounded over the wide (s, t) range: the
    dependence is capped
    by the bound's width."""
    sc, obj, mat, grid = scenes.light_field_scene(masked, grid_n=9, baseline=0.3)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = light_field_sampler(obj, sc, grid=grid)
    b = s.bounds(np.array([[0.1, 0.1, 0.0, 0.0]]), np.array([[0.2, 0.2, 8.0, 8.0]]))
    lo, hi, dep = b.lo, b.hi, b.view_dependence
    assert np.all(hi - lo < 1e-4) and np.all(dep <= hi - lo)


def test_principled_layering_refused_from_blender_5_3():
    """5.3 weights the Principled diffuse under the dielectric layer differently from the
    modelled albedo table: such light fields are refused there, naming the node; a
    metallic one (no dielectric layer) still bakes."""
    from affine_bake.lightfield import shading
    from affine_bake.shader_nodes import translate
    from affine_bake.shader_nodes.errors import UnsupportedVersionError

    sc, obj, mat, grid = scenes.light_field_scene(principled_dielectric)
    graph = translate.translate(mat)
    assert shading.version_gaps(graph, (5, 2, 4)) == []
    assert "Principled BSDF" in shading.version_gaps(graph, (5, 3, 1))[0]
    if bpy.app.version >= shading.PRINCIPLED_LAYERING_CHANGED:
        with pytest.raises(UnsupportedVersionError, match="'Principled BSDF'"):
            light_field_sampler(obj, sc, grid=grid)
    metal = translate.translate(scenes.light_field_scene(principled_multi_metal)[2])
    assert shading.version_gaps(metal, (5, 3, 1)) == []
