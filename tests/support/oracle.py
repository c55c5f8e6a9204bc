"""Cycles' own EMIT bake as the reference: the oracle tests and benchmarks compare against.

At 1 sample per pixel Cycles evaluates the shader exactly at texel centres, so a
1-spp bake of a material is the point evaluation the node maths must reproduce.
"""

from __future__ import annotations

import contextlib
import time

import bpy
import numpy as np

from affine_bake.blender.materials import new_node_material
from affine_bake.shader_nodes.mesh import pixel_centres

# Where Cycles' bake puts its single sample inside a texel, in texels from the
# lower-left corner (measured on a UV gradient: 0.501 and 0.502, not 0.5).
BAKE_SAMPLE_OFFSET = (0.501, 0.502)


def bake_sample_uvs(width: int, height: int | None = None) -> np.ndarray:
    """UVs where a 1-spp Cycles bake evaluates each texel: (H*W, 2), row-major."""
    return pixel_centres(width, height, BAKE_SAMPLE_OFFSET)


def setup_cycles(scene: bpy.types.Scene, samples: int = 1) -> None:
    """Deterministic CPU Cycles for baking: no denoise, no adaptive sampling (the bake
    ignores the pixel filter: bench/bake_vs_cycles.py measures it)."""
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = samples
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.bake_type = "EMIT"
    scene.render.bake.margin = 0
    scene.render.bake.use_clear = True


@contextlib.contextmanager
def _bake_target_image(material: bpy.types.Material, width: int, height: int):
    """A temporary float image selected as the bake target; removed afterwards."""
    image = bpy.data.images.new("_affine_bake_oracle", width, height, float_buffer=True, alpha=True)
    nodes = material.node_tree.nodes
    previous_active = nodes.active
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = image
    nodes.active = tex
    try:
        yield image
    finally:
        nodes.remove(tex)
        nodes.active = previous_active
        bpy.data.images.remove(image)


def _only_selected(obj: bpy.types.Object) -> None:
    view_layer = bpy.context.view_layer
    for other in view_layer.objects:
        other.select_set(False)
    obj.select_set(True)
    view_layer.objects.active = obj


def bake_emit(
    obj: bpy.types.Object,
    material: bpy.types.Material | None = None,
    resolution: int | tuple[int, int] = 64,
    samples: int = 1,
) -> np.ndarray:
    """Cycles' EMIT bake of `obj` into a (H, W, 3) float32 array, row 0 at v = 0.

    `material` defaults to the object's first material; every material slot must
    hold the same material for a clean bake (the tests use one-material objects).
    """
    width, height = (resolution, resolution) if isinstance(resolution, int) else resolution
    material = material or obj.active_material
    scene = bpy.context.scene
    setup_cycles(scene, samples)
    _only_selected(obj)
    with _bake_target_image(material, width, height) as image:
        bpy.ops.object.bake(type="EMIT", use_clear=True, margin=0)
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    return pixels.reshape(height, width, 4)[..., :3].copy()


def bake_emit_udim(obj: bpy.types.Object, tiles: list[int], resolution: int,
                   folder) -> dict[int, np.ndarray]:
    """Cycles' EMIT bake of `obj` into a tiled image with `tiles` (resolution² each), as
    {tile: (H, W, 3) float32, row 0 at v = 0}; the tiles pass through EXR files in
    `folder` (Blender reads and writes tiled images as files)."""
    from affine_bake.bake.outputs import read_exr, write_exr

    blank = np.zeros((resolution, resolution), np.float32)
    for tile in tiles:
        write_exr(folder / f"_oracle_in.{tile}.exr", dict.fromkeys("RGBA", blank))
    material = obj.active_material
    setup_cycles(bpy.context.scene)
    _only_selected(obj)
    image = bpy.data.images.load(str(folder / f"_oracle_in.{tiles[0]}.exr"))
    image.source = "TILED"
    nodes = material.node_tree.nodes
    previous_active, tex = nodes.active, nodes.new("ShaderNodeTexImage")
    tex.image, nodes.active = image, tex
    try:
        bpy.ops.object.bake(type="EMIT", use_clear=True, margin=0)
        image.filepath_raw = str(folder / "_oracle_out.<UDIM>.exr")
        image.file_format = "OPEN_EXR"
        image.save()
    finally:
        nodes.remove(tex)
        nodes.active = previous_active
        bpy.data.images.remove(image)
    out = {}
    for tile in tiles:
        planes = read_exr(folder / f"_oracle_out.{tile}.exr")
        out[tile] = np.stack([planes[c] for c in "RGB"], axis=-1)
    return out


