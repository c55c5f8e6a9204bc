"""Math and Vector Math nodes, operation by operation as Cycles' svm_math / svm_vector_math
(intern/cycles/kernel/svm/math_util.h with util/math_base.h and util/math_float3.h).

Every operation is Cycles' *safe* variant (safe_divide, safe_powf, safe_logf,
safe_modulo, compatible_signf, compatible_atan2, smoothminf ...), so point evaluation
matches the kernel and the range arithmetics bound the same function. Use Clamp on the
Math node is Cycles' inserted Clamp node (MathNode::expand): min(max(x, 0), 1).

Discontinuous operations (floor, modulo, compare, sign ...) rely on the arithmetic's
own piecewise handling: exact or affine where a region avoids the jump, the union of
both sides where it straddles one.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import UnsupportedOptionError
from ..registry import node
from ._constants import FLT_EPSILON, PI_F
from .colorspace import const_like

RADIANS_PER_DEGREE = float(PI_F / np.float32(180.0))  # MPI_F / 180.0f, as Cycles rounds it
DEGREES_PER_RADIAN = float(np.float32(180.0) / PI_F)  # 180.0f / MPI_F


# -- scalar helpers Cycles has and the arithmetic interface does not ---------------------

def select_const(ar, cond, yes: float, no: float, like) -> Any:
    """`yes` where cond holds, else `no`, as a form (for 0/1-valued operations)."""
    return ar.select(cond, const_like(ar, yes, like), const_like(ar, no, like))


def inverse_sqrt(ar, a):
    """Cycles inversesqrtf: 1 / sqrt(a) for a > 0, else 0."""
    fn = getattr(ar, "inversesqrt", None)
    if fn is not None:
        return fn(a)
    positive = ar.gt(a, const_like(ar, 0.0, a))
    return ar.select(positive, 1.0 / ar.safe_sqrt(a), const_like(ar, 0.0, a))


def compare(ar, a, b, eps):
    """NODE_MATH_COMPARE: 1 where a == b or |a - b| <= max(eps, FLT_EPSILON), else 0."""
    close = ar.le(ar.abs(a - b), ar.max(eps, FLT_EPSILON))
    return select_const(ar, ar.logical_or(ar.eq(a, b), close), 1.0, 0.0, a)


def smooth_min(ar, a, b, k):
    """Cycles smoothminf: min(a, b) - h³ k / 6 with h = max(k - |a - b|, 0) / k (0 if k = 0)."""
    h = ar.safe_divide(ar.max(k - ar.abs(a - b), 0.0), k)
    return ar.min(a, b) - h * h * h * k * (1.0 / 6.0)


def compatible_atan2(ar, y, x):
    """Cycles compatible_atan2: atan2(y, x), 0 at the origin."""
    zero = const_like(ar, 0.0, y)
    origin = ar.logical_and(ar.eq(x, zero), ar.eq(y, zero))
    return ar.select(origin, zero, ar.atan2(y, x))


def safe_pow(ar, a, b):
    """Cycles safe_powf: 0 if a < 0 and b is not an integer, else powf(a, b).

    A constant exponent goes to the arithmetic's exact per-row power; a varying one is
    exp(b log a) where a > 0 surely and unbounded where a may be <= 0 (there the result
    jumps between 0 and ±|a|^b with the integrality of b)."""
    if ar.name == "point":
        return ar.safe_pow(a, b)
    blo, bhi = ar.bounds(b)
    if np.array_equal(blo, bhi):
        return ar.safe_pow(a, b)
    zero = const_like(ar, 0.0, a)
    positive = ar.exp(b * ar.log(ar.intersect(a, 0.0, np.inf)))
    # a < 0: 0 unless b is an integer, then ±|a|^b; so [-M, M] if b's range holds one.
    _, m = ar.bounds(ar.exp(b * ar.log(ar.intersect(-a, 0.0, np.inf))))
    has_int = np.ceil(blo) <= bhi
    negative = ar.from_range(np.where(has_int, -m, 0.0), np.where(has_int, m, 0.0))
    # a == 0: powf(0, b) is 0 (b > 0), 1 (b == 0) or +inf (b < 0).
    at_zero = ar.from_range(np.zeros_like(blo),
                            np.where(blo < 0, np.inf, np.where(blo <= 0, 1.0, 0.0)))
    rest = ar.select(ar.lt(a, zero), negative, at_zero)
    return ar.select(ar.gt(a, zero), positive, rest)


def snap(ar, a, b):
    """NODE_MATH_SNAP: floor(safe_divide(a, b)) * b."""
    return ar.floor(ar.safe_divide(a, b)) * b


MATH_OPERATIONS: dict[str, Callable[..., Any]] = {
    "ADD": lambda ar, a, b, c: a + b,
    "SUBTRACT": lambda ar, a, b, c: a - b,
    "MULTIPLY": lambda ar, a, b, c: a * b,
    "DIVIDE": lambda ar, a, b, c: ar.safe_divide(a, b),
    "MULTIPLY_ADD": lambda ar, a, b, c: a * b + c,
    "POWER": lambda ar, a, b, c: safe_pow(ar, a, b),
    "LOGARITHM": lambda ar, a, b, c: ar.safe_log(a, b),
    "SQRT": lambda ar, a, b, c: ar.safe_sqrt(a),
    "INVERSE_SQRT": lambda ar, a, b, c: inverse_sqrt(ar, a),
    "ABSOLUTE": lambda ar, a, b, c: ar.abs(a),
    "EXPONENT": lambda ar, a, b, c: ar.exp(a),
    "MINIMUM": lambda ar, a, b, c: ar.min(a, b),
    "MAXIMUM": lambda ar, a, b, c: ar.max(a, b),
    "LESS_THAN": lambda ar, a, b, c: select_const(ar, ar.lt(a, b), 1.0, 0.0, a),
    "GREATER_THAN": lambda ar, a, b, c: select_const(ar, ar.gt(a, b), 1.0, 0.0, a),
    "SIGN": lambda ar, a, b, c: ar.sign(a),
    "COMPARE": lambda ar, a, b, c: compare(ar, a, b, c),
    "SMOOTH_MIN": lambda ar, a, b, c: smooth_min(ar, a, b, c),
    "SMOOTH_MAX": lambda ar, a, b, c: -smooth_min(ar, -a, -b, c),
    "ROUND": lambda ar, a, b, c: ar.floor(a + 0.5),
    "FLOOR": lambda ar, a, b, c: ar.floor(a),
    "CEIL": lambda ar, a, b, c: ar.ceil(a),
    "TRUNC": lambda ar, a, b, c: ar.trunc(a),
    "FRACT": lambda ar, a, b, c: ar.fract(a),
    "MODULO": lambda ar, a, b, c: ar.safe_modulo(a, b),
    "FLOORED_MODULO": lambda ar, a, b, c: ar.safe_floored_modulo(a, b),
    "WRAP": lambda ar, a, b, c: ar.wrap(a, b, c),
    "SNAP": lambda ar, a, b, c: snap(ar, a, b),
    "PINGPONG": lambda ar, a, b, c: ar.pingpong(a, b),
    "SINE": lambda ar, a, b, c: ar.sin(a),
    "COSINE": lambda ar, a, b, c: ar.cos(a),
    "TANGENT": lambda ar, a, b, c: ar.tan(a),
    "ARCSINE": lambda ar, a, b, c: ar.safe_asin(a),
    "ARCCOSINE": lambda ar, a, b, c: ar.safe_acos(a),
    "ARCTANGENT": lambda ar, a, b, c: ar.atan(a),
    "ARCTAN2": lambda ar, a, b, c: compatible_atan2(ar, a, b),
    "SINH": lambda ar, a, b, c: ar.sinh(a),
    "COSH": lambda ar, a, b, c: ar.cosh(a),
    "TANH": lambda ar, a, b, c: ar.tanh(a),
    "RADIANS": lambda ar, a, b, c: a * RADIANS_PER_DEGREE,
    "DEGREES": lambda ar, a, b, c: a * DEGREES_PER_RADIAN,
}


def math_operation(ar, operation: str, a, b, c):
    """svm_math(operation, a, b, c): one Math node operation on forms."""
    try:
        fn = MATH_OPERATIONS[operation]
    except KeyError:
        raise UnsupportedOptionError(f"math operation {operation!r} is not supported") from None
    return fn(ar, a, b, c)


@node("ShaderNodeMath")
def math_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Value = op(A, B, C), then clamped to [0, 1] when Use Clamp is on."""
    a = inp["Value"]
    b = inp.get("Value_001", a)
    c = inp.get("Value_002", a)
    result = math_operation(ar, node.props.get("operation", "ADD"), a, b, c)
    if node.props.get("use_clamp", False):
        result = ar.clamp(result, 0.0, 1.0)
    return {"Value": result}


