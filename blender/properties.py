"""Bake settings stored on the scene, shared by the sidebar panels and the operators."""

from __future__ import annotations

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from ..aa_core import BAKE_METHODS, RANGE_METHODS

METHOD_TEXT = {  # (label, tooltip) of each of aa_core.BAKE_METHODS
    "aa": ("Affine", "Affine arithmetic: tight certified bounds (recommended)"),
    "raa": ("Reduced affine", "Fixed-width affine forms: cheaper, a little looser"),
    "ia": ("Interval", "Interval arithmetic: cheapest per region, loosest bounds"),
    "mc": ("Monte Carlo", "Stratified point samples per texel, no certified bound"),
}
METHODS = [(name, *METHOD_TEXT[name]) for name in BAKE_METHODS]
TARGETS = [
    ("emit", "Emission", "What Cycles' Emit bake computes"),
    ("pbr", "PBR set", "Every linked Principled BSDF input to its own map"),
    ("socket", "Socket", "The value at one node socket: an input, or an output"),
]


LF_METHODS = [(name, *METHOD_TEXT[name]) for name in RANGE_METHODS] + [
    ("mc", "Point samples", "Shader evaluated at every texel centre of every view, no bound"),
]


def _pick_view(settings, context) -> None:
    from .lightfield_preview import pick_view

    pick_view(settings.id_data)


LF_FOLLOW = [
    ("CAMERA", "Scene Camera", "Drivers read the scene camera's position (move or animate it)"),
    ("VIEW", "Any View", "Shader nodes use the viewing position: follows the viewport too"),
    ("PICK", "Pick a View", "Shows the baked view (S, T) chosen below, wherever the camera is"),
]
LF_BLEND = [
    ("BLEND", "Blend 4 Nearest", "Bilinear blend of the four nearest baked views"),
    ("NEAREST", "Nearest", "The baked view nearest to the camera"),
]


def _is_camera(_self, obj) -> bool:
    return obj.type == "CAMERA"


