"""Displacement and Vector Displacement against Cycles' EMIT bake (their output linked to the
emission colour) on a moved, rotated, scaled plane and UV sphere, and as a socket target
(the Material Output's Displacement)."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.tests.support import cycles_check, oracle, scenes

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
MESHES = ("plane", "sphere")


def _object(make: str):
    return scenes.emission_mesh(make, transformed=True)


def _check(obj, unbounded: int | dict = 0) -> None:
    """Points within 1e-4 (relative above magnitude 1: float32), zero bound violations."""
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    err = (np.abs(ours - cycles) / np.maximum(np.abs(cycles), 1.0))[covered]
    assert covered.any() and err.max() < 1e-4, err.max()
    for method in ("ia", "aa", "raa"):
        bad, _ = cycles_check.bound_violations(obj, method, regions=4, per_region=8,
                                               unbounded=unbounded)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"


def _displacement(nt, space: str, midlevel: float, scale: float, normal: bool):
    node = nt.nodes.new("ShaderNodeDisplacement")
    node.space = space
    node.inputs["Midlevel"].default_value = midlevel
    node.inputs["Scale"].default_value = scale
    tc = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tc.outputs["Generated"], sep.inputs["Vector"])
    nt.links.new(sep.outputs["X"], node.inputs["Height"])
    if normal:
        nt.links.new(tc.outputs["Normal"], node.inputs["Normal"])
    return node


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("space", ["OBJECT", "WORLD"])
# |scale| <= 1: the sphere's shading normal is itself up to 6e-5 off Cycles' (float32), and
# the displacement scales that error by (Height - Midlevel) × Scale
@pytest.mark.parametrize("midlevel, scale", [(0.5, 0.01), (0.3, 0.7), (0.0, -1.0)])
@pytest.mark.parametrize("normal", [False, True])
def test_displacement(scene, make, space, midlevel, scale, normal):
    obj, nt, color = _object(make)
    node = _displacement(nt, space, midlevel, scale, normal)
    nt.links.new(node.outputs["Displacement"], color)
    # IA normalises the object-space normal of an IA box of normals: unbounded where the
    # box holds zero (measured)
    _check(obj, unbounded={"ia": 45} if (make, space, normal) == ("sphere", "OBJECT", True)
           else 0)


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("space", ["TANGENT", "OBJECT", "WORLD"])
@pytest.mark.parametrize("midlevel, scale", [(0.0, 0.01), (0.3, 0.7), (0.5, -1.0)])
@pytest.mark.parametrize("linked", [False, True])
def test_vector_displacement(scene, make, space, midlevel, scale, linked):
    obj, nt, color = _object(make)
    node = nt.nodes.new("ShaderNodeVectorDisplacement")
    node.space = space
    node.inputs["Midlevel"].default_value = midlevel
    node.inputs["Scale"].default_value = scale
    if linked:
        tc = nt.nodes.new("ShaderNodeTexCoord")
        nt.links.new(tc.outputs["Generated"], node.inputs["Vector"])
    nt.links.new(node.outputs["Displacement"], color)
    # IA: the bitangent normalises N × T over boxes where it may be zero (measured)
    _check(obj, unbounded={"ia": 21} if (make, space) == ("sphere", "TANGENT") else 0)


@pytest.mark.parametrize("make", MESHES)
def test_material_output_displacement_as_target(scene, make):
    """The value arriving at the Material Output's Displacement is Cycles' displacement
    vector, baked here through the emission (Cycles' bump then leaves it unchanged)."""
    obj, nt, color = _object(make)
    node = _displacement(nt, "OBJECT", 0.3, 0.7, False)
    nt.links.new(node.outputs["Displacement"], color)
    uv = oracle.bake_sample_uvs(RES)
    cycles = oracle.bake_emit(obj, resolution=RES).reshape(-1, 3)
    covered = oracle.bake_coverage(obj, RES).ravel()
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(node.outputs["Displacement"], out.inputs["Displacement"])
    sampler = api.Sampler(obj, target=f"{out.name}:Displacement")
    assert not sampler.is_colour
    ours = sampler.points(uv)
    if bpy.app.version >= (5, 3, 0):  # 5.3 samples edge texels at the nearest face point,
        covered &= ~np.isnan(ours).any(axis=1)  # where our texel-centre point is off the face
    err = np.abs(ours - cycles)[covered]
    assert err.max() < 1e-4, err.max()