# -- vectors ----------------------------------------------------------------------------

def _each(fn: Callable[..., Any], *vectors):
    """Apply a scalar function component-wise over 3-tuples."""
    return tuple(fn(*parts) for parts in zip(*vectors, strict=True))


def project(ar, a, b):
    """Cycles project(v, v_proj): (a·b / b·b) b, or 0 where b·b is 0."""
    k = ar.safe_divide(ar.dot(a, b), ar.dot(b, b))
    return tuple(k * bc for bc in b)


def reflect(ar, a, b):
    """a - 2 n (a·n) with n = safe_normalize(b) (NODE_VECTOR_MATH_REFLECT)."""
    n = ar.normalize(b)
    d = ar.dot(a, n)
    return tuple(ac - 2.0 * nc * d for ac, nc in zip(a, n, strict=True))


def refract(ar, a, b, eta):
    """Cycles refract(a, n, eta), n = safe_normalize(b): with k = 1 - eta²(1 - (n·a)²),
    0 where k < 0 (total internal reflection), else eta a - (eta n·a + sqrt(k)) n."""
    n = ar.normalize(b)
    d = ar.dot(n, a)
    k = 1.0 - eta * eta * (1.0 - d * d)
    w = eta * d + ar.safe_sqrt(k)
    zero = const_like(ar, 0.0, d)
    tir = ar.lt(k, zero)
    return tuple(ar.select(tir, zero, eta * ac - w * nc) for ac, nc in zip(a, n, strict=True))


