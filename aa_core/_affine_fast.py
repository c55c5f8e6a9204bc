"""Fast affine arithmetic (AA) and reduced affine arithmetic (RAA).

Same semantics as the reference implementation (``_affine_ref``, see its
docstring and docs/design.md), with a faster representation and fast paths:

* ``coef`` is stored symbol-major, shape (K, N) C-contiguous, so sums over the
  symbols (the radius) are K-1 vector adds and a per-row factor broadcasts
  over whole rows.
* Every fast path runs under ``np.errstate(all="raise")`` (underflow ignored):
  as long as no operation creates a NaN, an overflow or a division by zero,
  the result is built without any non-finite repair passes. The first such
  event raises ``FloatingPointError`` and the operation is recomputed by the
  reference implementation (which repairs non-finite rows); so the repair
  costs nothing when all values are finite. Infinities already present
  (unbounded rows: ``err = inf``, hull ends ``+-inf``) only propagate in the
  conservative direction without raising (``inf + x``, ``|inf|``, ``c - inf``);
  any ``0 * inf`` or ``inf - inf`` raises and falls back.
* The affine range of a form is rounded outward by a relative 2^-51 (at least
  one ulp, proven below in ``_tight``) instead of ``np.nextafter``; the tight
  range is cached on the form.
* Hull and rounding passes are fused where possible (``_fastround``).
"""

from __future__ import annotations

import numpy as np

from . import _affine_ref as ref
from . import approx as ap
from . import interval as iv
from ._fastround import down, up
from .affine_common import AffineMethods
from .composite import Composite, FormOperators, Truth, to_truth
from .rounding import ROUND_REL
from .unary import UnaryMethods

EPS64 = 2.0**-49
RAD_SLACK = ref.RAD_SLACK
TIGHT = 2.0**-51
"""Relative outward step of the affine range: >= 2 ulp of the rounded end."""
_RAISE = {"all": "raise", "under": "ignore"}


class Affine(FormOperators):
    """An affine form over a batch: ``c`` (N,), ``ids`` (K,), ``coef`` (K, N), ``err``,
    hull ``lo, hi`` and ``rad`` = sum |coef| + err (rounded up)."""

    __slots__ = ("ar", "c", "ids", "coef", "err", "lo", "hi", "rad", "_t")
    __array_ufunc__ = None

    def __init__(self, ar, c, ids, coef, err, lo, hi, rad):
        self.ar, self.c, self.ids, self.coef, self.err = ar, c, ids, coef, err
        self.lo, self.hi, self.rad = lo, hi, rad
        self._t = None

    @property
    def n(self) -> int:
        return self.c.shape[0]

    def __repr__(self):
        return f"Affine(K={self.ids.size}, bounds={self.ar.bounds(self)!r})"


def _arr(x) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _sum_abs(coef: np.ndarray, like: np.ndarray) -> np.ndarray:
    k = coef.shape[0]
    if k == 0:
        return np.zeros_like(like)
    if k == 1:
        return np.abs(coef[0])
    if k > 4:
        return np.abs(coef).sum(axis=0)
    s = np.abs(coef[0])
    for i in range(1, k):
        s += np.abs(coef[i])
    return s


def _ap_clamp(a, b, lo, hi):
    """Chebyshev approximation of clip(x, lo, hi) on [a, b]: the error of the secant
    is extreme at the ends or at the kinks lo, hi (the only critical points)."""
    def cands(al, a, b):
        return [np.broadcast_to(lo, a.shape), np.broadcast_to(hi, a.shape)]

    return ap.cheb(lambda x: np.clip(x, lo, hi), a, b, cands)


