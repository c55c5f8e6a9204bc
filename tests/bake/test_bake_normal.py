"""Tangent-space normal maps: the Principled BSDF's Normal driven by a Normal Map node,
against Cycles' own NORMAL bake in tangent space (1 spp, swizzle +X +Y +Z)."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.bake import read_exr
from affine_bake.jobs import texture as jobs
from affine_bake.shader_nodes.nodes import bump
from affine_bake.tests.support import oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 16
POINT_TOL = 2e-5  # measured: <= 6.6e-6 on the sphere, <= 3.4e-7 on the plane
TARGET = "Principled BSDF:Normal@tangent"


def _normal_map_material(obj, strength: float, space: str = "TANGENT", mix: float = 0.35):
    """Principled BSDF whose Normal is a Normal Map of a procedural colour: flat blue
    mixed with a Noise colour (a moderate tilt, inside the range where Cycles' Principled
    keeps the normal as given, see docs/baking.md)."""
    mat = bpy.data.materials.new("NormalMapped")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes.get("Principled BSDF")
    nmap = nt.nodes.new("ShaderNodeNormalMap")
    nmap.space = space
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 3.0
    mixer = nt.nodes.new("ShaderNodeMix")
    mixer.data_type = "RGBA"
    mixer.inputs["Factor"].default_value = mix
    mixer.inputs["A"].default_value = (0.5, 0.5, 1.0, 1.0)
    nt.links.new(noise.outputs["Color"], mixer.inputs["B"])
    nt.links.new(mixer.outputs["Result"], nmap.inputs["Color"])
    nmap.inputs["Strength"].default_value = strength
    nt.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"])
    obj.data.materials.append(mat)
    return mat


def _mesh(kind: str):
    return oracle.add_uv_sphere() if kind == "sphere" else oracle.add_plane()


def _cycles(obj, mat, res: int = RES):
    """(Cycles' tangent colours (N, 3), coverage mask (N,)) at the 1-spp sample points."""
    img = oracle.bake_normal_tangent(obj, mat, res).reshape(-1, 3).astype(np.float64)
    return img, oracle.bake_coverage(obj, res).ravel()


@pytest.mark.parametrize("kind", ["plane", "sphere"])
@pytest.mark.parametrize("strength", [0.0, 0.5, 1.0, 1.5])
def test_tangent_normal_map_points_match_cycles(scene, kind, strength):
    obj = _mesh(kind)
    mat = _normal_map_material(obj, strength)
    cycles, cov = _cycles(obj, mat)
    ours = api.Sampler(obj, target=TARGET).points(oracle.bake_sample_uvs(RES))
    assert not np.isnan(ours[cov]).any()
    err = np.abs(ours[cov] - cycles[cov]).max()
    assert err <= POINT_TOL, err
    if strength > 0:  # the map is not trivially flat
        assert np.abs(cycles[cov] - [0.5, 0.5, 1.0]).max() > 0.05


@pytest.mark.parametrize("kind", ["plane", "sphere"])
def test_directx_normal_map_matches_cycles_green_down_bake(scene, kind):
    """The DirectX convention (green down) is Cycles' bake with swizzle +X -Y +Z, points
    and bounds alike; it is the OpenGL map with G flipped about 0.5."""
    obj = _mesh(kind)
    mat = _normal_map_material(obj, 1.0)
    cycles = oracle.bake_normal_tangent(obj, mat, RES, green="NEG_Y").reshape(-1, 3)
    cov = oracle.bake_coverage(obj, RES).ravel()
    uv = oracle.bake_sample_uvs(RES)
    dx = api.Sampler(obj, target=f"Principled BSDF:Normal{bump.DIRECTX_SUFFIX}")
    ours = dx.points(uv)
    assert np.abs(ours[cov] - cycles[cov]).max() <= POINT_TOL
    gl = api.Sampler(obj, target=TARGET).points(uv)
    assert np.abs(ours[cov, 1] - (1.0 + 2 * bump.BAKE_BIAS - gl[cov, 1])).max() <= 1e-6
    assert np.abs(ours[cov, 1] - gl[cov, 1]).max() > 0.05  # the flip shows
    lo, hi = dx.bounds(uv[cov] - 0.5 / RES, uv[cov] + 0.5 / RES)
    assert np.all(lo <= cycles[cov] + 1e-6) and np.all(cycles[cov] <= hi + 1e-6)


@pytest.mark.parametrize("space", ["OBJECT", "WORLD"])
def test_object_and_world_normal_map_points_match_cycles(scene, space):
    obj = oracle.add_plane()
    obj.rotation_euler = (0.0, 0.0, 0.7)  # object space differs from world space
    mat = _normal_map_material(obj, 0.8, space)
    cycles, cov = _cycles(obj, mat)
    ours = api.Sampler(obj, target=TARGET).points(oracle.bake_sample_uvs(RES))
    assert np.abs(ours[cov] - cycles[cov]).max() <= POINT_TOL


@pytest.mark.parametrize("method", ["aa", "raa", "ia"])
@pytest.mark.parametrize("kind", ["plane", "sphere"])
def test_tangent_normal_bounds_contain_cycles(scene, kind, method):
    obj = _mesh(kind)
    mat = _normal_map_material(obj, 0.7)
    cycles, cov = _cycles(obj, mat)
    sampler = api.Sampler(obj, target=TARGET)
    # Cycles stores float32: allow its rounding of the stored colour (half an ulp at 1)
    slack = 2.0**-24
    corner = oracle.pixel_centres(RES, offset=(0.0, 0.0))
    pts = oracle.bake_sample_uvs(RES)
    for lo, hi, tight in ((corner, corner + 1.0 / RES, False),  # whole texels
                          (pts - 1.0 / 2048, pts + 1.0 / 2048, True)):  # boxes a bake reaches
        lo, hi = sampler.bounds(lo, hi, method=method)
        assert not np.isnan(lo[cov]).any()
        assert np.all(lo[cov] <= cycles[cov] + slack)
        assert np.all(cycles[cov] <= hi[cov] + slack)
        if tight:  # bounded, not the trivial enclosure [0, 1]
            width = np.quantile((hi - lo)[cov].max(axis=1), 0.9)
            assert width < (0.25 if method == "ia" else 0.05), width  # IA: no correlation


def test_unlinked_normal_is_the_flat_colour(scene):
    obj = oracle.add_uv_sphere()
    mat = bpy.data.materials.new("Flat")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    obj.data.materials.append(mat)
    ours = api.Sampler(obj, target=TARGET).points(oracle.bake_sample_uvs(8))
    ok = ~np.isnan(ours).any(axis=1)
    assert np.abs(ours[ok] - [0.5, 0.5, 1.0]).max() < 1e-4


@pytest.mark.parametrize("source", ["normal_map", "bump"])
def test_pbr_job_writes_a_non_colour_normal_map(scene, tmp_path, source):
    obj = oracle.add_plane()
    if source == "bump":
        mat = _bump_material(obj, "wave_obj", 1.0, 0.05, False)
    else:
        mat = _normal_map_material(obj, 1.0)
    request = jobs.BakeRequest(object_name=obj.name, target="pbr", resolution=RES,
                               tolerance=1.0 / 64, out_dir=str(tmp_path))
    outcome = jobs.TextureBakeJob(request).run()
    assert outcome.error is None, outcome.error
    figures = outcome.stats["maps"]["normal"]
    assert figures["target"] == TARGET
    assert figures["colorspace"] == "linear"
    certified = figures["certified_max_error"]
    # a bump map needs deeper refinement than the default max depth gives at 16²
    assert certified <= (0.1 if source == "bump" else 1.0 / 64)
    planes = read_exr(figures["files"]["texture"])
    ours = np.stack([planes["R"], planes["G"], planes["B"]], axis=-1).reshape(-1, 3)
    # The certificate is for the texel mean; the points that mean is taken of are
    # Cycles' (checked at its sample points), averaged on two midpoint grids.
    cycles, cov = _cycles(obj, mat)
    sampler = _bump_sampler(obj)
    assert np.abs(sampler.points(oracle.bake_sample_uvs(RES))[cov] - cycles[cov]).max() < 5e-5
    mean, coarse = (_texel_means(sampler, n) for n in (32, 16))
    quadrature = np.abs(mean - coarse)[cov].max()
    assert np.abs(ours[cov] - mean[cov]).max() <= certified + quadrature + 1e-6  # float32
    image = outcome.images["normal"]
    assert image.colorspace_settings.name == "Non-Color"
    images, _ = outcome.preview_inputs()
    assert "Normal" in images
    assert not any("coat" in w for w in figures.get("warnings", []))


def test_coated_normal_map_warns_that_blender_would_average_the_coat(scene, tmp_path):
    """With Coat Weight > 0 Blender's NORMAL pass also averages the coat normal; the map is
    the Normal input alone, and the bake says so (stats and summary)."""
    obj = oracle.add_plane()
    mat = _normal_map_material(obj, 1.0)
    mat.node_tree.nodes["Principled BSDF"].inputs["Coat Weight"].default_value = 0.3
    request = jobs.BakeRequest(object_name=obj.name, target="pbr", resolution=RES,
                               tolerance=1.0 / 64, out_dir=str(tmp_path))
    outcome = jobs.TextureBakeJob(request).run()
    assert outcome.error is None, outcome.error
    warning, = [w for w in outcome.stats["maps"]["normal"]["warnings"] if "Coat" in w]
    assert mat.name in warning and "Coat Weight" in warning
    assert warning in outcome.summary


def _texel_means(sampler, n: int, res: int = RES) -> np.ndarray:
    """(res², 3) midpoint-rule means of the sampler's points over each texel (n² each)."""
    g = (np.arange(n) + 0.5) / (n * res)
    offsets = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    corners = oracle.pixel_centres(res, offset=(0.0, 0.0))
    uv = (corners[:, None, :] + offsets[None]).reshape(-1, 2)
    return sampler.points(uv).reshape(len(corners), n * n, -1).mean(axis=1)


def _bump_material(obj, height: str, strength: float, distance: float, invert: bool,
                   filter_width: float = 0.1):
    """Principled BSDF whose Normal is a Bump of a procedural height: Noise (generated
    coordinates), a Wave on UV, or a Wave on object coordinates."""
    mat = bpy.data.materials.new("Bumped")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    bsdf = nt.nodes.get("Principled BSDF")
    bump = nt.nodes.new("ShaderNodeBump")
    bump.inputs["Strength"].default_value = strength
    bump.inputs["Distance"].default_value = distance
    bump.inputs["Filter Width"].default_value = filter_width
    bump.invert = invert
    coords = nt.nodes.new("ShaderNodeTexCoord")
    if height == "noise":
        tex = nt.nodes.new("ShaderNodeTexNoise")
        tex.inputs["Scale"].default_value = 4.0
    else:
        tex = nt.nodes.new("ShaderNodeTexWave")
        tex.inputs["Scale"].default_value = 1.0
        nt.links.new(coords.outputs["UV" if height == "wave_uv" else "Object"],
                     tex.inputs["Vector"])
    nt.links.new(tex.outputs["Fac"], bump.inputs["Height"])
    nt.links.new(bump.outputs["Normal"], bsdf.inputs["Normal"])
    obj.data.materials.append(mat)
    return mat


def _bump_sampler(obj, res: int = RES):
    sampler = api.Sampler(obj, target=TARGET)
    sampler.set_texel_size((1.0 / res, 1.0 / res))  # the bake's ray differentials
    return sampler


BUMP_CASES = [  # (height, strength, distance, invert, filter width): tilts below ~40 deg
    ("noise", 1.0, 0.1, False, 0.1), ("noise", 0.7, 0.3, True, 0.1),
    ("noise", 0.5, 0.2, True, 0.5), ("wave_uv", 1.0, 0.05, False, 0.1),
    ("wave_obj", 1.0, 0.05, False, 0.1), ("wave_obj", 0.4, 0.08, True, 1.0),
]


@pytest.mark.parametrize("kind", ["plane", "sphere"])
@pytest.mark.parametrize("case", BUMP_CASES)
def test_bump_points_match_cycles(scene, kind, case):
    obj = _mesh(kind)
    mat = _bump_material(obj, *case)
    cycles, cov = _cycles(obj, mat)
    ours = _bump_sampler(obj).points(oracle.bake_sample_uvs(RES))
    err = np.abs(ours[cov] - cycles[cov]).max()
    assert err <= 5e-5, err  # measured <= 1.7e-5
    assert np.abs(cycles[cov] - [0.5, 0.5, 1.0]).max() > 0.05  # really bumped


@pytest.mark.parametrize("method", ["aa", "raa", "ia"])
@pytest.mark.parametrize("kind", ["plane", "sphere"])
def test_bump_bounds_contain_cycles(scene, kind, method):
    obj = _mesh(kind)
    mat = _bump_material(obj, "noise", 0.8, 0.2, False)
    cycles, cov = _cycles(obj, mat)
    sampler = _bump_sampler(obj)
    slack = 2.0**-24  # Cycles' float32 storage of the colour
    pts = oracle.bake_sample_uvs(RES)
    corner = oracle.pixel_centres(RES, offset=(0.0, 0.0))
    for lo, hi in ((corner, corner + 1.0 / RES), (pts - 1.0 / 2048, pts + 1.0 / 2048)):
        lo, hi = sampler.bounds(lo, hi, method=method)
        assert not np.isnan(lo[cov]).any()
        assert np.all(lo[cov] <= cycles[cov] + slack)
        assert np.all(cycles[cov] <= hi[cov] + slack)
    if method != "ia":  # IA cannot see that h(P + fw dP) - h(P) is small (no correlation)
        width = np.quantile((hi - lo)[cov].max(axis=1), 0.9)
        assert width < {"aa": 0.1, "raa": 0.2}[method], width  # bounded, not [0, 1]


def _ngon():
    bpy.ops.mesh.primitive_circle_add(vertices=7, fill_type="NGON")
    return bpy.context.active_object


def _rotated_uv_sphere():
    """A UV sphere whose UV layout is turned 90 degrees: not affine over its quads."""
    obj = oracle.add_uv_sphere()
    uv = obj.data.uv_layers[0].uv
    flat = np.empty(len(uv) * 2, dtype=np.float32)
    uv.foreach_get("vector", flat)
    u, v = flat.reshape(-1, 2).T
    uv.foreach_set("vector", np.stack([v, 1.0 - u], axis=1).ravel())
    return obj


def _moved_plane():
    obj = oracle.add_plane()
    obj.location, obj.rotation_euler, obj.scale = (0.3, -0.2, 0.5), (0.4, 0.2, 0.9), (1.5, 0.7, 1)
    return obj


@pytest.mark.parametrize("make", [_ngon, _rotated_uv_sphere, _moved_plane],
                         ids=["ngon", "rotated_uv_sphere", "moved_plane"])
def test_tangent_space_map_on_triangulated_faces_matches_cycles(scene, make):
    """Cycles runs MikkTSpace over the loop triangles: n-gons, quads whose UVs are not affine
    and transformed objects get the tangents Cycles shades with."""
    obj = make()
    mat = _normal_map_material(obj, 1.0)
    cycles, cov = _cycles(obj, mat)
    ours = api.Sampler(obj, target=TARGET).points(oracle.bake_sample_uvs(RES))
    on_face = cov & ~np.isnan(ours).any(axis=1)  # 5.3 also bakes texels a face only overlaps
    assert on_face.sum() > 0.5 * cov.sum() > 20
    assert np.abs(ours[on_face] - cycles[on_face]).max() <= POINT_TOL


# Tilts past Cycles' specular limit (about 45 deg): Cycles gives the Principled's specular
# closures a corrected normal and bakes a weighted mean, which our bounds cover.
STRONG = {"bump": lambda obj: _bump_material(obj, "noise", 1.0, 1.0, False),
          "normal_map": lambda obj: _normal_map_material(obj, 3.0, mix=0.8)}


@pytest.mark.parametrize("method", ["aa", "raa", "ia"])
@pytest.mark.parametrize("kind", ["plane", "sphere"])
@pytest.mark.parametrize("source", ["bump", "normal_map"])
def test_strong_tilt_bounds_contain_cycles(scene, kind, source, method):
    obj = _mesh(kind)
    mat = STRONG[source](obj)
    cycles, cov = _cycles(obj, mat)
    sampler = _bump_sampler(obj)
    share = bump.tilt_share(sampler, (RES, RES))
    assert share > 0.3, share  # the case: many texels past the limit
    ours = sampler.points(oracle.bake_sample_uvs(RES))
    assert np.abs(ours[cov] - cycles[cov]).max() > 0.05  # Cycles differs from our N there
    slack = 2.0**-24
    pts = oracle.bake_sample_uvs(RES)
    corner = oracle.pixel_centres(RES, offset=(0.0, 0.0))
    for lo, hi in ((corner, corner + 1.0 / RES), (pts - 1.0 / 2048, pts + 1.0 / 2048)):
        lo, hi = sampler.bounds(lo, hi, method=method)
        assert not np.isnan(lo[cov]).any()
        assert np.all(lo[cov] <= cycles[cov] + slack)
        assert np.all(cycles[cov] <= hi[cov] + slack)


def test_moderate_tilt_is_not_flagged(scene):
    obj = oracle.add_plane()
    _normal_map_material(obj, 0.7)
    assert bump.tilt_share(api.Sampler(obj, target=TARGET), (RES, RES)) == 0.0


@pytest.mark.slow
def test_strong_tilt_bake_warns_and_certifies(scene, tmp_path):
    obj = oracle.add_plane()
    mat = STRONG["normal_map"](obj)
    request = jobs.BakeRequest(object_name=obj.name, target="pbr", resolution=RES,
                               tolerance=1.0 / 64, out_dir=str(tmp_path))
    outcome = jobs.TextureBakeJob(request).run()
    assert outcome.error is None, outcome.error
    figures = outcome.stats["maps"]["normal"]
    # the tilt, then what made texels costly or left them over: under-resolution, limits
    warning, *limits = figures["warnings"]
    assert "NormalMapped" in warning and "Principled BSDF:Normal" in warning, warning
    assert all("stayed over the tolerance" in w or "under-resolves the shader" in w
               for w in limits), limits
    assert f"Warning: {warning}" in outcome.summary  # the panel and the CLI show it
    planes = read_exr(figures["files"]["texture"])
    ours = np.stack([planes["R"], planes["G"], planes["B"]], axis=-1).reshape(-1, 3)
    cycles, cov = _cycles(obj, mat)
    certified = figures["certified_max_error"]
    assert np.abs(ours[cov] - cycles[cov]).max() <= certified + 1e-6  # float32 files
