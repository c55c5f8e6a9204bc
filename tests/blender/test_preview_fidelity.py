"""The EEVEE preview of a bake against Cycles rendering the applied baked material, judged by
their worst pixels inside the object (the silhouette's antialiasing differs by renderer):
the demo's wood vase, whose sharp rings EEVEE's mipmapped Linear lookup speckles."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.blender import demo_scene, preview, render
from affine_bake.blender.apply import apply_bake
from affine_bake.jobs.texture import BakeRequest, TextureBakeJob

pytestmark = [pytest.mark.bpy, pytest.mark.eevee, pytest.mark.cycles]
SIZE = 200


def _interior(scene, obj) -> np.ndarray:
    """Pixels fully inside the object, eroded by one pixel (a white emission's coverage)."""
    white = bpy.data.materials.new("CoverageWhite")
    white.use_nodes = True
    nt = white.node_tree
    nt.nodes.clear()
    em = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(em.outputs[0], nt.nodes.new("ShaderNodeOutputMaterial").inputs[0])
    saved = obj.material_slots[0].material
    obj.material_slots[0].material = white
    cov = render.render_to_array(scene, "CYCLES", 4)[..., 0] > 0.999
    obj.material_slots[0].material = saved
    inside = cov.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            inside &= np.roll(np.roll(cov, dy, 0), dx, 1)
    return inside


def test_eevee_preview_and_applied_material_match_cycles_inside_the_vase(tmp_path):
    obj = demo_scene.build_demo_scene()
    scene = bpy.context.scene
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    outcome = TextureBakeJob(BakeRequest(object_name=obj.name, resolution=1024,
                                         tolerance=1 / 32, out_dir=str(tmp_path))).run()
    assert outcome.error is None, outcome.error
    inside = _interior(scene, obj)
    original = obj.active_material
    apply_bake(obj, outcome.stats, outcome.images)
    cycles = render.render_to_array(scene, "CYCLES", 16)  # the applied material's "All" output
    eevee_applied = render.render_to_array(scene, "BLENDER_EEVEE", 4)  # its EEVEE output
    obj.material_slots[0].material = preview.make_preview_material(
        original, *outcome.preview_inputs())
    eevee = render.render_to_array(scene, "BLENDER_EEVEE", 4)
    obj.material_slots[0].material = preview.make_preview_material(  # the cause: mipmaps
        original, *outcome.preview_inputs(), interpolation="Linear")
    eevee_linear = render.render_to_array(scene, "BLENDER_EEVEE", 4)
    worst = {name: np.abs(image - cycles).max(axis=-1)[inside] for name, image in
             (("preview", eevee), ("applied", eevee_applied), ("Linear", eevee_linear))}
    render.write_png_rgb(tmp_path / "difference.png",
                         np.repeat(np.clip(np.abs(eevee - cycles).max(axis=-1) * 4, 0, 1)[
                             ..., None], 3, axis=-1))
    print(f"inside {inside.sum()} px: " + "; ".join(
        f"{name} max {d.max():.3f} p99.9 {np.percentile(d, 99.9):.3f}"
        for name, d in worst.items()))
    assert inside.sum() > 0.05 * SIZE * SIZE  # the vase, less its silhouette
    for name in ("preview", "applied"):
        d = worst[name]
        assert d.max() <= 0.05 and np.percentile(d, 99.9) <= 0.02, name
    assert worst["Linear"].max() > 2 * worst["applied"].max()  # what the EEVEE output mends
