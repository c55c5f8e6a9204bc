"""glTF export of a bake through Blender's exporter: the Khronos validator finds no error,
and three.js in headless Chromium renders it as EEVEE renders the baked material from the
same camera (PSNR, worst pixels, difference image)."""

from __future__ import annotations

import json
import struct

import bpy
import numpy as np
import pytest

from affine_bake import cli
from affine_bake.blender import render
from affine_bake.blender.gltf import GltfExportError, export_gltf
from affine_bake.tests.support import scenes, web

pytestmark = pytest.mark.bpy
W, H = 160, 120


def _glb_json(path) -> dict:
    data = path.read_bytes()
    n = struct.unpack("<I", data[12:16])[0]
    return json.loads(data[20:20 + n])


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """One bake, its export and both renders, shared by the tests of this module."""
    tmp = tmp_path_factory.mktemp("gltf")
    done = web.exported_sphere_renders(tmp, W, H)
    assert done["left_as_it_was"]  # the export left the object as it was
    return {**done, "tmp": tmp}


def test_the_exported_glb_passes_the_khronos_validator(exported):
    report = web.validate_gltf(exported["glb"])
    assert report["issues"]["numErrors"] == 0, report["issues"]["messages"]
    images = [r for r in report["info"]["resources"] if r["pointer"].startswith("/images/")]
    assert images and all(r["storage"] == "buffer-view" for r in images)  # embedded
    gltf = _glb_json(exported["glb"])
    assert gltf["materials"][0]["name"].endswith("(baked)")
    assert "emissiveTexture" in gltf["materials"][0]


@pytest.mark.eevee
def test_three_js_renders_the_glb_as_eevee_renders_the_baked_material(exported):
    three, eevee = exported["three"], exported["eevee"]
    assert three.shape == eevee.shape == (H, W, 3)
    diff = np.abs(three - eevee).max(axis=-1)
    psnr = render.psnr(three, eevee)
    p999 = float(np.percentile(diff, 99.9))
    render.write_png_rgb(exported["tmp"] / "difference.png", np.clip(diff * 4, 0, 1)[::-1, :,
                                                                                     None]
                         .repeat(3, axis=-1))
    print(f"three.js vs EEVEE: PSNR {psnr:.1f} dB, max {diff.max():.3f}, "
          f"99.9th percentile {p999:.3f}")
    assert (eevee.max(axis=-1) > 0.05).mean() > 0.2  # the sphere fills the frame
    assert psnr >= 30.0


def test_a_pbr_bake_exports_the_packed_orm_as_metallic_roughness(scene, tmp_path, capsys):
    obj, _ = scenes.pbr_plane("GltfPBR")
    blend = tmp_path / "pbr.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    glb = tmp_path / "pbr.glb"
    code = cli._blender_cli(["bake", "--object", obj.name, "--target", "pbr", "--resolution",
                             "32", "--tolerance", str(1 / 64), "--export-gltf", str(glb),
                             "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert web.validate_gltf(glb)["issues"]["numErrors"] == 0
    pbr = _glb_json(glb)["materials"][0]["pbrMetallicRoughness"]
    assert "metallicRoughnessTexture" in pbr and "baseColorTexture" in pbr
    assert list((tmp_path / "out").glob("*_gltf_orm.png"))  # packed for glTF by default
    assert [s.material.name for s in obj.material_slots] == ["GltfPBR"]


def test_export_refusals_name_the_file(scene, tmp_path, capsys):
    obj, _ = scenes.gradient_plane("GltfBad")
    with pytest.raises(GltfExportError, match="name a .glb or .gltf"):
        export_gltf(obj, {"material": "GltfBad"}, tmp_path / "x.obj")
    (tmp_path / "there.glb").write_bytes(b"keep")
    code = cli._blender_cli(["bake", "--object", obj.name, "--resolution", "16",
                             "--export-gltf", str(tmp_path / "there.glb"),
                             "--out", str(tmp_path / "out"), "--quiet"])
    assert code == 2 and "there.glb exists" in capsys.readouterr().err
    assert (tmp_path / "there.glb").read_bytes() == b"keep" and not (tmp_path / "out").exists()
