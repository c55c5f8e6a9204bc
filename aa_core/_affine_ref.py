"""Reference affine arithmetic (the fallback of _affine_fast).

A form is ``c + coef @ eps[ids] +- err`` per batch row, plus its interval hull
``[lo, hi]``:

* ``c`` (N,) centre, ``ids`` (K,) int64 symbol ids shared by the batch,
  ``coef`` (N, K), ``err`` (N,) a non-negative independent radius.
* AA: every non-affine op adds one fresh symbol; when K exceeds ``symbol_cap``
  the smallest columns are condensed into one fresh symbol (conservative).
* RAA: only the input symbols; non-affine errors accumulate into ``err``.

Rows that cannot be bounded are *unbounded*: ``c = 0, coef = 0, err = inf``;
the hull may still be finite. Bounds are the affine range intersected with the
hull; the same intersection is the input range of every non-affine
approximation. Arrays are never modified after a form is built (so forms can
share them).
"""

from __future__ import annotations

import numpy as np

from . import approx as ap
from . import interval as iv
from .affine_common import AffineMethods
from .composite import Composite, FormOperators, Truth, to_truth
from .rounding import INF, ROUND_REL
from .unary import UnaryMethods

EPS64 = 2.0**-49
RAD_SLACK = 1.0 + 2.0**-46
"""Covers float64 rounding in summing |coef| (K <= a few hundred terms)."""


class Affine(FormOperators):
    """An affine form over a batch (see module docstring)."""

    __slots__ = ("ar", "c", "ids", "coef", "err", "lo", "hi", "rad")
    __array_ufunc__ = None

    def __init__(self, ar, c, ids, coef, err, lo, hi, rad):
        self.ar, self.c, self.ids, self.coef, self.err = ar, c, ids, coef, err
        self.lo, self.hi, self.rad = lo, hi, rad

    @property
    def n(self) -> int:
        return self.c.shape[0]

    def __repr__(self):
        return f"Affine(K={self.ids.size}, bounds={self.ar.bounds(self)!r})"


