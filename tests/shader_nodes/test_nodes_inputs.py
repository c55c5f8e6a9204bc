"""Input and shader nodes against Cycles' EMIT bake: points within 1e-4 on a plane and a
UV sphere, bounds (ia, aa, raa) containing every Cycles sample."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
METHODS = ["ia", "aa", "raa"]


def _object(make: str):
    obj = oracle.add_plane() if make == "plane" else oracle.add_uv_sphere()
    mat, color = oracle.emission_material()
    obj.data.materials.append(mat)
    return obj, mat, color


def _check(obj, methods=METHODS, tol=1e-4, unbounded: int | dict = 0):
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    err = np.abs(ours - cycles)[covered]
    assert covered.any() and err.max() < tol, err.max()
    for method in methods:
        bad, _ = cycles_check.bound_violations(obj, method, regions=4, per_region=8,
                                               unbounded=unbounded)
        assert bad == 0, method


# Unbounded region-channels (of 4 × 4 × 3, measured): the normal is normalised from a range
# through zero length (Object coordinates at the plane's centre; the sphere's regions for IA),
# so Fresnel and Facing, though always in [0, 1], get no finite bound there.
ALL = {"ia": 48, "aa": 48, "raa": 48}
FRESNEL_UNBOUNDED = {("sphere", 1.0, "generated"): {"ia": 48, "aa": 30, "raa": 30},
                     ("sphere", 1.45, "generated"): {"ia": 21},
                     ("plane", 1.0, "tilted"): ALL, ("sphere", 1.0, "tilted"): {"ia": 48},
                     ("sphere", 1.45, "tilted"): {"ia": 48},
                     ("sphere", 1.0, "unlinked"): {"ia": 48},
                     ("sphere", 1.45, "unlinked"): {"ia": 48},
                     ("sphere", 3.0, "unlinked"): {"ia": 24}}
LAYER_WEIGHT_UNBOUNDED = {**{("plane", b, "Facing"): ALL for b in (0.0, 0.25, 0.5, 0.8, 1.0)},
                          ("sphere", 1.0, "Facing"): ALL, ("plane", 0.0, "Fresnel"): ALL,
                          ("sphere", 0.0, "Fresnel"): {"ia": 48},
                          ("sphere", 0.25, "Fresnel"): {"ia": 48},
                          ("sphere", 0.5, "Fresnel"): {"ia": 24}}


def _normal_source(mat, kind: str):
    """Something to feed a Normal input: unlinked, a constant tilted vector, or the
    object-space normal (not unit in world space on a sphere: exercises the dot)."""
    nt = mat.node_tree
    if kind == "unlinked":
        return None
    if kind == "tilted":
        tc = nt.nodes.new("ShaderNodeTexCoord")
        return tc.outputs["Object"]
    return nt.nodes.new("ShaderNodeTexCoord").outputs["Generated"]


@pytest.mark.parametrize("make", ["plane", "sphere"])
def test_value_and_rgb(scene, make):
    obj, mat, color = _object(make)
    nt = mat.node_tree
    val = nt.nodes.new("ShaderNodeValue")
    val.outputs[0].default_value = 2.25
    rgb = nt.nodes.new("ShaderNodeRGB")
    rgb.outputs[0].default_value = (0.3, 0.7, 0.15, 0.5)
    nt.links.new(rgb.outputs[0], color)
    nt.links.new(val.outputs[0], nt.nodes["Emission"].inputs["Strength"])
    _check(obj)


@pytest.mark.parametrize("make", ["plane", "sphere"])
@pytest.mark.parametrize("ior", [1.0, 1.45, 3.0])
@pytest.mark.parametrize("normal", ["unlinked", "tilted", "generated"])
def test_fresnel(scene, make, ior, normal):
    obj, mat, color = _object(make)
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeFresnel")
    node.inputs["IOR"].default_value = ior
    src = _normal_source(mat, normal)
    if src is not None:
        nt.links.new(src, node.inputs["Normal"])
    nt.links.new(node.outputs["Fac"], color)
    _check(obj, unbounded=FRESNEL_UNBOUNDED.get((make, ior, normal), 0))


@pytest.mark.parametrize("make", ["plane", "sphere"])
@pytest.mark.parametrize("blend", [0.0, 0.25, 0.5, 0.8, 1.0])
@pytest.mark.parametrize("output", ["Fresnel", "Facing"])
def test_layer_weight(scene, make, blend, output):
    obj, mat, color = _object(make)
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeLayerWeight")
    node.inputs["Blend"].default_value = blend
    nt.links.new(_normal_source(mat, "tilted"), node.inputs["Normal"])
    nt.links.new(node.outputs[output], color)
    _check(obj, unbounded=LAYER_WEIGHT_UNBOUNDED.get((make, blend, output), 0))


def test_layer_weight_blend_linked(scene):
    obj, mat, color = _object("sphere")
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeLayerWeight")
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], node.inputs["Blend"])
    nt.links.new(_normal_source(mat, "tilted"), node.inputs["Normal"])
    for output in ("Fresnel", "Facing"):
        nt.links.new(node.outputs[output], color)
        _check(obj, unbounded={"ia": 36})  # measured, see LAYER_WEIGHT_UNBOUNDED


def _add_color_attribute(obj, name, domain):
    me = obj.data
    attr = me.color_attributes.new(name, "FLOAT_COLOR", domain)
    n = len(attr.data)
    rng = np.random.default_rng(3)
    attr.data.foreach_set("color", rng.uniform(0, 1, (n, 4)).astype(np.float32).ravel())
    return attr


@pytest.mark.parametrize("domain", ["POINT", "CORNER"])
@pytest.mark.parametrize("output", ["Color", "Vector", "Fac", "Alpha"])
def test_attribute_colour(scene, domain, output):
    obj, mat, color = _object("sphere")
    _add_color_attribute(obj, "Col", domain)
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeAttribute")
    node.attribute_name = "Col"
    nt.links.new(node.outputs[output], color)
    _check(obj)


@pytest.mark.parametrize("name", ["UVMap", "Missing"])
@pytest.mark.parametrize("output", ["Color", "Fac", "Alpha"])
def test_attribute_uv_and_missing(scene, name, output):
    obj, mat, color = _object("sphere")
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeAttribute")
    node.attribute_name = name
    nt.links.new(node.outputs[output], color)
    _check(obj)


@pytest.mark.parametrize("output", ["Location", "Color", "Alpha", "Object Index",
                                    "Material Index", "Random"])
@pytest.mark.parametrize("name", ["Sphere", "Ünïcode.001"])
def test_object_info(scene, output, name):
    obj, mat, color = _object("sphere")
    obj.name = name
    obj.location = (0.25, -0.5, 1.5)
    obj.color = (0.2, 0.4, 0.9, 0.6)
    obj.pass_index = 3
    mat.pass_index = 5
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeObjectInfo")
    nt.links.new(node.outputs[output], color)
    _check(obj)


def test_uv_map_node(scene):
    obj, mat, color = _object("plane")
    me = obj.data
    second = me.uv_layers.new(name="Second")
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    me.uv_layers[0].data.foreach_get("uv", uv)
    second.data.foreach_set("uv", (1.0 - uv.reshape(-1, 2)).ravel())
    me.uv_layers.active = me.uv_layers[0]
    nt = mat.node_tree
    node = nt.nodes.new("ShaderNodeUVMap")
    for name in ("Second", "UVMap", ""):
        node.uv_map = name
        nt.links.new(node.outputs["UV"], color)
        _check(obj)


# --------------------------------------------------------------------------- shaders
@pytest.mark.parametrize("strength", [0.0, 0.5, 4.0])
def test_emission_strength_linked(scene, strength):
    obj, mat, color = _object("sphere")
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], color)
    em = nt.nodes["Emission"]
    em.inputs["Strength"].default_value = strength
    _check(obj)
    nt.links.new(tc.outputs["Object"], em.inputs["Strength"])
    _check(obj)


@pytest.mark.parametrize("fac", [-0.5, 0.0, 0.3, 1.0, "linked"])
def test_mix_and_add_shader(scene, fac):
    obj, mat, color = _object("sphere")
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], color)
    em2 = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(tc.outputs["Object"], em2.inputs["Color"])
    diffuse = nt.nodes.new("ShaderNodeBsdfDiffuse")
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(em2.outputs[0], add.inputs[0])
    nt.links.new(diffuse.outputs[0], add.inputs[1])
    mix = nt.nodes.new("ShaderNodeMixShader")
    if fac == "linked":
        nt.links.new(tc.outputs["Generated"], mix.inputs["Fac"])
    else:
        mix.inputs["Fac"].default_value = fac
    nt.links.new(nt.nodes["Emission"].outputs[0], mix.inputs[1])
    nt.links.new(add.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    _check(obj)


@pytest.mark.parametrize("alpha", [1.0, 0.4, "linked"])
def test_principled_emission(scene, alpha):
    obj, mat, color = _object("sphere")
    nt = mat.node_tree
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], bsdf.inputs["Emission Color"])
    bsdf.inputs["Emission Strength"].default_value = 2.0
    if alpha == "linked":
        nt.links.new(tc.outputs["Object"], bsdf.inputs["Alpha"])
    else:
        bsdf.inputs["Alpha"].default_value = alpha
    nt.links.new(bsdf.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    _check(obj)


@pytest.mark.parametrize("layer", ["Coat Weight", "Sheen Weight"])
def test_principled_emission_under_coat_or_sheen_is_unsupported(scene, layer):
    from affine_bake import api
    from affine_bake.shader_nodes.errors import UnsupportedOptionError

    obj, mat, color = _object("plane")
    nt = mat.node_tree
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    bsdf.inputs["Emission Strength"].default_value = 1.0
    bsdf.inputs[layer].default_value = 0.5
    nt.links.new(bsdf.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    with pytest.raises(UnsupportedOptionError, match="Principled BSDF"):
        api.Sampler(obj)
    bsdf.inputs["Emission Strength"].default_value = 0.0
    api.Sampler(obj)  # no emission: coat is irrelevant to the bake


def test_bsdf_socket_target(scene):
    obj, mat, color = _object("plane")
    nt = mat.node_tree
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["UV"], bsdf.inputs["Base Color"])
    nt.links.new(bsdf.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    from affine_bake import api

    s = api.Sampler(obj, target="Principled BSDF:Base Color")
    assert np.allclose(s.points([[0.25, 0.5]]), (0.25, 0.5, 0.0))
    s = api.Sampler(obj, target="Principled BSDF:Roughness")
    assert np.allclose(s.points([[0.25, 0.5]]), bsdf.inputs["Roughness"].default_value)
    assert np.allclose(api.Sampler(obj).points([[0.25, 0.5]]), 0.0)
    assert bpy.context.scene is not None


def test_object_coordinates_of_a_moved_flat_mesh(scene):
    """Cycles takes world positions back to object space in float32: on a moved, rotated,
    scaled plane the object z is noise around 0, which the bounds must contain."""
    obj, mat, color = _object("plane")
    obj.location = (0.3, -0.2, 0.5)
    obj.rotation_euler = (0.3, 0.2, 0.5)
    obj.scale = (1.5, 1.0, 0.7)
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["Object"], color)
    _check(obj)
