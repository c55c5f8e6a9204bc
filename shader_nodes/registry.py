"""Node functions by Blender node type: each is the node's maths written once against the
arithmetic interface, `fn(ar, node, inp, ctx) -> {output identifier: value}`."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

NodeFunction = Callable[..., dict[str, Any]]
NODE_FUNCTIONS: dict[str, NodeFunction] = {}


def node(*bl_idnames: str) -> Callable[[NodeFunction], NodeFunction]:
    """Register a node function for one or more Blender node types."""

    def register(fn: NodeFunction) -> NodeFunction:
        for name in bl_idnames:
            NODE_FUNCTIONS[name] = fn
        return fn

    return register


# Node types refused with a reason (they need ray tracing, lights or a renderer of their own)
REFUSED: dict[str, str] = {}


def refuse(reason: str, *bl_idnames: str) -> None:
    """Record node types that cannot be evaluated on the surface alone, and why."""
    for name in bl_idnames:
        REFUSED[name] = reason


def unsupported_reason(bl_idname: str) -> str | None:
    """Why a node type cannot be baked (None for a supported type)."""
    if bl_idname in NODE_FUNCTIONS:
        return None
    return REFUSED.get(bl_idname, "Affine Bake has no function for this node type")


PropExtractor = Callable[[Any], dict[str, Any]]
PROP_EXTRACTORS: dict[str, PropExtractor] = {}


def props(*bl_idnames: str) -> Callable[[PropExtractor], PropExtractor]:
    """Register an extractor of special settings (ramps, curves, images) for node types.

    The extractor receives the Blender node object (duck-typed, so this module never
    imports bpy) and returns extra plain-data props merged over the generic ones.
    """

    def register(fn: PropExtractor) -> PropExtractor:
        for name in bl_idnames:
            PROP_EXTRACTORS[name] = fn
        return fn

    return register
