"""EEVEE preview of a bake on its mesh: a copy of the material with the baked maps wired in.

The original material is never modified: the preview material is a new datablock, the
object's slot assignments are remembered on the object and restored by the toggle.
"""

from __future__ import annotations

import json

import bpy

from .images import load_image
from .materials import new_node_material

PREVIEW_KEY = "affine_bake_preview"  # object custom property: original slot materials
PREVIEW_SUFFIX = " (Affine Bake preview)"
# EEVEE reads a Linear image through mipmaps and anisotropic filtering whose level comes
# from screen-space UV derivatives; where they jump (the faces of a coarse, stretched mesh)
# it averages a wide footprint and speckles sharp texture detail (docs/baking.md). Its
# Cubic lookup reads the full-resolution image, as Cycles does, so the preview uses it.
PREVIEW_INTERPOLATION = "Cubic"
# The applied material: a Material Output for EEVEE (which takes it over an "All" one) read
# Cubic, and the active "All" one read Linear, which Cycles renders texel for texel and the
# glTF exporter (which reads only an active "All" output) exports.
APPLIED_INTERPOLATION = {"EEVEE": PREVIEW_INTERPOLATION, "ALL": "Linear"}


class PreviewError(Exception):
    """The preview cannot be made; the message says why and what to do."""


def has_preview_material(obj: bpy.types.Object) -> bool:
    return PREVIEW_KEY in obj.keys()


def toggle_preview(scene: bpy.types.Scene, obj: bpy.types.Object) -> str:
    """Show the last bake on `obj`, or restore the original materials if it is showing."""
    if has_preview_material(obj):
        restore_original(obj)
        return f'Restored the original material on "{obj.name}"'
    stats = json.loads(scene.affine_bake.last_stats or "{}")
    images, constants = inputs_from_stats(
        stats, lambda stem, figures: _load_image(figures["files"]["texture"])
        if figures.get("files", {}).get("texture") else None)
    if not images and not constants:
        raise PreviewError("Bake first: the last bake wrote no texture to preview")
    material = obj.active_material
    show_preview(obj, make_preview_material(material, images, constants, stats.get("uv_map"),
                                            directx=directx_normal(stats)))
    set_material_preview_shading()
    return f'Previewing the bake of "{material.name}" on "{obj.name}"'


def inputs_from_stats(stats: dict, image_for) -> tuple[dict, dict]:
    """(images, constants) of a bake's stats keyed as make_preview_material wants: "emit"
    for an emission bake, else the Principled input name. `image_for(stem, figures)`
    gives a map's image datablock (or None)."""
    images, constants = {}, {}
    for stem, figures in (stats.get("maps") or {"emit": stats}).items():
        key = _input_key(figures.get("target") or "emit")
        if "constant" in figures:
            constants[key] = figures["constant"]
        elif (image := image_for(stem, figures)) is not None:
            images[key] = image
    return images, constants


def _input_key(target: str) -> str:
    """A map's key in make_preview_material: "emit", or the input of "Node:Input[@...]"."""
    return "emit" if target == "emit" else target.split(":", 1)[-1].split("@", 1)[0]


def _load_image(path: str) -> bpy.types.Image:
    try:
        return load_image(path)
    except RuntimeError as exc:
        raise PreviewError(f"Cannot load the baked texture {path}: {exc}") from None


def make_preview_material(original, images: dict, constants: dict, uv_map: str | None = None,
                          *, name: str | None = None, packed: dict | None = None,
                          directx: bool = False,
                          interpolation: str | dict[str, str] = PREVIEW_INTERPOLATION):
    """A new material: Emission from the emit map, or a Principled BSDF fed by pbr maps,
    displaced (as bump, what EEVEE shows) by a baked height or displacement map. The
    original's unlinked Principled inputs keep their values; `packed` {input: (image,
    channel, invert)} feeds inputs from a packed map's channels through Separate Color
    (instead of their own maps); `directx`: the normal map has green down, flipped back for
    the Normal Map node. `interpolation`: the image nodes' (PREVIEW_INTERPOLATION, below),
    or {output target: interpolation}: one Material Output per target (EEVEE, CYCLES,
    ALL), each fed by its own image nodes; the last is the active one."""
    mat, nt, out = new_node_material(name or (original.name if original else "Bake")
                                     + PREVIEW_SUFFIX)
    per_engine = interpolation if isinstance(interpolation, dict) else {"ALL": interpolation}
    for index, (target, interp) in enumerate(per_engine.items()):
        if index:
            out = nt.nodes.new("ShaderNodeOutputMaterial")
            out.location = (0.0, -400.0 * index)
        out.target = target
        _shade(nt, out, original, images, constants, uv_map, packed or {}, directx, interp)
    out.is_active_output = True
    return mat


