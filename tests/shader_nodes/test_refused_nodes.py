"""Nodes that need ray tracing, the scene's lights or EEVEE are refused when the sampler is
built, before any work, naming the material, the node and why."""

from __future__ import annotations

import bpy
import pytest

from affine_bake import api
from affine_bake.shader_nodes import ir, sampler, translate
from affine_bake.shader_nodes.errors import UnsupportedNodeError
from affine_bake.tests.support import oracle

pytestmark = pytest.mark.bpy

# node type: (output linked into the emission, input it feeds, words of the reason)
REFUSED = {
    "ShaderNodeAmbientOcclusion": ("Color", "Color", "traces rays"),
    "ShaderNodeBevel": ("Normal", "Color", "traces rays"),
    "ShaderNodeRaycast": ("Is Hit", "Strength", "traces a ray"),
    "ShaderNodeShaderToRGB": ("Color", "Color", "EEVEE-only"),
    "ShaderNodeLightFalloff": ("Quadratic", "Strength", "length of the ray"),
    "ShaderNodeCameraData": ("View Z Depth", "Strength", "need a camera"),
}


def _emitting_plane(name: str):
    obj = oracle.add_plane()
    mat, color = oracle.emission_material(name)
    obj.data.materials.append(mat)
    return obj, mat, color.node


@pytest.mark.parametrize("node_type", sorted(REFUSED))
def test_refused_node_names_itself_and_why(scene, node_type):
    if not hasattr(bpy.types, node_type):
        pytest.skip(f"{node_type} does not exist in Blender {bpy.app.version_string}")
    output, socket, why = REFUSED[node_type]
    obj, mat, emission = _emitting_plane("Refusing")
    nt = mat.node_tree
    node = nt.nodes.new(node_type)
    node.name = "Under Test"
    nt.links.new(node.outputs[output], emission.inputs[socket])
    with pytest.raises(UnsupportedNodeError) as info:
        api.Sampler(obj)
    msg = str(info.value)
    assert "Refusing" in msg and "Under Test" in msg and node_type in msg and why in msg


def test_eevee_specular_refused_as_surface(scene):
    obj, mat, emission = _emitting_plane("Spec")
    nt = mat.node_tree
    spec = nt.nodes.new("ShaderNodeEeveeSpecular")
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(spec.outputs["BSDF"], out.inputs["Surface"])
    with pytest.raises(UnsupportedNodeError, match="EEVEE-only.*lights"):
        api.Sampler(obj)


def test_script_refused_by_the_bpy_free_sampler(scene):
    """A Script node has sockets only once its OSL is compiled: refused from the IR too."""
    obj, mat, emission = _emitting_plane("Osl")
    graph = translate.translate(mat)
    graph.add(ir.Node("My Script", "ShaderNodeScript", output_types={"Value": "VALUE"}))
    graph.nodes["Emission"].inputs["Strength"] = ir.Link("My Script", "Value")
    data = translate.extract_mesh(obj, mat)
    with pytest.raises(UnsupportedNodeError, match="'My Script'.*ShaderNodeScript.*OSL"):
        sampler.Sampler(graph, data)