def bake_coverage(obj: bpy.types.Object, resolution: int = 64) -> np.ndarray:
    """(H, W) bool: texels whose centre lies on a face, from a bake of constant emission 1."""
    mat, nt, out = new_node_material("_affine_bake_coverage")
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Color"].default_value = (1, 1, 1, 1)
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    saved = [slot.material for slot in obj.material_slots]
    try:
        for slot in obj.material_slots:
            slot.material = mat
        if not obj.material_slots:
            obj.data.materials.append(mat)
        rgb = bake_emit(obj, mat, resolution)
    finally:
        if saved:
            for slot, m in zip(obj.material_slots, saved, strict=True):
                slot.material = m
        else:
            obj.data.materials.clear()
        bpy.data.materials.remove(mat)
    return rgb[..., 0] > 0.5


def emission_material(name: str = "Oracle") -> tuple[bpy.types.Material, bpy.types.NodeSocket]:
    """A new material with an Emission (strength 1) wired to the output.

    Returns the material and the Emission's Color input, for a test to link into.
    """
    mat, nt, out = new_node_material(name)
    out.is_active_output = True
    em = nt.nodes.new("ShaderNodeEmission")
    em.inputs["Strength"].default_value = 1.0
    nt.links.new(em.outputs["Emission"], out.inputs["Surface"])
    return mat, em.inputs["Color"]


def add_plane(size: float = 2.0, name: str = "OraclePlane") -> bpy.types.Object:
    """A UV-mapped plane centred at the origin (UV [0,1]², object coords [-1,1]² at size 2)."""
    bpy.ops.mesh.primitive_plane_add(size=size)
    obj = bpy.context.active_object
    obj.name = name
    return obj


