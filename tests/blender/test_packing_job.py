"""Channel packing of a PBR set through the texture job and the command line: the packed
file's channels are the baked maps' (read back from their EXRs), unlinked inputs and preset
defaults fill the rest, and a bad packing is refused before any work."""

from __future__ import annotations

import json

import bpy
import numpy as np
import pytest

from affine_bake import cli
from affine_bake.bake import outputs
from affine_bake.jobs import texture as jobs
from affine_bake.tests.support import scenes
from affine_bake.tests.support.pngread import decode_png

pytestmark = pytest.mark.bpy
RES = scenes.TEXTURE_RES


def _exr(path, names):
    planes = outputs.read_exr(path)
    return np.stack([planes[n] for n in names], axis=-1)


def test_gltf_orm_packs_the_baked_roughness_bit_for_bit(scene, tmp_path):
    obj, _ = scenes.pbr_plane()
    request = scenes.texture_request(obj, tmp_path, target="pbr", packing="gltf", bits="float")
    outcome = jobs.TextureBakeJob(request).run()
    assert outcome.error is None, outcome.error
    packed = outcome.stats["packed"]
    rough = outcome.stats["maps"]["roughness"]["files"]
    orm = _exr(packed["files"]["image"], "RGB")
    assert np.array_equal(orm[..., 1], outputs.read_exr(rough["texture"])["R"])
    assert np.all(orm[..., 0] == 1.0)  # no occlusion map: glTF's default
    assert np.all(orm[..., 2] == np.float32(0.25))  # the unlinked Metallic's value
    bounds, rbounds = outputs.read_exr(packed["files"]["bounds"]), outputs.read_exr(
        rough["bounds"])
    assert np.array_equal(bounds["lo.G"], rbounds["lo.Y"], equal_nan=True)
    assert np.array_equal(bounds["hi.G"], rbounds["hi.Y"], equal_nan=True)
    assert packed["channels"]["G"]["source"] == "roughness"
    assert packed["channels"]["G"]["certified_max_error"] <= request.tolerance
    assert packed["channels"]["B"]["certified_max_error"] == 0.0
    assert outcome.images["packed"].colorspace_settings.name == "Non-Color"
    assert json.loads(open(packed["files"]["stats"]).read())["packing"] == "gltf"


def test_hdrp_mask_map_smoothness_is_one_minus_roughness_in_8_bits(scene, tmp_path):
    obj, _ = scenes.pbr_plane()
    request = scenes.texture_request(obj, tmp_path, target="pbr", packing="hdrp",
                                     bits="roughness=16,8")
    outcome = jobs.TextureBakeJob(request).run()
    assert outcome.error is None, outcome.error
    files = outcome.stats["packed"]["files"]
    assert files["image"].endswith("_hdrp_mask.png")
    mask = decode_png(open(files["image"], "rb").read(), RES, RES, 4, 8) / 255.0
    rough = outputs.read_exr(outcome.stats["maps"]["roughness"]["files"]["texture"])["R"]
    assert np.abs(mask[..., 3] - (1.0 - rough)).max() <= 0.5 / 255 + 1e-6
    assert np.abs(mask[..., 0] - 0.25).max() <= 0.5 / 255  # metallic
    assert np.all(mask[..., 1] == 1.0) and np.all(mask[..., 2] == 1.0)
    png = open(outcome.stats["maps"]["roughness"]["files"]["png"], "rb").read()
    assert png[24] == 16  # the roughness PNG's own depth: IHDR bit depth


def test_a_packing_naming_no_baked_map_is_refused_before_any_work(scene, tmp_path):
    obj, _ = scenes.pbr_plane()
    request = scenes.texture_request(obj, tmp_path, target="pbr",
                                     packing="R=rough,G=roughness,B=0")
    with pytest.raises(jobs.BakeInputError, match="no map named 'rough'.*roughness"):
        jobs.TextureBakeJob(request)
    assert not list(tmp_path.iterdir())


