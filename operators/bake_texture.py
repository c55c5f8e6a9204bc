"""`affine_bake.bake_texture`: the adaptive bake of the active mesh's material, modal in the UI
(a timer drives jobs.TextureBakeJob in slices, Esc cancels) and synchronous in background
mode; the modal logic is operators.modal's, shared with the light-field bake."""

from __future__ import annotations

import bpy

from .modal import ModalBakeOperator


class AFFINE_BAKE_OT_bake_texture(ModalBakeOperator, bpy.types.Operator):
    """Bake the material of the active mesh into textures with certified error bounds"""

    bl_idname = "affine_bake.bake_texture"
    bl_label = "Bake"
    bl_options = {"REGISTER", "UNDO"}

    status_label = "Affine Bake"
    prop_prefix = ""

    @classmethod
    def make_job(cls, context):
        from ..jobs.texture import TextureBakeJob

        return TextureBakeJob.from_scene(context.scene, context.active_object)

    def _store_outcome(self, settings, outcome) -> None:
        super()._store_outcome(settings, outcome)
        settings.error_plot = outcome.error_plot_image