def add_uv_sphere(name: str = "OracleSphere") -> bpy.types.Object:
    """A smooth UV sphere of radius 1 with Blender's default UV layout."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, radius=1.0)
    obj = bpy.context.active_object
    obj.name = name
    bpy.ops.object.shade_smooth()
    return obj


def reset_scene() -> None:
    """An empty factory scene (extensions stay enabled)."""
    bpy.ops.wm.read_homefile(use_empty=True, app_template="")


def bake_views(scene: bpy.types.Scene, obj: bpy.types.Object, material: bpy.types.Material,
               grid, res: int, views=None) -> tuple[list[float], list[np.ndarray]]:
    """The light-field oracle: Cycles' COMBINED bake with view_from ACTIVE_CAMERA,
    direct light only, 1 spp (deterministic at texel centres), from the camera moved to
    each grid position (`views`: indices into grid.grid_coords(), default all); the camera
    is put back. Returns (seconds per bake call, (res, res, 3) float32 per view)."""
    cam = scene.camera
    saved = cam.location.copy()
    setup_cycles(scene, 1)
    scene.cycles.bake_type = "COMBINED"
    scene.cycles.max_bounces = 0
    b = scene.render.bake
    b.view_from = "ACTIVE_CAMERA"
    b.use_pass_direct, b.use_pass_indirect, b.use_pass_emit = True, False, True
    _only_selected(obj)
    coords = grid.grid_coords()
    times, images = [], []
    try:
        with _bake_target_image(material, res, res) as image:
            px = np.empty(res * res * 4, dtype=np.float32)
            for view in range(len(coords)) if views is None else views:
                cam.location = tuple(grid.position(*coords[view]))
                t0 = time.perf_counter()
                bpy.ops.object.bake(type="COMBINED", use_clear=True, margin=0)
                image.pixels.foreach_get(px)
                times.append(time.perf_counter() - t0)
                images.append(px.reshape(res, res, 4)[..., :3].copy())
    finally:
        cam.location = saved
    return times, images


def glossy_patch_shader(nt: bpy.types.NodeTree) -> bpy.types.Node:
    """The light-field benchmark shader, a mostly diffuse material with one glossy
    region: Diffuse, and GGX Glossy (roughness 0.3) where u > 0.75 and v > 0.75,
    both colour (0.8, 0.6, 0.4). Returns the Mix Shader node."""
    colour = (0.8, 0.6, 0.4, 1.0)
    d = nt.nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = colour
    g = nt.nodes.new("ShaderNodeBsdfAnisotropic")
    g.distribution = "GGX"
    g.inputs["Roughness"].default_value = 0.3
    g.inputs["Color"].default_value = colour
    tc = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tc.outputs["UV"], sep.inputs[0])
    gu, gv, mul = (nt.nodes.new("ShaderNodeMath") for _ in range(3))
    gu.operation = gv.operation = "GREATER_THAN"
    gu.inputs[1].default_value = gv.inputs[1].default_value = 0.75
    mul.operation = "MULTIPLY"
    nt.links.new(sep.outputs[0], gu.inputs[0])
    nt.links.new(sep.outputs[1], gv.inputs[0])
    nt.links.new(gu.outputs[0], mul.inputs[0])
    nt.links.new(gv.outputs[0], mul.inputs[1])
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(mul.outputs[0], mix.inputs["Fac"])
    nt.links.new(d.outputs[0], mix.inputs[1])
    nt.links.new(g.outputs[0], mix.inputs[2])
    return mix


def add_light_field_rig(world_name: str = "LFWorld") -> bpy.types.Object:
    """The light-field oracle's fixed lighting: a Sun of angle 0 (no
    self-shadowing on a plane), a scene camera looking down at the origin, a black world.
    Returns the camera."""
    sc = bpy.context.scene
    bpy.ops.object.light_add(type="SUN", rotation=(0.5, 0.2, 0.0))
    sun = bpy.context.active_object
    sun.data.angle, sun.data.energy = 0.0, 3.0
    bpy.ops.object.camera_add(location=(0.3, -2.0, 1.5), rotation=(0.9, 0.0, 0.1))
    sc.camera = bpy.context.active_object
    world = bpy.data.worlds.new(world_name)
    world.color = (0.0, 0.0, 0.0)
    if world.node_tree is not None:
        world.node_tree.nodes["Background"].inputs[0].default_value = (0, 0, 0, 1)
    sc.world = world
    return sc.camera


def bake_normal_tangent(
    obj: bpy.types.Object,
    material: bpy.types.Material | None = None,
    resolution: int | tuple[int, int] = 64,
    green: str = "POS_Y",
) -> np.ndarray:
    """Cycles' NORMAL bake in tangent space (swizzle +X `green` +Z, 1 spp; NEG_Y is
    DirectX's) of `obj` into a (H, W, 3) float32 array, row 0 at v = 0: colour =
    n_tangent / 2 + 0.5 (+ 1e-5)."""
    width, height = (resolution, resolution) if isinstance(resolution, int) else resolution
    material = material or obj.active_material
    scene = bpy.context.scene
    setup_cycles(scene, 1)
    scene.cycles.bake_type = "NORMAL"
    bake = scene.render.bake
    bake.normal_space = "TANGENT"
    bake.normal_r, bake.normal_g, bake.normal_b = "POS_X", green, "POS_Z"
    _only_selected(obj)
    with _bake_target_image(material, width, height) as image:
        bpy.ops.object.bake(type="NORMAL", normal_space="TANGENT", normal_r="POS_X",
                            normal_g=green, normal_b="POS_Z", use_clear=True, margin=0)
        pixels = np.empty(width * height * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
    return pixels.reshape(height, width, 4)[..., :3].copy()
