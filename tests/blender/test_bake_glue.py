"""The Blender side of the texture bake: operators, job, cancel, preview, undo, headless CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import bpy
import numpy as np
import pytest

import affine_bake
from affine_bake import cli
from affine_bake.bake import BakeCancelled, read_exr
from affine_bake.blender import preview
from affine_bake.jobs import texture as jobs
from affine_bake.jobs.scene import MEMORY_SHARE, available_memory, memory_estimate
from affine_bake.tests.support import oracle, scenes

pytestmark = pytest.mark.bpy

RES = 32


@pytest.fixture
def registered():
    affine_bake.register()
    yield
    affine_bake.unregister()


@pytest.mark.cycles
def test_job_bakes_files_and_images_matching_cycles(scene, tmp_path):
    obj, mat = scenes.gradient_plane()
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path)).run()
    assert outcome.error is None
    stats = outcome.stats
    assert stats["resolution"] == [RES, RES]
    assert stats["certified_max_error"] <= 1.0 / 64
    for key in ("texture", "png", "bounds", "error_plot", "stats"):
        assert (tmp_path / stats["files"][key]).is_file(), key
    planes = read_exr(stats["files"]["texture"])
    ours = np.stack([planes["R"], planes["G"], planes["B"]], axis=-1)
    cycles = oracle.bake_emit(obj, resolution=RES)
    # texel means vs centre samples of a bilinear-ish function: within the tolerance
    assert np.abs(ours - cycles).max() <= 1.0 / 64
    image = outcome.images["emit"]
    assert tuple(image.size) == (RES, RES)
    json.loads(outcome.stats_json)


def test_operator_poll_says_why(scene, registered):
    bpy.ops.object.empty_add()
    assert not bpy.ops.affine_bake.bake_texture.poll()
    bpy.ops.mesh.primitive_plane_add()
    bpy.context.active_object.data.uv_layers.remove(bpy.context.active_object.data.uv_layers[0])
    assert not bpy.ops.affine_bake.bake_texture.poll()
    from affine_bake.operators.checks import why_not_bakeable

    assert "no UV map" in why_not_bakeable(bpy.context.active_object)


def test_operator_bakes_and_stores_stats_on_scene(scene, registered, tmp_path):
    obj, _ = scenes.gradient_plane()
    settings = bpy.context.scene.affine_bake
    settings.output_dir = str(tmp_path)
    settings.auto_resolution = False
    settings.resolution = RES
    settings.tolerance = 1.0 / 64
    assert bpy.ops.affine_bake.bake_texture() == {"FINISHED"}
    stats = json.loads(settings.last_stats)
    assert stats["certified_max_error"] <= 1.0 / 64
    assert settings.error_plot is not None


def test_operator_reports_bad_output_folder_without_changing_scene(scene, registered, tmp_path):
    scenes.gradient_plane()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    bpy.context.scene.affine_bake.output_dir = str(blocker)
    before = scenes.scene_state()
    with pytest.raises(RuntimeError, match="is a file"):
        bpy.ops.affine_bake.bake_texture()
    assert scenes.scene_state() == before


@pytest.mark.parametrize("steps", [0, 1, 3])
def test_cancel_leaves_scene_and_folder_as_before(scene, tmp_path, steps):
    obj, _ = scenes.gradient_plane()
    before = scenes.scene_state()
    job = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path / "out"))
    for _ in range(steps):
        job.step(0.01)
    job.cancel()
    with pytest.raises(BakeCancelled):
        job.run()
    assert scenes.scene_state() == before
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_existing_outputs_are_refused_before_any_work(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path)).run()
    with pytest.raises(jobs.BakeInputError, match="already exists"):
        jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path))


def test_preview_uses_a_copy_and_toggle_restores(scene, registered, tmp_path):
    obj, mat = scenes.gradient_plane()
    settings = bpy.context.scene.affine_bake
    settings.output_dir = str(tmp_path)
    settings.auto_resolution = False
    settings.resolution = RES
    bpy.ops.affine_bake.bake_texture()
    nodes_before = sorted(n.name for n in mat.node_tree.nodes)
    assert bpy.ops.affine_bake.preview() == {"FINISHED"}
    shown = obj.material_slots[0].material
    assert shown != mat and shown.name.endswith(preview.PREVIEW_SUFFIX)
    assert any(n.bl_idname == "ShaderNodeTexImage" for n in shown.node_tree.nodes)
    assert sorted(n.name for n in mat.node_tree.nodes) == nodes_before
    assert bpy.ops.affine_bake.preview() == {"FINISHED"}
    assert obj.material_slots[0].material == mat
    assert not any(m.name.endswith(preview.PREVIEW_SUFFIX) for m in bpy.data.materials)


def test_undo_after_bake_removes_its_images(scene, registered, tmp_path):
    scenes.gradient_plane()
    settings = bpy.context.scene.affine_bake
    settings.output_dir = str(tmp_path)
    settings.auto_resolution = False
    settings.resolution = RES
    bpy.ops.ed.undo_push(message="before bake")
    images_before = set(bpy.data.images.keys())
    bpy.ops.affine_bake.bake_texture()
    bpy.ops.ed.undo_push(message="Bake")  # what the UI does after an UNDO operator
    assert set(bpy.data.images.keys()) > images_before
    bpy.ops.ed.undo()
    assert set(bpy.data.images.keys()) == images_before


@pytest.fixture
def saved_blend(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path, obj.name


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "affine_bake", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_headless_bake_then_refuses_to_overwrite(saved_blend, tmp_path):
    blend, name = saved_blend
    out = tmp_path / "out"
    args = ("bake", blend, "--object", name, "--resolution", RES, "--tolerance", 1 / 64,
            "--out", out, "--quiet")
    first = _cli(*args, cwd=tmp_path)
    assert first.returncode == 0, first.stderr[-2000:]
    stats_path = next(out.glob("*.stats.json"))
    stats = json.loads(stats_path.read_text())
    assert stats["resolution"] == [RES, RES]
    # the default depth follows the size (1/8 texel, deepened only where texels stay over)
    assert stats["max_level"] == int(np.log2(RES)) + 3
    mtimes = {p: p.stat().st_mtime_ns for p in out.iterdir()}
    second = _cli(*args, cwd=tmp_path)
    assert second.returncode == 2
    assert "already exists" in second.stderr and "Traceback" not in second.stderr
    assert {p: p.stat().st_mtime_ns for p in out.iterdir()} == mtimes
    third = _cli(*args, "--overwrite", cwd=tmp_path)
    assert third.returncode == 0, third.stderr[-2000:]


@pytest.mark.parametrize("bad, message", [
    (("--object", "Nope"), "No object named"),
    (("--object", "Grad", "--resolution", "huge"), "--resolution"),
    (("--object", "Grad", "--method", "mc"), "explicit --resolution"),
    (("--object", "OBJ", "--scheduler", "tcp://127.0.0.1:9"), "no Dask scheduler answers"),
    (("--object", "OBJ", "--max-regions", "0"), "max-regions"),
])
def test_headless_bad_input_exits_2_with_one_message(saved_blend, tmp_path, bad, message):
    blend, name = saved_blend
    bad = [name if a == "OBJ" else a for a in bad]
    proc = _cli("bake", blend, *bad, "--out", tmp_path / "o", cwd=tmp_path)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_headless_rejects_a_file_that_is_not_blend(tmp_path, capsys):
    fake = tmp_path / "fake.blend"
    fake.write_text("not a blend")
    assert cli.main(["bake", str(fake), "--object", "X", "--out", str(tmp_path)]) == 2
    assert "not a .blend file" in capsys.readouterr().err


def test_blender_cli_command_runs_on_the_open_file(scene, registered, tmp_path, capsys):
    obj, _ = scenes.gradient_plane()
    code = cli._blender_cli(["bake", "--object", obj.name, "--resolution", str(RES),
                             "--out", str(tmp_path), "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert list(tmp_path.glob("*.exr"))


def test_pbr_set_bakes_linked_inputs_and_records_constants(scene, tmp_path):
    obj, mat, bsdf = scenes.principled_plane("PBR")
    nt = mat.node_tree
    rough = nt.nodes.new("ShaderNodeValue")
    rough.outputs[0].default_value = 0.35
    nt.links.new(rough.outputs[0], bsdf.inputs["Roughness"])
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path, target="pbr")).run()
    assert outcome.error is None
    maps = outcome.stats["maps"]
    assert set(maps) == {"base_color", "roughness"}
    assert maps["roughness"]["constant"] == pytest.approx([0.35], abs=1e-6)
    assert maps["base_color"]["colorspace"] == "srgb"
    assert (tmp_path / maps["base_color"]["files"]["texture"]).is_file()
    images, constants = outcome.preview_inputs()
    assert set(images) == {"Base Color"} and set(constants) == {"Roughness"}


@pytest.mark.parametrize("node_type, stem", [("ShaderNodeDisplacement", "height"),
                                             ("ShaderNodeVectorDisplacement", "displacement")])
def test_pbr_set_bakes_the_material_outputs_displacement(scene, tmp_path, node_type, stem):
    """A Displacement node's linked Height is the "height" map; any other displacement
    (Vector Displacement here) the world-space "displacement" vector map."""
    obj, mat, bsdf = scenes.principled_plane("PBRDisp")
    nt = mat.node_tree
    source = bsdf.inputs["Base Color"].links[0].from_socket
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    disp = nt.nodes.new(node_type)
    disp.inputs["Scale"].default_value = 1.0  # varies beyond the tolerance: a map
    nt.links.new(source, disp.inputs["Height" if stem == "height" else "Vector"])
    nt.links.new(disp.outputs["Displacement"], out.inputs["Displacement"])
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path, target="pbr")).run()
    assert outcome.error is None
    maps = outcome.stats["maps"]
    assert set(maps) == {"base_color", stem}
    expected = f"{disp.name}:Height" if stem == "height" else f"{out.name}:Displacement"
    assert maps[stem]["target"] == expected
    assert maps[stem]["colorspace"] != "srgb"
    assert (tmp_path / maps[stem]["files"]["texture"]).is_file()
    # the preview displaces (as bump) by the baked map, the original's Scale kept
    disp.inputs["Midlevel"].default_value = 0.25
    shown = preview.make_preview_material(mat, *outcome.preview_inputs())
    shown_out = next(n for n in shown.node_tree.nodes
                     if n.bl_idname == "ShaderNodeOutputMaterial")
    node = shown_out.inputs["Displacement"].links[0].from_node
    assert node.bl_idname == node_type
    socket = node.inputs["Height" if stem == "height" else "Vector"]
    tex = socket.links[0].from_node
    assert tex.bl_idname == "ShaderNodeTexImage"
    assert tex.image.filepath_from_user().endswith(maps[stem]["files"]["texture"])
    if stem == "height":
        assert node.inputs["Midlevel"].default_value == 0.25
        assert node.inputs["Scale"].default_value == 1.0
    else:
        assert node.space == "WORLD" and node.inputs["Midlevel"].default_value == 0.0


def test_memory_estimate_refuses_a_bake_too_large_for_this_machine(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    need = memory_estimate(65536, 3)
    assert need > available_memory()
    with pytest.raises(jobs.BakeInputError, match="GiB"):
        jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path, resolution=65536))
    # 8192² RGB fits this 24 GB machine when it is otherwise idle (the check itself uses
    # what is free now, so compare with physical memory, not with today's load)
    physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert memory_estimate(8192, 3) < MEMORY_SHARE * physical


def test_pack_option_packs_the_baked_images(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path, pack_images=True)).run()
    assert outcome.images["emit"].packed_file is not None
