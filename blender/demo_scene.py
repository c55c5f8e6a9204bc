"""The built-in demo scene: a UV-unwrapped curved mesh with a wood-like procedural material,
a camera and a light. Also used by tests and benchmarks."""

from __future__ import annotations

import bpy

from .materials import new_node_material

DEMO_OBJECT = "DemoVase"
DEMO_MATERIAL = "Wood"


def build_wood_material(name: str = DEMO_MATERIAL) -> bpy.types.Material:
    """Noise-perturbed rings through a colour ramp, emitted (so the bake is the whole look)."""
    mat, nt, out = new_node_material(name)
    coords = nt.nodes.new("ShaderNodeTexCoord")
    mapping = nt.nodes.new("ShaderNodeMapping")
    mapping.inputs["Scale"].default_value = (1.0, 1.0, 0.25)
    wave = nt.nodes.new("ShaderNodeTexWave")
    wave.wave_type = "RINGS"
    wave.rings_direction = "Z"
    wave.inputs["Scale"].default_value = 1.0
    wave.inputs["Distortion"].default_value = 1.5
    wave.inputs["Detail"].default_value = 0.0
    wave.inputs["Detail Scale"].default_value = 1.2
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    stops = ramp.color_ramp.elements
    stops[0].position, stops[0].color = 0.05, (0.16, 0.07, 0.03, 1.0)
    stops[1].position, stops[1].color = 0.95, (0.55, 0.32, 0.14, 1.0)
    emission = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(coords.outputs["Object"], mapping.inputs["Vector"])
    nt.links.new(mapping.outputs["Vector"], wave.inputs["Vector"])
    nt.links.new(wave.outputs["Fac"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], emission.inputs["Color"])
    nt.links.new(emission.outputs["Emission"], out.inputs["Surface"])
    return mat


def build_demo_scene() -> bpy.types.Object:
    """Replace the current file with the demo scene; returns the mesh object."""
    bpy.ops.wm.read_homefile(use_empty=True, app_template="")
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, radius=1.0)
    obj = bpy.context.active_object
    obj.name = DEMO_OBJECT
    obj.scale = (0.8, 0.8, 1.2)
    bpy.ops.object.shade_smooth()
    obj.data.materials.append(build_wood_material())
    bpy.ops.object.camera_add(location=(0.0, -5.2, 0.6), rotation=(1.46, 0.0, 0.0))
    scene.camera = bpy.context.active_object
    bpy.ops.object.light_add(type="SUN", location=(2.0, -2.0, 4.0))
    scene.render.resolution_x = 480
    scene.render.resolution_y = 480
    scene.view_settings.view_transform = "Standard"
    bpy.context.view_layer.objects.active = obj
    return obj
