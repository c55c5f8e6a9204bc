"""Shader nodes as an EMIT bake sees them: a closure is only its emission colour.

Emission gives Color × Strength; Add Shader sums; Mix Shader mixes by a clamped Fac;
BSDFs emit nothing except Principled's Emission Color × Emission Strength, which Cycles
compiles only when each of the two is linked or, as a constant, above CLOSURE_WEIGHT_CUTOFF
(PrincipledBsdfNode::has_surface_emission, after Cycles' constant folding). BSDF nodes are
still evaluated as containers, so "Principled BSDF:Base Color" style socket targets work.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from .. import ir
from ..errors import UnsupportedOptionError
from ..registry import node
from ..values import CONVERT, Closure

NO_EMISSION_SHADERS = (
    "ShaderNodeBsdfDiffuse", "ShaderNodeBsdfGlossy", "ShaderNodeBsdfAnisotropic",
    "ShaderNodeBsdfGlass",
    "ShaderNodeBsdfRefraction", "ShaderNodeBsdfTranslucent", "ShaderNodeBsdfTransparent",
    "ShaderNodeBsdfSheen", "ShaderNodeBsdfToon", "ShaderNodeBsdfHair",
    "ShaderNodeBsdfHairPrincipled", "ShaderNodeBsdfMetallic", "ShaderNodeBsdfRayPortal",
    "ShaderNodeSubsurfaceScattering", "ShaderNodeHoldout", "ShaderNodeVolumeAbsorption",
    "ShaderNodeVolumeScatter", "ShaderNodeVolumePrincipled", "ShaderNodeVolumeCoefficients",
)


def _scale(color: tuple, k: Any) -> tuple:
    return tuple(c * k for c in color)


@node("ShaderNodeEmission")
def emission(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """Emission = Color × Strength."""
    return {"Emission": Closure(_scale(inp["Color"], inp["Strength"]))}


@node("ShaderNodeAddShader")
def add_shader(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """The sum of both closures' emission."""
    a, b = inp["Shader"].emission, inp["Shader_001"].emission
    if a is None or b is None:
        return {"Shader": Closure(a if b is None else b)}
    return {"Shader": Closure(tuple(x + y for x, y in zip(a, b, strict=True)))}


