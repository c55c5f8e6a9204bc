"""glTF export of a baked object through Blender's bundled exporter: the object with its baked
material (PNG textures embedded, a packed glTF ORM map as the metallicRoughness texture),
optionally with the scene camera; the scene is left as it was unless the bake was applied."""

from __future__ import annotations

import contextlib
from pathlib import Path

import bpy

from .apply import Applied, ApplyError, apply_bake

GLTF_SUFFIXES = (".glb", ".gltf")


class GltfExportError(Exception):
    """The export cannot be made; the message says why and what to do."""


def export_gltf(obj: bpy.types.Object, stats: dict, path: str | Path,
                camera: bpy.types.Object | None = None) -> Path:
    """Write `obj` with the bake of `stats` applied (from its PNG files) to `path` (.glb:
    one binary file, textures embedded; .gltf: JSON with embedded buffers and images).
    Written to a temporary name and renamed when complete."""
    path = gltf_file(path)
    refuse_udim(tuple(stats.get("udim_tiles") or (None,)))
    temp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    with _applied(obj, stats) as done, _selected([done.object] + ([camera] if camera else [])):
        result = bpy.ops.export_scene.gltf(
            filepath=str(temp), export_format="GLB" if path.suffix.lower() == ".glb"
            else "GLTF_EMBEDDED", use_selection=True, export_cameras=camera is not None,
            export_lights=False, export_apply=True, export_image_format="AUTO",
            export_materials="EXPORT", export_yup=True)
    if result != {"FINISHED"} or not temp.is_file():
        temp.unlink(missing_ok=True)
        raise GltfExportError(f"Blender's glTF exporter did not write {path}")
    temp.replace(path)
    return path


def gltf_file(path: str | Path) -> Path:
    """`path` resolved, GltfExportError unless it names a .glb or .gltf file."""
    path = Path(path).resolve()
    if path.suffix.lower() not in GLTF_SUFFIXES:
        raise GltfExportError(f"--export-gltf {path.name}: name a .glb or .gltf file")
    return path


def refuse_udim(tiles: tuple) -> None:
    """GltfExportError for a UDIM bake (`tiles` its tile numbers; (None,): one image)."""
    if tiles != (None,):
        raise GltfExportError(
            f"glTF has no UDIM tiles, and this bake is tiled ({', '.join(map(str, tiles))}): "
            "export the tiled textures as they are for an engine that reads UDIM, or move the "
            "UVs into tile 1001 (0 to 1) and bake again for glTF")


@contextlib.contextmanager
def _applied(obj: bpy.types.Object, stats: dict):
    """The baked material (from the PNG files) on `obj`'s slots for the export, then the
    slots, the original's fake-user flag and the data as they were."""
    original = bpy.data.materials.get(stats.get("material") or "")
    fake = original.use_fake_user if original is not None else False
    slots = [slot.material for slot in obj.material_slots]
    try:
        done: Applied = apply_bake(obj, stats, assign="SLOT", files="png")
    except ApplyError as exc:
        raise GltfExportError(str(exc)) from None
    try:
        yield done
    finally:
        for slot, material in zip(obj.material_slots, slots, strict=True):
            slot.material = material
        if original is not None:
            original.use_fake_user = fake
        _remove(done.material)


def _remove(material: bpy.types.Material) -> None:
    """The temporary material and the images only it used."""
    images = {n.image for n in material.node_tree.nodes
              if n.bl_idname == "ShaderNodeTexImage" and n.image is not None}
    bpy.data.materials.remove(material)
    for image in images:
        if image.users == 0:
            bpy.data.images.remove(image)


@contextlib.contextmanager
def _selected(objects: list):
    """Only `objects` selected (the exporter's use_selection), then the selection restored."""
    layer = bpy.context.view_layer
    before = [o for o in layer.objects if o.select_get()]
    for o in before:
        o.select_set(False)
    for o in objects:
        o.select_set(True)
    try:
        yield
    finally:
        for o in objects:
            o.select_set(False)
        for o in before:
            o.select_set(True)
