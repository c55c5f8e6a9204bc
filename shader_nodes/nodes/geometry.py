"""Nodes of the surface's frame and attributes, as Cycles computes them: Color Attribute
(kernel/svm/vertex_color.h)."""

from __future__ import annotations

from typing import Any

from ..registry import node, props
from ..values import Unsupported


# --------------------------------------------------------------------------- Color Attribute
@props("ShaderNodeVertexColor")
def color_attribute_props(bl_node: Any) -> dict[str, Any]:
    return {"layer_name": bl_node.layer_name}


@node("ShaderNodeVertexColor")
def color_attribute(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """A colour attribute by name (empty: the mesh's default colour attribute), linear
    RGBA interpolated over the triangle; a missing one reads as colour 0, alpha 0."""
    name = nd.props.get("layer_name", "")
    key = f"color:{name}" if name else "color"
    if not ctx.has(key):
        if name and ctx.has(f"uv:{name}"):
            why = f"Color Attribute {name!r} names a UV map; use a UV Map node"
            return {"Color": Unsupported(why), "Alpha": Unsupported(why)}
        zero = ar.const(0.0, ctx.n)
        return {"Color": (zero, zero, zero), "Alpha": zero}
    r, g, b, a = ctx.attr(key)
    return {"Color": (r, g, b), "Alpha": a}
