"""`affine_bake.export_gltf`: the active object with the last bake's material, through
Blender's glTF exporter, to a file the user picks."""

from __future__ import annotations

import json

import bpy
from bpy_extras.io_utils import ExportHelper

from .checks import NeedsLastBake


class AFFINE_BAKE_OT_export_gltf(NeedsLastBake, bpy.types.Operator, ExportHelper):
    """Export the active object with the last bake's maps as a glTF binary (.glb)"""

    bl_idname = "affine_bake.export_gltf"
    bl_label = "Export glTF"
    filename_ext = ".glb"
    filter_glob: bpy.props.StringProperty(default="*.glb;*.gltf", options={"HIDDEN"})

    nothing_text = "Bake first: there is no baked texture to export"

    def execute(self, context):
        from ..blender.gltf import GltfExportError, export_gltf

        stats = json.loads(context.scene.affine_bake.last_stats)
        try:
            path = export_gltf(context.active_object, stats, self.filepath)
        except GltfExportError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Exported {path}")
        return {"FINISHED"}