def test_half_float_texture_certifies_its_stored_values(scene, tmp_path):
    obj, _ = scenes.gradient_plane("Half")
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path, bits="half")).run()
    assert outcome.error is None
    stats = outcome.stats
    tex = outputs.read_exr(stats["files"]["texture"])
    assert tex["R"].dtype == np.float16
    bounds = _exr(stats["files"]["bounds"], ["lo.R", "lo.G", "lo.B", "hi.R", "hi.G", "hi.B"])
    value = np.stack([tex[c] for c in "RGB"], axis=-1).astype(np.float64)
    covered = tex["A"] > 0.5
    err = np.maximum(value - bounds[..., :3], bounds[..., 3:] - value).max(axis=-1)
    # within the bounds file's outward float32 rounding of the float64 certificate
    assert np.nanmax(err[covered]) <= stats["certified_max_error"] + 1e-7
    half_width = 0.5 * (bounds[..., 3:] - bounds[..., :3]).max(axis=-1)
    assert np.nanmax(err[covered] - half_width[covered]) > 1e-6  # the rounding is counted


def test_command_line_packs_and_flips_the_normal_map(scene, tmp_path, capsys):
    obj, mat = scenes.pbr_plane()
    nt = mat.node_tree
    bsdf = nt.nodes["Principled BSDF"] if "Principled BSDF" in nt.nodes else next(
        n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    nmap = nt.nodes.new("ShaderNodeNormalMap")
    coords = nt.nodes.new("ShaderNodeTexCoord")
    mix = nt.nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    mix.inputs["Factor"].default_value = 0.3
    mix.inputs["A"].default_value = (0.5, 0.5, 1.0, 1.0)
    nt.links.new(coords.outputs["UV"], mix.inputs["B"])
    nt.links.new(mix.outputs["Result"], nmap.inputs["Color"])
    nt.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"])
    out = {}
    for convention in ("opengl", "directx"):
        folder = tmp_path / convention
        code = cli._blender_cli(["bake", "--object", obj.name, "--target", "pbr",
                                 "--resolution", str(RES), "--tolerance", str(1 / 64),
                                 "--pack", "unreal", "--bits", "16",
                                 "--normal-convention", convention, "--out", str(folder),
                                 "--quiet"])
        assert code == 0, capsys.readouterr().err
        out[convention] = next(folder.glob("*_normal.exr"))
        assert next(folder.glob("*_unreal_orm.png"))
    gl, dx = (outputs.read_exr(p) for p in (out["opengl"], out["directx"]))
    cov = gl["A"] > 0.5
    assert np.abs(gl["R"] - dx["R"])[cov].max() <= 1e-6
    assert np.abs((gl["G"] + dx["G"]) - (1.0 + 2e-5))[cov].max() <= 1e-5
    assert np.abs(gl["G"] - 0.5)[cov].max() > 0.02  # the map tilts: the flip shows
    bpy.data.materials.remove(mat)


def test_panel_settings_reach_the_request(scene, tmp_path):
    import affine_bake

    affine_bake.register()
    try:
        obj, _ = scenes.pbr_plane()
        s = bpy.context.scene.affine_bake
        s.target, s.packing, s.bits, s.normal_convention = "pbr", "hdrp", "16", "directx"
        s.output_dir = str(tmp_path)
        r = jobs.request_from_scene(bpy.context.scene, obj)
        assert (r.packing, r.bits, r.normal_convention) == ("hdrp", "16", "directx")
        s.packing = "none"
        assert jobs.request_from_scene(bpy.context.scene, obj).packing is None
        assert jobs.request_from_scene(bpy.context.scene, obj).max_depth is None  # 0: Auto
        s.max_depth = 9
        assert jobs.request_from_scene(bpy.context.scene, obj).max_depth == 9
    finally:
        affine_bake.unregister()
