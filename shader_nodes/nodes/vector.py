"""Vector nodes as Cycles computes them (kernel/svm/mapping_util.h, vector_rotate.h and
util/transform.h euler_to_transform): Mapping and Vector Rotate.

Rotations are written as sums of products of the input with cos/sin of the angles,
so an affine input stays affine (exactly so when the angles are constant)."""

from __future__ import annotations

from typing import Any

from ..errors import UnsupportedOptionError
from ..registry import node

Vec = tuple[Any, Any, Any]
Matrix = tuple[Vec, Vec, Vec]


def euler_to_matrix(ar, rot: Vec) -> Matrix:
    """Cycles euler_to_transform: the rotation X, then Y, then Z, as three rows."""
    cx, cy, cz = (ar.cos(a) for a in rot)
    sx, sy, sz = (ar.sin(a) for a in rot)
    row_x = (cy * cz, sy * sx * cz - cx * sz, sy * cx * cz + sx * sz)
    row_y = (cy * sz, sy * sx * sz + cx * cz, sy * cx * sz - sx * cz)
    row_z = (-sy, cy * sx, cy * cx)
    return (row_x, row_y, row_z)


def transform_direction(mat: Matrix, v: Vec) -> Vec:
    """Matrix times vector (Cycles transform_direction)."""
    return tuple(r[0] * v[0] + r[1] * v[1] + r[2] * v[2] for r in mat)


def transform_direction_transposed(mat: Matrix, v: Vec) -> Vec:
    """Transposed matrix times vector: the inverse rotation."""
    return tuple(mat[0][i] * v[0] + mat[1][i] * v[1] + mat[2][i] * v[2] for i in range(3))


def _sub(a: Vec, b: Vec) -> Vec:
    return tuple(x - y for x, y in zip(a, b, strict=True))


def _add(a: Vec, b: Vec) -> Vec:
    return tuple(x + y for x, y in zip(a, b, strict=True))


def _mul(a: Vec, b: Vec) -> Vec:
    return tuple(x * y for x, y in zip(a, b, strict=True))


def _safe_div(ar, a: Vec, b: Vec) -> Vec:
    return tuple(ar.safe_divide(x, y) for x, y in zip(a, b, strict=True))


def mapping_vector(ar, kind: str, v: Vec, loc: Vec, rot: Vec | None, scale: Vec) -> Vec:
    """Cycles svm_mapping for the four mapping types; `rot` None: no rotation."""
    mat = None if rot is None else euler_to_matrix(ar, rot)

    def turn(x: Vec) -> Vec:
        return x if mat is None else transform_direction(mat, x)

    if kind == "POINT":
        return _add(turn(_mul(v, scale)), loc)
    if kind == "TEXTURE":
        back = _sub(v, loc) if mat is None else transform_direction_transposed(mat, _sub(v, loc))
        return _safe_div(ar, back, scale)
    if kind == "VECTOR":
        return turn(_mul(v, scale))
    if kind == "NORMAL":
        return ar.normalize(turn(_safe_div(ar, v, scale)))
    raise UnsupportedOptionError(f"Mapping type {kind!r} is not supported")


def _unrotated(ar, node) -> bool:
    """A range evaluation of a Mapping whose Rotation is an unlinked zero: Cycles' matrix
    of zero angles is exactly the identity, so over finite inputs the rotation changes
    nothing (point evaluation keeps it: 0 · inf is NaN in Cycles)."""
    rot = node.inputs.get("Rotation")
    return ar.name != "point" and node.link("Rotation") is None and rot is not None \
        and not any(rot)


@node("ShaderNodeMapping")
def mapping(ar, node, inp, ctx) -> dict[str, Any]:
    """Mapping: Point = R(v s) + loc; Texture = R^T (v - loc) / s; Vector = R(v s);
    Normal = normalize(R(v / s)); R the Euler XYZ rotation."""
    kind = node.props.get("vector_type", "POINT")
    loc = inp.get("Location")
    scale = inp.get("Scale")
    rot = inp["Rotation"]
    v = inp["Vector"]
    if kind in ("VECTOR", "NORMAL"):
        loc = loc if loc is not None else v  # unused; these types have no Location socket
    if kind == "NORMAL":
        scale = scale if scale is not None else v
    return {"Vector": mapping_vector(ar, kind, v, loc, None if _unrotated(ar, node) else rot,
                                     scale)}


def rotate_around_axis(ar, p: Vec, axis: Vec, angle) -> Vec:
    """Rodrigues' rotation of p about the unit axis by angle (Cycles rotate_around_axis)."""
    c = ar.cos(angle)
    s = ar.sin(angle)
    t = 1.0 - c
    x, y, z = axis
    return (
        (c + t * x * x) * p[0] + (t * x * y - z * s) * p[1] + (t * x * z + y * s) * p[2],
        (t * x * y + z * s) * p[0] + (c + t * y * y) * p[1] + (t * y * z - x * s) * p[2],
        (t * x * z - y * s) * p[0] + (t * y * z + x * s) * p[1] + (c + t * z * z) * p[2],
    )


def _rotate_about_coordinate_axis(ar, p: Vec, axis: int, angle) -> Vec:
    """Rotation about a coordinate axis: rotate_around_axis with that unit axis, simplified."""
    c = ar.cos(angle)
    s = ar.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out = list(p)
    out[i] = c * p[i] - s * p[j]
    out[j] = s * p[i] + c * p[j]
    return tuple(out)


_AXES = {"X_AXIS": 0, "Y_AXIS": 1, "Z_AXIS": 2}


@node("ShaderNodeVectorRotate")
def vector_rotate(ar, node, inp, ctx) -> dict[str, Any]:
    """Vector Rotate: rotate Vector about Center by an Euler XYZ rotation, about a
    coordinate axis, or about Axis by Angle; Invert rotates the other way."""
    kind = node.props.get("rotation_type", "AXIS_ANGLE")
    invert = bool(node.props.get("invert", False))
    v, center = inp["Vector"], inp["Center"]
    p = _sub(v, center)
    if kind == "EULER_XYZ":
        mat = euler_to_matrix(ar, inp["Rotation"])
        rotated = transform_direction_transposed(mat, p) if invert else transform_direction(mat, p)
        return {"Vector": _add(rotated, center)}
    angle = -inp["Angle"] if invert else inp["Angle"]
    if kind in _AXES:
        return {"Vector": _add(_rotate_about_coordinate_axis(ar, p, _AXES[kind], angle), center)}
    if kind != "AXIS_ANGLE":
        raise UnsupportedOptionError(f"Vector Rotate type {kind!r} is not supported")
    axis = inp["Axis"]
    length = ar.length(axis)
    unit = tuple(a / length for a in axis)
    rotated = _add(rotate_around_axis(ar, p, unit, angle), center)
    zero = ar.eq(length, 0.0)
    return {"Vector": tuple(ar.select(zero, a, b) for a, b in zip(v, rotated, strict=True))}
