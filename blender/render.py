"""Camera renders that show a bake: EEVEE with the baked texture beside Cycles with the
procedural original, from the same camera, and their PSNR."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import bpy
import numpy as np

from . import preview


def render_to_array(scene: bpy.types.Scene, engine: str, samples: int) -> np.ndarray:
    """Render the scene camera with `engine` and return (H, W, 3) float32 display values."""
    scene.render.engine = engine
    if engine == "CYCLES":
        scene.cycles.samples = samples
        scene.cycles.use_denoising = False
        scene.cycles.device = "CPU"
    else:
        scene.eevee.taa_render_samples = samples
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "render.png")
        scene.render.image_settings.file_format = "PNG"
        scene.render.image_settings.color_depth = "8"
        scene.render.filepath = path
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(path)
        try:
            w, h = image.size
            pixels = np.empty(w * h * 4, dtype=np.float32)
            image.pixels.foreach_get(pixels)
        finally:
            bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)[..., :3]


def psnr(a: np.ndarray, b: np.ndarray) -> float:
    """Peak signal-to-noise ratio in dB of two display images in [0, 1]."""
    mse = float(np.mean((np.asarray(a, np.float64) - np.asarray(b, np.float64)) ** 2))
    return float("inf") if mse == 0 else 10.0 * np.log10(1.0 / mse)


def side_by_side(scene, obj, images: dict, out_path: Path, uv_map: str | None = None,
                 eevee_samples: int = 4, cycles_samples: int = 16) -> float:
    """Render EEVEE (baked) | Cycles (procedural) into one PNG at `out_path`; return PSNR.

    The scene is left as it was: engine, slot materials and the preview material restored.
    """
    if scene.camera is None:
        raise preview.PreviewError("The scene has no camera: add one for --preview")
    saved_engine = scene.render.engine
    saved_path = scene.render.filepath
    original = obj.active_material
    try:
        cycles = render_to_array(scene, "CYCLES", cycles_samples)
        # Closest: EEVEE's samples then point-sample the full-resolution texture, as Cycles'
        # do, and cost no more than Linear (Cubic is as faithful but 80x slower in software
        # GL on the demo's 4096² texture)
        preview.show_preview(obj, preview.make_preview_material(original, images, {}, uv_map,
                                                                interpolation="Closest"))
        eevee = render_to_array(scene, "BLENDER_EEVEE", eevee_samples)
    finally:
        if preview.has_preview_material(obj):
            preview.restore_original(obj)
        scene.render.engine = saved_engine
        scene.render.filepath = saved_path
    write_png_rgb(out_path, np.concatenate([eevee, cycles], axis=1))
    return psnr(eevee, cycles)


def write_png_rgb(path: Path, rgb: np.ndarray) -> None:
    """Save a (H, W, 3) display-space array as an 8-bit PNG through Blender, atomically."""
    h, w, _ = rgb.shape
    image = bpy.data.images.new("_affine_bake_side_by_side", w, h, alpha=False)
    try:
        rgba = np.concatenate([np.clip(rgb, 0, 1), np.ones((h, w, 1), np.float32)], axis=2)
        image.pixels.foreach_set(rgba.astype(np.float32).ravel())
        tmp = Path(path).with_name("." + Path(path).name + ".part.png")
        image.filepath_raw = str(tmp)
        image.file_format = "PNG"
        image.save()
        os.replace(tmp, path)
    finally:
        bpy.data.images.remove(image)
