"""The public API: shapes, channels, and clear errors for bad input."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.shader_nodes.contract import Capabilities, UVSampler
from affine_bake.shader_nodes.errors import BakeInputError, TargetError
from affine_bake.tests.support import oracle

pytestmark = pytest.mark.bpy


def _plane():
    obj = oracle.add_plane()
    mat, color = oracle.emission_material("Mat")
    obj.data.materials.append(mat)
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["UV"], color)
    return obj, mat


def test_points_and_bounds_shapes(scene):
    obj, _ = _plane()
    s = api.Sampler(obj)
    assert s.channels == 3
    uv = np.random.default_rng(0).uniform(0, 1, (100, 2))
    out = s.points(uv)
    assert out.shape == (100, 3) and out.dtype == np.float64
    assert np.allclose(out[:, :2], uv)
    lo, hi = s.bounds(uv, uv + 0.01, method="ia")
    assert lo.shape == hi.shape == (100, 3)
    inside = (uv + 0.01 <= 1).all(axis=1)
    assert np.all(lo[inside, :2] <= uv[inside] + 1e-9)
    assert np.all(hi[inside, :2] >= uv[inside] + 0.01 - 1e-9)


def test_empty_queries(scene):
    obj, _ = _plane()
    s = api.Sampler(obj)
    assert s.points(np.zeros((0, 2))).shape == (0, 3)
    lo, hi = s.bounds(np.zeros((0, 2)), np.zeros((0, 2)), method="ia")
    assert lo.shape == (0, 3)


def test_not_a_mesh(scene):
    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    empty.name = "MyEmpty"
    with pytest.raises(BakeInputError, match="MyEmpty.*not a mesh"):
        api.Sampler(empty)


def test_no_material(scene):
    obj = oracle.add_plane(name="Bare")
    with pytest.raises(BakeInputError, match="Bare.*no material"):
        api.Sampler(obj)


def test_material_not_on_object(scene):
    obj, _ = _plane()
    other, _ = oracle.emission_material("Elsewhere")
    with pytest.raises(BakeInputError, match="Elsewhere"):
        api.Sampler(obj, material=other)
    with pytest.raises(BakeInputError, match="NoSuch"):
        api.Sampler(obj, material="NoSuch")


def test_no_uv_map(scene):
    obj, _ = _plane()
    obj.name = "NoUV"
    obj.data.uv_layers.remove(obj.data.uv_layers[0])
    with pytest.raises(BakeInputError, match="NoUV.*no UV map"):
        api.Sampler(obj)


def test_unknown_uv_map(scene):
    obj, _ = _plane()
    with pytest.raises(BakeInputError, match="Other"):
        api.Sampler(obj, uv_map="Other")


def test_bad_target(scene):
    obj, _ = _plane()
    with pytest.raises(TargetError, match="Mat"):
        api.Sampler(obj, target="Emission")
    with pytest.raises(TargetError, match="Texture Coordinate"):
        api.Sampler(obj, target="Texture Coordinate:Vector")


def test_no_output_node(scene):
    obj, mat = _plane()
    mat.node_tree.nodes.remove(mat.node_tree.nodes["Material Output"])
    with pytest.raises(TargetError, match="Material Output"):
        api.Sampler(obj)


def test_bad_method(scene):
    obj, _ = _plane()
    with pytest.raises(ValueError, match="method"):
        api.Sampler(obj).bounds(np.zeros((1, 2)), np.ones((1, 2)), method="taylor")


def test_unlinked_surface_bakes_black(scene):
    obj, mat = _plane()
    nt = mat.node_tree
    nt.links.remove(nt.nodes["Material Output"].inputs["Surface"].links[0])
    assert np.array_equal(api.Sampler(obj).points([[0.5, 0.5]]), [[0.0, 0.0, 0.0]])


# ------------------------------------------------------------------ bake-core contract
def test_axis_weights_are_input_symbol_coefficients(scene):
    obj, _ = _plane()  # emission = (u, v, 0)
    s = api.Sampler(obj)
    lo = np.array([[0.1, 0.2], [0.5, 0.5]])
    hi = np.array([[0.2, 0.6], [0.9, 0.6]])
    for method in ("aa", "raa"):
        b = s.bounds(lo, hi, method, with_axis_weights=True)
        blo, w = b.lo, b.axis_weights
        half = 0.5 * (hi - lo)
        assert w.shape == (2, 2) and (w >= 0).all()
        assert np.allclose(w, half, rtol=1e-4, atol=1e-9)  # channel u ~ u, channel v ~ v
        assert np.allclose(blo[:, :2], lo, atol=1e-5)
    w = s.bounds(lo, hi, "ia", with_axis_weights=True).axis_weights
    assert w is None  # no symbols in IA: the bake core splits by edge length


def test_sampler_declares_and_gives_every_capability(scene):
    obj, _ = _plane()
    s = api.Sampler(obj)
    assert isinstance(s, UVSampler)
    assert s.capabilities == Capabilities(axis_weights=True, mean=True, tape=True, linear=True,
                                          jumps=True)
    lo, hi = np.array([[0.1, 0.2], [0.5, 0.5]]), np.array([[0.2, 0.6], [0.9, 0.6]])
    b = s.bounds(lo, hi, "aa", with_axis_weights=True, with_mean=True, with_tape=True)
    assert b.axis_weights.shape == (2, 2) and len(b.tape) == 2
    mlo, mhi = s.mean_bounds(lo, hi, "aa")
    assert np.array_equal(b.mean_lo, mlo) and np.array_equal(b.mean_hi, mhi)
    assert (b.lo <= b.mean_lo).all() and (b.mean_hi <= b.hi).all()
    plain = s.bounds(lo, hi, "aa")
    assert plain.axis_weights is None and plain.mean_lo is None and plain.tape is None
    assert np.array_equal(plain.lo, b.lo) and np.array_equal(plain.hi, b.hi)


def test_target_name_and_colour_space(scene):
    obj, mat = _plane()
    s = api.Sampler(obj)
    assert s.target == "emit" and s.is_colour and s.name == "OraclePlane_Mat"
    assert api.Sampler(obj, target="Emission:Color").is_colour
    assert not api.Sampler(obj, target="Emission:Strength").is_colour
    bsdf = mat.node_tree.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.name = "BSDF"
    s = api.Sampler(obj, target="BSDF:Normal")
    assert s.channels == 3 and not s.is_colour
    assert api.Sampler(obj, target="BSDF:Base Color").is_colour


def test_uv_island_bboxes(scene):
    obj, _ = _plane()
    boxes = api.Sampler(obj).uv_island_bboxes()
    assert np.allclose(boxes, [[0, 0, 1, 1]])
    # split the plane's two triangles into two UV islands by moving one corner's UVs
    bpy.ops.object.mode_set(mode="OBJECT")
    me = obj.data
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.modifier_add(type="TRIANGULATE")
    bpy.ops.object.modifier_apply(modifier=obj.modifiers[0].name)
    uv = me.uv_layers.active.data
    first = me.polygons[0]
    for li in first.loop_indices:  # shrink face 0 into the lower-left quarter
        uv[li].uv = (uv[li].uv[0] * 0.25, uv[li].uv[1] * 0.25)
    second = me.polygons[1]
    for li in second.loop_indices:  # and face 1 into the upper-right corner
        uv[li].uv = (uv[li].uv[0] * 0.25 + 0.7, uv[li].uv[1] * 0.25 + 0.7)
    boxes = api.Sampler(obj).uv_island_bboxes()
    assert len(boxes) == 2
    assert (boxes[:, 2:] <= 0.25 + 1e-6).all(axis=1).sum() == 1
    assert (boxes[:, :2] >= 0.7 - 1e-6).all(axis=1).sum() == 1


def test_mean_bounds_of_affine_shader_are_tight_and_contain_the_mean(scene):
    obj, _ = _plane()
    s = api.Sampler(obj)
    rng = np.random.default_rng(2)
    lo = rng.uniform(0.05, 0.4, (50, 2))
    hi = lo + rng.uniform(0.01, 0.1, (50, 2))
    mlo, mhi = s.mean_bounds(lo, hi, "aa")
    blo, bhi = s.bounds(lo, hi, "aa")
    mean = 0.5 * (lo + hi)  # the exact mean of (u, v) over the box
    assert (mlo >= blo - 1e-12).all() and (mhi <= bhi + 1e-12).all()
    assert (mlo[:, :2] <= mean).all() and (mhi[:, :2] >= mean).all()
    inside = s.domain.box_inside(np.zeros(50, np.int64), lo, hi) | \
        s.domain.box_inside(np.ones(50, np.int64), lo, hi)
    assert inside.any()
    # boxes inside one triangle: only the interpolation halo is left
    assert (mhi - mlo)[inside, :2].max() < 1e-4 < (bhi - blo)[inside, :2].min()
    # a box across the diagonal (two triangles, covering it): the mean of both
    mlo2, mhi2 = s.mean_bounds([[0.4, 0.4]], [[0.6, 0.6]], "aa")
    blo2, bhi2 = s.bounds([[0.4, 0.4]], [[0.6, 0.6]], "aa")
    assert (mlo2[0, :2] <= 0.5).all() and (mhi2[0, :2] >= 0.5).all()
    assert (mhi2 - mlo2)[0, :2].max() < 1e-4 < (bhi2 - blo2)[0, :2].min()
    ilo, ihi = s.mean_bounds(lo, hi, "ia")
    assert np.array_equal(ilo, s.bounds(lo, hi, "ia").lo)


def test_mean_bounds_contain_sampled_means_of_a_curved_shader(scene):
    obj, mat = _plane()
    nt = mat.node_tree
    tc = nt.nodes["Texture Coordinate"]
    magic = nt.nodes.new("ShaderNodeTexMagic")
    nt.links.new(tc.outputs["UV"], magic.inputs["Vector"])
    nt.links.new(magic.outputs["Color"], nt.nodes["Emission"].inputs["Color"])
    s = api.Sampler(obj)
    rng = np.random.default_rng(5)
    lo = rng.uniform(0.05, 0.35, (40, 2))
    hi = lo + 0.02
    mlo, mhi = s.mean_bounds(lo, hi, "aa")
    k = 40
    t = (np.arange(k) + 0.5) / k
    gu, gv = np.meshgrid(t, t)
    uv = lo[:, None] + np.stack([gu.ravel(), gv.ravel()], 1)[None] * (hi - lo)[:, None]
    vals = s.points(uv.reshape(-1, 2)).reshape(40, k * k, 3)
    mean = vals.mean(axis=1)
    spread = vals.max(axis=1) - vals.min(axis=1)
    # the midpoint rule's error is far below the slack used here
    assert ((mean >= mlo - 1e-4 * spread - 1e-7) & (mean <= mhi + 1e-4 * spread + 1e-7)).all()
    blo, bhi = s.bounds(lo, hi, "aa")
    assert np.median((mhi - mlo) / np.maximum(bhi - blo, 1e-12)) < 0.9


def _magic(obj, mat, coords="UV"):
    nt = mat.node_tree
    tc = nt.nodes["Texture Coordinate"]
    magic = nt.nodes.new("ShaderNodeTexMagic")
    nt.links.new(tc.outputs[coords], magic.inputs["Vector"])
    nt.links.new(magic.outputs["Color"], nt.nodes["Emission"].inputs["Color"])
    return api.Sampler(obj)


def _sampled_means(s, lo, hi, k=48):
    """Midpoint-rule means (and value spreads) of the target over each box's covered
    part (every box here meets a face)."""
    t = (np.arange(k) + 0.5) / k
    gu, gv = np.meshgrid(t, t)
    uv = lo[:, None] + np.stack([gu.ravel(), gv.ravel()], 1)[None] * (hi - lo)[:, None]
    vals = s.points(uv.reshape(-1, 2)).reshape(len(lo), k * k, -1)
    return (np.nanmean(vals, axis=1),  # over the covered samples
            np.nanmax(vals, axis=1) - np.nanmin(vals, axis=1))


def _check_means(s, lo, hi, method):
    """The mean bounds contain the sampled means; returns (mean width, pointwise width)."""
    mlo, mhi = s.mean_bounds(lo, hi, method)
    blo, bhi = s.bounds(lo, hi, method)
    mean, spread = _sampled_means(s, lo, hi)
    slack = 1e-3 * spread + 1e-7  # far above the midpoint rule's error here
    assert ((mean >= mlo - slack) & (mean <= mhi + slack)).all()
    assert (mlo >= blo).all() and (mhi <= bhi).all()
    return mhi - mlo, bhi - blo


@pytest.mark.parametrize("method", ["aa", "raa"])
def test_multi_triangle_mean_bounds_on_the_plane_diagonal(scene, method):
    obj, mat = _plane()
    s = _magic(obj, mat)
    rng = np.random.default_rng(11)
    centre = rng.uniform(0.1, 0.9, 30)
    half = rng.uniform(0.002, 0.01, (30, 2))
    shift = rng.uniform(-0.5, 0.5, (30, 1)) * half  # the diagonal crosses every box
    lo = np.stack([centre, centre], 1) + shift - half
    hi = lo + 2 * half
    region, _, _, _ = s.domain.pairs(lo, hi)
    assert (np.bincount(region, minlength=30) == 2).all()
    mwidth, bwidth = _check_means(s, lo, hi, method)
    assert np.median(mwidth / np.maximum(bwidth, 1e-12)) < 0.2
    # a box hanging over the plane's border is not covered: pointwise bounds
    mlo, mhi = s.mean_bounds([[0.98, 0.97]], [[1.02, 1.01]], method)
    blo, bhi = s.bounds([[0.98, 0.97]], [[1.02, 1.01]], method)
    assert np.array_equal(mlo, blo) and np.array_equal(mhi, bhi)


@pytest.mark.parametrize("method", ["aa", "raa"])
def test_multi_triangle_mean_bounds_across_sphere_edges(scene, method):
    obj = oracle.add_uv_sphere()
    mat, color = oracle.emission_material("Mat")
    obj.data.materials.append(mat)
    mat.node_tree.nodes.new("ShaderNodeTexCoord")
    s = _magic(obj, mat, "Generated")
    uv = s.domain.uv
    rng = np.random.default_rng(3)
    t = rng.choice(len(uv), 60, replace=False)
    e = rng.integers(0, 3, 60)
    mid = 0.5 * (uv[t, e] + uv[t, (e + 1) % 3])  # a point on a triangle edge
    half = 0.02 * np.abs(uv[t, e] - uv[t, (e + 1) % 3]).max(axis=1, keepdims=True)
    lo, hi = mid - half, mid + half
    region, _, _, _ = s.domain.pairs(lo, hi)
    shared = np.bincount(region, minlength=60) >= 2  # not on a seam or border
    assert shared.sum() > 40
    lo, hi = lo[shared], hi[shared]
    mwidth, bwidth = _check_means(s, lo, hi, method)
    ratio = (mwidth / np.maximum(bwidth, 1e-12)).max(axis=1)
    inner = (lo > 0).all(axis=1) & (hi < 1).all(axis=1)
    assert (ratio[inner] < 0.5).mean() > 0.8


def test_clip_moments_of_boxes_across_the_diagonal_add_up_to_the_box(scene):
    obj, _ = _plane()
    dom = api.Sampler(obj).domain
    rng = np.random.default_rng(4)
    lo = rng.uniform(0.0, 0.5, (200, 2))
    hi = lo + rng.uniform(1e-6, 0.5, (200, 2))
    tri = np.repeat([[0, 1]], 200, axis=0).ravel()
    area, err, cent, cent_err = dom.clip_moments(tri, np.repeat(lo, 2, 0), np.repeat(hi, 2, 0))
    area, err = area.reshape(200, 2), err.reshape(200, 2)
    box = np.prod(hi - lo, axis=1)
    assert (np.abs(area.sum(axis=1) - box) <= err.sum(axis=1) + 1e-15 * box).all()
    assert (err.sum(axis=1) < 1e-9 * box).all()  # the bound is rigorous yet tiny
    # the area-weighted centroids of the two parts are the box's centre
    w = area[..., None] / area.sum(axis=1)[:, None, None]
    mean = (w * cent.reshape(200, 2, 2)).sum(axis=1)
    assert np.allclose(mean, 0.5 * (lo + hi), rtol=0, atol=1e-12)
    assert np.isfinite(cent_err[area.ravel() > 1e-3 * np.repeat(box, 2)]).all()