class AffineBakeSettings(bpy.types.PropertyGroup):
    """Scene-level settings of the texture bake."""

    target: EnumProperty(name="Target", items=TARGETS, default="emit")
    socket: StringProperty(
        name="Socket", description='Node socket to bake, as "Node Name:Socket Name" (an input '
        'where the node has both of that name; "out:" or "in:" in front chooses)',
        default="Principled BSDF:Base Color",
    )
    method: EnumProperty(name="Method", items=METHODS, default="aa")
    tolerance: FloatProperty(
        name="Tolerance", description="Largest certified error allowed per texel",
        default=1.0 / 256.0, min=1e-6, max=1.0, precision=5,
    )
    auto_resolution: BoolProperty(
        name="Auto Resolution", default=True,
        description="Choose the coarsest power-of-two size that the shader's detail needs",
    )
    resolution: IntProperty(name="Resolution", default=1024, min=8, max=16384)
    max_depth: IntProperty(
        name="Max Depth", default=0, min=0, max=24,
        description="Deepest refinement level, leaf edge 2^-N of the UV square (0: Auto, "
                    "1/8 texel, deeper where texels stay over the tolerance, to 1/64 texel)",
    )
    mc_samples: IntProperty(name="Samples", default=16, min=1, max=4096)
    jobs: IntProperty(name="Processes", default=0, min=0, max=256,
                      description="Worker processes refining a bake in parallel (a texture's "
                                  "tiles, a light field's boxes; 0: one per core, 1: in "
                                  "Blender's own process)")
    margin: IntProperty(name="Margin", default=16, min=0, max=256, subtype="PIXEL")
    output_dir: StringProperty(name="Output", subtype="DIR_PATH", default="//affine_bake/")
    pack_images: BoolProperty(name="Pack Images", default=False,
                              description="Pack the baked images into the .blend file")
    packing: EnumProperty(
        name="Pack Channels", default="none",
        items=[("none", "None", "No packed map"),
               ("gltf", "glTF ORM", "R occlusion (1), G roughness, B metallic"),
               ("unreal", "Unreal ORM", "R occlusion (1), G roughness, B metallic"),
               ("hdrp", "HDRP Mask", "R metallic, G occlusion (1), B detail mask (1), "
                                     "A smoothness = 1 - roughness")],
        description="Also pack the PBR maps into one image as an engine reads it")
    bits: EnumProperty(
        name="Bit Depth", default="8",
        items=[("8", "8-bit PNG", ""), ("16", "16-bit PNG", ""),
               ("half", "Half EXR", "The texture EXR in half floats"),
               ("float", "Float EXR", "")],
        description="Bit depth of the PNGs, or the texture EXR's float type")
    normal_convention: EnumProperty(
        name="Normal Map", default="opengl",
        items=[("opengl", "OpenGL (Y+)", "Green up: Blender, glTF, Unity"),
               ("directx", "DirectX (Y-)", "Green down: Unreal, 3ds Max")],
        description="The normal map's green channel convention")
    overwrite: BoolProperty(name="Overwrite", default=False,
                            description="Replace outputs already in the output folder")
    # Run-time state shown by the panel.
    progress: FloatProperty(name="Progress", default=0.0, min=0.0, max=1.0, subtype="FACTOR")
    running: BoolProperty(default=False)
    preview_after_bake: BoolProperty(default=False)  # set by Bake Socket's Preview
    live_ranges: BoolProperty(
        name="Live Ranges", default=True,
        description="Inspect the active material again in the background whenever it "
        "changes (Shader Editor, Affine Bake tab)")
    status: StringProperty(default="")
    last_stats: StringProperty(default="")
    error_plot: PointerProperty(type=bpy.types.Image)
    # Light field: a grid of cameras on the plane through the centre camera.
    lf_grid_x: IntProperty(name="Columns", default=9, min=1, max=64,
                           description="Cameras along the camera's right axis")
    lf_grid_y: IntProperty(name="Rows", default=9, min=1, max=64,
                           description="Cameras along the camera's up axis")
    lf_baseline: FloatProperty(name="Baseline", default=0.05, min=1e-6, soft_max=1.0,
                               unit="LENGTH", precision=4,
                               description="Distance between neighbouring cameras")
    lf_auto_focus: BoolProperty(name="Auto Focus", default=True,
                                description="Zero disparity at the object's distance")
    lf_focus: FloatProperty(name="Focus", default=1.0, min=1e-4, unit="LENGTH",
                            description="Distance of the zero-disparity plane")
    lf_camera: PointerProperty(name="Camera", type=bpy.types.Object, poll=_is_camera,
                               description="Centre camera of the grid (empty: the scene camera)")
    lf_method: EnumProperty(name="Method", items=LF_METHODS, default="aa")
    lf_tolerance: FloatProperty(name="Tolerance", default=1e-3, min=1e-6, max=1.0, precision=5,
                                description="Largest certified radiance error per texel")
    lf_auto_resolution: BoolProperty(name="Auto Resolution", default=True,
                                     description="Coarsest power of two (16..256) the detail needs")
    lf_resolution: IntProperty(name="Resolution", default=64, min=8, max=16384,
                               description="Texture size per view")
    lf_render_views: BoolProperty(name="Render Views", default=True,
                                  description="Also render every view with EEVEE "
                                              "(input_Cam000.png …)")
    lf_output_dir: StringProperty(name="Output", subtype="DIR_PATH",
                                  default="//affine_bake_lightfield/")
    lf_overwrite: BoolProperty(name="Overwrite", default=False,
                               description="Replace light-field outputs already in the folder")
    lf_preview_follow: EnumProperty(name="Follow", items=LF_FOLLOW, default="CAMERA")
    lf_preview_blend: EnumProperty(name="Views", items=LF_BLEND, default="BLEND")
    lf_preview_s: IntProperty(name="S", default=0, min=0, max=255, update=_pick_view,
                              description="Column of the view the preview shows (Pick a View)")
    lf_preview_t: IntProperty(name="T", default=0, min=0, max=255, update=_pick_view,
                              description="Row of the view the preview shows (Pick a View)")
    lf_progress: FloatProperty(name="Progress", default=0.0, min=0.0, max=1.0, subtype="FACTOR")
    lf_running: BoolProperty(default=False)
    lf_status: StringProperty(default="")
    lf_last_stats: StringProperty(default="")


CLASSES = (AffineBakeSettings,)


def register() -> None:
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.affine_bake = PointerProperty(type=AffineBakeSettings)


def unregister() -> None:
    if hasattr(bpy.types.Scene, "affine_bake"):
        del bpy.types.Scene.affine_bake
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
