"""A full output disk: one clear message naming the folder and the room
needed, exit code 2 from the command line, no partial or temporary file, the scene as it was.

Real filesystems, no mocks: a 16 KiB tmpfs mounted in a private mount namespace
(`unshare -rm`, so no root is needed where user namespaces are allowed) gives ENOSPC, and a
file-size limit (RLIMIT_FSIZE; Python ignores SIGXFSZ, so writes fail with EFBIG) gives the
same failure anywhere.
"""

from __future__ import annotations

import errno
import json
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from affine_bake.bake import outputs
from affine_bake.tests.support.scenes import uv_gradient_blend

pytestmark = pytest.mark.bpy

SMALL_FS = "16k"  # 4 pages: six output files cannot fit, however well they compress


def _unshare_works(tmp_path) -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = tmp_path / "probe"
    probe.mkdir()
    proc = subprocess.run(["unshare", "-rm", "sh", "-c",
                           f"mount -t tmpfs -o size=64k tmpfs {probe}"], capture_output=True)
    probe.rmdir()
    return proc.returncode == 0


def _listing(folder) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_cli_on_a_full_tmpfs_says_so_once_and_leaves_nothing(tmp_path):
    if not _unshare_works(tmp_path):
        pytest.skip("cannot mount a small tmpfs here (no unshare -rm / user namespaces)")
    blend = tmp_path / "s.blend"
    name = uv_gradient_blend(blend)
    small = tmp_path / "small"
    small.mkdir()
    out = small / "out"  # does not exist yet: the bake creates it, and removes it again
    script = (f"mount -t tmpfs -o size={SMALL_FS} tmpfs {small} && "
              f"{sys.executable} -m affine_bake bake {blend} --object {name} "
              f"--resolution 256 --out {out} --quiet; rc=$?; "
              f"echo LISTING; ls -A {small}; exit $rc")
    proc = subprocess.run(["unshare", "-rm", "sh", "-c", script], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr[-2000:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1, proc.stderr[-2000:]
    message = errors[0]
    assert "Traceback" not in proc.stderr
    assert str(out) in message and "disk is full" in message
    assert "iB free" in message and "choose another output folder" in message
    listing = proc.stdout.split("LISTING", 1)[1].split()
    assert listing == [], f"left behind on the full disk: {listing}"


FSIZE_SCRIPT = textwrap.dedent("""
    import json, resource, sys
    import bpy
    from affine_bake.jobs import texture as jobs
    blend, name, out, limit = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    bpy.ops.wm.open_mainfile(filepath=blend)

    def state():
        obj = bpy.data.objects[name]
        return {"images": sorted(i.name for i in bpy.data.images),
                "materials": sorted(m.name for m in bpy.data.materials),
                "slots": [s.material.name for s in obj.material_slots],
                "last_stats": bpy.context.scene.affine_bake.last_stats}

    before = state()
    job = jobs.TextureBakeJob(jobs.BakeRequest(object_name=name, resolution=256, out_dir=out,
                                               margin=2))
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
    try:
        outcome = job.run()
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    print("RESULT" + json.dumps({"error": outcome.error, "before": before, "after": state(),
                                 "images": sorted(outcome.images)}))
""")


def test_file_size_limit_gives_one_message_and_changes_nothing(tmp_path):
    """EFBIG mid-write (the texture EXR is larger than the limit): the job's outcome is one
    message, the scene is as before and the folder holds only what it held."""
    blend = tmp_path / "s.blend"
    name = uv_gradient_blend(blend)
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("the user's own file")
    script = "import affine_bake; affine_bake.register()\n" + FSIZE_SCRIPT
    proc = subprocess.run([sys.executable, "-c", script, str(blend), name, str(out),
                           str(16 * 1024)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout.split("RESULT", 1)[1])
    assert result["error"] is not None, "the bake should have failed on the size limit"
    assert "file-size limit" in result["error"] and str(out) in result["error"]
    assert "iB free" in result["error"] and "nothing was written" in result["error"]
    assert result["after"] == result["before"] and result["images"] == []
    assert _listing(out) == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "the user's own file"


def test_cli_file_size_limit_exits_2_with_the_folder_named(tmp_path):
    blend = tmp_path / "s.blend"
    name = uv_gradient_blend(blend)
    out = tmp_path / "out"
    code = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 1024, resource.RLIM_INFINITY))
        from affine_bake import cli
        sys.exit(cli.main(["bake", {str(blend)!r}, "--object", {name!r}, "--resolution",
                           "256", "--out", {str(out)!r}, "--quiet"]))
    """)
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and str(out) in errors[0] and "file-size limit" in errors[0]
    assert not out.exists(), "the folder the bake created should be gone again"


def test_other_write_errors_are_not_reported_as_a_full_disk(tmp_path):
    """Only ENOSPC / EDQUOT / EFBIG become the space message; another error (here the output
    folder is a file) stays what it is and leaves nothing behind."""
    (tmp_path / "file").write_text("x")
    with pytest.raises(OSError) as info:
        outputs.write_atomic({tmp_path / "file" / "a.png": b"x" * 10})
    assert not isinstance(info.value, outputs.OutputSpaceError)
    assert _listing(tmp_path) == ["file"]


def test_space_error_is_an_oserror_with_the_errno(tmp_path):
    """The message names the folder and the room the payloads need (EXR uncompressed)."""
    planes = {"R": np.zeros((1024, 1024), np.float32)}
    err = outputs.no_space_error(OSError(errno.ENOSPC, "No space left on device"), tmp_path,
                                 outputs.payload_bytes(planes) + outputs.payload_bytes(b"x"))
    assert isinstance(err, OSError) and err.errno == errno.ENOSPC
    assert str(tmp_path) in str(err) and "4.0 MiB" in str(err) and "disk is full" in str(err)


PBR_SCRIPT = textwrap.dedent("""
    import json, os, resource, sys
    import bpy
    from affine_bake.jobs import texture as jobs
    from affine_bake.tests.support import oracle
    out, mode = sys.argv[1], sys.argv[2]
    oracle.reset_scene()
    obj = oracle.add_plane()
    mat = bpy.data.materials.new("P")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    bsdf = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    uv = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(uv.outputs["UV"], bsdf.inputs["Base Color"])
    nt.links.new(uv.outputs["UV"], sep.inputs["Vector"])
    nt.links.new(sep.outputs["X"], bsdf.inputs["Roughness"])
    obj.data.materials.append(mat)
    images = sorted(bpy.data.images.keys())
    job = jobs.TextureBakeJob(jobs.BakeRequest(object_name=obj.name, target="pbr",
                                               resolution=64, out_dir=out, margin=2))
    assert [stem for stem, _ in job.maps] == ["base_color", "roughness"], job.maps
    while len(job._results) < 1:  # until the first map is baked and its files written
        job.step(0.0)
    written = sorted(os.listdir(out))
    if mode == "full":
        soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
        resource.setrlimit(resource.RLIMIT_FSIZE, (1024, hard))
        outcome = job.run()
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
        error = outcome.error
    else:
        job.cancel()
        error = "cancelled"
    print("RESULT" + json.dumps({"written": written, "error": error, "left": os.listdir(out),
                                 "images": sorted(bpy.data.images.keys()) == images}))
""")


@pytest.mark.parametrize("mode", ["full", "cancel"])
def test_pbr_set_failing_after_its_first_map_leaves_no_map(tmp_path, mode):
    """A PBR set writes map by map: when the second map's files hit the size limit (or the
    bake is cancelled there), the first map's finished files are removed too."""
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-c", PBR_SCRIPT, str(out), mode], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout.split("RESULT", 1)[1])
    assert any(name.startswith("P_base_color") for name in result["written"]), result
    assert result["error"] and (mode == "cancel" or "file-size limit" in result["error"])
    assert result["left"] == [] and result["images"], result
