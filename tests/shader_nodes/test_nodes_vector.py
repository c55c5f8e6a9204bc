"""Mapping (Point, Texture, Vector, Normal; non-trivial and zero scales, varying rotation)
and Vector Rotate (Axis Angle, X/Y/Z axis, Euler XYZ, inverted or not, constant and varying
angles, zero axis) against Cycles on a plane and a UV sphere, pointwise and with bounds
(aa, raa, ia) that contain every Cycles sample."""

from __future__ import annotations

import pytest

from affine_bake.tests.support.cycles_check import assert_matches
from affine_bake.tests.support.scenes import node_scene as scene
from affine_bake.tests.support.scenes import shaped, sock

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

MAPPING_TYPES = ["POINT", "TEXTURE", "VECTOR", "NORMAL"]
TRANSFORMS = [
    ((0.3, -0.2, 0.5), (0.4, -0.7, 1.1), (1.5, 0.8, -1.2)),
    ((-0.5, 0.1, 0.0), (2.5, 0.3, -0.9), (0.0, 2.0, 0.5)),  # a zero scale: safe division
]
# Unbounded region-channels (of 8 × 8 × 3, measured): Normal normalises a vector range
# through zero length; Texture divides by the zero scale (IA)
UNBOUNDED = {(0, "NORMAL", "plane"): 12, (1, "NORMAL", "plane"): {"aa": 48, "raa": 48, "ia": 192},
             (1, "NORMAL", "sphere"): {"aa": 24, "raa": 24, "ia": 192},
             (1, "TEXTURE", "plane"): {"ia": 64}, (1, "TEXTURE", "sphere"): {"ia": 64}}


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("kind", MAPPING_TYPES)
@pytest.mark.parametrize("loc,rot,scale", TRANSFORMS)
def test_mapping_matches_cycles(shape, kind, loc, rot, scale):
    obj, nt, tc, out = scene(shape)
    node = nt.nodes.new("ShaderNodeMapping")
    node.vector_type = kind
    for name, value in (("Location", loc), ("Rotation", rot), ("Scale", scale)):
        if name in node.inputs:  # Vector and Normal have no Location
            node.inputs[name].default_value = value
    nt.links.new(tc.outputs["Object"], node.inputs["Vector"])
    nt.links.new(node.outputs["Vector"], out)
    transform = TRANSFORMS.index((loc, rot, scale))
    assert_matches(obj, unbounded=UNBOUNDED.get((transform, kind, shape), 0))


@pytest.mark.parametrize("shape", ["plane", "sphere"])
def test_mapping_with_varying_rotation_and_scale_matches_cycles(shape):
    obj, nt, tc, out = scene(shape)
    node = nt.nodes.new("ShaderNodeMapping")
    node.vector_type = "TEXTURE"
    nt.links.new(tc.outputs["Object"], node.inputs["Vector"])
    nt.links.new(shaped(nt, tc.outputs["Object"], loc=(0.2, 0.5, 1.0), scale=(1.5, 1.0, 0.5)),
                 node.inputs["Rotation"])
    nt.links.new(shaped(nt, tc.outputs["Object"], loc=(1.5, 1.2, 1.0), scale=(0.3, 0.2, 0.4)),
                 node.inputs["Scale"])
    nt.links.new(node.outputs["Vector"], out)
    assert_matches(obj)


ROTATE_TYPES = ["AXIS_ANGLE", "X_AXIS", "Y_AXIS", "Z_AXIS", "EULER_XYZ"]


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("kind", ROTATE_TYPES)
@pytest.mark.parametrize("invert", [False, True])
def test_vector_rotate_matches_cycles(shape, kind, invert):
    obj, nt, tc, out = scene(shape)
    node = nt.nodes.new("ShaderNodeVectorRotate")
    node.rotation_type = kind
    node.invert = invert
    values = {"Center": (0.2, -0.3, 0.1), "Axis": (0.3, -0.5, 0.8), "Angle": 1.3,
              "Rotation": (0.6, -1.1, 2.0)}
    for name, value in values.items():
        if name in node.inputs:  # only the sockets of this rotation type exist
            node.inputs[name].default_value = value
    nt.links.new(tc.outputs["Object"], node.inputs["Vector"])
    nt.links.new(node.outputs["Vector"], out)
    assert_matches(obj)


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("kind", ["AXIS_ANGLE", "Z_AXIS", "EULER_XYZ"])
def test_vector_rotate_with_varying_angle_and_axis_matches_cycles(shape, kind):
    obj, nt, tc, out = scene(shape)
    node = nt.nodes.new("ShaderNodeVectorRotate")
    node.rotation_type = kind
    varying = shaped(nt, tc.outputs["Object"], loc=(0.5, 0.3, 0.8), scale=(0.8, 0.6, 0.4))
    for name in ("Axis", "Angle", "Rotation"):
        if name in node.inputs:
            nt.links.new(varying, node.inputs[name])
    nt.links.new(tc.outputs["Object"], node.inputs["Vector"])
    nt.links.new(node.outputs["Vector"], out)
    assert_matches(obj)


def test_vector_rotate_about_a_zero_axis_returns_the_vector():
    obj, nt, tc, out = scene("plane")
    node = nt.nodes.new("ShaderNodeVectorRotate")
    node.rotation_type = "AXIS_ANGLE"
    node.inputs["Axis"].default_value = (0.0, 0.0, 0.0)
    node.inputs["Angle"].default_value = 0.7
    nt.links.new(tc.outputs["Object"], node.inputs["Vector"])
    nt.links.new(sock(node.outputs, "Vector"), out)
    assert_matches(obj)
