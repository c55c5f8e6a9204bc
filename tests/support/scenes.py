"""Small scenes the Blender-side tests share: a gradient plane to bake (also saved as a
.blend), node-test scenes, a glossy plane under a Sun for light fields, and the scene state
a cancelled job must leave untouched."""

from __future__ import annotations

import bpy

from affine_bake.lightfield import camera_plane
from affine_bake.tests.support import oracle

TEXTURE_RES = 32


def gradient_plane(name: str = "Grad"):
    """A plane whose emission is a smooth function of UV (cheap to bake and certify)."""
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material(name)
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    mul = nt.nodes.new("ShaderNodeMath")
    mul.operation = "MULTIPLY"
    comb = nt.nodes.new("ShaderNodeCombineXYZ")
    nt.links.new(coords.outputs["UV"], sep.inputs["Vector"])
    nt.links.new(sep.outputs["X"], mul.inputs[0])
    nt.links.new(sep.outputs["Y"], mul.inputs[1])
    nt.links.new(mul.outputs["Value"], comb.inputs["X"])
    nt.links.new(sep.outputs["Y"], comb.inputs["Y"])
    nt.links.new(comb.outputs["Vector"], colour)
    obj.data.materials.append(mat)
    return obj, mat


def sock(collection, identifier: str):
    """A node socket by identifier (bpy indexes sockets by name, which repeats on Math)."""
    return next(s for s in collection if s.identifier == identifier)


def shaped(nt, coords, loc=(0.0, 0.0, 0.0), rot=(0.0, 0.0, 0.0), scale=(1.0, 1.0, 1.0)):
    """A Point Mapping of a coordinate output: varied, affine inputs for the node under test."""
    m = nt.nodes.new("ShaderNodeMapping")
    m.vector_type = "POINT"
    m.inputs["Location"].default_value = loc
    m.inputs["Rotation"].default_value = rot
    m.inputs["Scale"].default_value = scale
    nt.links.new(coords, m.inputs["Vector"])
    return m.outputs["Vector"]


def node_scene(shape: str):
    """A fresh scene with a plane or a UV sphere and an emission material on it.

    Returns (object, node tree, Texture Coordinate node, Emission colour input)."""
    oracle.reset_scene()
    obj = oracle.add_plane() if shape == "plane" else oracle.add_uv_sphere()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    return obj, nt, nt.nodes.new("ShaderNodeTexCoord"), color_in


def uv_gradient_blend(path) -> str:
    """A plane whose emission is its UV coordinates, saved to `path`; the object name."""
    oracle.reset_scene()
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material("Grad")
    coords = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(coords.outputs["UV"], colour)
    obj.data.materials.append(mat)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return obj.name


def texture_request(obj, out_dir, **kw):
    """A small fixed-size bake request (32², tolerance 1/64) for `obj`."""
    from affine_bake.jobs.texture import BakeRequest

    base = dict(object_name=obj.name, resolution=TEXTURE_RES, tolerance=1.0 / 64,
                out_dir=str(out_dir))
    return BakeRequest(**(base | kw))


def glossy_plane_scene():
    """A glossy 2 m plane under a Sun, a camera above; render 16² (the EEVEE views)."""
    oracle.reset_scene()
    sc = bpy.context.scene
    obj = oracle.add_plane(2.0, name="Plane")
    mat = bpy.data.materials.new("Gloss")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    g = nt.nodes.new("ShaderNodeBsdfAnisotropic")
    g.distribution = "GGX"
    g.inputs["Roughness"].default_value = 0.3
    g.inputs["Color"].default_value = (0.8, 0.6, 0.4, 1.0)
    nt.links.new(g.outputs[0], out.inputs["Surface"])
    obj.data.materials.append(mat)
    oracle.add_light_field_rig("Black")
    sc.render.resolution_x = sc.render.resolution_y = 16
    bpy.context.view_layer.objects.active = obj
    return sc, obj


def scene_state():
    """What a cancelled or failed job must leave untouched."""
    return (sorted(bpy.data.images.keys()), sorted(bpy.data.materials.keys()),
            sorted(bpy.data.objects.keys()),
            {o.name: [s.material.name if s.material else None for s in o.material_slots]
             for o in bpy.data.objects})


def light_field_scene(make_material, grid_n=3, baseline=0.3):
    oracle.reset_scene()
    sc = bpy.context.scene
    obj = oracle.add_plane(2.0)
    mat = bpy.data.materials.new("LF")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    nt.nodes.clear()
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    nt.links.new(make_material(nt).outputs[0], out.inputs["Surface"])
    obj.data.materials.append(mat)
    oracle.add_light_field_rig()
    grid = camera_plane.grid_from_scene(sc, target=obj, num_x=grid_n, num_y=grid_n,
                                        baseline=baseline)
    return sc, obj, mat, grid


def glossy(nt):
    n = nt.nodes.new("ShaderNodeBsdfAnisotropic")
    n.distribution = "GGX"
    n.inputs["Roughness"].default_value = 0.3
    n.inputs["Color"].default_value = (0.8, 0.6, 0.4, 1.0)
    return n
