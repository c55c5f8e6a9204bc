"""Rigorous linear (Chebyshev-style) approximations of non-affine functions.

For f on [a, b] (per batch row) we pick the secant slope ``alpha`` and bound the
error e(x) = f(x) - alpha*x exactly: e is smooth, so its extremes over [a, b]
are at the ends or at critical points e'(x) = 0, i.e. f'(x) = alpha. Each
function supplies those candidates analytically (a superset is harmless: any
point of [a, b] only evaluates e at a real point). For convex/concave f this
is exactly the Chebyshev (best uniform) approximation. Rows where no valid
approximation exists get ``alpha = NaN`` and the caller falls back to the
interval hull (min-range with alpha = 0).

Every function returns ``(alpha, zeta, delta)``: f(x) in alpha*x + zeta +- delta
for x in [a, b], delta widened for float64 evaluation of e, ROUND_REL of the
function magnitude (float32 Cycles) and ROUND_ABS_TRANS.
"""

from __future__ import annotations

import numpy as np

from .rounding import HALF_PI, PI, ROUND_ABS_TRANS, ROUND_REL, TAU

EPS64 = 2.0**-49
NARROW = 2.0**-40


def cheb(f, a, b, cands, valid=None):
    """Secant-slope approximation of f on [a, b] with the exact error range."""
    with np.errstate(all="ignore"):
        fa, fb = f(a), f(b)
        w = b - a
        scale = np.maximum(np.abs(a), np.abs(b))
        wide = w > NARROW * scale
        alpha = np.where(wide, (fb - fa) / np.where(wide, w, 1.0), 0.0)
        alpha = np.where(np.isfinite(alpha), alpha, 0.0)
        ea, eb = fa - alpha * a, fb - alpha * b
        lo, hi = np.minimum(ea, eb), np.maximum(ea, eb)
        for x in cands(alpha, a, b):
            inside = (x > a) & (x < b)
            if not inside.any():
                continue
            ex = f(x) - alpha * x
            lo = np.where(inside, np.minimum(lo, ex), lo)
            hi = np.where(inside, np.maximum(hi, ex), hi)
        zeta = 0.5 * (lo + hi)
        delta = 0.5 * (hi - lo)
        fmag = np.maximum(np.abs(fa), np.abs(fb)) + np.abs(fb - fa) + (hi - lo)
        delta = (delta + ROUND_REL * fmag + EPS64 * (np.abs(alpha) * scale + np.abs(zeta))
                 + ROUND_ABS_TRANS)
        ok = np.isfinite(zeta) & np.isfinite(delta)
        if valid is not None:
            ok &= valid
    return np.where(ok, alpha, np.nan), zeta, delta


def _pm(x):
    return [x, -x]


def ap_exp(a, b):
    return cheb(np.exp, a, b, lambda al, a, b: [np.log(al)])


def ap_log(a, b):
    return cheb(np.log, a, b, lambda al, a, b: [1.0 / al], valid=a > 0)


def ap_sqrt(a, b):
    a, b = np.maximum(a, 0.0), np.maximum(b, 0.0)
    return cheb(np.sqrt, a, b, lambda al, a, b: [0.25 / (al * al)])


def ap_recip(a, b):
    return cheb(lambda x: 1.0 / x, a, b, lambda al, a, b: _pm(np.sqrt(-1.0 / al)),
                valid=(a > 0) | (b < 0))


def ap_abs(a, b):
    return cheb(np.abs, a, b, lambda al, a, b: [np.zeros_like(a)])


def ap_sqr(a, b):
    return cheb(np.square, a, b, lambda al, a, b: [0.5 * al])


def _sin_cands(al, a, b):
    th = np.arccos(np.clip(al, -1.0, 1.0))
    m = 0.5 * (a + b)
    return [th + TAU * np.round((m - th) / TAU), -th + TAU * np.round((m + th) / TAU)]


def _cos_cands(al, a, b):
    s = np.arcsin(np.clip(-al, -1.0, 1.0))
    m = 0.5 * (a + b)
    t = PI - s
    return [s + TAU * np.round((m - s) / TAU), t + TAU * np.round((m - t) / TAU)]


def ap_sin(a, b):
    return cheb(np.sin, a, b, _sin_cands, valid=(b - a) < 6.0)