def _shade(nt, out, original, images, constants, uv_map, packed: dict, directx: bool,
           interpolation: str) -> None:
    """make_preview_material's nodes into Material Output `out`."""
    uv = nt.nodes.new("ShaderNodeUVMap")
    if uv_map:
        uv.uv_map = uv_map
    if "emit" in images or "emit" in constants:
        shader = nt.nodes.new("ShaderNodeEmission")
        _feed(nt, uv, shader.inputs["Color"], images.get("emit"), constants.get("emit"),
              interpolation)
        nt.links.new(shader.outputs["Emission"], out.inputs["Surface"])
        return
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    _copy_unlinked_inputs(original, bsdf)
    for key in set(images) | set(constants):
        socket = bsdf.inputs.get(key)
        if socket is None or key in packed:
            continue
        if key == "Normal":
            nmap = nt.nodes.new("ShaderNodeNormalMap")
            if uv_map:
                nmap.uv_map = uv_map
            _feed(nt, uv, nmap.inputs["Color"], images.get(key), constants.get(key),
                  interpolation)
            if directx and key in images:
                _flip_green(nt, nmap.inputs["Color"])
            nt.links.new(nmap.outputs["Normal"], socket)
        else:
            _feed(nt, uv, socket, images.get(key), constants.get(key), interpolation)
    _feed_packed(nt, uv, bsdf, packed, interpolation)
    _wire_displacement(nt, uv, out, original, images, constants, interpolation)