def faceforward(ar, a, b, c):
    """Cycles faceforward(vector, incident, reference): a where c·b < 0, else -a."""
    facing = ar.lt(ar.dot(c, b), const_like(ar, 0.0, a[0]))
    return tuple(ar.select(facing, x, -x) for x in a)


def _vector(fn):
    """A vector-valued operation: returns (vector, value = 0)."""
    return lambda ar, a, b, c, s: (fn(ar, a, b, c, s), None)


def _value(fn):
    """A scalar-valued operation: returns (vector = 0, value)."""
    return lambda ar, a, b, c, s: (None, fn(ar, a, b, c, s))


def _componentwise(fn):
    """A vector operation applying a scalar Math function to each component of a and b."""
    return _vector(lambda ar, a, b, c, s: _each(lambda x, y: fn(ar, x, y), a, b))


VECTOR_OPERATIONS: dict[str, Callable[..., Any]] = {
    "ADD": _vector(lambda ar, a, b, c, s: _each(lambda x, y: x + y, a, b)),
    "SUBTRACT": _vector(lambda ar, a, b, c, s: _each(lambda x, y: x - y, a, b)),
    "MULTIPLY": _vector(lambda ar, a, b, c, s: _each(lambda x, y: x * y, a, b)),
    "DIVIDE": _componentwise(lambda ar, x, y: ar.safe_divide(x, y)),
    "MULTIPLY_ADD": _vector(lambda ar, a, b, c, s: _each(lambda x, y, z: x * y + z, a, b, c)),
    "CROSS_PRODUCT": _vector(lambda ar, a, b, c, s: ar.cross(a, b)),
    "PROJECT": _vector(lambda ar, a, b, c, s: project(ar, a, b)),
    "REFLECT": _vector(lambda ar, a, b, c, s: reflect(ar, a, b)),
    "REFRACT": _vector(lambda ar, a, b, c, s: refract(ar, a, b, s)),
    "FACEFORWARD": _vector(lambda ar, a, b, c, s: faceforward(ar, a, b, c)),
    "DOT_PRODUCT": _value(lambda ar, a, b, c, s: ar.dot(a, b)),
    "DISTANCE": _value(lambda ar, a, b, c, s: ar.distance(a, b)),
    "LENGTH": _value(lambda ar, a, b, c, s: ar.length(a)),
    "SCALE": _vector(lambda ar, a, b, c, s: tuple(x * s for x in a)),
    "NORMALIZE": _vector(lambda ar, a, b, c, s: ar.normalize(a)),
    "ABSOLUTE": _vector(lambda ar, a, b, c, s: tuple(ar.abs(x) for x in a)),
    "POWER": _componentwise(safe_pow),
    "SIGN": _vector(lambda ar, a, b, c, s: tuple(ar.sign(x) for x in a)),
    "MINIMUM": _componentwise(lambda ar, x, y: ar.min(x, y)),
    "MAXIMUM": _componentwise(lambda ar, x, y: ar.max(x, y)),
    "FLOOR": _vector(lambda ar, a, b, c, s: tuple(ar.floor(x) for x in a)),
    "CEIL": _vector(lambda ar, a, b, c, s: tuple(ar.ceil(x) for x in a)),
    "ROUND": _vector(lambda ar, a, b, c, s: tuple(ar.floor(x + 0.5) for x in a)),  # 5.1+
    "FRACTION": _vector(lambda ar, a, b, c, s: tuple(ar.fract(x) for x in a)),
    "MODULO": _componentwise(lambda ar, x, y: ar.safe_modulo(x, y)),
    "WRAP": _vector(lambda ar, a, b, c, s: _each(lambda x, y, z: ar.wrap(x, y, z), a, b, c)),
    "SNAP": _componentwise(snap),
    "SINE": _vector(lambda ar, a, b, c, s: tuple(ar.sin(x) for x in a)),
    "COSINE": _vector(lambda ar, a, b, c, s: tuple(ar.cos(x) for x in a)),
    "TANGENT": _vector(lambda ar, a, b, c, s: tuple(ar.tan(x) for x in a)),
}


def vector_math_operation(ar, operation: str, a, b, c, scale):
    """svm_vector_math: (vector, value) of one operation; the unused output is 0."""
    try:
        fn = VECTOR_OPERATIONS[operation]
    except KeyError:
        raise UnsupportedOptionError(
            f"vector math operation {operation!r} is not supported") from None
    vector, value = fn(ar, a, b, c, scale)
    zero = const_like(ar, 0.0, a[0])
    return (vector if vector is not None else (zero, zero, zero),
            value if value is not None else zero)


@node("ShaderNodeVectorMath")
def vector_math_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Vector / Value = op(A, B, C, Scale) (Scale feeds Scale and Refract's IOR ratio)."""
    a = inp["Vector"]
    b = inp.get("Vector_001", a)
    c = inp.get("Vector_002", a)
    scale = inp.get("Scale", const_like(ar, 1.0, a[0]))
    vector, value = vector_math_operation(ar, node.props.get("operation", "ADD"), a, b, c, scale)
    return {"Vector": vector, "Value": value}
