"""Options new in Blender 5.1 and 5.2, against Cycles' EMIT bake: Principled BSDF's Thin Wall
(5.2; it changes transmission and subsurface, never the emission a bake sees) and Normal
Map's OpenGL / DirectX convention (5.1; DirectX flips the green channel)."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.tests.support import cycles_check, oracle, scenes

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
MESHES = ("plane", "sphere")


_object = scenes.emission_mesh


def _check(obj, unbounded: int | dict = 0) -> None:
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    err = np.abs(ours - cycles)[covered]
    assert covered.any() and err.max() < 1e-4, err.max()
    for method in ("ia", "aa", "raa"):
        bad, _ = cycles_check.bound_violations(obj, method, regions=4, per_region=8,
                                               unbounded=unbounded)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"


def _u_above_half(nt):
    """1 where the UV's u > 0.5, else 0: a linked boolean."""
    tc = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tc.outputs["UV"], sep.inputs["Vector"])
    gt = nt.nodes.new("ShaderNodeMath")
    gt.operation = "GREATER_THAN"
    gt.inputs[1].default_value = 0.5
    nt.links.new(sep.outputs["X"], gt.inputs[0])
    return gt.outputs["Value"]


def _needs_thin_wall():
    mat = bpy.data.materials.new("_probe")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    has = "Thin Wall" in mat.node_tree.nodes.new("ShaderNodeBsdfPrincipled").inputs
    bpy.data.materials.remove(mat)
    if not has:
        pytest.skip(f"Principled BSDF has no Thin Wall in Blender {bpy.app.version_string} "
                    "(it arrived in 5.2)")


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("thin_wall", [False, True, "linked"])
@pytest.mark.parametrize("transmission", [0.0, 1.0])
def test_principled_thin_wall_leaves_the_emission(scene, make, thin_wall, transmission):
    _needs_thin_wall()
    obj, nt, _ = _object(make)
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], bsdf.inputs["Emission Color"])
    bsdf.inputs["Emission Strength"].default_value = 1.5
    bsdf.inputs["Transmission Weight"].default_value = transmission
    bsdf.inputs["Subsurface Weight"].default_value = 0.5
    if thin_wall == "linked":
        nt.links.new(_u_above_half(nt), bsdf.inputs["Thin Wall"])
    else:
        bsdf.inputs["Thin Wall"].default_value = thin_wall
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    _check(obj)


def test_thin_wall_as_a_socket_target(scene):
    _needs_thin_wall()
    obj, nt, color = _object("plane")
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    flag = _u_above_half(nt)
    nt.links.new(flag, bsdf.inputs["Thin Wall"])
    nt.links.new(flag, color)
    cycles = oracle.bake_emit(obj, resolution=RES)[..., 0].ravel()
    ours = api.Sampler(obj, target=f"{bsdf.name}:Thin Wall").points(oracle.bake_sample_uvs(RES))
    assert np.array_equal(ours[:, 0], cycles)


NORMAL_MAP_CASES = [(m, s) for m in MESHES
                    for s in ("TANGENT", "OBJECT", "WORLD", "BLENDER_OBJECT", "BLENDER_WORLD")]


# Region-channels on the sphere without a finite bound (of 4 × 4 × 3; measured), by
# (strength, convention, Blender space): the map's normal is normalised over boxes that may
# hold a zero vector
SPHERE_UNBOUNDED = {(0.4, "OPENGL", False): {"ia": 18}, (0.4, "OPENGL", True): {"ia": 21},
                    (0.4, "DIRECTX", False): {"ia": 21, "aa": 3, "raa": 3},
                    (0.4, "DIRECTX", True): {"ia": 24, "aa": 3, "raa": 3}}


@pytest.mark.parametrize("make, space", NORMAL_MAP_CASES)
@pytest.mark.parametrize("convention", ["OPENGL", "DIRECTX"])
@pytest.mark.parametrize("strength", [1.0, 0.4])
def test_normal_map_convention(scene, make, space, convention, strength):
    obj, nt, color = _object(make)
    node = nt.nodes.new("ShaderNodeNormalMap")
    if not hasattr(node, "convention"):
        pytest.skip(f"Normal Map has no convention in Blender {bpy.app.version_string} "
                    "(it arrived in 5.1)")
    node.space = space
    node.convention = convention
    node.inputs["Strength"].default_value = strength
    tc = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.inputs["Scale"].default_value = (0.5, 0.4, 0.3)
    mapping.inputs["Location"].default_value = (0.25, 0.3, 0.6)
    nt.links.new(tc.outputs["UV"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], node.inputs["Color"])
    nt.links.new(node.outputs["Normal"], color)
    unbounded = SPHERE_UNBOUNDED.get((strength, convention, space.startswith("BLENDER")),
                                     {"ia": 42})
    _check(obj, unbounded=unbounded if make == "sphere" else 0)


@pytest.mark.parametrize("transform", [
    {"location": (0.3, -0.2, 0.5)}, {"rotation_euler": (0.4, 0.3, 0.9)},
    {"scale": (1.3, 0.8, 1.1)}, {"scale": (2.0, 2.0, 2.0)},
    {"location": (0.3, -0.2, 0.5), "rotation_euler": (0.4, 0.3, 0.9), "scale": (1.3, 0.8, 1.1)}])
def test_tangent_normal_map_on_a_transformed_flat_plane(scene, transform):
    """A flat face's tangent frame takes Ng to object space normalised, as Cycles'
    object_inverse_normal_transform does (a scaled plane was 0.26 off on Blender 5.0)."""
    obj, nt, color = _object("plane")
    for name, value in transform.items():
        setattr(obj, name, value)
    node = nt.nodes.new("ShaderNodeNormalMap")
    node.space = "TANGENT"
    tc = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.inputs["Scale"].default_value = (0.5, 0.4, 0.3)
    mapping.inputs["Location"].default_value = (0.25, 0.3, 0.6)
    nt.links.new(tc.outputs["UV"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], node.inputs["Color"])
    nt.links.new(node.outputs["Normal"], color)
    _check(obj)


def test_directx_flips_the_green_channel(scene):
    """DirectX reads the colour's green as −y: the same normal as OpenGL of 1 − green."""
    obj, nt, color = _object("plane")
    node = nt.nodes.new("ShaderNodeNormalMap")
    if not hasattr(node, "convention"):
        pytest.skip(f"Normal Map has no convention in Blender {bpy.app.version_string}")
    node.inputs["Color"].default_value = (0.6, 0.3, 0.9, 1.0)
    nt.links.new(node.outputs["Normal"], color)
    uv = oracle.bake_sample_uvs(8)
    node.convention = "DIRECTX"
    directx = api.Sampler(obj).points(uv)
    node.convention = "OPENGL"
    node.inputs["Color"].default_value = (0.6, 0.7, 0.9, 1.0)
    assert np.allclose(api.Sampler(obj).points(uv), directx, atol=1e-6)
