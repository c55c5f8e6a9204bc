"""EEVEE preview of a light field on its mesh: as the camera moves across the camera plane,
the mesh shows the baked view nearest to it, or a bilinear blend of the four nearest; or
it shows one view the user picks (s, t), whatever the camera does.

A copy of the material reads a packed atlas of the views through four Image Texture nodes
blended by three Mix nodes; the tile and factors follow the scene camera by drivers
("CAMERA"), the viewport by shader nodes ("VIEW"), or are set to the scene's picked view
(`lf_preview_s`, `lf_preview_t`; "PICK", `pick_view` on every change). The node setup:
docs/lightfield.md, "EEVEE preview: node setup".
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..lightfield.camera_plane import CameraGrid

LF_PREVIEW_SUFFIX = " light field (Affine Bake preview)"  # ends with preview.PREVIEW_SUFFIX
ATLAS_PREFIX = "LF atlas "
FOLLOW = ("CAMERA", "VIEW", "PICK")
BLEND = ("BLEND", "NEAREST")
CORNERS = ((0, 0), (1, 0), (0, 1), (1, 1))


class LightFieldPreviewError(Exception):
    """The preview cannot be made; the message says why and what to do."""


def atlas_pixels(values: np.ndarray, num_x: int, num_y: int,
                 coverage: np.ndarray | None = None) -> np.ndarray:
    """(views, R, R, ≥3) row 0 at v = 0 → (ny (R + 2), nx (R + 2), 4) RGBA, row 0 at the
    bottom (Blender's pixel order), view s + t nx at column s, row t, edge-padded."""
    views, res = values.shape[0], values.shape[1]
    if views != num_x * num_y:
        raise LightFieldPreviewError(f"{views} views do not fill a {num_x}x{num_y} grid")
    tile = res + 2
    out = np.zeros((num_y * tile, num_x * tile, 4), dtype=np.float32)
    alpha = (np.ones((res, res)) if coverage is None else coverage).astype(np.float32)
    for view in range(views):
        t, s = divmod(view, num_x)
        rgba = np.concatenate([np.nan_to_num(values[view][..., :3]), alpha[..., None]], axis=-1)
        out[t * tile:(t + 1) * tile, s * tile:(s + 1) * tile] = np.pad(
            rgba, ((1, 1), (1, 1), (0, 0)), mode="edge")
    return out


def plane_coordinates(grid: CameraGrid) -> tuple[tuple, tuple]:
    """S = a_s·C + b_s, T = a_t·C + b_t: the continuous grid coordinates of a point C
    projected onto the camera plane ((a_s, b_s), (a_t, b_t))."""
    c0, ks, kt = grid.affine_position()
    a_s = ks / float(ks @ ks)
    a_t = kt / float(kt @ kt)
    return (tuple(float(x) for x in a_s), -float(a_s @ c0)), \
        (tuple(float(x) for x in a_t), -float(a_t @ c0))


def driver_expressions(grid: CameraGrid, blend: str = "BLEND") -> dict[str, str]:
    """Simple driver expressions in the camera position x, y, z: {"s0", "t0", "fs", "ft"}."""
    out = {}
    for key, (a, b), n in (("s", plane_coordinates(grid)[0], grid.num_x),
                           ("t", plane_coordinates(grid)[1], grid.num_y)):
        coord = (f"clamp({a[0]!r}*x + {a[1]!r}*y + {a[2]!r}*z + {b!r}, 0.0, "
                 f"{float(n - 1)!r})")
        if blend == "NEAREST" or n == 1:
            out[key + "0"] = f"floor({coord} + 0.5)" if n > 1 else "0.0"
            out["f" + key] = "0.0"
        else:
            low = f"min(floor({coord}), {float(n - 2)!r})"
            out[key + "0"] = low
            out["f" + key] = f"{coord} - {low}"
    return out


def make_light_field_preview(original, values: np.ndarray, grid: CameraGrid, scene,
                             coverage: np.ndarray | None = None, follow: str = "CAMERA",
                             blend: str = "BLEND", uv_map: str | None = None):
    """A copy of `original` whose surface shows the light field `values` (views, R, R, 3)
    of `grid`, following the scene camera (drivers), the view (nodes) or showing the
    scene's picked view."""
    import bpy

    if follow not in FOLLOW or blend not in BLEND:
        raise LightFieldPreviewError(f"follow must be one of {FOLLOW} and blend one of {BLEND}")
    res = values.shape[1]
    base = original.name if original else "Light field"
    mat = original.copy() if original else bpy.data.materials.new(base)
    mat.name = base + LF_PREVIEW_SUFFIX
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    if nt.animation_data:
        nt.animation_data_clear()
    nt.nodes.clear()
    pix = atlas_pixels(values, grid.num_x, grid.num_y, coverage)
    img = bpy.data.images.new(ATLAS_PREFIX + base, pix.shape[1], pix.shape[0],
                              float_buffer=True, alpha=True)
    img.pixels.foreach_set(pix.ravel())
    img.update()
    img.pack()
    img["affine_bake_lf_atlas"] = True

    out = nt.nodes.new("ShaderNodeOutputMaterial")
    emission = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(emission.outputs["Emission"], out.inputs["Surface"])
    uv = nt.nodes.new("ShaderNodeUVMap")
    if uv_map:
        uv.uv_map = uv_map
    n = np.array([grid.num_x, grid.num_y], dtype=np.float64)
    inner = nt.nodes.new("ShaderNodeVectorMath")  # uv · R/(n (R + 2)) + 1/(n (R + 2))
    inner.operation = "MULTIPLY_ADD"
    inner.inputs[1].default_value = (*(res / (n * (res + 2))), 0.0)
    inner.inputs[2].default_value = (*(1.0 / (n * (res + 2))), 0.0)
    nt.links.new(uv.outputs["UV"], inner.inputs[0])
    tile = nt.nodes.new("ShaderNodeCombineXYZ")
    tile.name = tile.label = "LF Tile"
    samples = []
    for ds, dt in CORNERS:
        shifted = nt.nodes.new("ShaderNodeVectorMath")
        shifted.operation = "ADD"
        shifted.inputs[1].default_value = (float(ds), float(dt), 0.0)
        nt.links.new(tile.outputs[0], shifted.inputs[0])
        place = nt.nodes.new("ShaderNodeVectorMath")  # tile · (1/n) + inner
        place.operation = "MULTIPLY_ADD"
        place.inputs[1].default_value = (*(1.0 / n), 0.0)
        nt.links.new(shifted.outputs[0], place.inputs[0])
        nt.links.new(inner.outputs[0], place.inputs[2])
        tex = nt.nodes.new("ShaderNodeTexImage")
        tex.name = tex.label = f"LF View +{ds}+{dt}"
        tex.image, tex.interpolation, tex.extension = img, "Linear", "EXTEND"
        nt.links.new(place.outputs[0], tex.inputs["Vector"])
        samples.append(tex)
    mixes = {}
    for name, a, b in (("LF Mix s0", samples[0], samples[1]), ("LF Mix s1", samples[2],
                                                               samples[3])):
        mix = nt.nodes.new("ShaderNodeMix")
        mix.data_type, mix.name, mix.label = "RGBA", name, name
        nt.links.new(a.outputs["Color"], _socket(mix.inputs, "A_Color"))
        nt.links.new(b.outputs["Color"], _socket(mix.inputs, "B_Color"))
        mixes[name] = mix
    mix_t = nt.nodes.new("ShaderNodeMix")
    mix_t.data_type, mix_t.name, mix_t.label = "RGBA", "LF Mix t", "LF Mix t"
    for name, socket in (("LF Mix s0", "A_Color"), ("LF Mix s1", "B_Color")):
        nt.links.new(_socket(mixes[name].outputs, "Result_Color"), _socket(mix_t.inputs, socket))
    nt.links.new(_socket(mix_t.outputs, "Result_Color"), emission.inputs["Color"])
    targets = {"s0": (tile.inputs["X"], "default_value"),
               "t0": (tile.inputs["Y"], "default_value"),
               "fs": [(mix_factor(mixes["LF Mix s0"]), "default_value"),
                      (mix_factor(mixes["LF Mix s1"]), "default_value")],
               "ft": (mix_factor(mix_t), "default_value")}
    if follow == "CAMERA":
        _add_drivers(scene, targets, driver_expressions(grid, blend))
    elif follow == "VIEW":
        _add_view_nodes(nt, grid, blend, targets)
    else:  # PICK: no blend; the tile is set by pick_view
        for socket, prop in [*targets["fs"], targets["ft"]]:
            setattr(socket, prop, 0.0)
    _arrange(nt)
    mat["affine_bake_lf_preview"] = json.dumps({"follow": follow, "blend": blend,
                                                "atlas": img.name, "num_x": grid.num_x,
                                                "num_y": grid.num_y})
    if follow == "PICK":
        pick_view(scene)
    return mat


def _socket(sockets, identifier: str):
    return next(s for s in sockets if s.identifier == identifier)


def mix_factor(mix_node):
    """The float Factor input of a Mix (Color) node (what the drivers drive)."""
    return _socket(mix_node.inputs, "Factor_Float")


def _add_drivers(scene, targets: dict, expressions: dict) -> None:
    for key, expr in expressions.items():
        for socket, prop in (targets[key] if isinstance(targets[key], list) else [targets[key]]):
            driver = socket.driver_add(prop).driver
            driver.type = "SCRIPTED"
            for name, axis in (("x", 0), ("y", 1), ("z", 2)):
                var = driver.variables.new()
                var.name, var.type = name, "SINGLE_PROP"
                var.targets[0].id_type = "SCENE"
                var.targets[0].id = scene
                var.targets[0].data_path = f"camera.matrix_world[3][{axis}]"
            driver.expression = expr


def pick_view(scene) -> None:
    """Point every "PICK" preview at the scene's picked view (`lf_preview_s`, `lf_preview_t`,
    clamped to its grid): the S and T settings' update callback."""
    import bpy

    settings = scene.affine_bake
    for mat in bpy.data.materials:
        info = json.loads(mat.get("affine_bake_lf_preview", "{}"))
        if info.get("follow") != "PICK" or mat.node_tree is None:
            continue
        tile = mat.node_tree.nodes.get("LF Tile")
        if tile is not None:
            tile.inputs["X"].default_value = float(min(settings.lf_preview_s, info["num_x"] - 1))
            tile.inputs["Y"].default_value = float(min(settings.lf_preview_t, info["num_y"] - 1))


def _math(nt, op: str, a, b=None, c=None):
    node = nt.nodes.new("ShaderNodeMath")
    node.operation = op
    for i, x in enumerate((a, b, c)):
        if x is None:
            continue
        if isinstance(x, (int, float)):
            node.inputs[i].default_value = float(x)
        else:
            nt.links.new(x, node.inputs[i])
    return node.outputs[0]


def _add_view_nodes(nt, grid: CameraGrid, blend: str, targets: dict) -> None:
    """(s0, t0, fs, ft) from the camera position Position + Incoming · View Distance."""
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    cam = nt.nodes.new("ShaderNodeCameraData")
    cpos = nt.nodes.new("ShaderNodeVectorMath")
    cpos.operation = "MULTIPLY_ADD"
    nt.links.new(geo.outputs["Incoming"], cpos.inputs[0])
    nt.links.new(cam.outputs["View Distance"], cpos.inputs[1])
    nt.links.new(geo.outputs["Position"], cpos.inputs[2])
    for key, (a, b), n in (("s", plane_coordinates(grid)[0], grid.num_x),
                           ("t", plane_coordinates(grid)[1], grid.num_y)):
        dot = nt.nodes.new("ShaderNodeVectorMath")
        dot.operation = "DOT_PRODUCT"
        nt.links.new(cpos.outputs[0], dot.inputs[0])
        dot.inputs[1].default_value = a
        coord = _math(nt, "MINIMUM", _math(nt, "MAXIMUM", _math(nt, "ADD", dot.outputs["Value"],
                                                                 b), 0.0), float(n - 1))
        if blend == "NEAREST" or n == 1:
            low = _math(nt, "FLOOR", _math(nt, "ADD", coord, 0.5 if n > 1 else 0.0))
            frac = None
        else:
            low = _math(nt, "MINIMUM", _math(nt, "FLOOR", coord), float(n - 2))
            frac = _math(nt, "SUBTRACT", coord, low)
        socket, _ = targets[key + "0"]
        nt.links.new(low, socket)
        if frac is not None:
            for socket, _ in (targets["f" + key] if isinstance(targets["f" + key], list)
                              else [targets["f" + key]]):
                nt.links.new(frac, socket)


def _arrange(nt) -> None:
    """A readable left-to-right layout (depth from the output)."""
    depth = {}
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")

    def visit(node, d):
        if depth.get(node.name, -1) >= d:
            return
        depth[node.name] = d
        for sock in node.inputs:
            for link in sock.links:
                visit(link.from_node, d + 1)

    visit(out, 0)
    rows: dict[int, int] = {}
    for node in nt.nodes:
        d = depth.get(node.name, 0)
        node.location = (-220.0 * d, -160.0 * rows.get(d, 0))
        rows[d] = rows.get(d, 0) + 1


def is_light_field_preview(material) -> bool:
    return material is not None and "affine_bake_lf_preview" in material.keys()


def showing(obj) -> bool:
    return any(is_light_field_preview(s.material) for s in obj.material_slots)


def show(scene, obj, values: np.ndarray, grid: CameraGrid, coverage=None,
         follow: str = "CAMERA", blend: str = "BLEND", uv_map: str | None = None):
    """Assign the preview to every slot of `obj` (restoring any preview shown first)."""
    from . import preview

    if preview.has_preview_material(obj):
        restore(obj)
    mat = make_light_field_preview(obj.active_material, values, grid, scene, coverage,
                                   follow, blend, uv_map)
    for i, slot in enumerate(obj.material_slots):  # ID properties keep the originals
        if slot.material is not None:              # alive (a user) while unassigned
            mat[f"affine_bake_original_{i}"] = slot.material
    preview.show_preview(obj, mat)
    return mat


def restore(obj) -> None:
    """Put back the original materials; drop the preview material and its atlas."""
    import bpy

    from . import preview

    atlases = {json.loads(s.material["affine_bake_lf_preview"]).get("atlas")
               for s in obj.material_slots if is_light_field_preview(s.material)}
    preview.restore_original(obj)
    for name in atlases:
        img = bpy.data.images.get(name) if name else None
        if img is not None and img.users == 0:
            bpy.data.images.remove(img)


def toggle(scene, obj) -> str:
    """Show the last light field (scene.affine_bake.lf_last_stats) on `obj`, or restore."""
    from . import preview

    if preview.has_preview_material(obj):
        restore(obj)
        return f'Restored the original material on "{obj.name}"'
    settings = scene.affine_bake
    stats = json.loads(settings.lf_last_stats or "{}")
    path = (stats.get("files") or {}).get("texture")
    if not path:
        raise LightFieldPreviewError("Bake a light field with textures first: there is no "
                                     "light-field texture to preview")
    if not Path(path).is_file():
        raise LightFieldPreviewError(f"The light-field texture {path} is missing: bake again")
    values, coverage = load_views(path, stats["views"])
    grid = CameraGrid.from_dict(stats["grid"])
    show(scene, obj, values, grid, coverage, settings.lf_preview_follow,
         settings.lf_preview_blend, stats.get("uv_map"))
    preview.set_material_preview_shading()
    how = {"CAMERA": "follows the scene camera", "VIEW": "follows the view",
           "PICK": "shows the picked view"}[settings.lf_preview_follow]
    return f'Previewing the light field on "{obj.name}" ({how})'


def load_views(path: str, views: int) -> tuple[np.ndarray, np.ndarray]:
    """The multi-part EXR → values (views, R, R, 3), coverage (R, R)."""
    from ..lightfield.outputs import part_name, read_exr_views

    try:
        parts = read_exr_views(Path(path))
    except Exception as exc:  # OpenEXR errors are plain RuntimeErrors
        raise LightFieldPreviewError(f"Cannot read the light-field texture {path}: {exc}") \
            from None
    missing = [part_name(v) for v in range(views) if part_name(v) not in parts]
    if missing:
        raise LightFieldPreviewError(f"{path} has no part {missing[0]}: bake again")
    stack = np.stack([parts[part_name(v)] for v in range(views)]).astype(np.float32)
    return stack[..., :3], stack[0, ..., 3] > 0.5
