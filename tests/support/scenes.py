"""Small scenes the Blender-side tests share: a gradient plane to bake (also saved as a
.blend), node-test scenes, a glossy plane under a Sun for light fields, and the scene state
a cancelled job must leave untouched."""

from __future__ import annotations

import bpy

from affine_bake.blender.materials import new_node_material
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


UDIM_TILES = (1001, 1002, 1011)


def udim_plane(name: str = "Udim", tiles=UDIM_TILES, inset: float = 0.1):
    """One quad per UDIM tile (side by side in space), its UVs the tile's square less
    `inset` on each side, with a noisy gradient of UV as emission (UV reaches 2)."""
    import bmesh

    from affine_bake.shader_nodes import udim

    me = bpy.data.meshes.new(name)
    bm = bmesh.new()
    layer = bm.loops.layers.uv.new("UVMap")
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for tile in tiles:
        i, j = udim.offset(tile)
        face = bm.faces.new([bm.verts.new((i + x, j + y, 0.0)) for x, y in corners])
        for loop, (x, y) in zip(face.loops, corners, strict=True):
            loop[layer].uv = (i + inset + (1 - 2 * inset) * x, j + inset + (1 - 2 * inset) * y)
    bm.to_mesh(me)
    bm.free()
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    mat, colour = oracle.emission_material(name)
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 1.5
    noise.inputs["Detail"].default_value = 1.0
    mix = nt.nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    mix.inputs["Factor"].default_value = 0.5
    nt.links.new(coords.outputs["UV"], noise.inputs["Vector"])
    nt.links.new(coords.outputs["UV"], sock(mix.inputs, "A_Color"))
    nt.links.new(noise.outputs["Color"], sock(mix.inputs, "B_Color"))
    nt.links.new(sock(mix.outputs, "Result_Color"), colour)
    me.materials.append(mat)
    return obj, mat


def noise_sphere():
    """A UV sphere whose emission is a Noise texture's colour (seams, curvature, detail)."""
    obj = oracle.add_uv_sphere()
    mat, colour = oracle.emission_material("GltfNoise")
    noise = mat.node_tree.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 4.0
    mat.node_tree.links.new(noise.outputs["Color"], colour)
    obj.data.materials.append(mat)
    return obj, mat


def gltf_camera(scene, width: int, height: int):
    """A camera on the noise sphere and a film as the three.js page renders (black world,
    Standard view, about 4x MSAA's pixel footprint)."""
    cam = bpy.data.objects.new("GltfCam", bpy.data.cameras.new("GltfCam"))
    scene.collection.objects.link(cam)
    cam.location = (0.0, -3.2, 1.1)
    cam.rotation_euler = (1.25, 0.0, 0.0)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.world = None  # a black background, as the three.js page's
    scene.render.filter_size = 0.75  # about the pixel footprint of 4x MSAA
    return cam


def principled_plane(name: str):
    """gradient_plane with a Principled BSDF into the output, its Base Color from the
    gradient: (object, material, bsdf)."""
    obj, mat = gradient_plane(name)
    nt = mat.node_tree
    emission = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeEmission")
    colour = emission.inputs["Color"].links[0].from_socket
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    nt.links.new(colour, bsdf.inputs["Base Color"])
    return obj, mat, bsdf


