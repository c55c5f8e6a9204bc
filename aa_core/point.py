"""Point arithmetic: plain float arrays, the reference every range arithmetic must contain.

Every function is Cycles' float formula (intern/cycles/util/math_base.h and
kernel/svm/math_util.h) evaluated in float64 (or float32 with ``dtype``).
Invalid real operations (sqrt of a negative, log of 0) give NaN/inf here just
as in C; the ``safe_*`` variants are the ones Cycles' nodes use.
"""

from __future__ import annotations

import functools

import numpy as np

from .rounding import FLT_EPSILON
from .vectors import VectorOps


def _quiet(fn):
    """Silence numpy floating-point warnings (NaN/inf are part of C semantics)."""

    @functools.wraps(fn)
    def wrapper(*args, **kw):
        with np.errstate(all="ignore"):
            return fn(*args, **kw)

    return wrapper


class PointArithmetic(VectorOps):
    """Forms are float arrays of shape (N,); truths are bool arrays."""

    name = "point"

    def __init__(self, dtype=np.float64, **_ignored):
        self.dtype = np.dtype(dtype)

    def _a(self, x):
        return np.asarray(x, dtype=self.dtype)

    # construction ---------------------------------------------------------
    def inputs(self, lo: np.ndarray, hi: np.ndarray | None = None) -> list[np.ndarray]:
        """One form per column of ``lo`` (the point; ``hi`` is ignored)."""
        lo = np.asarray(lo, dtype=self.dtype)
        return [lo[:, i].copy() for i in range(lo.shape[1])]

    def const(self, value, n: int) -> np.ndarray:
        return np.broadcast_to(np.asarray(value, dtype=self.dtype), (n,)).copy()

    def from_range(self, lo, hi=None) -> np.ndarray:
        return self._a(lo)

    def linear(self, c0, terms, radius=0.0) -> np.ndarray:
        out = self._a(c0)
        for k, x in terms:
            out = out + k * x
        return out

    def intersect(self, x, lo, hi):
        return x

    def bounds(self, x) -> tuple[np.ndarray, np.ndarray]:
        x = self._a(x)
        return x, x

    def mid(self, x) -> np.ndarray:
        return self._a(x)

    # arithmetic as functions (same names in every arithmetic) --------------
    def add(self, a, b):
        return a + b

    def sub(self, a, b):
        return a - b

    def mul(self, a, b):
        return a * b

    @_quiet
    def div(self, a, b):
        return self._a(a) / b

    def neg(self, a):
        return -a

    # comparisons and selection --------------------------------------------
    def lt(self, a, b):
        return np.asarray(a < b)

    def le(self, a, b):
        return np.asarray(a <= b)

    def gt(self, a, b):
        return np.asarray(a > b)

    def ge(self, a, b):
        return np.asarray(a >= b)

    @_quiet
    def eq(self, a, b, eps=0.0):
        return np.asarray((a == b) | (np.abs(self._a(a) - b) <= eps))

    def ne(self, a, b):
        return np.asarray(a != b)

    def logical_and(self, a, b):
        return a & b

    def logical_or(self, a, b):
        return a | b

    def logical_not(self, a):
        return ~a

    def decided(self, cond):
        return np.ones(np.shape(cond), dtype=bool)

    def select(self, cond, a, b):
        return np.where(cond, a, b).astype(self.dtype)

    # elementary functions ---------------------------------------------------
    def abs(self, x):
        return np.abs(x)

    def sign(self, x):
        """Cycles compatible_signf: 0 at 0, else +-1."""
        x = self._a(x)
        return np.where(x == 0, 0.0, np.where(x < 0, -1.0, 1.0)).astype(self.dtype)

    def min(self, a, b):
        return np.minimum(a, b).astype(self.dtype)

    def max(self, a, b):
        return np.maximum(a, b).astype(self.dtype)

    @_quiet
    def sqrt(self, x):
        return np.sqrt(self._a(x))

    @_quiet
    def inversesqrt(self, x):
        """Cycles inversesqrtf: 1/sqrt(x) for x > 0, else 0."""
        x = self._a(x)
        return np.where(x > 0, 1.0 / np.sqrt(x), 0.0).astype(self.dtype)

    @_quiet
    def exp(self, x):
        return np.exp(self._a(x))

    @_quiet
    def log(self, x):
        return np.log(self._a(x))

    @_quiet
    def pow(self, a, b):
        """C powf: NaN for a negative base with a non-integer exponent."""
        return np.power(self._a(a), self._a(b))

    @_quiet
    def powi(self, x, n):
        """x**n for integer n (any sign of x)."""
        return np.power(self._a(x), self._a(np.asarray(n, dtype=np.float64)))

    @_quiet
    def sin(self, x):
        return np.sin(self._a(x))

    @_quiet
    def cos(self, x):
        return np.cos(self._a(x))

    @_quiet
    def tan(self, x):
        return np.tan(self._a(x))

    @_quiet
    def asin(self, x):
        return np.arcsin(self._a(x))

    @_quiet
    def acos(self, x):
        return np.arccos(self._a(x))

    @_quiet
    def atan(self, x):
        return np.arctan(self._a(x))

    @_quiet
    def atan2(self, y, x):
        return np.arctan2(self._a(y), self._a(x))

    @_quiet
    def sinh(self, x):
        return np.sinh(self._a(x))

    @_quiet
    def cosh(self, x):
        return np.cosh(self._a(x))

    @_quiet
    def tanh(self, x):
        return np.tanh(self._a(x))

    def floor(self, x):
        return np.floor(self._a(x))

    def ceil(self, x):
        return np.ceil(self._a(x))

    def round(self, x):
        """Cycles NODE_MATH_ROUND: floor(x + 0.5)."""
        return np.floor(self._a(x) + 0.5)

    def trunc(self, x):
        """Cycles NODE_MATH_TRUNC: x >= 0 ? floor(x) : ceil(x)."""
        x = self._a(x)
        return np.where(x >= 0, np.floor(x), np.ceil(x))

    def fract(self, x):
        """Cycles fractf: x - floor(x) (lies in [0, 1], 1 possible by rounding)."""
        x = self._a(x)
        return x - np.floor(x)

    @_quiet
    def fmod(self, a, b):
        """C fmodf: truncated modulo, sign of a."""
        return np.fmod(self._a(a), self._a(b))

    @_quiet
    def mod_integer(self, k, m: float):
        """mod_floored(k, m) for integer-valued k (see Composite.mod_integer)."""
        return self.mod_floored(k, m)

    def mod_floored(self, a, b):
        """a - floor(a / b) * b (no zero check; see safe_floored_modulo)."""
        a = self._a(a)
        return a - np.floor(a / b) * b

    @_quiet
    def wrap(self, x, vmax, vmin):
        """Cycles wrapf(value, max, min)."""
        x, vmax, vmin = self._a(x), self._a(vmax), self._a(vmin)
        rng = vmax - vmin
        out = x - rng * np.floor((x - vmin) / rng)
        return np.where(rng != 0, out, vmin).astype(self.dtype)

    @_quiet
    def pingpong(self, a, b):
        """Cycles pingpongf."""
        a, b = self._a(a), self._a(b)
        t = (a - b) / (b * 2.0)
        out = np.abs((t - np.floor(t)) * b * 2.0 - b)
        return np.where(b != 0, out, 0.0).astype(self.dtype)

    @_quiet
    def snap(self, a, b):
        """Cycles NODE_MATH_SNAP: floor(safe_divide(a, b)) * b."""
        return np.floor(self.safe_divide(a, b)) * b

    def step(self, edge, x):
        """GLSL step: x < edge ? 0 : 1."""
        return np.where(self._a(x) >= edge, 1.0, 0.0).astype(self.dtype)

    @_quiet
    def compare(self, a, b, eps=0.0):
        """Cycles NODE_MATH_COMPARE: |a - b| <= max(eps, FLT_EPSILON) ? 1 : 0."""
        a = self._a(a)
        hit = (a == b) | (np.abs(a - b) <= np.maximum(eps, FLT_EPSILON))
        return np.where(hit, 1.0, 0.0).astype(self.dtype)

    @_quiet
    def smoothstep(self, edge0, edge1, x):
        """Cycles smoothstep(edge0, edge1, x)."""
        x, e0, e1 = self._a(x), self._a(edge0), self._a(edge1)
        t = (x - e0) / (e1 - e0)
        mid = (3.0 - 2.0 * t) * (t * t)
        return np.where(x < e0, 0.0, np.where(x >= e1, 1.0, mid)).astype(self.dtype)

    @_quiet
    def smootherstep(self, edge0, edge1, x):
        """Cycles map_range smootherstep: t = clamp(safe_divide(x-e0, e1-e0), 0, 1)."""
        t = self.clamp(self.safe_divide(self._a(x) - edge0, self._a(edge1) - edge0), 0.0, 1.0)
        return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)

    def clamp(self, x, lo, hi):
        return np.minimum(np.maximum(self._a(x), lo), hi).astype(self.dtype)

    def mix(self, a, b, t):
        """Cycles mix: a + t * (b - a)."""
        return self._a(a) + t * (self._a(b) - a)

    # Blender-safe variants ----------------------------------------------
    @_quiet
    def safe_divide(self, a, b):
        a, b = self._a(a), self._a(b)
        return np.where(b != 0, a / b, 0.0).astype(self.dtype)

    @_quiet
    def safe_sqrt(self, x):
        return np.sqrt(np.maximum(self._a(x), 0.0))

    @_quiet
    def safe_log(self, a, b=None):
        """Cycles safe_logf(a, b) = log(a)/log(b), 0 if a<=0 or b<=0; 1-arg: natural."""
        a = self._a(a)
        if b is None:
            return np.where(a > 0, np.log(a), 0.0).astype(self.dtype)
        b = self._a(b)
        ok = (a > 0) & (b > 0)
        return np.where(ok, self.safe_divide(np.log(a), np.log(b)), 0.0).astype(self.dtype)

    @_quiet
    def safe_pow(self, a, b):
        """Cycles safe_powf: 0 if a < 0 and b is not an integer, else powf(a, b)."""
        a, b = self._a(a), self._a(b)
        bad = (a < 0) & (b != np.trunc(b))
        return np.where(bad, 0.0, np.power(a, b)).astype(self.dtype)

    @_quiet
    def safe_modulo(self, a, b):
        a, b = self._a(a), self._a(b)
        return np.where(b != 0, np.fmod(a, b), 0.0).astype(self.dtype)

    @_quiet
    def safe_floored_modulo(self, a, b):
        a, b = self._a(a), self._a(b)
        return np.where(b != 0, a - np.floor(a / b) * b, 0.0).astype(self.dtype)

    @_quiet
    def safe_asin(self, x):
        return np.arcsin(np.clip(self._a(x), -1.0, 1.0))

    @_quiet
    def safe_acos(self, x):
        return np.arccos(np.clip(self._a(x), -1.0, 1.0))

    # vectors (3-tuples of forms) -----------------------------------------
    @_quiet
    def normalize(self, a):
        """Cycles safe_normalize: a / length(a), or a itself where the length is 0."""
        n = self.length(a)
        return tuple(np.where(n != 0, c / n, c).astype(self.dtype) for c in a)
