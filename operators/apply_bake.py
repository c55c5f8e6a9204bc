"""`affine_bake.apply_bake`: a new material with the last bake's maps, on the active object's
slots or on a duplicate of it (undoable; the original material is never modified)."""

from __future__ import annotations

import json

import bpy

from .checks import NeedsLastBake


class AFFINE_BAKE_OT_apply_bake(NeedsLastBake, bpy.types.Operator):
    """Create a material from the last bake's maps and assign it"""

    bl_idname = "affine_bake.apply_bake"
    bl_label = "Create Baked Material"
    bl_options = {"REGISTER", "UNDO"}

    assign: bpy.props.EnumProperty(
        name="Assign To",
        items=[("SLOT", "This Object", "Replace the baked material in this object's slots"),
               ("DUPLICATE", "A Duplicate", "Assign it to a copy of the object and its mesh")],
        default="SLOT")

    nothing_text = "Bake first: there is no baked texture to apply"

    def execute(self, context):
        from ..blender.apply import ApplyError, apply_bake

        stats = json.loads(context.scene.affine_bake.last_stats)
        try:
            done = apply_bake(context.active_object, stats, assign=self.assign)
        except ApplyError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, f'"{done.material.name}" on "{done.object.name}"')
        return {"FINISHED"}