class AffineArithmetic(AffineMethods, UnaryMethods, Composite):
    """AA (``reduced=False``) or RAA (``reduced=True``) over batches."""

    form = Affine

    def __init__(self, reduced: bool = False, symbol_cap: int = 48, **_ignored):
        self.reduced = reduced
        self.name = "raa" if reduced else "aa"
        self.symbol_cap = max(int(symbol_cap), 2)
        self._next = 0
        self._no_ids = np.zeros(0, dtype=np.int64)
        self._ref = ref.AffineArithmetic(reduced=reduced, symbol_cap=symbol_cap)
        self._ref._fresh = self._fresh  # one id counter for both

    # bookkeeping ------------------------------------------------------------

    def _to_ref(self, x):
        if isinstance(x, Affine):
            return ref.Affine(self._ref, x.c, x.ids, x.coef.T, x.err, x.lo, x.hi, x.rad)
        if isinstance(x, tuple):
            return tuple(self._to_ref(v) for v in x)
        return x

    def _from_ref(self, y):
        if isinstance(y, ref.Affine):
            return Affine(self, y.c, y.ids, np.ascontiguousarray(y.coef.T), y.err, y.lo, y.hi,
                          y.rad)
        if isinstance(y, tuple):
            return tuple(self._from_ref(v) for v in y)
        return y

    def _slow(self, name, *args):
        """The reference implementation of method ``name`` (non-finite repair path)."""
        return self._from_ref(getattr(self._ref, name)(*[self._to_ref(a) for a in args]))

    def _const_form(self, v, n: int) -> Affine:
        v = np.broadcast_to(_arr(v), (n,))
        z = np.zeros(n)
        return Affine(self, v, self._no_ids, np.zeros((0, n)), z, v, v, z)

    def _build(self, c, ids, coef, err, lo, hi, linear_round: bool, s=None) -> Affine:
        """A form from fresh parts (inside a raising errstate): rounding, condensing, rad."""
        if s is None:
            s = _sum_abs(coef, c)
        if linear_round:
            t = np.abs(c)
            t += s
            t += err
            t *= ROUND_REL
            err = err + t
        if ids.size > self.symbol_cap:
            ids, coef, s = self._condense(ids, coef)
        rad = s + err
        rad *= RAD_SLACK
        return Affine(self, c, ids, coef, err, lo, hi, rad)

    def _condense(self, ids, coef):
        """Keep the cap-1 largest rows; sum |rest| into one fresh symbol."""
        keep = self.symbol_cap - 1
        score = np.abs(coef).max(axis=1)
        order = np.sort(np.argsort(-score, kind="stable")[:keep])
        drop = np.ones(ids.size, dtype=bool)
        drop[order] = False
        rest = np.abs(coef[drop]).sum(axis=0) * (1.0 + 4 * EPS64)
        out = np.empty((keep + 1, coef.shape[1]))
        out[:keep] = coef[order]
        out[keep] = rest
        ids = np.concatenate([ids[order], self._fresh()])
        return ids, out, _sum_abs(out, rest)

    def _align(self, a: Affine, b: Affine):
        """Common ids and both coefficient matrices over them ((K, N) each)."""
        if a.ids is b.ids or (a.ids.size == b.ids.size and np.array_equal(a.ids, b.ids)):
            return a.ids, a.coef, b.coef
        n = a.c.shape[0]
        if b.ids.size == 0:
            return a.ids, a.coef, np.zeros((a.ids.size, n))
        if a.ids.size == 0:
            return b.ids, np.zeros((b.ids.size, n)), b.coef
        ids = np.union1d(a.ids, b.ids)
        ca = np.zeros((ids.size, n))
        cb = np.zeros((ids.size, n))
        ca[np.searchsorted(ids, a.ids)] = a.coef
        cb[np.searchsorted(ids, b.ids)] = b.coef
        return ids, ca, cb

    def _combine(self, a: Affine, b: Affine, sub: bool):
        """ids and a.coef +- b.coef over the union of ids (fresh array)."""
        if a.ids is b.ids or (a.ids.size == b.ids.size and np.array_equal(a.ids, b.ids)):
            return a.ids, (a.coef - b.coef) if sub else (a.coef + b.coef)
        if b.ids.size == 0:
            return a.ids, a.coef
        if a.ids.size == 0:
            return b.ids, (-b.coef if sub else b.coef)
        ids = np.union1d(a.ids, b.ids)
        out = np.zeros((ids.size, a.c.shape[0]))
        out[np.searchsorted(ids, a.ids)] = a.coef
        ib = np.searchsorted(ids, b.ids)
        if sub:
            out[ib] -= b.coef
        else:
            out[ib] += b.coef
        return ids, out

    def _tight(self, x: Affine):
        """Affine range (rounded outward) intersected with the hull; cached.

        ``t = fl(c - rad)`` is within half an ulp of the real ``c - rad``;
        ``w = |t| 2^-51 >= 2 ulp(t)`` is exact (a power-of-two scaling), so
        ``fl(t - w) <= t - 1.5 ulp(t)`` is below the real end. Subnormal
        differences are exact. Infinite radii give infinite ends.
        """
        if x._t is not None:
            return x._t
        with np.errstate(invalid="ignore", over="ignore"):
            t1 = x.c - x.rad
            w = np.abs(t1)
            w *= TIGHT
            t1 -= w
            t2 = x.c + x.rad
            w = np.abs(t2, out=w)
            w *= TIGHT
            t2 += w
        lo = np.maximum(x.lo, t1, out=t1)
        hi = np.minimum(x.hi, t2, out=t2)
        bad = lo > hi
        if bad.any():
            lo = np.where(bad, x.lo, lo)
            hi = np.where(bad, x.hi, hi)
        lo.flags.writeable = False  # cached and shared: never modified
        hi.flags.writeable = False
        x._t = (lo, hi)
        return x._t

    # construction -----------------------------------------------------------
    def inputs(self, lo: np.ndarray, hi: np.ndarray) -> list[Affine]:
        return [self._from_ref(f) for f in self._ref.inputs(lo, hi)]

    def from_range(self, lo, hi) -> Affine:
        return self._from_ref(self._ref.from_range(lo, hi))

    def _unbounded(self, n: int) -> Affine:
        return self._from_ref(self._ref._unbounded(n))

    # linear operations --------------------------------------------------------
    def _addsub(self, a, b, sub: bool):
        if not isinstance(b, Affine):
            v = _arr(b)
            if sub:
                lo, hi = down(a.lo - v), up(a.hi - v)
                c = a.c - v
            else:
                lo, hi = down(a.lo + v), up(a.hi + v)
                c = a.c + v
            return self._build(c, a.ids, a.coef, a.err, lo, hi, True)
        if not isinstance(a, Affine):  # v - b
            v = _arr(a)
            lo, hi = down(v - b.hi), up(v - b.lo)
            return self._build(v - b.c, b.ids, -b.coef, b.err, lo, hi, True)
        ids, coef = self._combine(a, b, sub)
        if sub:
            lo, hi = down(a.lo - b.hi), up(a.hi - b.lo)
            c = a.c - b.c
        else:
            lo, hi = down(a.lo + b.lo), up(a.hi + b.hi)
            c = a.c + b.c
        return self._build(c, ids, coef, a.err + b.err, lo, hi, True)

    def add(self, a, b):
        if not isinstance(a, Affine):
            a, b = b, a
        if not isinstance(a, Affine):
            return _arr(a) + _arr(b)
        try:
            with np.errstate(**_RAISE):
                return self._addsub(a, b, False)
        except FloatingPointError:
            return self._slow("add", a, b)

    def sub(self, a, b):
        if a is b and isinstance(a, Affine):
            return self._const_form(np.zeros(a.c.shape[0]), a.c.shape[0])
        if not isinstance(a, Affine) and not isinstance(b, Affine):
            return _arr(a) - _arr(b)
        try:
            with np.errstate(**_RAISE):
                return self._addsub(a, b, True)
        except FloatingPointError:
            return self._slow("sub", a, b)

    def _scale(self, a: Affine, v: np.ndarray, div=None) -> Affine:
        """a * v; with ``div`` (v = 1/div) the hull is the IA quotient a.hull / div."""
        av = np.abs(v)
        err = a.err * av
        coef = a.coef * v
        if div is None:
            p, q = a.lo * v, a.hi * v
        else:
            p, q = a.lo / div, a.hi / div
        if v.ndim == 0:
            if v >= 0:
                lo, hi = down(p), up(q)
            else:
                lo, hi = down(q), up(p)
        else:
            lo, hi = down(np.minimum(p, q)), up(np.maximum(p, q))
        return self._build(a.c * v, a.ids, coef, err, lo, hi, True)

    def mul(self, a, b):
        if not isinstance(a, Affine):
            a, b = b, a
        if not isinstance(b, Affine):
            if not isinstance(a, Affine):
                return _arr(a) * _arr(b)
            try:
                with np.errstate(**_RAISE):
                    return self._scale(a, _arr(b))
            except FloatingPointError:
                return self._slow("mul", a, b)
        if a is b:
            return self._unary(a, ap.ap_sqr, iv.iv_sqr)
        try:
            with np.errstate(**_RAISE):
                return self._mul2(a, b)
        except FloatingPointError:
            return self._slow("mul", a, b)

    def _mul2(self, a: Affine, b: Affine) -> Affine:
        ids, ca, cb = self._align(a, b)
        al, ah = self._tight(a)
        bl, bh = self._tight(b)
        u = np.minimum(a.rad, np.maximum(a.c - al, ah - a.c))
        v = np.minimum(b.rad, np.maximum(b.c - bl, bh - b.c))
        c = a.c * b.c
        coef = cb * a.c
        coef += ca * b.c
        err = np.abs(a.c) * b.err
        err += np.abs(b.c) * a.err
        quad = u * v
        s = _sum_abs(coef, c)
        mag = np.abs(c)
        mag += s
        mag += err
        mag += quad
        mag *= ROUND_REL
        quad += mag
        lo, hi = iv.iv_mul(al, ah, bl, bh)
        return self._add_term(c, ids, coef, err, quad, lo, hi, s)

    def _add_term(self, c, ids, coef, err, delta, lo, hi, s=None) -> Affine:
        """Attach a new independent error ``delta`` >= 0 (fresh symbol in AA)."""
        if self.reduced:
            return self._build(c, ids, coef, err + delta, lo, hi, False, s)
        if not delta.any():
            return self._build(c, ids, coef, err, lo, hi, False, s)
        k, n = coef.shape
        full = np.empty((k + 1, n))
        full[:k] = coef
        full[k] = delta
        if s is not None:
            s = s + delta
        return self._build(c, np.concatenate([ids, self._fresh()]), full, err, lo, hi, False, s)

    def div(self, a, b):
        if not isinstance(b, Affine):
            if not isinstance(a, Affine):
                with np.errstate(all="ignore"):
                    return _arr(a) / _arr(b)
            v = _arr(b)
            try:
                with np.errstate(**_RAISE):
                    return self._scale(a, 1.0 / v, div=v)
            except FloatingPointError:
                return self._slow("div", a, b)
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
        try:
            with np.errstate(**_RAISE):
                return self._unary_fast(x, approx, ivf)
        except FloatingPointError:
            return self._from_ref(self._ref._unary(self._to_ref(x), approx, ivf))

    def _unary_fast(self, x, approx, ivf):
        tl, th = self._tight(x)
        lo, hi = ivf(tl, th)
        alpha, zeta, delta = approx(tl, th)
        # rows without a valid approximation (alpha NaN) or unbounded input: reference path
        chk = alpha.sum() + x.rad.sum()
        if chk - chk != 0:
            raise FloatingPointError
        aa = np.abs(alpha)
        c = alpha * x.c
        c += zeta
        coef = x.coef * alpha
        err = aa * x.err
        t = np.abs(x.c)
        t += x.rad
        t *= aa
        t += np.abs(zeta)
        t *= EPS64
        delta = delta + t
        if not alpha.any():
            k = x.c.shape[0]
            return self._add_term(c, self._no_ids, np.zeros((0, k)), err, delta, lo, hi)
        return self._add_term(c, x.ids, coef, err, delta, lo, hi)

    # hull-tightened composites (never wider than IA) ---------------------------
    def clamp(self, x, lo, hi):
        """Against plain bounds: one Chebyshev step of the piecewise-linear clamp
        (kinks as critical points), hull [clip(a), clip(b)] = the IA result."""
        if isinstance(x, Affine) and not isinstance(lo, Affine) and not isinstance(hi, Affine):
            return self._clamp(x, _arr(lo), _arr(hi))
        return Composite.clamp(self, x, lo, hi)

    def _clamp(self, x, lo, hi):
        def approx(a, b):
            return _ap_clamp(a, b, lo, hi)

        def ivf(a, b):
            return np.clip(a, lo, hi), np.clip(b, lo, hi)

        return self._unary(x, approx, ivf)

    def min(self, a, b):
        if isinstance(a, Affine) != isinstance(b, Affine):
            x, v = (a, b) if isinstance(a, Affine) else (b, a)
            return self._clamp(x, np.array(-np.inf), _arr(v))
        out = Composite.min(self, a, b)
        return self._with_hull(out, *iv.iv_min(*self.bounds(a), *self.bounds(b)))

    def max(self, a, b):
        if isinstance(a, Affine) != isinstance(b, Affine):
            x, v = (a, b) if isinstance(a, Affine) else (b, a)
            return self._clamp(x, _arr(v), np.array(np.inf))
        out = Composite.max(self, a, b)
        return self._with_hull(out, *iv.iv_max(*self.bounds(a), *self.bounds(b)))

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
        if t.all():
            if isinstance(a, Affine):
                return a
            if not isinstance(b, Affine):
                return self._const_form(_arr(a), t.shape[0])
        if f.all():
            if isinstance(b, Affine):
                return b
            if not isinstance(a, Affine):
                return self._const_form(_arr(b), t.shape[0])
        try:
            with np.errstate(**_RAISE):
                return self._select(t, f, a, b)
        except FloatingPointError:
            return self._slow("select", Truth(c.maybe_true, c.maybe_false), a, b)

    def _select(self, t, f, a, b):
        n = next((v.c.shape[0] for v in (a, b) if isinstance(v, Affine)), t.shape[0])
        a, b = self._lift(a, n), self._lift(b, n)
        ids, ca, cb = self._align(a, b)
        u = ~(t | f)
        al, ah = self._tight(a)
        bl, bh = self._tight(b)
        if u.any():
            cc = np.where(t, a.c, np.where(f, b.c, 0.5 * (a.c + b.c)))
            coef = np.where(t, ca, np.where(f, cb, 0.5 * (ca + cb)))
            err = np.where(t, a.err, np.where(f, b.err, 0.0))
            dev = _sum_abs(ca - cb, a.c)
            dev += np.abs(a.c - b.c)
            dev *= 0.5
            dev += np.maximum(a.err, b.err)
            s = _sum_abs(coef, cc)
            m = np.abs(cc)
            m += s
            m += dev
            m *= ROUND_REL
            dev += m
            dev = np.where(u, dev, 0.0)
            lo = np.where(t, al, np.where(f, bl, np.minimum(al, bl)))
            hi = np.where(t, ah, np.where(f, bh, np.maximum(ah, bh)))
            return self._add_term(cc, ids, coef, err, dev, lo, hi, s)
        # every row decided: pick rows, no new error term
        cc = np.where(t, a.c, b.c)
        coef = np.where(t, ca, cb)
        err = np.where(t, a.err, b.err)
        lo = np.where(t, al, bl)
        hi = np.where(t, ah, bh)
        return self._build(cc, ids, coef, err, lo, hi, False)


__all__ = ["Affine", "AffineArithmetic", "Truth"]
