"""Interval arithmetic (IA) on batches: forms carry ``lo`` and ``hi`` arrays of shape (N,).

The module-level ``iv_*`` functions work on bare ``(lo, hi)`` arrays; the affine
arithmetics reuse them for the interval hull they carry beside every form.
Every result end is rounded outward (see rounding.py); unbounded results are
``-inf``/``+inf`` ends and never NaN.
"""

from __future__ import annotations

import numpy as np

from .composite import Composite, FormOperators, Truth, to_truth
from .rounding import (
    BIG,
    HALF_PI,
    INF,
    PI,
    ROUND_ABS_TRANS,
    ROUND_REL,
    TAU,
    down,
    exact,
    outward,
    up,
)

T = ROUND_ABS_TRANS


def _nan0(x: np.ndarray) -> np.ndarray:
    """0 * inf products are 0 in real semantics (inf ends stand for unbounded reals)."""
    return np.where(np.isnan(x), 0.0, x)


# arithmetic --------------------------------------------------------------
def iv_add(al, ah, bl, bh):
    with np.errstate(invalid="ignore"):
        return outward(al + bl, ah + bh)


def iv_sub(al, ah, bl, bh):
    with np.errstate(invalid="ignore"):
        return outward(al - bh, ah - bl)


def iv_neg(al, ah):
    return -ah, -al


def iv_mul(al, ah, bl, bh):
    with np.errstate(invalid="ignore", over="ignore"):
        p1, p2, p3, p4 = (_nan0(al * bl), _nan0(al * bh), _nan0(ah * bl), _nan0(ah * bh))
    lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return outward(lo, hi)


def iv_scale(al, ah, v):
    """[al, ah] * v for a plain (scalar or (N,)) factor v."""
    with np.errstate(invalid="ignore", over="ignore"):
        p, q = _nan0(al * v), _nan0(ah * v)
    return outward(np.minimum(p, q), np.maximum(p, q))


def iv_sqr(al, ah):
    """x*x of one quantity: never negative."""
    with np.errstate(over="ignore"):
        ql, qh = al * al, ah * ah
    straddle = (al < 0) & (ah > 0)
    lo = np.where(straddle, 0.0, np.minimum(ql, qh))
    lo, hi = outward(lo, np.maximum(ql, qh))
    return np.maximum(lo, 0.0), hi


