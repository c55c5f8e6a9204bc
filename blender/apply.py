"""Create the baked material: a new material in which the baked maps feed a Principled BSDF
(an Emission for an emit bake), assigned to the slots that held the original material, on
the object itself or on a duplicate of it. The original material is never modified."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import bpy

from .images import load_image, udim_files
from .preview import (
    APPLIED_INTERPOLATION,
    directx_normal,
    inputs_from_stats,
    make_preview_material,
    packed_inputs,
)

BAKED_SUFFIX = " (baked)"
ASSIGN = ("SLOT", "DUPLICATE")


class ApplyError(Exception):
    """The baked material cannot be made; the message says why and what to do."""


@dataclass
class Applied:
    """What apply_bake made: the material, the object it is on, the slots it fills."""

    material: bpy.types.Material
    object: bpy.types.Object
    slots: list[int]
    duplicate: bool


def apply_bake(obj: bpy.types.Object, stats: dict, images: dict | None = None,
               assign: str = "SLOT", files: str = "texture") -> Applied:
    """The bake whose `stats` (a job's outcome stats) are given, as a new material on `obj`
    (assign "SLOT") or on a duplicate of `obj` with its own mesh ("DUPLICATE"). `images`:
    the job's image datablocks by map stem (else the maps' files are loaded); `files`:
    which of a map's files to load, "texture" (the float EXR) or "png" (what a glTF
    embeds)."""
    if assign not in ASSIGN:
        raise ApplyError(f"assign must be one of {', '.join(ASSIGN)}, not {assign!r}")
    original = bpy.data.materials.get(stats.get("material") or "")
    if original is None:
        raise ApplyError(f"The baked material {stats.get('material')!r} is not in this file: "
                         "bake again")
    if not any(slot.material == original for slot in obj.material_slots):
        raise ApplyError(f'"{obj.name}" has no slot with material "{original.name}": select '
                         "the object that was baked")
    if files == "png":
        images = None  # the job's datablocks are the EXRs
    baked, constants = inputs_from_stats(stats, lambda stem, figures: _image(
        (images or {}).get(stem), figures, files))
    if not baked and not constants:
        raise ApplyError("Bake first: the last bake wrote no texture to apply")
    material = make_preview_material(
        original, baked, constants, stats.get("uv_map"), name=original.name + BAKED_SUFFIX,
        packed=packed_inputs(stats, _data_image), directx=directx_normal(stats),
        interpolation=APPLIED_INTERPOLATION)
    target = _duplicate(obj) if assign == "DUPLICATE" else obj
    slots = [i for i, slot in enumerate(target.material_slots) if slot.material == original]
    for i in slots:
        target.material_slots[i].material = material
    if original.users == 0:  # kept, so that saving the file does not drop it
        original.use_fake_user = True
    return Applied(material, target, slots, assign == "DUPLICATE")


def _image(image, figures: dict, files: str):
    """A map's image: the job's datablock, else its `files` file loaded (None: no file)."""
    if image is not None:
        return image
    path = (figures.get("files") or {}).get(files)
    return _data_image(path, colour=figures.get("colorspace") == "srgb") if path else None


def _data_image(path: str, colour: bool = False) -> bpy.types.Image:
    """A baked file as an image: data maps Non-Color; a colour PNG is sRGB-encoded, a colour
    EXR linear (Blender's defaults for them)."""
    if not udim_files(path):
        raise ApplyError(f"The baked texture {path} is missing: bake again")
    image = load_image(path)
    if not colour:
        image.colorspace_settings.name = "Non-Color"
    return image


def _duplicate(obj: bpy.types.Object) -> bpy.types.Object:
    """A copy of `obj` with a copy of its mesh (slots on the mesh would otherwise be shared),
    in the same collections."""
    copy = obj.copy()
    copy.data = obj.data.copy()
    copy.name = obj.name + BAKED_SUFFIX
    for collection in obj.users_collection:
        collection.objects.link(copy)
    return copy


def saved_blend_path(blend: str, overwrite: bool) -> Path:
    """Where the file with the baked material goes: beside `blend` as NAME_baked.blend, or
    `blend` itself when `overwrite`; ApplyError when that file exists and may not be
    replaced."""
    if not blend:
        raise ApplyError("--apply saves the .blend with the baked material: save the file "
                         "first (it has no path)")
    path = Path(blend).resolve()
    if overwrite:
        return path
    out = path.with_name(f"{path.stem}_baked.blend")
    if out.exists():
        raise ApplyError(f"{out} exists; pass --overwrite to save the baked material into "
                         f"{path.name} itself, or move {out.name} away")
    return out


def save_blend(path: Path) -> None:
    """Save the open file to `path` (the open file's own path stays unchanged unless it is
    `path`)."""
    same = bpy.data.filepath and Path(bpy.data.filepath).resolve() == path
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=not same, check_existing=False)