def ap_cos(a, b):
    return cheb(np.cos, a, b, _cos_cands, valid=(b - a) < 6.0)


def ap_tan(a, b):
    with np.errstate(all="ignore"):
        same = np.floor((a + HALF_PI) / PI) == np.floor((b + HALF_PI) / PI)
        ok = same & (np.tan(a) <= np.tan(b)) & ((b - a) < 3.0)

    def cands(al, a, b):
        t = np.arctan(np.sqrt(np.maximum(al - 1.0, 0.0)))
        k = PI * np.round(0.5 * (a + b) / PI)
        return [t + k, -t + k]

    return cheb(np.tan, a, b, cands, valid=ok)


def _asin_cands(al, a, b):
    return _pm(np.sqrt(np.maximum(1.0 - 1.0 / (al * al), 0.0)))


def ap_asin(a, b):
    return cheb(np.arcsin, np.clip(a, -1, 1), np.clip(b, -1, 1), _asin_cands)


def ap_acos(a, b):
    return cheb(np.arccos, np.clip(a, -1, 1), np.clip(b, -1, 1), _asin_cands)


def ap_atan(a, b):
    return cheb(np.arctan, a, b, lambda al, a, b: _pm(np.sqrt(np.maximum(1.0 / al - 1.0, 0.0))))


def ap_sinh(a, b):
    return cheb(np.sinh, a, b, lambda al, a, b: _pm(np.arccosh(np.maximum(al, 1.0))))


def ap_cosh(a, b):
    return cheb(np.cosh, a, b, lambda al, a, b: [np.arcsinh(al)])


def ap_tanh(a, b):
    return cheb(np.tanh, a, b,
                lambda al, a, b: _pm(np.arctanh(np.sqrt(np.clip(1.0 - al, 0.0, 1.0)))))


def ap_pow_const(a, b, p):
    """x**p for constant p per row (integer p: any sign; otherwise x >= 0)."""
    p = np.broadcast_to(np.asarray(p, dtype=np.float64), np.shape(a))
    isint = np.isfinite(p) & (p == np.trunc(p))
    a = np.where(isint, a, np.maximum(a, 0.0))
    b = np.where(isint, b, np.maximum(b, 0.0))
    ok = (p >= 0) | (a > 0) | (b < 0)

    def cands(al, a, b):
        with np.errstate(all="ignore"):
            r = np.power(np.abs(al / p), 1.0 / (p - 1.0))
        return _pm(r)

    return cheb(lambda x: np.power(x, p), a, b, cands, valid=ok)


def _smooth(t):
    return (3.0 - 2.0 * t) * (t * t)


def _smoother(t):
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def ap_smooth_poly(a, b):
    def cands(al, a, b):
        r = np.sqrt(np.maximum(1.0 - al / 1.5, 0.0))
        return [0.5 * (1.0 + r), 0.5 * (1.0 - r)]

    return cheb(_smooth, np.clip(a, 0, 1), np.clip(b, 0, 1), cands)


def ap_smoother_poly(a, b):
    def cands(al, a, b):
        s = 4.0 * np.sqrt(np.maximum(al, 0.0) / 30.0)
        r1, r2 = np.sqrt(np.maximum(1.0 - s, 0.0)), np.sqrt(1.0 + s)
        return [0.5 * (1.0 + r1), 0.5 * (1.0 - r1), 0.5 * (1.0 + r2), 0.5 * (1.0 - r2)]

    return cheb(_smoother, np.clip(a, 0, 1), np.clip(b, 0, 1), cands)


def ap_floor(a, b):
    """floor: exact constant inside one cell; else the tighter of a constant band
    (floor a .. floor b) and x - 1/2 +- 1/2 (keeps correlation for wide ranges)."""
    with np.errstate(invalid="ignore", over="ignore"):
        ka, kb = np.floor(a), np.floor(b)
        band = 0.5 * (kb - ka)
        use_x = band > 0.5
        alpha = np.where(use_x, 1.0, 0.0)
        zeta = np.where(use_x, -0.5, 0.5 * (ka + kb))
        delta = np.where(use_x, 0.5 + ROUND_REL * np.maximum(np.abs(a), np.abs(b)), band)
        ok = np.isfinite(zeta) & np.isfinite(delta)
    return np.where(ok, alpha, np.nan), zeta, delta
