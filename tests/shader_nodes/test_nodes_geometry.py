"""Surface-frame and attribute nodes against Cycles' EMIT bake, on a plane and a UV sphere
(moved, rotated and scaled where the object transform matters): points within 1e-4 at
Cycles' sample positions, ia / aa / raa bounds containing every Cycles sample."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
METHODS = ("ia", "aa", "raa")
MESHES = ("plane", "sphere")


def _object(make: str, transformed: bool = False):
    obj = oracle.add_plane() if make == "plane" else oracle.add_uv_sphere()
    if transformed:
        obj.location = (0.3, -0.2, 0.5)
        obj.rotation_euler = (0.3, 0.2, 0.5)
        obj.scale = (1.5, 1.0, 0.7)
    mat, color = oracle.emission_material()
    obj.data.materials.append(mat)
    return obj, mat.node_tree, color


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
