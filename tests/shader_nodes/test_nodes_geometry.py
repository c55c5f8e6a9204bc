"""Surface-frame and attribute nodes against Cycles' EMIT bake, on a plane and a UV sphere
(moved, rotated and scaled where the object transform matters): points within 1e-4 at
Cycles' sample positions, ia / aa / raa bounds containing every Cycles sample."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle, scenes

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
METHODS = ("ia", "aa", "raa")
MESHES = ("plane", "sphere")


_object = scenes.emission_mesh


def _check(obj, tol: float = 1e-4, unbounded: int | dict = 0) -> None:
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    err = np.abs(ours - cycles)[covered]
    assert covered.any() and err.max() < tol, err.max()
    for method in METHODS:
        bad, _ = cycles_check.bound_violations(obj, method, regions=4, per_region=8,
                                               unbounded=unbounded)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"


# --------------------------------------------------------------------------- Color Attribute
def _add_colors(obj, data_type: str, domain: str, name: str = "Col"):
    """A random colour attribute, made the default one, beside a second (point) one."""
    me = obj.data
    attr = me.color_attributes.new(name, data_type, domain)
    rng = np.random.default_rng(3)
    attr.data.foreach_set("color", rng.uniform(0, 1, (len(attr.data), 4)).astype(
        np.float32).ravel())
    other = me.color_attributes.new("Other", "FLOAT_COLOR", "POINT")
    other.data.foreach_set("color", np.full(4 * len(other.data), 0.25, np.float32))
    me.color_attributes.default_color_name = name
    return attr


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("data_type", ["FLOAT_COLOR", "BYTE_COLOR"])
@pytest.mark.parametrize("domain", ["POINT", "CORNER"])
@pytest.mark.parametrize("layer", ["Col", ""])
@pytest.mark.parametrize("output", ["Color", "Alpha"])
def test_color_attribute(scene, make, data_type, domain, layer, output):
    obj, nt, color = _object(make)
    _add_colors(obj, data_type, domain)
    node = nt.nodes.new("ShaderNodeVertexColor")
    node.layer_name = layer
    nt.links.new(node.outputs[output], color)
    _check(obj)


@pytest.mark.parametrize("output", ["Color", "Alpha"])
def test_color_attribute_missing_is_zero(scene, output):
    obj, nt, color = _object("sphere")
    node = nt.nodes.new("ShaderNodeVertexColor")
    node.layer_name = "Nowhere"
    nt.links.new(node.outputs[output], color)
    emission = color.node
    emission.inputs["Strength"].default_value = 1.0
    _check(obj)
    from affine_bake import api

    assert np.all(api.Sampler(obj).points(oracle.bake_sample_uvs(4)) == 0.0)


@pytest.mark.parametrize("domain", ["POINT", "CORNER"])
def test_attribute_node_reads_byte_colours_as_cycles(scene, domain):
    obj, nt, color = _object("sphere")
    _add_colors(obj, "BYTE_COLOR", domain)
    node = nt.nodes.new("ShaderNodeAttribute")
    node.attribute_name = "Col"
    nt.links.new(node.outputs["Color"], color)
    _check(obj)


# --------------------------------------------------------------------------- Normal
DIRECTIONS = [(0.0, 0.0, 1.0), (0.3, -0.5, 0.8), (-2.0, 1.0, 0.5), (1.0, 0.0, 0.0)]


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("direction", DIRECTIONS)
@pytest.mark.parametrize("output", ["Normal", "Dot"])
@pytest.mark.parametrize("source", ["unlinked", "Object", "Normal"])
def test_normal_node(scene, make, direction, output, source):
    obj, nt, color = _object(make, transformed=True)
    node = nt.nodes.new("ShaderNodeNormal")
    node.outputs["Normal"].default_value = direction
    if source != "unlinked":
        tc = nt.nodes.new("ShaderNodeTexCoord")
        nt.links.new(tc.outputs[source], node.inputs["Normal"])
    nt.links.new(node.outputs[output], color)
    # Object coordinates pass through zero length at the plane's centre: normalising them
    # has no finite bound there (the centre's 4 regions × 3 channels)
    _check(obj, unbounded=12 if (make, source) == ("plane", "Object") else 0)


# --------------------------------------------------------------------------- Tangent
@pytest.mark.parametrize("make, axis", [("plane", "Z"), ("sphere", "X"), ("sphere", "Y"),
                                        ("sphere", "Z")])
def test_tangent_radial(scene, make, axis):
    """Radial tangents about an axis (X and Y on the flat plane point along its normal:
    Cycles' result there is the direction of float32 noise, so only Z is compared)."""
    obj, nt, color = _object(make, transformed=True)
    node = nt.nodes.new("ShaderNodeTangent")
    node.direction_type = "RADIAL"
    node.axis = axis
    nt.links.new(node.outputs["Tangent"], color)
    _check(obj, unbounded={"ia": 48, "aa": 48, "raa": 48})


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("uv_map", ["", "UVMap", "Second", "Missing"])
def test_tangent_uv_map(scene, make, uv_map):
    obj, nt, color = _object(make, transformed=True)
    me = obj.data
    second = me.uv_layers.new(name="Second")
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    me.uv_layers[0].data.foreach_get("uv", uv)
    second.data.foreach_set("uv", (uv.reshape(-1, 2) * (-0.5, 0.5) + (0.75, 0.1)).ravel())
    me.uv_layers.active = me.uv_layers[0]
    node = nt.nodes.new("ShaderNodeTangent")
    node.direction_type = "UV_MAP"
    node.uv_map = uv_map
    nt.links.new(node.outputs["Tangent"], color)
    _check(obj, unbounded={"ia": 48, "aa": 48, "raa": 48})


# --------------------------------------------------------------------------- Vector Transform
SPACE_PAIRS = [("WORLD", "OBJECT"), ("OBJECT", "WORLD"), ("WORLD", "WORLD"),
               ("OBJECT", "OBJECT")]


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("kind", ["POINT", "VECTOR", "NORMAL"])
@pytest.mark.parametrize("spaces", SPACE_PAIRS)
@pytest.mark.parametrize("source", [("ShaderNodeNewGeometry", "Position"),
                                    ("ShaderNodeTexCoord", "Object")])
def test_vector_transform(scene, make, kind, spaces, source):
    obj, nt, color = _object(make, transformed=True)
    node = nt.nodes.new("ShaderNodeVectorTransform")
    node.vector_type = kind
    node.convert_from, node.convert_to = spaces
    src = nt.nodes.new(source[0])
    nt.links.new(src.outputs[source[1]], node.inputs["Vector"])
    nt.links.new(node.outputs["Vector"], color)
    # a normal's change of space normalises it; unbounded region-channels where the input
    # may have zero length (measured): the plane's centre (4 regions × 3 channels), and for
    # IA the sphere's regions whose box of positions holds the origin
    unbounded = 0
    if kind == "NORMAL" and spaces[0] != spaces[1]:
        on_sphere = {"ia": 9, "aa": 6 * (spaces[0] == "OBJECT"), "raa": 6 * (spaces[0] == "OBJECT")}
        unbounded = 12 if make == "plane" else on_sphere if source[1] == "Position" else 0
    _check(obj, unbounded=unbounded)


@pytest.mark.parametrize("spaces", [("WORLD", "CAMERA"), ("CAMERA", "OBJECT")])
def test_vector_transform_camera_space_refused(scene, spaces):
    from affine_bake import api
    from affine_bake.shader_nodes.errors import BakeInputError

    obj, nt, color = _object("plane")
    node = nt.nodes.new("ShaderNodeVectorTransform")
    node.convert_from, node.convert_to = spaces
    nt.links.new(node.outputs["Vector"], color)
    with pytest.raises(BakeInputError, match="Camera space needs a camera"):
        api.Sampler(obj)


# --------------------------------------------------------------------------- Light Path
# Cycles' bake shades each texel as a camera ray of length 1 at depth 0 (measured)
LIGHT_PATH = {"Is Camera Ray": 1.0, "Ray Length": 1.0}


@pytest.mark.parametrize("make", MESHES)
def test_light_path_is_the_bakes_camera_ray(scene, make):
    from affine_bake import api

    obj, nt, color = _object(make, transformed=True)
    node = nt.nodes.new("ShaderNodeLightPath")
    uv = oracle.bake_sample_uvs(4)
    for out in node.outputs:
        nt.links.new(out, color)
        _check(obj)
        assert np.all(api.Sampler(obj).points(uv) == LIGHT_PATH.get(out.identifier, 0.0))
