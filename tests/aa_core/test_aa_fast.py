"""The fast paths of aa_core (``_fastround``, ``_affine_fast``) against their references."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.aa_core import _fastround as F
from affine_bake.aa_core import arithmetic
from affine_bake.aa_core import rounding as R
from affine_bake.aa_core._affine_ref import AffineArithmetic as RefAffine

SPECIALS = np.array([np.inf, -np.inf, np.nan, 0.0, -0.0, 1e308, -1e308, R.BIG, -R.BIG,
                     5e-324, 1.0])


def test_fast_rounding_bit_identical_to_reference():
    rng = np.random.default_rng(0)
    for trial in range(3000):
        n = int(rng.integers(1, 20))
        if trial % 2:
            x = rng.choice(SPECIALS, n)
        else:
            x = rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, n)
        if trial % 3 == 0:
            x = np.where(rng.random(n) < 0.5, x, rng.choice(SPECIALS, n))
        for a in (R.ROUND_ABS, R.ROUND_ABS_TRANS):
            assert np.array_equal(R.ref_down(x, a), F.down(x, a), equal_nan=True)
            assert np.array_equal(R.ref_up(x, a), F.up(x, a), equal_nan=True)
        y = rng.permutation(x)
        for u, v in zip(R.ref_exact(x, y), F.exact(x, y), strict=True):
            assert np.array_equal(u, v, equal_nan=True)


def _boxes(rng, n):
    c = rng.uniform(-3, 3, (n, 2))
    w = 10.0 ** rng.uniform(-9, 0.5, (n, 2))
    w[rng.random((n, 2)) < 0.1] = 0.0
    return c - w / 2, c + w / 2


def _samples(rng, lo, hi, s):
    t = rng.random((lo.shape[0], s, lo.shape[1]))
    t[:, 0], t[:, 1] = 0.0, 1.0
    return np.clip(lo[:, None] + t * (hi - lo)[:, None], lo[:, None], hi[:, None])


FAST_OPS = {
    "clamp_scalar": lambda ar, u, v, k: ar.clamp(u, -0.5, 0.75),
    "clamp_array": lambda ar, u, v, k: ar.clamp(u * v, k - 1.0, k + 0.5),
    "min_const": lambda ar, u, v, k: ar.min(u, 0.3),
    "max_const_left": lambda ar, u, v, k: ar.max(-1.0, u * 2.0),
    "min_array": lambda ar, u, v, k: ar.min(k, ar.sin(u) + v),
    "div_scalar": lambda ar, u, v, k: (u - v) / -3.0,
    "div_array": lambda ar, u, v, k: (u + 1.0) / k,
    "div_zero": lambda ar, u, v, k: u / 0.0 + 0.0,
    "select_const": lambda ar, u, v, k: ar.select(ar.gt(u, 10.0), 1.0, 2.0) * v,
    "smoothstep": lambda ar, u, v, k: ar.smoothstep(0.0, 1.0, u * v + 0.5),
    "chain": lambda ar, u, v, k: ar.tanh(ar.clamp(u, -1.0, 1.0) * v - ar.max(v, 0.0)),
}


@pytest.mark.parametrize("name", sorted(FAST_OPS))
@pytest.mark.parametrize("kind", ["aa", "raa"])
def test_fast_paths_sound_dense(name, kind):
    """Dense samples inside the bounds; bounds never NaN; never wider than IA."""
    fn = FAST_OPS[name]
    rng = np.random.default_rng(len(name))
    n, s = 600, 40
    lo, hi = _boxes(rng, n)
    k = rng.uniform(-2, 2, n)
    k[::7] = 0.0
    ar = arithmetic(kind)
    with np.errstate(all="ignore"):
        blo, bhi = (np.broadcast_to(b, (n,)) for b in ar.bounds(fn(ar, *ar.inputs(lo, hi), k)))
    assert not np.isnan(blo).any() and not np.isnan(bhi).any() and (blo <= bhi).all()
    ia = arithmetic("ia")
    with np.errstate(all="ignore"):
        ilo, ihi = (np.broadcast_to(b, (n,)) for b in ia.bounds(fn(ia, *ia.inputs(lo, hi), k)))
    fin = np.isfinite(ihi - ilo)
    assert ((bhi - blo)[fin] <= (ihi - ilo)[fin] * (1 + 1e-9) + 1e-300).all()
    x = _samples(rng, lo, hi, s)
    pt = arithmetic("point")
    with np.errstate(all="ignore"):
        val = fn(pt, x[..., 0].ravel(), x[..., 1].ravel(), np.repeat(k, s))
    val = np.broadcast_to(val, (n * s,))
    rl, rh = np.repeat(blo, s), np.repeat(bhi, s)
    real = ~np.isnan(val)
    assert not (real & ((val < rl) | (val > rh))).any()


def test_fast_engine_close_to_reference():
    """The fast engine's bounds match the reference engine's to rounding level."""
    rng = np.random.default_rng(5)
    lo, hi = _boxes(rng, 2000)
    for reduced in (False, True):
        for fast, refr in ((arithmetic("raa" if reduced else "aa"), RefAffine(reduced=reduced)),):
            out = []
            for ar in (fast, refr):
                u, v = ar.inputs(lo, hi)
                w = (ar.sin(u * 3.0 + v) * ar.exp(-(u * u))
                     + ar.sqrt(ar.abs(v) + 0.1) / (u * u + 1.0))
                out.append(ar.bounds(ar.select(ar.gt(w, 0.0), w * 2.0, w - 1.0)))
            wf = out[0][1] - out[0][0]
            wr = out[1][1] - out[1][0]
            assert np.allclose(wf, wr, rtol=1e-5, atol=1e-12)


def test_fast_engine_falls_back_on_non_finite():
    """Unbounded rows take the reference repair path: still sound, never NaN."""
    for kind in ("aa", "raa"):
        ar = arithmetic(kind)
        x, = ar.inputs(np.array([[-1.0], [0.5], [2.0]]), np.array([[1.0], [1.0], [3.0]]))
        inf = 1.0 / x
        for f in (inf * 0.0, inf - inf, inf / 0.0, ar.clamp(inf, 0.0, 1.0), ar.min(inf, 2.0),
                  ar.exp(ar.const(800.0, 3)) * x, ar.max(inf * inf, -1.0)):
            lo, hi = ar.bounds(f)
            assert not np.isnan(lo).any() and not np.isnan(hi).any() and (lo <= hi).all()
        lo, hi = ar.bounds(ar.clamp(inf, 0.0, 1.0))
        assert lo[0] == 0.0 and hi[0] == 1.0


def test_cached_bounds_are_read_only():
    ar = arithmetic("aa")
    u, v = ar.inputs(*_boxes(np.random.default_rng(1), 10))
    lo, hi = ar.bounds(u * v)
    with pytest.raises(ValueError):
        lo[0] = 0.0