def _copy_unlinked_inputs(original, bsdf) -> None:
    """The values of the original Principled BSDF's unlinked inputs (a baked map or constant
    replaces the linked ones)."""
    tree = original.node_tree if original is not None else None
    source = next((n for n in tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None) \
        if tree is not None else None
    if source is None:
        return
    for sock in source.inputs:
        target = bsdf.inputs.get(sock.name)
        if target is not None and not sock.is_linked and hasattr(sock, "default_value"):
            target.default_value = sock.default_value
    for prop in ("distribution", "subsurface_method"):
        setattr(bsdf, prop, getattr(source, prop))


def _feed_packed(nt, uv, bsdf, packed: dict, interpolation: str) -> None:
    """Each input in `packed` from its channel of the packed image (1 - it when inverted)."""
    splits: dict = {}
    for key, (image, channel, invert) in packed.items():
        if image.name not in splits:
            tex = _image_node(nt, image, interpolation)
            nt.links.new(uv.outputs["UV"], tex.inputs["Vector"])
            sep = nt.nodes.new("ShaderNodeSeparateColor")
            nt.links.new(tex.outputs["Color"], sep.inputs["Color"])
            splits[image.name] = (tex, sep)
        tex, sep = splits[image.name]
        out = tex.outputs["Alpha"] if channel == 3 else sep.outputs[channel]
        nt.links.new(_one_minus(nt, out) if invert else out, bsdf.inputs[key])


def _one_minus(nt, socket):
    """The output of a Math node computing 1 - `socket`."""
    node = nt.nodes.new("ShaderNodeMath")
    node.operation = "SUBTRACT"
    node.inputs[0].default_value = 1.0
    nt.links.new(socket, node.inputs[1])
    return node.outputs["Value"]


def _flip_green(nt, socket) -> None:
    """Insert G -> 1 - G before `socket` (a DirectX normal map into the Normal Map node)."""
    link = socket.links[0]
    sep = nt.nodes.new("ShaderNodeSeparateColor")
    comb = nt.nodes.new("ShaderNodeCombineColor")
    nt.links.new(link.from_socket, sep.inputs["Color"])
    nt.links.new(sep.outputs[0], comb.inputs[0])
    nt.links.new(_one_minus(nt, sep.outputs[1]), comb.inputs[1])
    nt.links.new(sep.outputs[2], comb.inputs[2])
    nt.links.new(comb.outputs["Color"], socket)


def packed_inputs(stats: dict, load) -> dict:
    """{Principled input: (image, channel, invert)} for the packed map of a PBR bake's
    stats: the channels whose source is a baked map; `load(path)` gives its image."""
    from ..bake.packing import parse_packing

    packed = stats.get("packed")
    if not packed:
        return {}
    maps = stats.get("maps") or {}
    image = load(packed["files"]["image"])
    out = {}
    for channel, src in enumerate(parse_packing(packed["packing"])):
        figures = maps.get(src.name) if src.name else None
        if figures is None or "constant" in figures:
            continue
        out[_input_key(figures.get("target", ""))] = (image, channel, src.invert)
    return out


def directx_normal(stats: dict) -> bool:
    """Whether a bake's normal map has green down (DirectX)."""
    from ..shader_nodes.nodes.bump import split_tangent_target

    target = ((stats.get("maps") or {}).get("normal") or {}).get("target", "")
    return split_tangent_target(target)[1] == "directx"


def _wire_displacement(nt, uv, out, original, images: dict, constants: dict,
                       interpolation: str) -> None:
    """A baked "Height" (the Displacement node's input) through a Displacement node with the
    original's Midlevel and Scale, or a baked world-space "Displacement" vector through a
    Vector Displacement node, into the Material Output's Displacement."""
    if "Height" in images or "Height" in constants:
        node = nt.nodes.new("ShaderNodeDisplacement")
        source = _original_displacement_node(original)
        for name in ("Midlevel", "Scale"):
            if source is not None and not source.inputs[name].is_linked:
                node.inputs[name].default_value = source.inputs[name].default_value
        _feed(nt, uv, node.inputs["Height"], images.get("Height"), constants.get("Height"),
              interpolation)
    elif "Displacement" in images or "Displacement" in constants:
        node = nt.nodes.new("ShaderNodeVectorDisplacement")
        node.space = "WORLD"
        node.inputs["Midlevel"].default_value = 0.0
        _feed(nt, uv, node.inputs["Vector"], images.get("Displacement"),
              constants.get("Displacement"), interpolation)
    else:
        return
    nt.links.new(node.outputs["Displacement"], out.inputs["Displacement"])


def _original_displacement_node(original):
    """The Displacement node feeding the original's Material Output, if any."""
    from ..shader_nodes.translate import active_output

    out = active_output(original.node_tree) if original is not None and original.node_tree else None
    socket = out.inputs.get("Displacement") if out is not None else None
    if socket is None or not socket.is_linked:
        return None
    node = socket.links[0].from_node
    return node if node.bl_idname == "ShaderNodeDisplacement" else None


def _image_node(nt, image, interpolation: str):
    """An Image Texture node reading `image`, clamped at the UV square's edges (Repeat would
    blend the opposite edge into the border texels)."""
    tex = nt.nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation, tex.extension = image, interpolation, "EXTEND"
    return tex


def _feed(nt, uv_node, socket, image, constant, interpolation: str) -> None:
    if image is not None:
        tex = _image_node(nt, image, interpolation)
        nt.links.new(uv_node.outputs["UV"], tex.inputs["Vector"])
        nt.links.new(tex.outputs["Color"], socket)
        return
    value = constant if isinstance(constant, (list, tuple)) else [constant]
    if socket.type == "RGBA":
        socket.default_value = (*value[:3], 1.0) if len(value) >= 3 else (value[0],) * 3 + (1.0,)
    elif socket.type == "VECTOR":
        socket.default_value = value[:3]
    else:
        socket.default_value = value[0]


def show_preview(obj: bpy.types.Object, material: bpy.types.Material) -> None:
    """Assign `material` to every slot of `obj`, remembering the originals."""
    obj[PREVIEW_KEY] = [slot.material.name if slot.material else "" for slot in obj.material_slots]
    for slot in obj.material_slots:
        slot.material = material


def restore_original(obj: bpy.types.Object) -> None:
    """Put back the slot materials saved by show_preview and drop the preview material."""
    names = list(obj.get(PREVIEW_KEY, []))
    previews = {slot.material for slot in obj.material_slots
                if slot.material and slot.material.name.endswith(PREVIEW_SUFFIX)}
    for slot, name in zip(obj.material_slots, names, strict=False):
        slot.material = bpy.data.materials.get(name) if name else None
    del obj[PREVIEW_KEY]
    for mat in previews:
        if mat.users == 0:
            bpy.data.materials.remove(mat)


def set_material_preview_shading() -> None:
    """Switch every 3D Viewport to Material Preview (EEVEE); no-op in background mode."""
    screen = getattr(bpy.context, "screen", None)
    for area in (screen.areas if screen else []):
        if area.type == "VIEW_3D":
            for space in area.spaces:
                if space.type == "VIEW_3D":
                    space.shading.type = "MATERIAL"
