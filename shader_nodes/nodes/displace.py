"""Displacement and Vector Displacement (Cycles kernel/svm/displace.h): the offset vector a
Material Output's Displacement receives, bakeable as a map or read by other nodes."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import UnsupportedOptionError
from ..registry import node
from ..values import Unsupported
from .geometry import object_inverse_normal_transform
from .inputs import _transform_direction


def _object_dir_transform(ar: Any, ctx: Any, v: tuple) -> tuple:
    """Cycles object_dir_transform: object to world by the object matrix (not normalised)."""
    m = np.asarray(ctx.object_info["matrix_world"], dtype=np.float64)
    return _transform_direction(ar, m[:3, :3], v)


@node("ShaderNodeDisplacement")
def displacement(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """(Height − Midlevel) × Scale along the Normal; in Object space the normal is taken
    to object space (normalised), scaled there and brought back by the object matrix."""
    amount = (inp["Height"] - inp["Midlevel"]) * inp["Scale"]
    normal = inp["Normal"]
    space = nd.props.get("space", "OBJECT")
    if space == "WORLD":
        return {"Displacement": tuple(c * amount for c in normal)}
    if space != "OBJECT":
        raise UnsupportedOptionError(f"Displacement space {space!r} is not supported")
    local = object_inverse_normal_transform(ar, ctx, normal)
    return {"Displacement": _object_dir_transform(ar, ctx, tuple(c * amount for c in local))}


@node("ShaderNodeVectorDisplacement")
def vector_displacement(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """(Vector − Midlevel) × Scale in Tangent (render UV map's tangent, normal,
    bitangent), Object or World space, returned in world space."""
    mid = inp["Midlevel"]
    d = tuple((c - mid) * inp["Scale"] for c in inp["Vector"][:3])
    space = nd.props.get("space", "TANGENT")
    if space == "WORLD":
        return {"Displacement": d}
    if space == "TANGENT":
        if not (ctx.has("tangent") and ctx.has("tangent_sign")):
            return {"Displacement": Unsupported(
                "Vector Displacement in Tangent space needs a UV map for its tangents; "
                "add one (UV > Unwrap)")}
        normal = object_inverse_normal_transform(ar, ctx, ctx.attr("N"))
        tangent = ctx.attr("tangent")
        sign = ctx.attr("tangent_sign")[0]
        bitangent = tuple(c * sign for c in ar.normalize(ar.cross(normal, tangent)))
        d = tuple(t * d[0] + n * d[1] + b * d[2]
                  for t, n, b in zip(tangent, normal, bitangent, strict=True))
    elif space != "OBJECT":
        raise UnsupportedOptionError(f"Vector Displacement space {space!r} is not supported")
    return {"Displacement": _object_dir_transform(ar, ctx, d)}
