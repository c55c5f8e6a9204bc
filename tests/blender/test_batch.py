"""Many objects in one job: --object several times, --all, a TOML job file and the panel's
selection; each object's files in its own folder, a failing entry reported while the
others go on, the exit code, and cancel removing everything the batch wrote."""

from __future__ import annotations

import re

import bpy
import pytest

import affine_bake
from affine_bake import cli
from affine_bake.jobs import batch
from affine_bake.operators.bake_texture import AFFINE_BAKE_OT_bake_texture
from affine_bake.tests.support import scenes

pytestmark = pytest.mark.bpy
RES = "16"


def _two_planes():
    a, _ = scenes.gradient_plane("BatchA")
    a.name = "PlaneA"
    b, _ = scenes.gradient_plane("BatchB")
    b.name = "PlaneB"
    b.location.x = 3.0
    return a, b


def _files(folder):
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def test_several_objects_bake_into_their_folders_and_a_failure_does_not_stop_the_rest(
        scene, tmp_path, capsys):
    _two_planes()
    out = tmp_path / "out"
    code = cli._blender_cli(["bake", "--object", "PlaneA", "--object", "Missing", "--object",
                             "PlaneB", "--resolution", RES, "--out", str(out), "--quiet"])
    printed = capsys.readouterr().out
    assert code == 1  # one entry failed
    assert "Baked 2 of 3 objects" in printed and "Missing: FAILED" in printed
    for name in ("PlaneA", "PlaneB"):
        assert any(f.endswith("_emit.exr") for f in _files(out / name)), name
    assert not (out / "Missing").exists()


def test_all_bakes_every_mesh_with_a_material(scene, tmp_path, capsys):
    _two_planes()
    bpy.data.objects.new("NoMaterial", bpy.data.meshes.new("Empty"))
    out = tmp_path / "out"
    code = cli._blender_cli(["bake", "--all", "--resolution", RES, "--out", str(out),
                             "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert _files(out) == ["PlaneA", "PlaneB"]


def test_a_job_file_sets_defaults_and_entries(scene, tmp_path, capsys):
    _two_planes()
    job = tmp_path / "job.toml"
    job.write_text('out = "baked"\n[defaults]\nresolution = 16\ntolerance = 0.02\n'
                   '[[bake]]\nobject = "PlaneA"\nexport_gltf = "a.glb"\n'
                   '[[bake]]\nobject = "PlaneB"\nresolution = 32\nbits = "16"\n')
    assert cli._blender_cli(["batch", str(job), "--quiet"]) == 0, capsys.readouterr().err
    assert (tmp_path / "baked" / "PlaneA" / "a.glb").is_file()
    png = next((tmp_path / "baked" / "PlaneB").glob("*_emit.png")).read_bytes()
    assert png[24] == 16 and int.from_bytes(png[16:20], "big") == 32  # IHDR depth, width


@pytest.mark.parametrize("text,words", [
    ('out = "x"\n[[bake]]\nobject = "PlaneA"\nresolutoin = 16\n', "unknown key.*resolutoin"),
    ('out = "x"\n[[bake]]\nresolution = 16\n', "give object = NAME"),
    ('[[bake]]\nobject = "PlaneA"\n', "give out = FOLDER"),
    ('out = "x"\n[[bake]]\nobject = "PlaneA"\nmethod = "magic"\n', "method must be one of")])
def test_a_bad_job_file_is_refused_naming_the_key(scene, tmp_path, capsys, text, words):
    _two_planes()
    job = tmp_path / "job.toml"
    job.write_text(text)
    assert cli._blender_cli(["batch", str(job), "--quiet"]) == 2
    assert re.search(words, capsys.readouterr().err)
    assert not (tmp_path / "x").exists()


def test_cancel_removes_what_the_batch_wrote(scene, tmp_path):
    _two_planes()
    template = scenes.texture_request(bpy.data.objects["PlaneA"], tmp_path)
    job = batch.BatchJob(batch.entries_for(["PlaneA", "PlaneB"], template, str(tmp_path)))
    while not job.results:  # until the first entry is finished
        assert not job.step(0.0)
    assert _files(tmp_path / "PlaneA")
    job.cancel()
    assert not any(p.is_file() for p in tmp_path.rglob("*"))
    assert not any(i.name.startswith("BatchA") for i in bpy.data.images)


def test_the_panel_bakes_every_selected_object(scene, tmp_path):
    affine_bake.register()
    try:
        a, b = _two_planes()
        settings = bpy.context.scene.affine_bake
        settings.output_dir = str(tmp_path)
        settings.auto_resolution, settings.resolution = False, 16
        for o in (a, b):
            o.select_set(True)
        bpy.context.view_layer.objects.active = a
        job = AFFINE_BAKE_OT_bake_texture.make_job(bpy.context)
        assert isinstance(job, batch.BatchJob)
        assert [e.name for e in job.entries] == ["PlaneA", "PlaneB"]
        outcome = job.run()
        assert [e["ok"] for e in outcome.stats["entries"]] == [True, True]
        assert _files(tmp_path) == ["PlaneA", "PlaneB"]
        assert outcome.stats["maps"]  # the active object's figures, for preview and apply
        b.select_set(False)
        assert not isinstance(AFFINE_BAKE_OT_bake_texture.make_job(bpy.context),
                              batch.BatchJob)
    finally:
        affine_bake.unregister()
