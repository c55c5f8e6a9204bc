"""A bake whose Image Texture file is missing: exit 0, magenta as Cycles renders it, and a
warning naming the image."""

from __future__ import annotations

import json
import subprocess
import sys

import bpy
import numpy as np
import pytest

from affine_bake.tests.support import oracle

pytestmark = pytest.mark.bpy


def test_cli_bakes_a_missing_image_magenta_and_warns(scene, tmp_path):
    obj = oracle.add_plane()
    obj.name = "Tex"
    mat, color = oracle.emission_material("Missing")
    obj.data.materials.append(mat)
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.new("gone.png", 4, 4)
    tex.image.source = "FILE"
    tex.image.filepath = str(tmp_path / "does_not_exist.png")
    mat.node_tree.links.new(tex.outputs["Color"], color)
    blend = tmp_path / "missing.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    proc = subprocess.run([sys.executable, "-m", "affine_bake", "bake", str(blend), "--object",
                           "Tex", "--resolution", "8", "--out", str(tmp_path / "out"),
                           "--quiet"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Warning: image 'gone.png'" in proc.stdout and "does_not_exist.png" in proc.stdout
    assert "Traceback" not in proc.stderr
    stats = json.loads(next((tmp_path / "out").glob("*.stats.json")).read_text())
    assert len(stats["warnings"]) == 1 and "magenta" in stats["warnings"][0]
    img = bpy.data.images.load(str(next((tmp_path / "out").glob("*_emit.exr"))))
    px = np.empty(len(img.pixels), dtype=np.float32)
    img.pixels.foreach_get(px)
    assert np.array_equal(px.reshape(-1, 4)[:, :3], np.tile([1.0, 0.0, 1.0], (64, 1)))