def iv_recip(bl, bh):
    ok = (bl > 0) | (bh < 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lo, hi = 1.0 / bh, 1.0 / bl
    lo, hi = outward(lo, hi)
    return np.where(ok, lo, -INF), np.where(ok, hi, INF)


def iv_div(al, ah, bl, bh):
    ok = (bl > 0) | (bh < 0)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        q = [_nan0(al / bl), _nan0(al / bh), _nan0(ah / bl), _nan0(ah / bh)]
    lo = np.minimum(np.minimum(q[0], q[1]), np.minimum(q[2], q[3]))
    hi = np.maximum(np.maximum(q[0], q[1]), np.maximum(q[2], q[3]))
    lo, hi = outward(lo, hi)
    zero = (al == 0) & (ah == 0)
    lo = np.where(ok, lo, np.where(zero, 0.0, -INF))
    hi = np.where(ok, hi, np.where(zero, 0.0, INF))
    return lo, hi


# elementary functions ------------------------------------------------------
def _mono(f, al, ah):
    with np.errstate(all="ignore"):
        return outward(f(al), f(ah), T)


def iv_exp(al, ah):
    return _mono(np.exp, al, ah)


def iv_log(al, ah):
    """Natural log over the positive part of the range (-inf where it reaches 0)."""
    lo, hi = _mono(np.log, np.maximum(al, 0.0), np.maximum(ah, 0.0))
    return lo, np.maximum(hi, lo)


def iv_sqrt(al, ah):
    """sqrt over the non-negative part of the range."""
    lo, hi = _mono(np.sqrt, np.maximum(al, 0.0), np.maximum(ah, 0.0))
    return np.maximum(lo, 0.0), hi


def iv_atan(al, ah):
    return _mono(np.arctan, al, ah)


def iv_sinh(al, ah):
    return _mono(np.sinh, al, ah)


def iv_tanh(al, ah):
    lo, hi = _mono(np.tanh, al, ah)
    return np.maximum(lo, -1.0), np.minimum(hi, 1.0)


def iv_asin(al, ah):
    """asin of the range clipped to [-1, 1] (Cycles safe_asinf)."""
    lo, hi = _mono(np.arcsin, np.clip(al, -1, 1), np.clip(ah, -1, 1))
    cap = HALF_PI * (1 + ROUND_REL)
    return np.maximum(lo, -cap), np.minimum(hi, cap)


def iv_acos(al, ah):
    """acos of the range clipped to [-1, 1] (Cycles safe_acosf)."""
    with np.errstate(all="ignore"):
        lo, hi = outward(np.arccos(np.clip(ah, -1, 1)), np.arccos(np.clip(al, -1, 1)), T)
    return np.maximum(lo, 0.0), hi


def iv_abs(al, ah):
    straddle = (al < 0) & (ah > 0)
    lo = np.where(straddle, 0.0, np.minimum(np.abs(al), np.abs(ah)))
    return lo, np.maximum(np.abs(al), np.abs(ah))


def iv_cosh(al, ah):
    ml, mh = iv_abs(al, ah)
    lo, hi = _mono(np.cosh, ml, mh)
    return np.maximum(lo, 1.0), hi


def _periodic(f, al, ah, top_phase, bottom_phase, period=TAU):
    """Range of a 2pi-periodic f in [-1, 1] with maxima at top_phase + k*period, etc."""
    with np.errstate(all="ignore"):
        fl, fh = f(al), f(ah)
        lo, hi = np.minimum(fl, fh), np.maximum(fl, fh)
        kt = np.ceil((al - top_phase) / period)
        kb = np.ceil((al - bottom_phase) / period)
        has_top = top_phase + kt * period <= ah
        has_bot = bottom_phase + kb * period <= ah
    wide = ~((ah - al) < period)
    hi = np.where(has_top | wide, 1.0, hi)
    lo = np.where(has_bot | wide, -1.0, lo)
    lo, hi = outward(lo, hi, T)
    return np.maximum(lo, -1.0), np.minimum(hi, 1.0)


def iv_sin(al, ah):
    return _periodic(np.sin, al, ah, HALF_PI, -HALF_PI)


def iv_cos(al, ah):
    return _periodic(np.cos, al, ah, 0.0, PI)


def iv_tan(al, ah):
    """tan: monotone between poles; unbounded when the range reaches a pole."""
    with np.errstate(all="ignore"):
        kl = np.floor((al + HALF_PI) / PI)
        kh = np.floor((ah + HALF_PI) / PI)
        tl, th = np.tan(al), np.tan(ah)
    ok = (kl == kh) & (tl <= th) & ((ah - al) < PI)
    lo, hi = outward(tl, th, T)
    return np.where(ok, lo, -INF), np.where(ok, hi, INF)


def iv_atan2(yl, yh, xl, xh):
    """atan2 has no interior extrema: corners, unless the box meets the origin or the cut."""
    with np.errstate(all="ignore"):
        c = [np.arctan2(y, x) for y in (yl, yh) for x in (xl, xh)]
    lo = np.minimum(np.minimum(c[0], c[1]), np.minimum(c[2], c[3]))
    hi = np.maximum(np.maximum(c[0], c[1]), np.maximum(c[2], c[3]))
    cut = (xl < 0) & (yl <= 0) & (yh >= 0)
    origin = (xl <= 0) & (xh >= 0) & (yl <= 0) & (yh >= 0)
    full = cut | origin
    lo, hi = outward(lo, hi, T)
    cap = PI * (1 + ROUND_REL)
    return np.where(full, -cap, lo), np.where(full, cap, hi)


def iv_floor(al, ah):
    return exact(np.floor(al), np.floor(ah))


def _is_int(p) -> np.ndarray:
    p = np.asarray(p, dtype=np.float64)
    return np.isfinite(p) & (p == np.trunc(p))


def iv_pow_const(al, ah, p):
    """x**p for a constant exponent p (scalar or (N,)), per row.

    Integer p: any sign of x (even p folds through 0, negative p is unbounded
    over 0). Non-integer p: the real part of the domain, x >= 0 (C powf gives
    NaN for negative bases).
    """
    p = np.broadcast_to(np.asarray(p, dtype=np.float64), np.shape(al))
    isint = _is_int(p)
    even = isint & (np.fmod(p, 2.0) == 0)
    straddle = (al < 0) & (ah > 0)
    # base range actually used: |x| for even integers, clipped for non-integers
    bl = np.where(even, np.where(straddle, 0.0, np.minimum(np.abs(al), np.abs(ah))), al)
    bh = np.where(even, np.maximum(np.abs(al), np.abs(ah)), ah)
    bl = np.where(isint, bl, np.maximum(bl, 0.0))
    bh = np.where(isint, bh, np.maximum(bh, 0.0))
    with np.errstate(all="ignore"):
        fl, fh = np.power(bl, p), np.power(bh, p)
    lo, hi = outward(np.minimum(fl, fh), np.maximum(fl, fh), T)
    pole = (p < 0) & (bl <= 0) & (bh >= 0)
    lo = np.where(pole, np.where(bl < 0, -INF, down(fh, T)), lo)
    hi = np.where(pole, np.where(bh > 0, INF, up(fl, T)), hi)
    one = p == 0
    return exact(np.where(one, 1.0, lo), np.where(one, 1.0, hi))


def iv_smooth_poly(al, ah):
    """3t^2 - 2t^3 for t in [0, 1] (monotone there; input clipped to [0, 1])."""
    tl, th = np.clip(al, 0.0, 1.0), np.clip(ah, 0.0, 1.0)
    return outward((3.0 - 2.0 * tl) * tl * tl, (3.0 - 2.0 * th) * th * th, T)


def iv_smoother_poly(al, ah):
    """6t^5 - 15t^4 + 10t^3 for t in [0, 1] (monotone there; input clipped)."""
    tl, th = np.clip(al, 0.0, 1.0), np.clip(ah, 0.0, 1.0)

    def f(t):
        return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)

    return outward(f(tl), f(th), T)


