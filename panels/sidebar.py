"""The bake settings, the Bake button, progress and the last bake's figures."""

from __future__ import annotations

import json

import bpy


def draw_bake_panel(layout, context) -> None:
    """Shared body of both sidebar panels."""
    settings = context.scene.affine_bake
    col = layout.column(align=True)
    col.prop(settings, "target")
    if settings.target == "socket":
        col.prop(settings, "socket")
    col.prop(settings, "method")
    if settings.method == "mc":
        col.prop(settings, "mc_samples")
    else:
        col.prop(settings, "tolerance")
        col.prop(settings, "max_depth")
        col.prop(settings, "jobs")
    row = col.row(align=True)
    row.prop(settings, "auto_resolution", text="Auto")
    sub = row.row(align=True)
    sub.enabled = not settings.auto_resolution
    sub.prop(settings, "resolution", text="")
    col.prop(settings, "margin")
    col.prop(settings, "output_dir")
    col.prop(settings, "overwrite")
    col.prop(settings, "pack_images")
    if settings.target == "pbr":
        col.prop(settings, "packing")
        col.prop(settings, "normal_convention")
    col.prop(settings, "bits")
    layout.separator()
    if settings.running:
        layout.progress(factor=settings.progress, text=settings.status or "Baking… (Esc cancels)")
    else:
        layout.operator("affine_bake.bake_texture", icon="RENDER_STILL")
    layout.operator("affine_bake.preview", icon="SHADING_TEXTURE")
    row = layout.row(align=True)
    row.operator("affine_bake.apply_bake", icon="MATERIAL").assign = "SLOT"
    row.operator("affine_bake.apply_bake", text="On a Duplicate").assign = "DUPLICATE"
    layout.operator("affine_bake.export_gltf", icon="EXPORT")
    _draw_last_stats(layout, settings)
    draw_light_field_section(layout, context)


def draw_light_field_section(layout, context) -> None:
    """A collapsible "Light Field" sub-panel: grid, baseline, focus, camera, bake, preview."""
    settings = context.scene.affine_bake
    header, body = layout.panel("affine_bake_light_field", default_closed=True)
    header.label(text="Light Field", icon="VIEW_CAMERA")
    if body is None:
        return
    col = body.column(align=True)
    row = col.row(align=True)
    row.prop(settings, "lf_grid_x")
    row.prop(settings, "lf_grid_y")
    col.prop(settings, "lf_baseline")
    row = col.row(align=True)
    row.prop(settings, "lf_auto_focus", text="Auto Focus")
    sub = row.row(align=True)
    sub.enabled = not settings.lf_auto_focus
    sub.prop(settings, "lf_focus", text="")
    col.prop(settings, "lf_camera")
    col.separator()
    col.prop(settings, "lf_method")
    if settings.lf_method != "mc":
        col.prop(settings, "lf_tolerance")
        col.prop(settings, "jobs")
    row = col.row(align=True)
    row.prop(settings, "lf_auto_resolution", text="Auto")
    sub = row.row(align=True)
    sub.enabled = not settings.lf_auto_resolution
    sub.prop(settings, "lf_resolution", text="")
    col.prop(settings, "lf_render_views")
    col.prop(settings, "lf_output_dir")
    col.prop(settings, "lf_overwrite")
    note = body.column(align=True)
    note.label(text="Direct light, the object's own shadows;", icon="INFO")
    note.label(text="no indirect light, no other objects")
    if settings.lf_running:
        body.progress(factor=settings.lf_progress,
                      text=settings.lf_status or "Baking light field… (Esc cancels)")
    else:
        body.operator("affine_bake.bake_light_field", icon="RENDER_STILL")
    row = body.row(align=True)
    row.prop(settings, "lf_preview_follow", text="")
    if settings.lf_preview_follow == "PICK":
        row.prop(settings, "lf_preview_s")
        row.prop(settings, "lf_preview_t")
    else:
        row.prop(settings, "lf_preview_blend", text="")
    body.operator("affine_bake.preview_light_field", icon="SHADING_TEXTURE")
    if settings.lf_status and not settings.lf_running:
        body.label(text=settings.lf_status)
    if settings.lf_last_stats:
        stats = json.loads(settings.lf_last_stats)
        box = body.box()
        nx, ny = stats.get("num_cams", (0, 0))
        w = (stats.get("resolution") or (0, 0))[0]
        box.label(text=f"{nx}×{ny} views, {w}×{w}, {stats.get('wall_s', 0):.1f} s")
        err = stats.get("certified_max_error")
        box.label(text=f"Certified max error {err:.2e}" if err is not None
                  else "No certified bound (point samples)")
        vd = stats.get("view_dependent_fraction")
        if vd is not None:
            box.label(text=f"View-dependent fraction {vd:.2f}")
        over = stats.get("texel_views_over_tolerance")
        if over:
            box.label(text=f"{over} of {stats['texel_views']} texel-views over the "
                           "tolerance (error plot)", icon="ERROR")


def _draw_last_stats(layout, settings) -> None:
    if settings.status and not settings.running:
        layout.label(text=settings.status)
    if not settings.last_stats:
        return
    stats = json.loads(settings.last_stats)
    box = layout.box()
    w, h = stats.get("resolution", (0, 0))
    box.label(text=f"{w}×{h}, {stats.get('method', '?')}, {stats.get('wall_s', 0):.1f} s")
    box.label(text=f"Certified max error {stats.get('certified_max_error', float('nan')):.2e}")
    box.label(text=f"Texels over tolerance {stats.get('pixels_over_tolerance', 0)}")
    if settings.error_plot:
        box.template_ID_preview(settings, "error_plot", hide_buttons=True)


class VIEW3D_PT_affine_bake(bpy.types.Panel):
    bl_label = "Affine Bake"
    bl_idname = "VIEW3D_PT_affine_bake"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Affine Bake"

    def draw(self, context):
        draw_bake_panel(self.layout, context)


class ShaderEditorPanel:
    """Mixin of the Shader Editor sidebar's panels (tab Affine Bake, shader trees only)."""

    bl_space_type = "NODE_EDITOR"
    bl_region_type = "UI"
    bl_category = "Affine Bake"

    @classmethod
    def poll(cls, context):
        return getattr(context.space_data, "tree_type", "") == "ShaderNodeTree"


class NODE_PT_affine_bake(ShaderEditorPanel, bpy.types.Panel):
    bl_label = "Affine Bake"
    bl_idname = "NODE_PT_affine_bake"

    def draw(self, context):
        draw_bake_panel(self.layout, context)
