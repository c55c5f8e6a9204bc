"""The translator against real Cycles: groups, reroutes, mutes, conversions, outputs,
targets, pruning and errors, each checked by baking the same material with Cycles."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.shader_nodes import ir, translate
from affine_bake.shader_nodes.errors import BakeInputError, TargetError, UnsupportedNodeError
from affine_bake.shader_nodes.values import LUMINANCE
from affine_bake.tests.support import cycles_check, oracle

pytestmark = pytest.mark.bpy

RES = 16


def _plane_with(name: str = "M"):
    obj = oracle.add_plane()
    mat, color = oracle.emission_material(name)
    obj.data.materials.append(mat)
    return obj, mat, color


def _max_error(obj, material=None) -> float:
    ours, cycles, covered = cycles_check.point_errors(obj, RES, material=material)
    assert covered.sum() == RES * RES
    return float(np.abs(ours - cycles)[covered].max())


def _group(name: str, inputs: list[tuple[str, str]], outputs: list[tuple[str, str]]):
    tree = bpy.data.node_groups.new(name, "ShaderNodeTree")
    for sock_name, sock_type in inputs:
        tree.interface.new_socket(sock_name, in_out="INPUT", socket_type=sock_type)
    for sock_name, sock_type in outputs:
        tree.interface.new_socket(sock_name, in_out="OUTPUT", socket_type=sock_type)
    gin = tree.nodes.new("NodeGroupInput")
    gout = tree.nodes.new("NodeGroupOutput")
    return tree, gin, gout


@pytest.mark.cycles
def test_vector_to_colour_link_matches_cycles(scene):
    obj, mat, color = _plane_with()
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["Object"], color)
    assert _max_error(obj) < 1e-4


@pytest.mark.cycles
def test_vector_to_float_is_component_mean(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    color.default_value = (0.2, 0.5, 1.0, 1.0)
    nt.links.new(tc.outputs["Generated"], nt.nodes["Emission"].inputs["Strength"])
    assert _max_error(obj) < 1e-4


@pytest.mark.cycles
def test_colour_to_float_is_cycles_luminance(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    rgb = nt.nodes.new("ShaderNodeRGB")
    rgb.outputs[0].default_value = (0.9, 0.1, 0.4, 1.0)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    # colour -> float (luminance) on Strength; vector -> colour on Color
    nt.links.new(rgb.outputs[0], nt.nodes["Emission"].inputs["Strength"])
    nt.links.new(tc.outputs["Generated"], color)
    assert _max_error(obj) < 1e-4
    s = api.Sampler(obj, target="Emission:Strength")
    expected = np.dot((0.9, 0.1, 0.4), LUMINANCE)
    assert np.allclose(s.points([[0.3, 0.3]]), expected, atol=1e-7)


@pytest.mark.cycles
def test_group_flattened_with_conversions_and_defaults(scene):
    """A colour into a float group socket (luminance) and out to a colour (broadcast),
    plus an unlinked group input using the group node's own value."""
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    tree, gin, gout = _group("G", [("Fac", "NodeSocketFloat"), ("Scale", "NodeSocketFloat")],
                             [("Color", "NodeSocketColor"), ("Strength", "NodeSocketFloat")])
    tree.links.new(gin.outputs["Fac"], gout.inputs["Color"])
    tree.links.new(gin.outputs["Scale"], gout.inputs["Strength"])
    group = nt.nodes.new("ShaderNodeGroup")
    group.node_tree = tree
    group.inputs["Scale"].default_value = 2.5
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], group.inputs["Fac"])
    nt.links.new(group.outputs["Color"], color)
    nt.links.new(group.outputs["Strength"], nt.nodes["Emission"].inputs["Strength"])
    assert _max_error(obj) < 1e-4
    graph = translate.translate(mat)
    assert not any(n.type in ("ShaderNodeGroup", "NodeGroupInput") for n in graph.nodes.values())


