"""Random shader node graphs for the property tests (tests/shader_nodes/test_random_graphs.py).

Two generators over the same node set (every registered non-shader node type of
`shader_nodes.registry.NODE_FUNCTIONS`, every enum option Blender offers, booleans, int and
float settings, ramps, curves, an image):

* `build_bpy(draw, nt)` builds the graph in a bpy node tree, so the translator runs on it;
* `build_ir(draw)` builds an `ir.Graph` directly (no translator, faster), free to link any
  socket to any socket and to feed disabled sockets, so the evaluator's conversions and
  the node functions see what the translator would never produce.

`draw` is hypothesis' `data.draw`. Each graph starts from Texture Coordinate (and
sometimes Geometry) so values vary over the UV domain; its last value (or a random earlier
one) is the emission colour, sometimes through Mix Shader / Add Shader / Principled BSDF.
A short text description (`describe`) is attached to failures with `hypothesis.note`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Any

from hypothesis import strategies as st

# node types never generated as value nodes (targets, outputs, IR-internal)
EXCLUDED = {"ShaderNodeOutputMaterial", "affine_bake.Convert", "affine_bake.Target"}
# inputs a node needs constant over the batch (Noise and Wave: the octave structure; Radial
# Tiling: the polygon; a varying one is refused at construction:
# test_varying_octave_input_refused_at_construction)
CONST_ONLY = {"ShaderNodeTexNoise": {"Detail", "Roughness", "Lacunarity", "Offset", "Gain"},
              "ShaderNodeTexWave": {"Detail", "Detail Roughness"},
              "ShaderNodeRadialTiling": {"Sides", "Roundness"}}
# whole Sides only: a fractional one with rounded corners is refused (tested separately)
CONST_CHOICES: dict[str, list[float]] = {"Lacunarity": [2.0, 0.5, 3.0, 1.5, 0.0],
                                         "Row Height": [0.25, 0.5, 0.1, 0.0],
                                         "Mortar Smooth": [0.0, 0.1, 0.5, 1.0, -1.0],
                                         "Sides": [5.0, 3.0, 8.0, 4.0],
                                         "Roundness": [0.0, 0.3, 1.0]}
# outputs documented as unsupported (they raise when read)
BAD_OUTPUTS = {
    "ShaderNodeTexCoord": {"Camera", "Window", "Reflection"},
    "ShaderNodeNewGeometry": {"Tangent", "Pointiness", "Random Per Island"},
}
# options the node functions refuse with UnsupportedOptionError (tested separately):
# never generated, so examples are not wasted
UNSUPPORTED = {
    ("ShaderNodeMix", "data_type"): {"ROTATION"},
    ("ShaderNodeAttribute", "attribute_type"): {"OBJECT", "INSTANCER", "VIEW_LAYER"},
    ("ShaderNodeTexImage", "projection"): {"BOX", "SPHERE", "TUBE"},
    ("ShaderNodeVectorTransform", "convert_from"): {"CAMERA"},
    ("ShaderNodeVectorTransform", "convert_to"): {"CAMERA"},
}
SETTINGS_LIMITS = {  # int/float node settings: (min, max) drawn
    "turbulence_depth": (0, 10), "offset_frequency": (1, 4), "squash_frequency": (1, 4),
    "offset": (0.0, 1.0), "squash": (0.0, 2.0), "projection_blend": (0.0, 1.0),
}
SHADER_FINISH = ("emission", "emission", "mix", "add", "principled", "direct")

values = st.one_of(
    st.sampled_from([0.0, 1.0, -1.0, 0.5, 2.0, 1e-3, 5.0, -0.25, 0.999, 10.0]),
    st.floats(-8.0, 8.0, allow_nan=False, width=32))
colors = st.floats(0.0, 1.5, allow_nan=False, width=32)


class Chooser:
    """Random choices from hypothesis' `data.draw` (shrinkable, reproducible) or, for
    prepared props, from a seeded `random.Random`."""

    def __init__(self, draw=None, seed: int | None = None):
        import random

        self.draw = draw
        self.rng = random.Random(seed) if draw is None else None

    def pick(self, items):
        items = list(items)
        return self.draw(st.sampled_from(items)) if self.draw else self.rng.choice(items)

    def int(self, lo: int, hi: int) -> int:
        return self.draw(st.integers(lo, hi)) if self.draw else self.rng.randint(lo, hi)

    def real(self, lo: float, hi: float) -> float:
        if self.draw:
            return float(self.draw(st.floats(lo, hi, allow_nan=False, width=32)))
        return self.rng.uniform(lo, hi)

    def bool(self) -> bool:
        return self.draw(st.booleans()) if self.draw else self.rng.random() < 0.5

    def value(self) -> float:
        return float(self.draw(values)) if self.draw else self.rng.uniform(-8.0, 8.0)

    def colour(self) -> float:
        return float(self.draw(colors)) if self.draw else self.rng.uniform(0.0, 1.5)


@dataclass
class NodeSpec:
    """What the generators need to know about one node type (read from bpy once)."""

    bl_idname: str
    inputs: list[tuple[str, str, Any]]  # identifier, socket type, default (all sockets)
    outputs: list[tuple[str, str]]  # identifier, socket type
    enums: dict[str, list[str]] = field(default_factory=dict)
    bools: list[str] = field(default_factory=list)
    numbers: dict[str, tuple[float, float, str]] = field(default_factory=dict)


def _plain_default(sock) -> Any:
    if not hasattr(sock, "default_value"):
        return None
    v = sock.default_value
    if sock.type in ("VECTOR", "RGBA"):
        return [float(x) for x in v]
    if sock.type in ("INT", "BOOLEAN"):
        return int(v)
    if sock.type == "VALUE":
        return float(v)
    return None


@functools.cache
def specs() -> dict[str, NodeSpec]:
    """Spec of every generated node type, introspected from a scratch bpy material."""
    import bpy

    from affine_bake.shader_nodes import registry
    from affine_bake.shader_nodes.nodes import load_all

    load_all()
    base = {p.identifier for p in bpy.types.Node.bl_rna.properties}
    mat = bpy.data.materials.new("_graphgen_specs")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    out: dict[str, NodeSpec] = {}
    try:
        for name in sorted(registry.NODE_FUNCTIONS):
            if name in EXCLUDED or not hasattr(bpy.types, name):
                continue
            node = nt.nodes.new(name)
            sp = NodeSpec(name, [(s.identifier, s.type, _plain_default(s)) for s in node.inputs],
                          [(s.identifier, s.type) for s in node.outputs])
            for p in node.bl_rna.properties:
                if p.identifier in base or p.is_readonly:
                    continue
                if p.type == "ENUM" and not p.is_enum_flag:
                    bad = UNSUPPORTED.get((name, p.identifier), set())
                    items = [i.identifier for i in p.enum_items if i.identifier not in bad]
                    if items:
                        sp.enums[p.identifier] = items
                elif p.type == "BOOLEAN" and not getattr(p, "array_length", 0):
                    sp.bools.append(p.identifier)
                elif p.type in ("INT", "FLOAT") and p.identifier in SETTINGS_LIMITS:
                    lo, hi = SETTINGS_LIMITS[p.identifier]
                    sp.numbers[p.identifier] = (lo, hi, p.type)
            out[name] = sp
    finally:
        bpy.data.materials.remove(mat)
    return out


def shader_types() -> list[str]:
    return sorted(n for n, sp in specs().items() if any(t == "SHADER" for _, t in sp.outputs))


# draw weights (default 1): node types with many operations or costly bounds come more often
WEIGHTS = {"ShaderNodeMath": 6, "ShaderNodeVectorMath": 4, "ShaderNodeMix": 3,
           "ShaderNodeTexVoronoi": 3, "ShaderNodeTexNoise": 2, "ShaderNodeMapRange": 2,
           "ShaderNodeTexWave": 2, "ShaderNodeTexMagic": 2, "ShaderNodeTexGradient": 2,
           "ShaderNodeTexGabor": 2}


def value_types(weighted: bool = False) -> list[str]:
    """Node types with at least one non-shader output (the value nodes); `weighted`
    repeats each by its WEIGHTS entry (for drawing)."""
    names = sorted(n for n, sp in specs().items()
                   if any(t != "SHADER" for _, t in sp.outputs)
                   and not any(t == "SHADER" for _, t, _ in sp.inputs))
    if not weighted:
        return names
    return [n for n in names for _ in range(WEIGHTS.get(n, 1))]


def _default(ch: Chooser, sock_type: str):
    if sock_type == "VALUE":
        return ch.value()
    if sock_type == "INT":
        return ch.int(-3, 12)
    if sock_type == "BOOLEAN":
        return ch.bool()
    if sock_type == "VECTOR":
        return tuple(ch.value() for _ in range(3))
    if sock_type == "RGBA":
        return tuple(ch.colour() for _ in range(3)) + (1.0,)
    return None


# --------------------------------------------------------------------------- bpy graphs
_IMAGE = "_graphgen_image"


def _image():
    import bpy
    import numpy as np

    img = bpy.data.images.get(_IMAGE)
    if img is None:
        img = bpy.data.images.new(_IMAGE, 7, 5, alpha=True, float_buffer=True)
        px = np.random.default_rng(3).random((5, 7, 4)).astype(np.float32)
        img.pixels.foreach_set(px.ravel())
        img.pack()
    return img


def _setup_special(ch: Chooser, node, log: list[str]) -> None:
    """Ramps, curves and images: settings that are not plain RNA properties."""
    t = node.bl_idname
    if t == "ShaderNodeValToRGB":
        ramp = node.color_ramp
        ramp.interpolation = ch.pick(["LINEAR", "CONSTANT", "EASE", "CARDINAL", "B_SPLINE"])
        ramp.color_mode = ch.pick(["RGB", "HSV", "HSL"])
        for _ in range(ch.int(0, 3)):
            e = ramp.elements.new(ch.real(0.0, 1.0))
            e.color = tuple(ch.colour() for _ in range(3)) + (1.0,)
        ramp.elements[0].color = tuple(ch.colour() for _ in range(3)) + (1.0,)
        log.append(f"ramp {ramp.interpolation}/{ramp.color_mode} {len(ramp.elements)} stops")
    elif t in ("ShaderNodeRGBCurve", "ShaderNodeVectorCurve", "ShaderNodeFloatCurve"):
        mapping = node.mapping
        for curve in mapping.curves:
            for _ in range(ch.int(0, 2)):
                # distinct x only: two points at one x make Blender's extrapolated curve
                # table NaN (test_stability_numeric.test_nan_curve_table_refused_or_matched)
                x = ch.real(0.0, 1.0)
                if all(abs(x - p.location[0]) > 1e-3 for p in curve.points):
                    curve.points.new(x, ch.real(-0.5, 1.5))
        mapping.extend = ch.pick(["EXTRAPOLATED", "HORIZONTAL"])
        mapping.update()
        log.append(f"curve extend={mapping.extend}")
    elif t == "ShaderNodeTexImage":
        node.image = _image()
    elif t == "ShaderNodeAttribute":
        node.attribute_name = ch.pick(["UVMap", "missing", ""])
        log.append(f"attribute_name={node.attribute_name!r}")
    elif t == "ShaderNodeUVMap":
        node.uv_map = ch.pick(["", "UVMap"])


def _draw_props(ch: Chooser, sp: NodeSpec) -> dict[str, Any]:
    props: dict[str, Any] = {}
    for prop, items in sp.enums.items():
        props[prop] = ch.pick(items)
    for prop in sp.bools:
        props[prop] = ch.bool()
    for prop, (lo, hi, kind) in sp.numbers.items():
        props[prop] = ch.int(int(lo), int(hi)) if kind == "INT" else ch.real(lo, hi)
    return props


def _set_props(ch: Chooser, node, sp: NodeSpec, log: list[str]) -> None:
    for prop, v in _draw_props(ch, sp).items():
        setattr(node, prop, v)
        if v is not False:
            log.append(f"{prop}={v}")


def build_bpy(draw, nt, max_nodes: int = 10, exclude: frozenset = frozenset()
              ) -> tuple[Any, list[str]]:
    """A random graph in node tree `nt` ending in its Material Output's Surface (the tree is
    expected to hold one Material Output, nothing else); node types in `exclude` are not
    drawn. Returns (output node, log)."""
    ch = Chooser(draw)
    sp_all = specs()
    types = [t for t in value_types(weighted=True) if t not in exclude]
    log: list[str] = []
    pool: list[Any] = []  # output sockets usable as sources

    tc = nt.nodes.new("ShaderNodeTexCoord")
    pool += [tc.outputs[k] for k in ("UV", "Object", "Generated")]
    if ch.bool():
        geo = nt.nodes.new("ShaderNodeNewGeometry")
        pool += [geo.outputs[k] for k in ("Position", "Normal", "Parametric")]
    for i in range(ch.int(2, max_nodes)):
        t = ch.pick(types)
        sp = sp_all[t]
        node = nt.nodes.new(t)
        entry = [f"#{i} {t}"]
        _set_props(ch, node, sp, entry)
        _setup_special(ch, node, entry)
        const = CONST_ONLY.get(t, set())
        for sock in node.inputs:
            if not sock.enabled or sock.type not in ("VALUE", "VECTOR", "RGBA", "INT",
                                                     "BOOLEAN"):
                continue
            if sock.identifier not in const and pool and ch.int(0, 9) < 6:
                src = ch.pick(pool[-8:])  # favour recent outputs: deeper graphs
                nt.links.new(src, sock)
                entry.append(f"{sock.identifier}<-{src.node.name}.{src.identifier}")
            elif hasattr(sock, "default_value"):
                v = _default(ch, sock.type)
                if sock.identifier in const:  # keep the octave count small
                    v = ch.pick(CONST_CHOICES.get(sock.identifier, [0.0, 1.0, 2.0, 2.5, 0.5]))
                if sock.type == "VECTOR":  # 2D vectors (Radial Tiling) take 2 components
                    v = v[:len(sock.default_value)]
                sock.default_value = v
                entry.append(f"{sock.identifier}={v}")
        bad = BAD_OUTPUTS.get(t, set())
        pool += [s for s in node.outputs
                 if s.enabled and s.type != "SHADER" and s.identifier not in bad]
        log.append(" ".join(entry))
    out = nt.nodes.get("Material Output") or next(
        n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    colour = ch.pick(pool[-4:])
    finish = ch.pick(SHADER_FINISH)
    log.append(f"finish {finish} <- {colour.node.name}.{colour.identifier}")
    _finish(ch, nt, finish, colour, pool, out.inputs["Surface"])
    return out, log


def _emission(nt, colour, strength: float = 1.0):
    em = nt.nodes.new("ShaderNodeEmission")
    nt.links.new(colour, em.inputs["Color"])
    em.inputs["Strength"].default_value = strength
    return em.outputs[0]


def _finish(ch: Chooser, nt, finish: str, colour, pool, surface) -> None:
    if finish == "direct":  # a colour straight into Surface: Cycles adds an Emission
        nt.links.new(colour, surface)
    elif finish == "emission":
        nt.links.new(_emission(nt, colour, ch.pick([1.0, 0.5, 3.0])), surface)
    elif finish == "mix":
        mix = nt.nodes.new("ShaderNodeMixShader")
        nt.links.new(ch.pick(pool), mix.inputs["Fac"])
        nt.links.new(_emission(nt, colour), mix.inputs[1])
        other = ch.pick([t for t in shader_types()
                         if t not in ("ShaderNodeMixShader", "ShaderNodeAddShader")])
        o = nt.nodes.new(other)
        nt.links.new(o.outputs[0], mix.inputs[2])
        nt.links.new(mix.outputs[0], surface)
    elif finish == "add":
        add = nt.nodes.new("ShaderNodeAddShader")
        nt.links.new(_emission(nt, colour), add.inputs[0])
        nt.links.new(_emission(nt, ch.pick(pool)), add.inputs[1])
        nt.links.new(add.outputs[0], surface)
    else:  # principled: emission colour and strength, the rest ignored by an EMIT bake
        p = nt.nodes.new("ShaderNodeBsdfPrincipled")
        nt.links.new(colour, p.inputs["Emission Color"])
        p.inputs["Emission Strength"].default_value = ch.pick([1.0, 2.0, -1.0, 1e-6])
        nt.links.new(p.outputs[0], surface)


# --------------------------------------------------------------------------- IR graphs
@functools.cache
def special_props() -> dict[str, list[dict]]:
    """Extractor props (ramp tables, curve tables, image pixels) of a few prepared bpy
    nodes, reused by the IR generator."""
    import bpy

    from affine_bake.shader_nodes.translate import extract_props

    mat = bpy.data.materials.new("_graphgen_special")
    if mat.node_tree is None:  # Blender < 5.0 starts without nodes
        mat.use_nodes = True
    nt = mat.node_tree
    out: dict[str, list[dict]] = {}
    try:
        for t in ("ShaderNodeValToRGB", "ShaderNodeRGBCurve", "ShaderNodeVectorCurve",
                  "ShaderNodeFloatCurve", "ShaderNodeTexImage", "ShaderNodeValue",
                  "ShaderNodeRGB", "ShaderNodeTexCoord", "ShaderNodeUVMap",
                  "ShaderNodeAttribute", "ShaderNodeObjectInfo"):
            out[t] = []
            for seed in range(3):
                node = nt.nodes.new(t)
                _setup_special(Chooser(seed=seed), node, [])
                if t == "ShaderNodeValue":
                    node.outputs[0].default_value = [0.25, -3.0, 7.5][seed]
                if t == "ShaderNodeRGB":
                    node.outputs[0].default_value = [(0.2, 0.5, 0.9, 1.0), (1.2, 0.0, 0.3, 1.0),
                                                     (0.0, 0.0, 0.0, 1.0)][seed]
                out[t].append(extract_props(node))
    finally:
        bpy.data.materials.remove(mat)
    return out


def build_ir(draw, max_nodes: int = 10):
    """A random `ir.Graph` (target: emission colour) and a log."""
    from affine_bake.shader_nodes import ir
    from affine_bake.shader_nodes.values import TARGET

    ch = Chooser(draw)
    sp_all = specs()
    special = special_props()
    g = ir.Graph(material="random-ir")
    log: list[str] = []
    pool: list[tuple[str, str, str]] = []  # node, output, type

    def add(name: str, t: str, props: dict) -> ir.Node:
        sp = sp_all[t]
        node = ir.Node(name, t, props=props,
                       input_types={i: ty for i, ty, _ in sp.inputs},
                       output_types={o: ty for o, ty in sp.outputs})
        g.add(node)
        return node

    tc = add("TexCoord", "ShaderNodeTexCoord", dict(special["ShaderNodeTexCoord"][0]))
    pool += [("TexCoord", o, "VECTOR") for o in ("UV", "Object", "Generated", "Normal")]
    for i in range(ch.int(2, max_nodes)):
        t = ch.pick(value_types(weighted=True))
        sp = sp_all[t]
        props = _draw_props(ch, sp)
        if t in special:
            props.update(special[t][ch.int(0, len(special[t]) - 1)])
        name = f"N{i}"
        node = add(name, t, props)
        entry = [f"#{i} {t} {props if t not in special else '(prepared)'}"]
        const = CONST_ONLY.get(t, set())
        for ident, ty, default in sp.inputs:
            if ty not in ("VALUE", "VECTOR", "RGBA", "INT", "BOOLEAN"):
                node.inputs[ident] = default
                continue
            if ident not in const and ch.int(0, 9) < 6:
                src = ch.pick(pool[-8:])
                node.inputs[ident] = ir.Link(src[0], src[1])
                entry.append(f"{ident}<-{src[0]}.{src[1]}")
            else:
                v = _default(ch, ty)
                if ident in const:
                    v = ch.pick(CONST_CHOICES.get(ident, [0.0, 1.0, 2.0, 0.5]))
                node.inputs[ident] = list(v) if isinstance(v, tuple) else v
        bad = set(BAD_OUTPUTS.get(t, set()))
        if t == "ShaderNodeMix":  # only the output of the chosen data type exists
            keep = {"FLOAT": "Result_Float", "VECTOR": "Result_Vector",
                    "RGBA": "Result_Color"}.get(props.get("data_type"), "")
            bad |= {o for o, _ in sp.outputs if o != keep}
        pool += [(name, o, ty) for o, ty in sp.outputs if ty != "SHADER" and o not in bad]
        log.append(" ".join(entry))
    src = ch.pick(pool[-4:])
    sink = ir.Node("affine_bake:Target", TARGET, props={"target": "emit"},
                   inputs={"Value": ir.Link(src[0], src[1])},
                   input_types={"Value": "SHADER"}, output_types={"Value": "RGBA"})
    g.add(sink)
    g.target = ir.Link(sink.name, "Value")
    log.append(f"target <- {src[0]}.{src[1]} ({src[2]})")
    del tc
    return g, log


def describe(log: list[str]) -> str:
    return "\n".join(log)
