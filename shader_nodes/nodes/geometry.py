"""Nodes of the surface's frame and attributes, as Cycles computes them: Color Attribute
(kernel/svm/vertex_color.h), Normal (normal.h), Tangent (tex_coord.h), Vector Transform
(vector_transform.h) and Light Path (light_path.h) as Cycles' bake sees it."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..registry import node, props
from ..values import Lazy, Unsupported
from .inputs import _transform_direction, _transform_point

_CAMERA = "needs a camera, which a texture bake does not have"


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


# --------------------------------------------------------------------------- Normal
@props("ShaderNodeNormal")
def normal_props(bl_node: Any) -> dict[str, Any]:
    """The direction set on the node (its Normal output's value)."""
    return {"direction": [float(x) for x in bl_node.outputs["Normal"].default_value]}


def _unit_constant(direction, n: int, ar: Any) -> tuple:
    """A constant direction normalised in float32, as Cycles does at run time."""
    d = np.asarray(direction, dtype=np.float32)
    length = np.sqrt(np.float32(np.dot(d, d)))
    unit = d / length if length != 0 else d
    return tuple(ar.const(float(c), n) for c in unit)


@node("ShaderNodeNormal")
def normal(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """Normal = the node's direction, normalised; Dot = its dot with the normalised input."""
    direction = _unit_constant(nd.props.get("direction", (0.0, 0.0, 1.0)), ctx.n, ar)
    return {"Normal": direction,
            "Dot": Lazy(lambda: ar.dot(direction, ar.normalize(inp["Normal"])))}


# --------------------------------------------------------------------------- transforms
def _matrices(ctx: Any) -> tuple[np.ndarray, np.ndarray]:
    m = np.asarray(ctx.object_info["matrix_world"], dtype=np.float64)
    minv = np.asarray(ctx.object_info.get("matrix_world_inv", np.linalg.inv(m)),
                      dtype=np.float64)
    return m, minv


def object_normal_transform(ar: Any, ctx: Any, v: tuple) -> tuple:
    """Cycles object_normal_transform: object to world by the inverse transpose, normalised."""
    _, minv = _matrices(ctx)
    return tuple(ar.normalize(_transform_direction(ar, minv[:3, :3].T, v)))


def object_inverse_normal_transform(ar: Any, ctx: Any, v: tuple) -> tuple:
    """World to object for a normal: the transpose of the object matrix, normalised."""
    m, _ = _matrices(ctx)
    return tuple(ar.normalize(_transform_direction(ar, m[:3, :3].T, v)))


def transform_vector(ar: Any, ctx: Any, kind: str, to_object: bool, v: tuple) -> tuple:
    """A point, vector or normal taken from world to object space (or back)."""
    m, minv = _matrices(ctx)
    if kind == "NORMAL":
        return (object_inverse_normal_transform if to_object else object_normal_transform)(
            ar, ctx, v)
    mat = minv if to_object else m
    if kind == "VECTOR":
        return _transform_direction(ar, mat[:3, :3], v)
    return _transform_point(ar, mat, v)


@node("ShaderNodeVectorTransform")
def vector_transform(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """Point, Vector or Normal between World and Object space (a normal is normalised by
    the change of space, not within one); Camera space is unsupported."""
    kind = nd.props.get("vector_type", "VECTOR")
    src, dst = nd.props.get("convert_from", "WORLD"), nd.props.get("convert_to", "OBJECT")
    if "CAMERA" in (src, dst):
        return {"Vector": Unsupported(f"Vector Transform to or from Camera space {_CAMERA}")}
    v = inp["Vector"]
    if src == dst:
        return {"Vector": v}
    return {"Vector": transform_vector(ar, ctx, kind, dst == "OBJECT", v)}


# --------------------------------------------------------------------------- Tangent
@props("ShaderNodeTangent")
def tangent_props(bl_node: Any) -> dict[str, Any]:
    return {"uv_map": bl_node.uv_map}


def _radial(ar: Any, g: tuple, axis: str, n: int) -> tuple:
    """The tangent of a circle about the axis through the texture space's centre."""
    x, y, z = (c - 0.5 for c in g)
    zero = ar.const(0.0, n)
    if axis == "X":
        return (zero, -z, y)
    if axis == "Y":
        return (-z, zero, x)
    return (-y, x, zero)


@node("ShaderNodeTangent")
def tangent(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """Radial (about X, Y or Z of the generated coordinates) or the UV map's MikkTSpace
    tangent, taken to world space and made orthogonal to the shading normal:
    N x normalize(t x N). A missing UV map gives 0."""
    if nd.props.get("direction_type", "RADIAL") == "UV_MAP":
        name = nd.props.get("uv_map") or ""
        key = f"tangent:{name}" if name else "tangent"
        if not ctx.has(key):  # no such UV map
            zero = ar.const(0.0, ctx.n)
            return {"Tangent": (zero, zero, zero)}
        t = ctx.attr(key)
    else:
        t = _radial(ar, ctx.attr("generated"), nd.props.get("axis", "Z"), ctx.n)
    t = object_normal_transform(ar, ctx, t)
    n = ctx.attr("N")
    return {"Tangent": ar.cross(n, ar.normalize(ar.cross(t, n)))}


# --------------------------------------------------------------------------- Light Path
# Cycles' bake shades every texel as a camera ray of length 1 at depth 0 (measured, bpy
# 5.2: the same on a plane and a sphere), so every output is a constant.
LIGHT_PATH_BAKE = {"Is Camera Ray": 1.0, "Ray Length": 1.0}


@node("ShaderNodeLightPath")
def light_path(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """The bake's camera ray: Is Camera Ray 1, Ray Length 1, every other output 0."""
    return {out: ar.const(LIGHT_PATH_BAKE.get(out, 0.0), ctx.n) for out in nd.output_types}
