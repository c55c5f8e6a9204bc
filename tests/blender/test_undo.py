"""Undo after a bake or a preview restores the previous state.

Blender's global (memfile) undo works in background bpy. A button in the UI calls an
operator with undo on, so Blender pushes an undo step named after it when it finishes; from
a script `bpy.ops` runs without that unless asked, hence the `("INVOKE_DEFAULT", True)`
calls here: they are what pressing Bake / Preview does (in background mode invoke runs the
bake synchronously; the modal UI path ends in the same push when the modal returns
FINISHED). Files the bake wrote stay on disk: undo is about the scene.
"""

from __future__ import annotations

import json

import bpy
import pytest

import affine_bake
from affine_bake.blender import preview
from affine_bake.operators.bake_texture import AFFINE_BAKE_OT_bake_texture
from affine_bake.operators.preview import AFFINE_BAKE_OT_preview
from affine_bake.tests.support.scenes import gradient_plane

pytestmark = pytest.mark.bpy

RES = 16
AS_A_BUTTON = ("INVOKE_DEFAULT", True)  # execution context, undo: what a UI button does


@pytest.fixture
def registered():
    affine_bake.register()
    yield
    affine_bake.unregister()


def _state() -> dict:
    """Everything a bake or a preview changes in the scene (looked up afresh: undo reloads
    the data, so Python references from before it are stale)."""
    settings = bpy.context.scene.affine_bake
    return {
        "images": sorted(bpy.data.images.keys()),
        "materials": sorted(bpy.data.materials.keys()),
        "slots": {o.name: [s.material.name if s.material else None for s in o.material_slots]
                  for o in bpy.data.objects},
        "preview_keys": {o.name: preview.PREVIEW_KEY in o.keys() for o in bpy.data.objects},
        "last_stats": settings.last_stats,
        "error_plot": settings.error_plot.name if settings.error_plot else None,
        "active": bpy.context.view_layer.objects.active.name,
    }


def _ready(tmp_path) -> None:
    gradient_plane()
    settings = bpy.context.scene.affine_bake
    settings.output_dir = str(tmp_path)
    settings.auto_resolution = False
    settings.resolution = RES
    settings.tolerance = 1.0 / 64
    bpy.ops.ed.undo_push(message="ready to bake")


def test_operators_are_undoable():
    for op in (AFFINE_BAKE_OT_bake_texture, AFFINE_BAKE_OT_preview):
        assert {"REGISTER", "UNDO"} <= op.bl_options, op.bl_idname


def test_undo_after_a_bake_restores_the_scene_and_redo_brings_it_back(scene, registered,
                                                                       tmp_path):
    _ready(tmp_path)
    before = _state()
    assert bpy.ops.affine_bake.bake_texture(*AS_A_BUTTON) == {"FINISHED"}
    baked = _state()
    assert set(baked["images"]) > set(before["images"]) and baked["last_stats"]
    assert baked["error_plot"] is not None
    assert bpy.ops.ed.undo() == {"FINISHED"}
    assert _state() == before  # one step back: the scene as it was before the bake
    assert bpy.ops.ed.redo() == {"FINISHED"}
    assert _state() == baked
    assert json.loads(bpy.context.scene.affine_bake.last_stats)["resolution"] == [RES, RES]
    assert any(tmp_path.glob("*.exr")), "undo leaves the written files on disk"


def test_undo_after_a_preview_restores_the_original_material(scene, registered, tmp_path):
    _ready(tmp_path)
    assert bpy.ops.affine_bake.bake_texture(*AS_A_BUTTON) == {"FINISHED"}
    baked = _state()
    assert bpy.ops.affine_bake.preview(*AS_A_BUTTON) == {"FINISHED"}
    shown = _state()
    (name, slots), = shown["slots"].items()
    assert slots[0].endswith(preview.PREVIEW_SUFFIX) and shown["preview_keys"][name]
    assert bpy.ops.ed.undo() == {"FINISHED"}
    assert _state() == baked  # original material back, the preview copy gone, bake kept
    assert bpy.ops.ed.undo() == {"FINISHED"}
    assert _state()["images"] == [] and not _state()["last_stats"]


def test_undo_of_a_preview_toggle_off_shows_the_preview_again(scene, registered, tmp_path):
    _ready(tmp_path)
    bpy.ops.affine_bake.bake_texture(*AS_A_BUTTON)
    bpy.ops.affine_bake.preview(*AS_A_BUTTON)
    shown = _state()
    bpy.ops.affine_bake.preview(*AS_A_BUTTON)  # toggle: restore the original
    assert not any(_state()["preview_keys"].values())
    bpy.ops.ed.undo()
    assert _state() == shown