@pytest.mark.cycles
def test_nested_groups_and_reroutes(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    inner, iin, iout = _group("Inner", [("V", "NodeSocketVector")], [("V", "NodeSocketVector")])
    reroute = inner.nodes.new("NodeReroute")
    inner.links.new(iin.outputs["V"], reroute.inputs[0])
    inner.links.new(reroute.outputs[0], iout.inputs["V"])
    outer, oin, oout = _group("Outer", [("V", "NodeSocketVector")], [("C", "NodeSocketColor")])
    ginner = outer.nodes.new("ShaderNodeGroup")
    ginner.node_tree = inner
    outer.links.new(oin.outputs["V"], ginner.inputs["V"])
    outer.links.new(ginner.outputs["V"], oout.inputs["C"])
    gouter = nt.nodes.new("ShaderNodeGroup")
    gouter.node_tree = outer
    tc = nt.nodes.new("ShaderNodeTexCoord")
    r2 = nt.nodes.new("NodeReroute")
    nt.links.new(tc.outputs["Object"], r2.inputs[0])
    nt.links.new(r2.outputs[0], gouter.inputs["V"])
    nt.links.new(gouter.outputs["C"], color)
    assert _max_error(obj) < 1e-4


@pytest.mark.cycles
def test_muted_node_passes_through_its_internal_link(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    em2 = nt.nodes.new("ShaderNodeEmission")
    em2.inputs["Color"].default_value = (0.1, 0.9, 0.3, 1.0)
    mix = nt.nodes.new("ShaderNodeMixShader")
    mix.inputs["Fac"].default_value = 0.7
    color.default_value = (0.8, 0.2, 0.5, 1.0)
    nt.links.new(nt.nodes["Emission"].outputs[0], mix.inputs[1])
    nt.links.new(em2.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], nt.nodes["Material Output"].inputs["Surface"])
    assert _max_error(obj) < 1e-4
    mix.mute = True
    assert _max_error(obj) < 1e-4
    assert np.allclose(api.Sampler(obj).points([[0.5, 0.5]]), (0.8, 0.2, 0.5))


@pytest.mark.cycles
def test_active_cycles_output_is_used(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    color.default_value = (0.3, 0.6, 0.9, 1.0)
    eevee_out = nt.nodes.new("ShaderNodeOutputMaterial")
    eevee_out.target = "EEVEE"
    other = nt.nodes.new("ShaderNodeEmission")
    other.inputs["Color"].default_value = (1.0, 0.0, 0.0, 1.0)
    nt.links.new(other.outputs[0], eevee_out.inputs["Surface"])
    eevee_out.is_active_output = True
    assert _max_error(obj) < 1e-4
    assert np.allclose(api.Sampler(obj).points([[0.5, 0.5]]), (0.3, 0.6, 0.9))


def test_socket_target_reads_linked_or_default_value(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["UV"], color)
    nt.nodes["Emission"].inputs["Strength"].default_value = 3.0
    s = api.Sampler(obj, target="Emission:Color")
    assert s.channels == 3
    assert np.allclose(s.points([[0.25, 0.75]]), (0.25, 0.75, 0.0))
    s = api.Sampler(obj, target="Emission:Strength")
    assert s.channels == 1
    assert np.allclose(s.points([[0.25, 0.75]]), 3.0)


def test_pruning_ignores_unsupported_nodes_the_target_does_not_need(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    nt.nodes.new("ShaderNodeAmbientOcclusion")  # unlinked
    graph = translate.translate(mat)
    assert all(n.type != "ShaderNodeAmbientOcclusion" for n in graph.nodes.values())
    assert "Material Output" not in graph.nodes


def test_unsupported_node_fails_naming_material_node_and_type(scene):
    obj, mat, color = _plane_with("Brick Wall")
    nt = mat.node_tree
    ao = nt.nodes.new("ShaderNodeAmbientOcclusion")
    ao.name = "My AO"
    nt.links.new(ao.outputs["Color"], color)
    with pytest.raises(UnsupportedNodeError) as info:
        api.Sampler(obj)
    msg = str(info.value)
    assert "Brick Wall" in msg and "My AO" in msg and "ShaderNodeAmbientOcclusion" in msg


def test_unsupported_output_fails_at_construction(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Camera"], color)
    with pytest.raises(UnsupportedNodeError.__base__, match="Camera"):
        api.Sampler(obj)


def test_missing_target_socket_names_node_and_material(scene):
    obj, mat, color = _plane_with("Mat1")
    with pytest.raises(TargetError, match="Mat1"):
        api.Sampler(obj, target="Nope:Color")
    with pytest.raises(TargetError, match="Bogus"):
        api.Sampler(obj, target="Emission:Bogus")


@pytest.mark.cycles
def test_json_round_trip_evaluates_the_same(scene):
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    tree, gin, gout = _group("G", [("Fac", "NodeSocketFloat")], [("Color", "NodeSocketColor")])
    tree.links.new(gin.outputs["Fac"], gout.inputs["Color"])
    group = nt.nodes.new("ShaderNodeGroup")
    group.node_tree = tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], group.inputs["Fac"])
    nt.links.new(group.outputs["Color"], color)
    s = api.Sampler(obj)
    text = s.graph.to_json()
    again = ir.Graph.from_json(text)
    assert again.to_json() == text
    s2 = api.Sampler.from_parts(again, s.domain.data)
    uv = oracle.bake_sample_uvs(8)
    assert np.array_equal(s.points(uv), s2.points(uv))


@pytest.mark.cycles
@pytest.mark.parametrize("node_type", ["ShaderNodeRGBToBW", "ShaderNodeMath"])
def test_muted_node_does_not_convert_its_pass_through(scene, node_type):
    """Blender hands Cycles the muted node's source directly: a vector through a muted
    colour->float node still arrives as a vector (measured)."""
    obj, mat, color = _plane_with()
    nt = mat.node_tree
    node = nt.nodes.new(node_type)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    nt.links.new(tc.outputs["Generated"], node.inputs[0])
    nt.links.new(node.outputs[0], color)
    node.mute = True
    assert _max_error(obj) < 1e-4


@pytest.mark.cycles
def test_link_from_unavailable_output_counts_as_unlinked(scene):
    """Voronoi 2D hides its W output; Cycles ignores a link from it (Emission stays white)."""
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material()
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    voronoi = nt.nodes.new("ShaderNodeTexVoronoi")
    voronoi.voronoi_dimensions = "2D"
    nt.links.new(coords.outputs["Object"], voronoi.inputs["Vector"])
    w_out = next(o for o in voronoi.outputs if o.identifier == "W")
    nt.links.new(w_out, colour)
    obj.data.materials.append(mat)
    ours, cycles, covered = cycles_check.point_errors(obj, resolution=8)
    assert covered.all()
    np.testing.assert_allclose(ours, cycles, atol=1e-6)
    np.testing.assert_allclose(ours, 1.0)


def test_from_instancer_coordinates_are_refused_by_name(scene):
    obj, mat, colour = _plane_with("Inst")
    coords = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    coords.from_instancer = True
    mat.node_tree.links.new(coords.outputs["Generated"], colour)
    with pytest.raises(BakeInputError, match="From Instancer"):
        api.Sampler(obj)