def pbr_plane(name: str = "Packed"):
    """Base Color and Roughness from UV (Roughness = U), Metallic unlinked at 0.25."""
    obj, mat, bsdf = principled_plane(name)
    sep = next(n for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeSeparateXYZ")
    mat.node_tree.links.new(sep.outputs["X"], bsdf.inputs["Roughness"])
    bsdf.inputs["Metallic"].default_value = 0.25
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
    mat, nt, out = new_node_material("Gloss")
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


def light_field_scene(make_material, grid_n=3, baseline=0.3, mesh=None):
    """A fresh scene with the light-field rig and `mesh()` (default: a 2 m plane) whose
    surface is `make_material(node_tree)`; returns (scene, object, material, grid)."""
    oracle.reset_scene()
    sc = bpy.context.scene
    obj = oracle.add_plane(2.0) if mesh is None else mesh()
    mat, nt, out = new_node_material("LF")
    nt.links.new(make_material(nt).outputs[0], out.inputs["Surface"])
    obj.data.materials.append(mat)
    oracle.add_light_field_rig()
    grid = camera_plane.grid_from_scene(sc, target=obj, num_x=grid_n, num_y=grid_n,
                                        baseline=baseline)
    return sc, obj, mat, grid


def add_box_on_floor(name: str = "BoxOnFloor") -> bpy.types.Object:
    """A non-convex, flat-shaded mesh: a 2 × 2 floor at z = 0 and an open box (no bottom)
    0.6 wide and 0.5 high standing on it, each quad in its own cell of a 3 × 2 UV atlas
    (cells inset by 0.05, no cell edge on a texel centre of a power-of-two texture), so
    that every point has one UV and the box shades the floor."""
    w, h = 0.3, 0.5
    verts = [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0),
             (-w, -w, 0), (w, -w, 0), (w, w, 0), (-w, w, 0),
             (-w, -w, h), (w, -w, h), (w, w, h), (-w, w, h)]
    quads = [(0, 1, 2, 3), (8, 9, 10, 11), (4, 5, 9, 8), (5, 6, 10, 9), (6, 7, 11, 10),
             (7, 4, 8, 11)]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], quads)
    layer = mesh.uv_layers.new(name="UVMap")
    inset = 0.05
    corners = [(0, 0), (1, 0), (1, 1), (0, 1)]
    for face, poly in enumerate(mesh.polygons):
        cx, cy = face % 3, face // 3
        for k, loop in enumerate(poly.loop_indices):
            u, v = corners[k]
            layer.data[loop].uv = ((cx + inset + u * (1 - 2 * inset)) / 3.0,
                                   (cy + inset + v * (1 - 2 * inset)) / 2.0)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def shadow_scene(make_material, grid_n=3, baseline=0.3):
    """`light_field_scene` with the box on the floor (`add_box_on_floor`) in place of the
    plane: under the rig's oblique Sun the box casts a shadow on the floor and on itself."""
    return light_field_scene(make_material, grid_n, baseline, mesh=add_box_on_floor)


def glossy(nt):
    n = nt.nodes.new("ShaderNodeBsdfAnisotropic")
    n.distribution = "GGX"
    n.inputs["Roughness"].default_value = 0.3
    n.inputs["Color"].default_value = (0.8, 0.6, 0.4, 1.0)
    return n


def tape_material(factor: str = "checker"):
    """A plane emitting Mix(factor, Voronoi distance, Magic), the factor a Checker ("checker")
    or a step of U ("step"), or Magic alone ("none"): where the tape decides the mix."""
    from affine_bake import api

    obj = oracle.add_plane()
    mat, colour = oracle.emission_material(f"Tape_{factor}")
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    mag = nt.nodes.new("ShaderNodeTexMagic")
    mag.inputs["Scale"].default_value = 0.7
    nt.links.new(tc.outputs["UV"], mag.inputs["Vector"])
    if factor == "none":
        nt.links.new(mag.outputs["Color"], colour)
    else:
        vor = nt.nodes.new("ShaderNodeTexVoronoi")
        vor.inputs["Scale"].default_value = 2.0
        nt.links.new(tc.outputs["UV"], vor.inputs["Vector"])
        mix = nt.nodes.new("ShaderNodeMix")
        mix.data_type = "RGBA"
        if factor == "checker":
            fac = nt.nodes.new("ShaderNodeTexChecker")
            fac.inputs["Scale"].default_value = 4.0
            nt.links.new(tc.outputs["UV"], fac.inputs["Vector"])
            nt.links.new(fac.outputs["Fac"], mix.inputs["Factor"])
        else:
            sep = nt.nodes.new("ShaderNodeSeparateXYZ")
            gt = nt.nodes.new("ShaderNodeMath")
            gt.operation = "GREATER_THAN"
            gt.inputs[1].default_value = 0.37
            nt.links.new(tc.outputs["UV"], sep.inputs["Vector"])
            nt.links.new(sep.outputs["X"], gt.inputs[0])
            nt.links.new(gt.outputs["Value"], mix.inputs["Factor"])
        nt.links.new(vor.outputs["Distance"], mix.inputs["A"])
        nt.links.new(mag.outputs["Color"], mix.inputs["B"])
        nt.links.new(mix.outputs["Result"], colour)
    obj.data.materials.append(mat)
    return api.Sampler(obj)


def emission_mesh(make: str, transformed: bool = False):
    """A plane or UV sphere ("plane" / "sphere") with an emission material, optionally
    moved, rotated and non-uniformly scaled: (object, node tree, the emission colour socket)."""
    obj = oracle.add_plane() if make == "plane" else oracle.add_uv_sphere()
    if transformed:
        obj.location = (0.3, -0.2, 0.5)
        obj.rotation_euler = (0.3, 0.2, 0.5)
        obj.scale = (1.5, 1.0, 0.7)
    mat, color = oracle.emission_material()
    obj.data.materials.append(mat)
    return obj, mat.node_tree, color
