"""Safety of the headless command: no auto-run scripts, outputs stay inside the folder,
signals cancel without leaving files, unusable inputs are refused with one message."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
import time

import bpy
import pytest

from affine_bake.jobs import texture as jobs
from affine_bake.tests.support import oracle

pytestmark = pytest.mark.bpy


def _plane_blend(path, material_name="M", autorun_marker=None):
    oracle.reset_scene()
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material(material_name)
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(coords.outputs["UV"], colour)
    obj.data.materials.append(mat)
    if autorun_marker is not None:
        text = bpy.data.texts.new("autorun.py")
        text.write(f"open({str(autorun_marker)!r}, 'w').write('ran')\n")
        text.use_module = True  # Blender runs registered text blocks on load if trusted
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return obj.name


def _run(code: str, cwd):
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True,
                          text=True, timeout=300)


def test_cli_does_not_run_auto_run_scripts_of_the_blend(tmp_path):
    marker = tmp_path / "marker.txt"
    blend = tmp_path / "evil.blend"
    name = _plane_blend(blend, autorun_marker=marker)
    # Positive control: Blender itself runs the text block when scripts are trusted.
    trusted = _run(textwrap.dedent(f"""
        import bpy
        bpy.context.preferences.filepaths.use_scripts_auto_execute = True
        bpy.ops.wm.open_mainfile(filepath={str(blend)!r}, use_scripts=True)
    """), tmp_path)
    assert trusted.returncode == 0, trusted.stderr[-1500:]
    assert marker.exists(), "control failed: the text block did not run even when trusted"
    marker.unlink()
    proc = subprocess.run([sys.executable, "-m", "affine_bake", "bake", str(blend), "--object",
                           name, "--resolution", "16", "--out", str(tmp_path / "out"),
                           "--quiet"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-1500:]
    assert not marker.exists()


def test_output_names_from_datablocks_stay_inside_the_folder(scene, tmp_path):
    obj_name = _plane_blend(tmp_path / "s.blend", material_name="../../escape/evil")
    out = tmp_path / "out"
    outcome = jobs.TextureBakeJob(jobs.BakeRequest(object_name=obj_name, resolution=16,
                                                   out_dir=str(out))).run()
    assert outcome.error is None
    for path in outcome.stats["files"].values():
        resolved = (out / path).resolve()
        assert resolved.parent == out.resolve(), resolved
    assert not (tmp_path / "escape").exists()


def test_output_folder_under_a_file_is_refused(scene, tmp_path):
    obj_name = _plane_blend(tmp_path / "s.blend")
    (tmp_path / "file").write_text("x")
    with pytest.raises(jobs.BakeInputError, match="is a file|not writable"):
        jobs.TextureBakeJob(jobs.BakeRequest(object_name=obj_name, resolution=16,
                                             out_dir=str(tmp_path / "file")))


def test_non_mesh_and_missing_material_name_the_object(scene):
    bpy.ops.object.empty_add()
    empty = bpy.context.active_object.name
    with pytest.raises(jobs.BakeInputError, match=f'"{empty}" is a empty'):
        jobs.TextureBakeJob(jobs.BakeRequest(object_name=empty))
    plane = oracle.add_plane()
    with pytest.raises(jobs.BakeInputError, match="has no material"):
        jobs.TextureBakeJob(jobs.BakeRequest(object_name=plane.name))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_cancels_cli_bake_and_writes_nothing(tmp_path, sig):
    blend = tmp_path / "s.blend"
    name = _plane_blend(blend)
    out = tmp_path / "out"
    # A fine tolerance at a large size keeps the bake busy long enough to interrupt.
    log = tmp_path / "stderr.txt"
    with log.open("w") as err_file:
        proc = subprocess.Popen(
            [sys.executable, "-m", "affine_bake", "bake", str(blend), "--object", name,
             "--resolution", "2048", "--tolerance", "1e-6", "--out", str(out)],
            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=err_file)
        deadline = time.time() + 120
        while time.time() < deadline and "refining" not in log.read_text():
            time.sleep(0.3)
        proc.send_signal(sig)
        proc.wait(timeout=120)
    err = log.read_text()
    assert proc.returncode == 1, err[-1500:]
    assert "cancelled" in err and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())

