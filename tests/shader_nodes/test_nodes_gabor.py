"""Gabor Texture (Blender 4.3+) against Cycles' 1-spp EMIT bake.

Sweeps of the 2D and 3D noise over every input (Scale, Frequency, Anisotropy, the 2D angle
and the 3D direction, linked or not) and every output, on the plane and a UV sphere: points
within 1e-4 of Cycles at its sample positions, and aa / raa / ia bounds of 16 × 16 UV
regions that contain every Cycles sample.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles,
              pytest.mark.skipif(not hasattr(bpy.types, "ShaderNodeTexGabor"),
                                 reason="Blender before 4.3 has no Gabor Texture node")]

RES = 32
REGIONS = 16
TOL = 1e-4
METHODS = ("aa", "raa", "ia")
MESHES = ("plane", "sphere")
OUTPUTS = ("Value", "Phase", "Intensity")


def _build(mesh: str, gabor_type: str, values: dict, out: str, link: str | None = None):
    """TexCoord(Object) → Gabor → Emission on `mesh`; `link` names an input fed by a
    Separate XYZ of the coordinate (its X, offset), to vary it over the surface."""
    oracle.reset_scene()
    obj = oracle.add_plane() if mesh == "plane" else oracle.add_uv_sphere()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    tex = nt.nodes.new("ShaderNodeTexGabor")
    tex.gabor_type = gabor_type
    for key, value in values.items():
        next(s for s in tex.inputs if s.identifier == key).default_value = value
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Object"], tex.inputs["Vector"])
    if link is not None:
        sep = nt.nodes.new("ShaderNodeSeparateXYZ")
        nt.links.new(tc.outputs["Object"], sep.inputs[0])
        add = nt.nodes.new("ShaderNodeMath")
        add.operation = "MULTIPLY_ADD"
        add.inputs[1].default_value = 0.5
        add.inputs[2].default_value = float(np.mean(np.atleast_1d(values.get(link, 1.0))))
        nt.links.new(sep.outputs["X"], add.inputs[0])
        target = next(s for s in tex.inputs if s.identifier == link)
        if target.type == "VECTOR":
            comb = nt.nodes.new("ShaderNodeCombineXYZ")
            nt.links.new(add.outputs[0], comb.inputs["X"])
            comb.inputs["Y"].default_value = 0.6
            comb.inputs["Z"].default_value = 0.3
            nt.links.new(comb.outputs[0], target)
        else:
            nt.links.new(add.outputs[0], target)
    nt.links.new(tex.outputs[out], color_in)
    return obj


def _assert_matches(obj, jumps: bool) -> dict:
    from affine_bake import api

    sampler = api.Sampler(obj)
    cycles = oracle.bake_emit(obj, resolution=RES)[..., :sampler.channels].astype(np.float64)
    covered = oracle.bake_coverage(obj, RES)
    ours = sampler.points(oracle.bake_sample_uvs(RES)).reshape(cycles.shape)
    valid = covered & ~np.isnan(ours).any(-1)
    stats = cycles_check.assert_points_match(ours, cycles, valid, TOL, jumps, relative=False)
    for method in METHODS:
        bad, widths = cycles_check.region_violations(sampler, cycles, covered, method, REGIONS)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"
        stats[method] = float(np.nanmedian(widths))
    cycles_check.record_stats({"err": stats["max_err"], "off": stats["off"],
                              **{m: stats[m] for m in METHODS}})
    return stats


CASES_2D = [  # Scale, Frequency, Anisotropy, Orientation 2D
    {}, {"Scale": 2.0, "Frequency": 1.0, "Anisotropy": 0.0},
    {"Scale": 4.0, "Frequency": 3.5, "Anisotropy": 0.6, "Orientation 2D": -1.2},
    {"Scale": 7.5, "Frequency": 0.0005, "Anisotropy": 1.7, "Orientation 2D": 2.9},
]
CASES_3D = [  # Scale, Frequency, Anisotropy, Orientation 3D
    {}, {"Scale": 2.0, "Frequency": 1.5, "Anisotropy": 0.0},
    {"Scale": 4.0, "Frequency": 3.0, "Anisotropy": 0.4, "Orientation 3D": (0.2, -0.7, 0.5)},
    {"Scale": 3.0, "Frequency": 2.0, "Anisotropy": -0.3, "Orientation 3D": (-1.0, 0.0, 2.0)},
]


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("out", OUTPUTS)
@pytest.mark.parametrize("case", range(len(CASES_2D)))
def test_gabor_2d_matches_cycles(mesh, out, case):
    # Phase jumps where the phasor crosses the negative real axis
    _assert_matches(_build(mesh, "2D", CASES_2D[case], out), jumps=out == "Phase")


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("out", OUTPUTS)
@pytest.mark.parametrize("case", range(len(CASES_3D)))
def test_gabor_3d_matches_cycles(mesh, out, case):
    _assert_matches(_build(mesh, "3D", CASES_3D[case], out), jumps=out == "Phase")


LINKED = [("2D", "Scale"), ("2D", "Frequency"), ("2D", "Anisotropy"), ("2D", "Orientation 2D"),
          ("3D", "Scale"), ("3D", "Frequency"), ("3D", "Anisotropy"), ("3D", "Orientation 3D")]


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("gabor_type,link", LINKED)
def test_gabor_linked_inputs_match_cycles(mesh, gabor_type, link):
    values = {"Scale": 3.0, "Frequency": 2.0, "Anisotropy": 0.5}
    _assert_matches(_build(mesh, gabor_type, values, "Value", link), jumps=False)
