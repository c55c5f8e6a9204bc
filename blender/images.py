"""Blender image datablocks from bake results: the only bake module that imports bpy."""

from __future__ import annotations

from pathlib import Path

import bpy
import numpy as np

from ..bake.job import BakeResult
from ..shader_nodes.udim import TOKEN


def udim_files(path: str) -> list[Path]:
    """The files a baked path names: itself if it exists, or every tile of a <UDIM> set."""
    pattern = Path(path)
    if TOKEN not in pattern.name:
        return [pattern] if pattern.is_file() else []
    head, _, tail = pattern.name.partition(TOKEN)
    return sorted(pattern.parent.glob(f"{head}[0-9][0-9][0-9][0-9]{tail}"))


def load_image(path: str) -> bpy.types.Image:
    """A baked file as an image datablock (an existing one of that file reused); a path
    with Blender's <UDIM> token loads every tile of the set as one tiled image."""
    if TOKEN not in str(path):
        return bpy.data.images.load(str(path), check_existing=True)
    pattern = Path(path).resolve()
    existing = next((i for i in bpy.data.images if i.source == "TILED"
                     and Path(bpy.path.abspath(i.filepath)).resolve() == pattern), None)
    if existing is not None:
        return existing
    tiles = udim_files(path)
    if not tiles:
        raise RuntimeError(f"no tile of {path} exists")
    image = bpy.data.images.load(str(tiles[0]))
    image.source = "TILED"  # Blender finds the other tiles and tokenises the path
    return image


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
