"""`affine_bake.preview`: show the last bake on the active mesh in EEVEE, or restore the original.

The preview assigns a copy of the material with the baked maps wired in; the original
material is never modified, and toggling restores the original assignment. The toggle
operator is written once here (`PreviewToggleOperator`) for this and the light-field
preview (operators.bake_light_field)."""

from __future__ import annotations

import bpy

from .checks import PollReason


class PreviewToggleOperator(PollReason):
    """Mixin for a preview toggle (before bpy.types.Operator in the bases). A subclass sets
    `stats_prop` (the scene.affine_bake property a bake fills) and `nothing_text`, and
    defines `toggler()` -> (toggle(scene, obj) -> state text, its error class)."""

    stats_prop = "last_stats"
    nothing_text = "Bake first: there is no baked texture to preview"

    @staticmethod
    def toggler():
        raise NotImplementedError

    @classmethod
    def poll_reason(cls, context) -> str | None:
        """None when the preview can be toggled, else why not (the poll message)."""
        reason = super().poll_reason(context)
        if reason:
            return reason
        from ..blender.preview import has_preview_material

        if not getattr(context.scene.affine_bake, cls.stats_prop) \
                and not has_preview_material(context.active_object):
            return cls.nothing_text
        return None

    def execute(self, context):
        toggle, error = self.toggler()
        try:
            state = toggle(context.scene, context.active_object)
        except error as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, state)
        return {"FINISHED"}


class AFFINE_BAKE_OT_preview(PreviewToggleOperator, bpy.types.Operator):
    """Toggle an EEVEE preview of the last bake on the active mesh"""

    bl_idname = "affine_bake.preview"
    bl_label = "Preview"
    bl_options = {"REGISTER", "UNDO"}

    @staticmethod
    def toggler():
        from ..blender.preview import PreviewError, toggle_preview

        return toggle_preview, PreviewError
