"""register()/unregister() add and remove everything, cleanly, twice in a row."""

from __future__ import annotations

import bpy
import pytest

import affine_bake

pytestmark = pytest.mark.bpy

OPERATORS = ("bake_texture", "preview")
PANELS = ("VIEW3D_PT_affine_bake", "NODE_PT_affine_bake")


def _present() -> dict:
    return {
        "operators": [hasattr(bpy.types, f"AFFINE_BAKE_OT_{name}") for name in OPERATORS],
        "panels": [hasattr(bpy.types, name) for name in PANELS],
        "settings": hasattr(bpy.types.Scene, "affine_bake"),
        "cli": affine_bake.cli._cli_handle is not None,
    }


def test_register_unregister_twice_in_a_row(scene):
    for _ in range(2):
        affine_bake.register()
        state = _present()
        assert all(state["operators"]) and all(state["panels"])
        assert state["settings"] and state["cli"]
        assert bpy.context.scene.affine_bake.tolerance == 1.0 / 256.0
        affine_bake.unregister()
        state = _present()
        assert not any(state["operators"]) and not any(state["panels"])
        assert not state["settings"] and not state["cli"]
    affine_bake.unregister()  # a second unregister is harmless
