"""UDIM bakes: a mesh over tiles 1001, 1002 and 1011 bakes tile by tile into NAME.<UDIM>.EXT
files, loads back as one tiled image, and matches Cycles' bake into a tiled image per tile."""

from __future__ import annotations

import json

import bpy
import numpy as np
import pytest

from affine_bake import cli
from affine_bake.bake import read_exr
from affine_bake.blender.apply import apply_bake
from affine_bake.jobs import texture as jobs
from affine_bake.tests.support import oracle, scenes
from affine_bake.tests.support.pngread import decode_png

pytestmark = pytest.mark.bpy

TILES = list(scenes.UDIM_TILES)
RES = scenes.TEXTURE_RES


@pytest.fixture
def udim_bake(scene, tmp_path):
    obj, mat = scenes.udim_plane()
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path / "out")).run()
    assert outcome.error is None, outcome.error
    return obj, outcome, tmp_path


@pytest.mark.cycles
def test_each_tile_matches_cycles_baking_a_tiled_image(udim_bake):
    obj, outcome, tmp_path = udim_bake
    cycles = oracle.bake_emit_udim(obj, TILES, RES, tmp_path)
    stats = outcome.stats
    assert stats["udim_tiles"] == TILES
    means = {}
    for tile in TILES:
        figures = stats["udim"][str(tile)]
        texture = figures["files"]["texture"]
        assert texture.endswith(f"Udim_emit.{tile}.exr")
        planes = read_exr(texture)
        ours = np.stack([planes[c] for c in "RGB"], axis=-1)
        covered = planes["A"] > 0.999
        assert covered.sum() > 0.5 * RES * RES  # the quad covers 0.8² of the tile
        # texel means against Cycles' centre samples, as the single-tile bake
        assert np.abs(ours - cycles[tile])[covered].max() <= 1.0 / 64, tile
        assert figures["certified_max_error"] <= 1.0 / 64
        means[tile] = ours[covered].mean(axis=0)
    # the shader reads the unshifted UVs: half of U's step of 1 shows in tile 1002, of V's
    # in 1011
    assert means[1002][0] - means[1001][0] > 0.25
    assert means[1011][1] - means[1001][1] > 0.25
    assert stats["certified_max_error"] == max(
        stats["udim"][str(t)]["certified_max_error"] for t in TILES)


def test_tiles_load_back_as_one_tiled_image(udim_bake):
    _, outcome, _ = udim_bake
    stats = outcome.stats
    assert stats["files"]["texture"].endswith("Udim_emit.<UDIM>.exr")
    image = outcome.images["emit"]
    assert image.source == "TILED"
    assert [t.number for t in image.tiles] == TILES
    assert image.filepath.endswith("Udim_emit.<UDIM>.exr")
    assert all(tuple(t.size) == (RES, RES) for t in image.tiles)
    for tile in TILES:  # stats per tile, also as files
        on_disk = json.loads(open(stats["udim"][str(tile)]["files"]["stats"]).read())
        assert on_disk["resolution"] == [RES, RES]


def test_baked_material_reads_the_tiled_image(udim_bake):
    obj, outcome, _ = udim_bake
    done = apply_bake(obj, outcome.stats, outcome.images)
    tex = next(n for n in done.material.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage")
    assert tex.image.source == "TILED" and len(tex.image.tiles) == 3


def test_auto_resolution_is_chosen_per_tile(scene, tmp_path):
    obj, _ = scenes.udim_plane()
    request = scenes.texture_request(obj, tmp_path, resolution="auto", tolerance=1.0 / 32)
    stats = jobs.TextureBakeJob(request).run().stats
    sizes = {t: stats["udim"][str(t)]["resolution"] for t in TILES}
    assert all(s[0] >= 16 for s in sizes.values())
    assert stats["resolution"] == [max(s[0] for s in sizes.values()),
                                   max(s[1] for s in sizes.values())]


def test_a_udim_bake_needs_an_output_folder(scene):
    obj, _ = scenes.udim_plane()
    request = scenes.texture_request(obj, "unused")
    request.out_dir = None
    with pytest.raises(jobs.BakeInputError, match="UDIM tiles 1001, 1002, 1011"):
        jobs.TextureBakeJob(request)


def test_existing_tile_files_are_refused_before_any_work(scene, tmp_path):
    obj, _ = scenes.udim_plane()
    (tmp_path / "Udim_emit.1011.png").write_bytes(b"mine")
    with pytest.raises(jobs.BakeInputError, match="Udim_emit.1011.png"):
        jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path))
    assert (tmp_path / "Udim_emit.1011.png").read_bytes() == b"mine"


def test_gltf_export_of_a_udim_bake_is_refused_before_baking(scene, tmp_path, capsys):
    obj, _ = scenes.udim_plane()
    blend = tmp_path / "udim.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    code = cli.main(["bake", str(blend), "--object", obj.name, "--out", str(tmp_path / "o"),
                     "--resolution", "16", "--export-gltf", str(tmp_path / "x.glb")])
    assert code == 2
    err = capsys.readouterr().err
    assert "glTF has no UDIM tiles" in err and "1001, 1002, 1011" in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_pbr_set_packs_each_tile(scene, tmp_path):
    obj, mat = scenes.udim_plane()
    nt = mat.node_tree
    emission = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeEmission")
    noise = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeTexNoise")
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(emission.inputs["Color"].links[0].from_socket, bsdf.inputs["Base Color"])
    nt.links.new(noise.outputs["Fac"], bsdf.inputs["Roughness"])
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    request = scenes.texture_request(obj, tmp_path, target="pbr", packing="gltf",
                                     resolution=16)
    outcome = jobs.TextureBakeJob(request).run()
    assert outcome.error is None, outcome.error
    packed = outcome.stats["packed"]
    assert packed["files"]["image"].endswith("Udim_gltf_orm.<UDIM>.png")
    assert sorted(packed["udim"]) == [str(t) for t in TILES]
    for tile in TILES:  # G = roughness of the same tile, within one 8-bit level
        png = decode_png((tmp_path / f"Udim_gltf_orm.{tile}.png").read_bytes(), 16, 16, 3, 8)
        rough = read_exr(tmp_path / f"Udim_roughness.{tile}.exr")["R"]
        covered = read_exr(tmp_path / f"Udim_roughness.{tile}.exr")["A"] > 0
        assert np.abs(png[..., 1] / 255.0 - rough)[covered].max() <= 0.5 / 255 + 1e-6
    assert outcome.images["packed"].source == "TILED"
    assert outcome.images["base_color"].source == "TILED"
    assert outcome.stats["maps"]["roughness"]["files"]["texture"].endswith(".<UDIM>.exr")
