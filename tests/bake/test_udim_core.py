"""UDIM tiles without Blender: which tiles a mesh covers, each tile's domain (bake UVs
shifted, the shader's UVs not), a tile bake's values, and stats merged over tiles."""

from __future__ import annotations

import numpy as np

from affine_bake.bake import bake_texture
from affine_bake.bake.outputs import merge_tile_stats
from affine_bake.shader_nodes import ir, udim
from affine_bake.shader_nodes.sampler import Sampler
from affine_bake.shader_nodes.values import TARGET
from affine_bake.tests.support.stability_util import ir_uv_graph, plane_mesh


def _uv_sampler(data) -> Sampler:
    """Emission = (U, V, 0) over `data`."""
    g, x, y = ir_uv_graph("Udim")
    g.add(ir.Node("C", "ShaderNodeCombineXYZ", inputs={"X": x, "Y": y, "Z": 0.0},
                  input_types=dict.fromkeys("XYZ", "VALUE"), output_types={"Vector": "VECTOR"}))
    g.add(ir.Node("T", TARGET, inputs={"Value": ir.Link("C", "Vector")},
                  input_types={"Value": "VECTOR"}, output_types={"Value": "VECTOR"}))
    g.target = ir.Link("T", "Value")
    return Sampler.from_parts(g, data)


def test_layout_lists_the_tiles_triangles_overlap():
    data = plane_mesh(n=2, uv_scale=2.0)  # one quad per tile of [0, 2]^2
    layout = udim.layout(data)
    assert layout.tiles == (1001, 1002, 1011, 1012) and layout.outside == 0
    assert layout.tiled and not layout.warnings()
    assert not udim.layout(plane_mesh()).tiled  # UVs in [0, 1]^2: one plain image


def test_triangles_outside_the_udim_range_are_counted_and_named():
    layout = udim.layout(plane_mesh(n=2, uv_scale=2.0, uv_offset=(-1.0, 0.0)))
    assert layout.tiles == (1001, 1011) and layout.outside == 4
    assert "4 triangle(s)" in layout.warnings()[0]
    touching = udim.layout(plane_mesh(uv_offset=(0.0, 1.0)))  # [0, 1] x [1, 2]: on v = 1
    assert touching.tiles == (1011,) and touching.outside == 0
    rounded = udim.layout(plane_mesh(uv_scale=1.0 + 1e-6))  # UV rounding past u, v = 1
    assert rounded.tiles == (1001,) and not rounded.tiled


def test_tile_domain_shifts_the_bake_uvs_not_the_shaders():
    data = plane_mesh(n=2, uv_scale=2.0)
    tile = udim.tile_data(data, 1012)
    assert len(tile.tri_loops) == 2  # the two triangles of the quad in [1, 2]^2
    baked = tile.uvs[tile.bake_uv][tile.tri_loops]
    assert baked.min() >= 0.0 and baked.max() <= 1.0
    assert tile.render_uv == data.render_uv and tile.uvs[tile.render_uv] is data.uvs["UVMap"]
    sampler = _uv_sampler(data).for_tile(1012)
    lo, hi = sampler.bounds(np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]))
    assert np.allclose(lo[0, :2], 1.0) and np.allclose(hi[0, :2], 2.0)
    assert sampler.name.endswith(".1012")


def test_a_tile_bakes_the_shader_at_its_own_uvs():
    sampler = _uv_sampler(plane_mesh(n=2, uv_scale=2.0)).for_tile(1002)
    result = bake_texture(sampler, resolution=8, tolerance=1 / 64, margin=0)
    centres = (np.arange(8) + 0.5) / 8
    assert np.allclose(result.value[0, :, 0], 1.0 + centres, atol=1 / 64)  # U in [1, 2]
    assert np.allclose(result.value[:, 0, 1], centres, atol=1 / 64)  # V in [0, 1]
    assert result.stats["certified_max_error"] <= 1 / 64


def test_a_triangle_across_tile_borders_bakes_in_every_tile_it_overlaps():
    data = plane_mesh(uv_scale=1.5)  # UVs [0, 1.5]^2: triangles (0,0)-(1.5,0)-(1.5,1.5) and
    layout = udim.layout(data)       # (0,0)-(1.5,1.5)-(0,1.5)
    assert layout.tiles == (1001, 1002, 1011, 1012)
    assert [len(udim.tile_data(data, t).tri_loops) for t in layout.tiles] == [2, 1, 1, 2]


def test_merged_stats_take_the_worst_tile():
    def tile(err, over, size, name):
        return {"certified_max_error": err, "pixels_over_tolerance": over, "resolution": size,
                "wall_s": 1.0, "warnings": ["w"], "files": {"texture": f"/o/M_emit.{name}.exr"}}

    merged = merge_tile_stats({1001: tile(0.01, 0, [64, 64], 1001),
                               1002: tile(0.03, 5, [128, 32], 1002)})
    assert merged["certified_max_error"] == 0.03 and merged["pixels_over_tolerance"] == 5
    assert merged["resolution"] == [128, 64] and merged["wall_s"] == 2.0
    assert merged["files"]["texture"] == "/o/M_emit.<UDIM>.exr"
    assert merged["tiles"] == [1001, 1002] and merged["warnings"] == ["w"]
    assert merged["udim"]["1002"]["pixels_over_tolerance"] == 5


def test_tokenized_replaces_only_the_tile_number():
    assert udim.tokenized("/a.1001/M_x.1001.bounds.exr", 1001) == "/a.1001/M_x.<UDIM>.bounds.exr"
