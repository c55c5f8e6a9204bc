"""Exceptions for bad bake input: each message names the object, material, node or socket
at fault and says what to do, so a user can fix the material without reading code."""

from __future__ import annotations


class BakeInputError(ValueError):
    """The object, material or target cannot be baked as given."""


class UnsupportedNodeError(BakeInputError):
    """A node type that Affine Bake has no function for."""


class UnsupportedVersionError(UnsupportedNodeError):
    """Supported nodes whose maths in the running Blender differ from what Affine Bake
    models (docs/versions.md), and no other unsupported node."""


class UnsupportedOptionError(BakeInputError):
    """A node setting (or socket use) that Affine Bake does not implement.

    Node functions raise it with a short reason, e.g.
    ``UnsupportedOptionError("distance 'MINKOWSKI' is not supported")``; the evaluator
    re-raises it with the material and node named.
    """


class TargetError(BakeInputError):
    """The requested bake target (emit, or "Node Name:Input Name") does not exist."""