def iv_min(al, ah, bl, bh):
    return np.minimum(al, bl), np.minimum(ah, bh)


def iv_max(al, ah, bl, bh):
    return np.maximum(al, bl), np.maximum(ah, bh)


def iv_intersect(al, ah, bl, bh):
    """Intersection; if rounding made it empty, keep the (valid) first interval."""
    lo, hi = np.maximum(al, bl), np.minimum(ah, bh)
    bad = lo > hi
    return np.where(bad, al, lo), np.where(bad, ah, hi)


# the arithmetic ------------------------------------------------------------
class Interval(FormOperators):
    """An interval form: ``lo``, ``hi`` arrays of shape (N,)."""

    __slots__ = ("ar", "lo", "hi")
    __array_ufunc__ = None

    def __init__(self, ar, lo, hi):
        self.ar, self.lo, self.hi = ar, lo, hi

    def __repr__(self):
        return f"Interval(lo={self.lo!r}, hi={self.hi!r})"


class IntervalArithmetic(Composite):
    """Interval arithmetic over batches; see docs/design.md."""

    name = "ia"

    def __init__(self, **_ignored):
        pass

    # conversion -------------------------------------------------------------
    def _iv(self, x):
        if isinstance(x, Interval):
            return x.lo, x.hi
        a = np.asarray(x, dtype=np.float64)
        return a, a

    def _wrap(self, lohi):
        return Interval(self, lohi[0], lohi[1])

    def _n(self, *xs):
        for x in xs:
            if isinstance(x, Interval):
                return x.lo.shape[0]
        return None

    def is_form(self, x) -> bool:
        return isinstance(x, Interval)

    # construction ---------------------------------------------------------
    def inputs(self, lo: np.ndarray, hi: np.ndarray) -> list[Interval]:
        lo = np.asarray(lo, dtype=np.float64)
        hi = np.asarray(hi, dtype=np.float64)
        return [Interval(self, lo[:, i].copy(), hi[:, i].copy()) for i in range(lo.shape[1])]

    def const(self, value, n: int) -> Interval:
        v = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
        return Interval(self, v, v)

    def from_range(self, lo, hi) -> Interval:
        lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
        return Interval(self, *exact(lo, hi))

    def linear(self, c0, terms, radius=0.0) -> Interval:
        out = self._wrap(self._iv(c0))
        for k, x in terms:
            out = out + self.mul(k, x)
        r = np.abs(np.asarray(radius, dtype=np.float64))
        return Interval(self, down(out.lo - r), up(out.hi + r))

    def intersect(self, x, lo, hi) -> Interval:
        xl, xh = self._iv(x)
        n = np.shape(xl)
        lo = np.broadcast_to(np.asarray(lo, dtype=np.float64), n)
        hi = np.broadcast_to(np.asarray(hi, dtype=np.float64), n)
        return self._wrap(iv_intersect(xl, xh, lo, hi))

    def bounds(self, x) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = self._iv(x)
        return lo, hi

    def mid(self, x) -> np.ndarray:
        lo, hi = self._iv(x)
        with np.errstate(invalid="ignore", over="ignore"):
            m = 0.5 * lo + 0.5 * hi
        m = np.where(np.isfinite(m), m, np.where(np.isfinite(lo), lo, np.where(
            np.isfinite(hi), hi, 0.0)))
        return np.clip(m, lo, hi)

    # arithmetic -----------------------------------------------------------
    def add(self, a, b):
        return self._wrap(iv_add(*self._iv(a), *self._iv(b)))

    def sub(self, a, b):
        return self._wrap(iv_sub(*self._iv(a), *self._iv(b)))

    def mul(self, a, b):
        if a is b:
            return self._wrap(iv_sqr(*self._iv(a)))
        return self._wrap(iv_mul(*self._iv(a), *self._iv(b)))

    def div(self, a, b):
        return self._wrap(iv_div(*self._iv(a), *self._iv(b)))

    def neg(self, a):
        return self._wrap(iv_neg(*self._iv(a)))

    # comparisons -----------------------------------------------------------
    def _diff_bounds(self, a, b):
        return self.bounds(self.sub(a, b))

    def lt(self, a, b) -> Truth:
        lo, hi = self._diff_bounds(a, b)
        return Truth(lo < 0, hi >= 0)

    def le(self, a, b) -> Truth:
        lo, hi = self._diff_bounds(a, b)
        return Truth(lo <= 0, hi > 0)

    def gt(self, a, b) -> Truth:
        return self.lt(b, a)

    def ge(self, a, b) -> Truth:
        return self.le(b, a)

    def eq(self, a, b, eps=0.0) -> Truth:
        lo, hi = self._diff_bounds(a, b)
        eps = np.asarray(eps, dtype=np.float64)
        maybe_false = (lo < -eps) | (hi > eps) | ((eps == 0) & (lo < hi))
        return Truth((lo <= eps) & (hi >= -eps), maybe_false)

    def select(self, cond, a, b) -> Interval:
        c = to_truth(cond)
        al, ah = self._iv(a)
        bl, bh = self._iv(b)
        t = c.maybe_true & ~c.maybe_false
        f = c.maybe_false & ~c.maybe_true
        lo = np.where(t, al, np.where(f, bl, np.minimum(al, bl)))
        hi = np.where(t, ah, np.where(f, bh, np.maximum(ah, bh)))
        return Interval(self, lo, hi)

    # primitives ------------------------------------------------------------
    def _unary(self, fn, x):
        return self._wrap(fn(*self._iv(x)))

    def abs(self, x):
        return self._unary(iv_abs, x)

    def sqrt(self, x):
        return self._unary(iv_sqrt, x)

    def exp(self, x):
        return self._unary(iv_exp, x)

    def log(self, x):
        return self._unary(iv_log, x)

    def sin(self, x):
        return self._unary(iv_sin, x)

    def cos(self, x):
        return self._unary(iv_cos, x)

    def tan(self, x):
        return self._unary(iv_tan, x)

    def asin(self, x):
        return self._unary(iv_asin, x)

    def acos(self, x):
        return self._unary(iv_acos, x)

    def atan(self, x):
        return self._unary(iv_atan, x)

    def sinh(self, x):
        return self._unary(iv_sinh, x)

    def cosh(self, x):
        return self._unary(iv_cosh, x)

    def tanh(self, x):
        return self._unary(iv_tanh, x)

    def floor(self, x):
        return self._unary(iv_floor, x)

    def atan2(self, y, x):
        return self._wrap(iv_atan2(*self._iv(y), *self._iv(x)))

    def _pow_const(self, x, p):
        return self._wrap(iv_pow_const(*self._iv(x), p))

    def _smooth_poly(self, t):
        return self._unary(iv_smooth_poly, t)

    def _smoother_poly(self, t):
        return self._unary(iv_smoother_poly, t)

    # direct (tighter) versions of composites ------------------------------------
    def min(self, a, b):
        return self._wrap(iv_min(*self._iv(a), *self._iv(b)))

    def max(self, a, b):
        return self._wrap(iv_max(*self._iv(a), *self._iv(b)))


__all__ = ["BIG", "Interval", "IntervalArithmetic"]