def _arr(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


class AffineArithmetic(AffineMethods, UnaryMethods, Composite):
    """AA (``reduced=False``) or RAA (``reduced=True``) over batches."""

    form = Affine

    def __init__(self, reduced: bool = False, symbol_cap: int = 48, **_ignored):
        self.reduced = reduced
        self.name = "raa" if reduced else "aa"
        self.symbol_cap = max(int(symbol_cap), 2)
        self._next = 0
        self._no_ids = np.zeros(0, dtype=np.int64)

    # bookkeeping ------------------------------------------------------------

    def _const_form(self, v, n: int) -> Affine:
        v = np.broadcast_to(_arr(v), (n,))
        z = np.zeros(n)
        return Affine(self, v, self._no_ids, np.zeros((n, 0)), z, v, v, z)

    def _finish(self, c, ids, coef, err, lo, hi, linear_round: bool) -> Affine:
        """Build a form: repair non-finite rows, add linear rounding, condense."""
        s = np.abs(coef).sum(axis=1) if coef.shape[1] else np.zeros_like(c)
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~np.isfinite(c + s + err)
        if bad.any():
            c = np.where(bad, 0.0, c)
            coef = np.where(bad[:, None], 0.0, coef)
            err = np.where(bad, INF, err)
            s = np.where(bad, 0.0, s)
        if linear_round:
            err = err + ROUND_REL * (np.abs(c) + s + err)
        if ids.size > self.symbol_cap:
            c, ids, coef, s = self._condense(c, ids, coef, s)
        return Affine(self, c, ids, coef, err, lo, hi, (s + err) * RAD_SLACK)

    def _condense(self, c, ids, coef, s):
        """Keep the cap-1 largest columns; sum |rest| into one fresh symbol."""
        keep = self.symbol_cap - 1
        score = np.abs(coef).max(axis=0)
        order = np.sort(np.argsort(-score, kind="stable")[:keep])
        drop = np.ones(ids.size, dtype=bool)
        drop[order] = False
        rest = np.abs(coef[:, drop]).sum(axis=1) * (1.0 + 4 * EPS64)
        coef = np.concatenate([coef[:, order], rest[:, None]], axis=1)
        ids = np.concatenate([ids[order], self._fresh()])
        return c, ids, coef, np.abs(coef).sum(axis=1)

    def _align(self, a: Affine, b: Affine):
        """Common ids and both coefficient matrices over them."""
        if a.ids is b.ids or (a.ids.size == b.ids.size and np.array_equal(a.ids, b.ids)):
            return a.ids, a.coef, b.coef
        n = a.c.shape[0]
        if b.ids.size == 0:
            return a.ids, a.coef, np.zeros((n, a.ids.size))
        if a.ids.size == 0:
            return b.ids, np.zeros((n, b.ids.size)), b.coef
        ids = np.union1d(a.ids, b.ids)
        ca = np.zeros((n, ids.size))
        cb = np.zeros((n, ids.size))
        ca[:, np.searchsorted(ids, a.ids)] = a.coef
        cb[:, np.searchsorted(ids, b.ids)] = b.coef
        return ids, ca, cb

    def _tight(self, x: Affine):
        """The tightest known range: affine range intersected with the hull."""
        with np.errstate(invalid="ignore", over="ignore"):
            alo, ahi = x.c - x.rad, x.c + x.rad
        pos = x.rad > 0
        alo = np.where(pos, np.nextafter(alo, -INF), alo)
        ahi = np.where(pos, np.nextafter(ahi, INF), ahi)
        return iv.iv_intersect(x.lo, x.hi, alo, ahi)

    # construction -----------------------------------------------------------
    def inputs(self, lo: np.ndarray, hi: np.ndarray) -> list[Affine]:
        lo, hi = _arr(lo), _arr(hi)
        n, k = lo.shape
        ids = self._fresh(k)
        c = 0.5 * lo + 0.5 * hi
        r = np.maximum(hi - c, c - lo) * RAD_SLACK
        z = np.zeros(n)
        out = []
        for i in range(k):
            coef = np.zeros((n, k))
            coef[:, i] = r[:, i]
            out.append(Affine(self, c[:, i].copy(), ids, coef, z, lo[:, i].copy(),
                              hi[:, i].copy(), r[:, i] * RAD_SLACK))
        return out

    def _noise(self, c, r, lo, hi) -> Affine:
        """c +- r as a fresh symbol (AA) or error radius (RAA), with hull [lo, hi]."""
        n = c.shape[0]
        if self.reduced:
            return self._finish(c, self._no_ids, np.zeros((n, 0)), r, lo, hi, False)
        return self._finish(c, self._fresh(), r[:, None], np.zeros(n), lo, hi, False)

    def from_range(self, lo, hi) -> Affine:
        lo, hi = np.broadcast_arrays(_arr(lo), _arr(hi))
        if lo.ndim == 0:
            lo, hi = lo.reshape(1), hi.reshape(1)
        with np.errstate(invalid="ignore", over="ignore"):
            c = 0.5 * lo + 0.5 * hi
            r = np.maximum(hi - c, c - lo) * RAD_SLACK
        return self._noise(c, r, lo.copy(), hi.copy())

    def _unbounded(self, n: int) -> Affine:
        return self.from_range(np.full(n, -INF), np.full(n, INF))

    # linear operations --------------------------------------------------------
    def add(self, a, b):
        if not isinstance(a, Affine):
            a, b = b, a
        if not isinstance(b, Affine):
            if not isinstance(a, Affine):
                return _arr(a) + _arr(b)
            v = _arr(b)
            lo, hi = iv.iv_add(a.lo, a.hi, v, v)
            return self._finish(a.c + v, a.ids, a.coef, a.err, lo, hi, True)
        ids, ca, cb = self._align(a, b)
        lo, hi = iv.iv_add(a.lo, a.hi, b.lo, b.hi)
        return self._finish(a.c + b.c, ids, ca + cb, a.err + b.err, lo, hi, True)

    def sub(self, a, b):
        if a is b and isinstance(a, Affine):
            return self._const_form(np.zeros(a.c.shape[0]), a.c.shape[0])
        if isinstance(b, Affine):
            return self.add(a, self.neg(b))
        return self.add(a, -_arr(b))

    def _scale(self, a: Affine, v: np.ndarray) -> Affine:
        with np.errstate(invalid="ignore", over="ignore"):
            err = a.err * np.abs(v)
            err = np.where(np.isnan(err), 0.0, err)
            coef = a.coef * (v[:, None] if v.ndim else v)
        lo, hi = iv.iv_scale(a.lo, a.hi, v)
        return self._finish(a.c * v, a.ids, coef, err, lo, hi, True)

    def mul(self, a, b):
        if not isinstance(a, Affine):
            a, b = b, a
        if not isinstance(b, Affine):
            if not isinstance(a, Affine):
                return _arr(a) * _arr(b)
            return self._scale(a, _arr(b))
        if a is b:
            return self._unary(a, ap.ap_sqr, iv.iv_sqr)
        ids, ca, cb = self._align(a, b)
        al, ah = self._tight(a)
        bl, bh = self._tight(b)
        with np.errstate(invalid="ignore", over="ignore"):
            u = np.minimum(a.rad, np.maximum(a.c - al, ah - a.c))
            v = np.minimum(b.rad, np.maximum(b.c - bl, bh - b.c))
            c = a.c * b.c
            coef = a.c[:, None] * cb + b.c[:, None] * ca
            err = np.abs(a.c) * b.err + np.abs(b.c) * a.err
            quad = u * v
            mag = np.abs(c) + np.abs(coef).sum(axis=1) + err + quad
            quad = quad + ROUND_REL * mag
        lo, hi = iv.iv_mul(al, ah, bl, bh)
        return self._add_term(c, ids, coef, err, quad, lo, hi)

    def _add_term(self, c, ids, coef, err, delta, lo, hi) -> Affine:
        """Attach a new independent error ``delta`` (fresh symbol in AA)."""
        if self.reduced or not np.any(delta):
            return self._finish(c, ids, coef, err + delta, lo, hi, False)
        n, k = coef.shape
        full = np.empty((n, k + 1))
        full[:, :k] = coef
        full[:, k] = delta
        return self._finish(c, np.concatenate([ids, self._fresh()]), full, err, lo, hi, False)

    def div(self, a, b):
        if not isinstance(b, Affine):
            if not isinstance(a, Affine):
                with np.errstate(all="ignore"):
                    return _arr(a) / _arr(b)
            v = _arr(b)
            with np.errstate(divide="ignore"):
                out = self._scale(a, 1.0 / v)
            return self._with_hull(out, *iv.iv_div(a.lo, a.hi, v, v))
        r = self._unary(b, ap.ap_recip, iv.iv_recip)
        if not isinstance(a, Affine):
            out = self.mul(r, a)
            av = _arr(a)
            return self._with_hull(out, *iv.iv_div(av, av, b.lo, b.hi))
        out = self.mul(a, r)
        return self._with_hull(out, *iv.iv_div(*self._tight(a), *self._tight(b)))

    # non-affine unary machinery ---------------------------------------------
    def _unary(self, x, approx, ivf) -> Affine:
        """f(x) = alpha x + zeta +- delta over x's tight range; hull = ivf(tight range)."""
        tl, th = self._tight(x)
        lo, hi = ivf(tl, th)
        alpha, zeta, delta = approx(tl, th)
        bad = ~np.isfinite(alpha) | ~np.isfinite(x.err)
        if bad.any():
            with np.errstate(invalid="ignore", over="ignore"):
                hm = 0.5 * lo + 0.5 * hi
                hr = np.maximum(hi - hm, hm - lo)
            fin = np.isfinite(hm) & np.isfinite(hr)
            alpha = np.where(bad, 0.0, alpha)
            zeta = np.where(bad, np.where(fin, hm, 0.0), zeta)
            delta = np.where(bad, np.where(fin, hr, INF), delta)
        with np.errstate(invalid="ignore", over="ignore"):
            c = alpha * x.c + zeta
            coef = x.coef * alpha[:, None]
            err = np.where(alpha == 0, 0.0, np.abs(alpha) * x.err)
            delta = delta + EPS64 * (np.abs(alpha) * (np.abs(x.c) + x.rad) + np.abs(zeta))
        if np.all(alpha == 0):
            coef = np.zeros((x.c.shape[0], 0))
            return self._add_term(c, self._no_ids, coef, err, delta, lo, hi)
        return self._add_term(c, x.ids, coef, err, delta, lo, hi)

    # hull-tightened composites (never wider than IA) ---------------------------
    def min(self, a, b):
        out = Composite.min(self, a, b)
        return self._with_hull(out, *iv.iv_min(*self._bnd(a), *self._bnd(b)))

    def max(self, a, b):
        out = Composite.max(self, a, b)
        return self._with_hull(out, *iv.iv_max(*self._bnd(a), *self._bnd(b)))

    def _bnd(self, x):
        return self.bounds(x)

    # comparisons and selection ----------------------------------------------

    lt = iv.IntervalArithmetic.lt
    le = iv.IntervalArithmetic.le
    gt = iv.IntervalArithmetic.gt
    ge = iv.IntervalArithmetic.ge
    eq = iv.IntervalArithmetic.eq

    def select(self, cond, a, b):
        """a where cond surely holds, b where surely not, else (a+b)/2 +- max|a-b|/2."""
        c = to_truth(cond)
        t, f = c.surely_true, c.surely_false
        if isinstance(a, Affine) and t.all():
            return a
        if isinstance(b, Affine) and f.all():
            return b
        n = next((v.c.shape[0] for v in (a, b) if isinstance(v, Affine)), t.shape[0])
        a, b = self._lift(a, n), self._lift(b, n)
        ids, ca, cb = self._align(a, b)
        u = ~(t | f)
        tc, fc = t[:, None], f[:, None]
        with np.errstate(invalid="ignore", over="ignore"):
            cc = np.where(t, a.c, np.where(f, b.c, 0.5 * (a.c + b.c)))
            coef = np.where(tc, ca, np.where(fc, cb, 0.5 * (ca + cb)))
            err = np.where(t, a.err, np.where(f, b.err, 0.0))
            if u.any():
                dev = 0.5 * (np.abs(a.c - b.c) + np.abs(ca - cb).sum(axis=1))
                dev = dev + np.maximum(a.err, b.err)
                dev = dev + ROUND_REL * (np.abs(cc) + np.abs(coef).sum(axis=1) + dev)
                dev = np.where(u, dev, 0.0)
            else:
                dev = np.zeros(n)
        al, ah = self._tight(a)
        bl, bh = self._tight(b)
        lo = np.where(t, al, np.where(f, bl, np.minimum(al, bl)))
        hi = np.where(t, ah, np.where(f, bh, np.maximum(ah, bh)))
        return self._add_term(cc, ids, coef, err, dev, lo, hi)


__all__ = ["Affine", "AffineArithmetic", "Truth"]