@node("ShaderNodeMixShader")
def mix_shader(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """(1 − Fac) · first + Fac · second, Fac clamped to [0, 1]."""
    fac = ar.clamp(inp["Fac"], 0.0, 1.0)
    a, b = inp["Shader"].emission, inp["Shader_001"].emission
    parts = []
    if a is not None:
        parts.append(_scale(a, 1.0 - fac))
    if b is not None:
        parts.append(_scale(b, fac))
    if not parts:
        return {"Shader": Closure(None)}
    if len(parts) == 1:
        return {"Shader": Closure(parts[0])}
    return {"Shader": Closure(tuple(x + y for x, y in zip(*parts, strict=True)))}


@node(*NO_EMISSION_SHADERS)
def no_emission(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """A BSDF (or holdout, volume): no emission; its inputs stay targetable."""
    return {out: Closure(None) for out in nd.output_types}


# Cycles skips a Principled layer whose weight is at most this (CLOSURE_WEIGHT_CUTOFF)
WEIGHT_CUTOFF = 1e-5


def _layer_present(ar: Any, weight: Any) -> bool:
    """Whether a Sheen or Coat layer may be on anywhere in the batch."""
    return bool(np.any(ar.bounds(weight)[1] > WEIGHT_CUTOFF))


# Node types Cycles constant-folds when all their inputs are constant (the constant_fold of
# scene/shader_nodes.cpp), so a subgraph of only these, fed by constants, reaches a
# Principled BSDF as an unlinked constant
CYCLES_FOLDED = frozenset({
    "ShaderNodeValue", "ShaderNodeRGB", "ShaderNodeMath", "ShaderNodeVectorMath",
    "ShaderNodeMix", "ShaderNodeMixRGB", "ShaderNodeCombineColor", "ShaderNodeCombineXYZ",
    "ShaderNodeSeparateColor", "ShaderNodeSeparateXYZ", "ShaderNodeMapRange",
    "ShaderNodeClamp", "ShaderNodeRGBToBW", "ShaderNodeInvert", "ShaderNodeGamma",
    "ShaderNodeBrightContrast", "ShaderNodeBlackbody", "ShaderNodeMapping",
    "ShaderNodeRGBCurve", "ShaderNodeVectorCurve", "ShaderNodeFloatCurve", CONVERT,
})
EMISSION_INPUTS = ("Emission Color", "Emission Strength")


def folds_to_constant(graph: ir.Graph, value: Any, seen: dict | None = None) -> bool:
    """Whether an input value (a constant or a Link) is a constant once Cycles has folded
    the graph: unlinked, or fed only by CYCLES_FOLDED nodes with constant inputs."""
    if not isinstance(value, ir.Link):
        return True
    seen = {} if seen is None else seen
    if value.node not in seen:
        seen[value.node] = False  # a cycle is not constant
        src = graph.nodes.get(value.node)
        seen[value.node] = src is not None and src.type in CYCLES_FOLDED and all(
            folds_to_constant(graph, v, seen) for v in src.inputs.values())
    return seen[value.node]


def _principled_compile(graph: ir.Graph, nd: ir.Node) -> ir.Node:
    """Record which emission inputs Cycles sees as constants (props "cycles_constant")."""
    const = [i for i in EMISSION_INPUTS if folds_to_constant(graph, nd.inputs.get(i))]
    return replace(nd, props={**nd.props, "cycles_constant": const})


def _gate(ar: Any, emission: tuple, value: Any, on_max: bool, off: tuple | None = None) -> tuple:
    """emission where the constant `value` (its largest component if on_max) exceeds
    WEIGHT_CUTOFF, else `off` (0 if None); over a range still undecided, the union."""
    top = value
    if on_max:
        top = ar.max(ar.max(value[0], value[1]), value[2])
    on = ar.gt(top, WEIGHT_CUTOFF)
    off = off if off is not None else (0.0,) * len(emission)
    return tuple(ar.select(on, e, o) for e, o in zip(emission, off, strict=True))


def _emission_compiled(ar: Any, nd: Any, emission: tuple, inp: dict) -> tuple:
    """Principled's emission as Cycles compiles it (has_surface_emission). Blender 5.2
    (props "constant_emission_kept", set by the translator) keeps an emission whose Color
    and Strength are both constant, whatever their values; one constant still gates, but
    a gated constant Strength with a linked Color emits the Color socket's own value
    (props "emission_color_own") times Strength instead of 0."""
    const = nd.props.get("cycles_constant")
    if const is None:  # a node not compiled by compile_graph: unlinked inputs only
        const = [i for i in EMISSION_INPUTS if not isinstance(nd.inputs.get(i), ir.Link)]
    if nd.props.get("constant_emission_kept") and len(const) == len(EMISSION_INPUTS):
        return emission
    if "Emission Color" in const:
        emission = _gate(ar, emission, inp["Emission Color"], True)
    if "Emission Strength" in const:
        own = nd.props.get("emission_color_own")
        off = None
        if own is not None and "Emission Color" not in const:
            weight = inp["Emission Strength"] * ar.clamp(inp["Alpha"], 0.0, 1.0)
            off = tuple(weight * float(c) for c in own[:3])
        emission = _gate(ar, emission, inp["Emission Strength"], False, off)
    return emission


@node("ShaderNodeBsdfPrincipled")
def principled(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """Principled BSDF: Emission Color × Emission Strength × clamped Alpha reaches the bake,
    where Cycles compiles the emission at all (`_emission_compiled`). Cycles attenuates
    that emission by the Sheen and Coat layers' albedo (lookup tables we do not
    reproduce), so an emitting Principled with Sheen or Coat is unsupported."""
    strength = inp["Emission Strength"]
    emitting = bool(np.any(np.abs(np.asarray(ar.bounds(strength))) > 0.0))
    if emitting and (_layer_present(ar, inp["Sheen Weight"])
                     or _layer_present(ar, inp["Coat Weight"])):
        raise UnsupportedOptionError("emission under a Sheen or Coat layer (weight > 0) is "
                                     "not supported; set Sheen and Coat Weight to 0 or use "
                                     "an Emission shader added to the BSDF")
    alpha = ar.clamp(inp["Alpha"], 0.0, 1.0)
    emission = _scale(inp["Emission Color"], strength * alpha)
    return {"BSDF": Closure(_emission_compiled(ar, nd, emission, inp))}


principled.compile_hook = _principled_compile


# the Sheen / Coat refusal depends on these inputs' range: probed at Sampler construction
principled.range_checked_inputs = ("Emission Strength", "Sheen Weight", "Coat Weight")


@node("ShaderNodeOutputMaterial")
def material_output(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """A sink: no outputs."""
    return {}
