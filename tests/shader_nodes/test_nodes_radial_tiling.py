"""Radial Tiling (Blender 5.0+) against Cycles' 1-spp EMIT bake.

Object coordinates (scaled so the plane and the sphere cover several rings around the
origin) → Radial Tiling → Emission, for whole and fractional Sides, sharp, rounded and
fully round corners, Normalize on and off, and every output: points within 1e-4 of Cycles
at its sample positions (the segment borders jump: 1 % of texels may sit across one), and
aa / raa / ia bounds of 16 × 16 UV regions that contain every Cycles sample.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles,
              pytest.mark.skipif(not hasattr(bpy.types, "ShaderNodeRadialTiling"),
                                 reason="Blender before 5.0 has no Radial Tiling node")]

RES = 32
REGIONS = 16
TOL = 1e-4
METHODS = ("aa", "raa", "ia")
MESHES = ("plane", "sphere")
OUTPUTS = ("Segment Coordinates", "Segment ID", "Segment Width", "Segment Rotation")


def _build(mesh: str, sides: float, roundness: float, normalize: bool, out: str):
    """TexCoord(Object) · (1.7, 1.3, 1) + (0.1, −0.2, 0) → Radial Tiling → Emission."""
    oracle.reset_scene()
    obj = oracle.add_plane() if mesh == "plane" else oracle.add_uv_sphere()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.inputs["Scale"].default_value = (1.7, 1.3, 1.0)
    mapping.inputs["Location"].default_value = (0.1, -0.2, 0.0)
    nt.links.new(tc.outputs["Object"], mapping.inputs["Vector"])
    tile = nt.nodes.new("ShaderNodeRadialTiling")
    tile.normalize = normalize
    tile.inputs["Sides"].default_value = sides
    tile.inputs["Roundness"].default_value = roundness
    nt.links.new(mapping.outputs["Vector"], tile.inputs["Vector"])
    nt.links.new(tile.outputs[out], color_in)
    return obj


def _assert_matches(obj) -> dict:
    from affine_bake import api

    sampler = api.Sampler(obj)
    cycles = oracle.bake_emit(obj, resolution=RES)[..., :sampler.channels].astype(np.float64)
    covered = oracle.bake_coverage(obj, RES)
    ours = sampler.points(oracle.bake_sample_uvs(RES)).reshape(cycles.shape)
    valid = covered & ~np.isnan(ours).any(-1)
    stats = cycles_check.assert_points_match(ours, cycles, valid, TOL, True, relative=False)
    for method in METHODS:
        bad, widths = cycles_check.region_violations(sampler, cycles, covered, method, REGIONS)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"
        stats[method] = float(np.nanmedian(widths))
    cycles_check.record_stats({"err": stats["max_err"], "off": stats["off"],
                              **{m: stats[m] for m in METHODS}})
    return stats


SHAPES = [(5.0, 0.0), (6.0, 0.35), (3.0, 1.0), (4.0, 0.8), (2.0, 0.0), (4.6, 0.0), (7.3, 0.0),
          (4.5, 0.3), (6.7, 0.6), (3.4, 1.0), (5.2, 0.1)]


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("out", OUTPUTS)
@pytest.mark.parametrize("normalize", (False, True))
@pytest.mark.parametrize("sides,roundness", SHAPES)
def test_radial_tiling_matches_cycles(mesh, out, normalize, sides, roundness):
    _assert_matches(_build(mesh, sides, roundness, normalize, out))


def test_varying_sides_is_refused_at_construction():
    from affine_bake import api
    from affine_bake.shader_nodes.errors import UnsupportedOptionError

    obj = _build("plane", 5.0, 0.0, False, "Segment ID")
    nt = obj.active_material.node_tree
    tile = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeRadialTiling")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(nt.nodes["Texture Coordinate"].outputs["Object"], sep.inputs[0])
    nt.links.new(sep.outputs["X"], tile.inputs["Sides"])
    with pytest.raises(UnsupportedOptionError, match="Sides"):
        api.Sampler(obj)


@pytest.mark.parametrize("out", OUTPUTS)
def test_unlinked_vector_matches_cycles(out):
    obj = _build("sphere", 5.0, 0.3, True, out)
    nt = obj.active_material.node_tree
    tile = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeRadialTiling")
    nt.links.remove(tile.inputs["Vector"].links[0])
    _assert_matches(obj)
