"""`affine_bake.bake_light_field`: the light field of the active mesh (a grid of camera views),
modal in the UI (a timer drives jobs.lightfield.LightFieldJob in slices, Esc cancels) and
synchronous in background mode; `affine_bake.preview_light_field` toggles the EEVEE preview
that follows the camera (blender.lightfield_preview).

Nothing in the scene changes on failure or cancel: the job writes into a staging folder
moved into place at the end, the EEVEE view renders restore the scene after themselves,
and only the panel's status and last figures are updated on success."""

from __future__ import annotations

import bpy

from .modal import ModalBakeOperator
from .preview import PreviewToggleOperator


class AFFINE_BAKE_OT_bake_light_field(ModalBakeOperator, bpy.types.Operator):
    """Bake the light field of the active mesh: per-view textures over a camera grid with
    certified bounds (direct light only), and EEVEE renders of the views"""

    bl_idname = "affine_bake.bake_light_field"
    bl_label = "Bake Light Field"
    bl_options = {"REGISTER"}

    status_label = "Affine Bake light field"
    prop_prefix = "lf_"

    @classmethod
    def make_job(cls, context):
        from ..jobs.lightfield import LightFieldJob

        return LightFieldJob.from_scene(context.scene, context.active_object)


class AFFINE_BAKE_OT_preview_light_field(PreviewToggleOperator, bpy.types.Operator):
    """Toggle an EEVEE preview of the last light field on the active mesh: it shows the baked
    view nearest the camera, or a blend of the four nearest, as the camera moves"""

    bl_idname = "affine_bake.preview_light_field"
    bl_label = "Preview Light Field"
    bl_options = {"REGISTER", "UNDO"}

    stats_prop = "lf_last_stats"
    nothing_text = "Bake a light field first: there is nothing to preview"

    @staticmethod
    def toggler():
        from ..blender.lightfield_preview import LightFieldPreviewError, toggle

        return toggle, LightFieldPreviewError
