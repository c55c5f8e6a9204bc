"""Blender image datablocks from bake results: the only bake module that imports bpy."""

from __future__ import annotations

import bpy
import numpy as np

from ..bake.job import BakeResult


def rgba(result: BakeResult, alpha: str = "coverage") -> np.ndarray:
    """(H, W, 4) float32 pixels, row 0 at the bottom; alpha = coverage or 1 ("opaque").

    Filled in place (no float64 full-size temporaries: 8192² RGBA is 1 GiB as float32).
    """
    v = result.value
    out = np.empty(v.shape[:2] + (4,), np.float32)
    out[..., :3] = v if v.shape[2] == 3 else v[..., :1]
    out[..., 3] = result.coverage if alpha == "coverage" else 1.0
    return out


def create_image(result: BakeResult, name: str, alpha: str = "opaque",
                 replace: bool = True) -> bpy.types.Image:
    """A float image holding the baked texture (Non-Color for data maps).

    With ``replace`` an existing image of that name and size is reused.
    """
    w, h = result.resolution
    image = bpy.data.images.get(name) if replace else None
    if image is None or tuple(image.size) != (w, h) or not image.is_float:
        if image is not None:
            bpy.data.images.remove(image)
        image = bpy.data.images.new(name, w, h, alpha=True, float_buffer=True)
    srgb = result.stats.get("colorspace") == "srgb"
    image.colorspace_settings.name = "Linear Rec.709" if srgb else "Non-Color"
    image.pixels.foreach_set(rgba(result, alpha).reshape(-1))
    image.update()
    return image
