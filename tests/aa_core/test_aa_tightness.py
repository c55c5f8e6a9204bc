"""Tightness, API and robustness properties of the aa_core range arithmetics."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.aa_core import Truth, arithmetic
from affine_bake.aa_core.affine import Affine


def boxes(n=2000, dim=2, width=0.1, seed=0):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-3, 3, (n, dim))
    return lo, lo + width * rng.uniform(0.2, 1.0, (n, dim))


def width(ar, x):
    lo, hi = ar.bounds(x)
    return hi - lo


@pytest.mark.parametrize("kind", ["aa", "raa"])
def test_x_minus_x_is_exactly_zero(kind):
    ar = arithmetic(kind)
    x, y = ar.inputs(*boxes())
    s = ar.sin(x * 3.0 + y)
    lo, hi = ar.bounds(x - x)
    assert (lo == 0).all() and (hi == 0).all()
    lo, hi = ar.bounds(s - s)
    assert (lo == 0).all() and (hi == 0).all()
    z = x + y
    lo, hi = ar.bounds(z - z)
    assert (lo == 0).all() and (hi == 0).all()
    # same value built twice: exact cancellation of the input symbols
    lo, hi = ar.bounds((x * 2.0 + y) - (y + x * 2.0))
    assert np.abs(lo).max() < 5e-5 and np.abs(hi).max() < 5e-5  # only rounding slack
    ia = arithmetic("ia")
    xi, _ = ia.inputs(*boxes())
    assert (width(ia, xi - xi) > 0).all()


@pytest.mark.parametrize("kind", ["aa", "raa"])
def test_difference_of_squares_narrower_than_ia(kind):
    ar, ia = arithmetic(kind), arithmetic("ia")
    b = boxes()
    x, y = ar.inputs(*b)
    xi, yi = ia.inputs(*b)
    wa = width(ar, (x + y) * (x - y))
    wi = width(ia, (xi + yi) * (xi - yi))
    assert (wa <= wi).all()
    assert np.median(wa / wi) < 0.8


@pytest.mark.parametrize("kind", ["aa", "raa"])
@pytest.mark.parametrize("w", [1e-6, 1e-3, 0.1])
def test_sin2_plus_cos2_close_to_one(kind, w):
    ar = arithmetic(kind)
    x, _ = ar.inputs(*boxes(width=w))
    s, c = ar.sin(x), ar.cos(x)
    lo, hi = ar.bounds(s * s + c * c)
    wx = width(ar, x)
    assert (lo <= 1.0).all() and (hi >= 1.0).all()
    dev = np.maximum(hi - 1.0, 1.0 - lo)
    assert (dev <= 2.0 * wx + 1e-5).all(), dev.max() / wx.max()
    # interval arithmetic is far worse on the same boxes for the wide case
    if w == 0.1:
        ia = arithmetic("ia")
        xi, _ = ia.inputs(*boxes(width=w))
        wi = width(ia, ia.sin(xi) * ia.sin(xi) + ia.cos(xi) * ia.cos(xi))
        assert np.median(hi - lo) < 0.5 * np.median(wi)


def shader(ar, u, v):
    """The benchmark-like expression (shared with bench/bench_aa.py in spirit)."""
    a = ar.sin(u * 7.0 + v * 3.0) * ar.cos(v * 5.0 - u)
    b = ar.pow(ar.abs(u - v) + 0.1, 1.5) + ar.exp(-(u * u + v * v))
    c = ar.select(ar.gt(a, 0.0), a * b, b - a)
    return ar.smoothstep(0.0, 1.0, c) + ar.fract(u * 4.0) * 0.1


def smooth_chain(ar, u, v):
    """A smooth chain where keeping per-op symbols (AA) pays off over RAA."""
    w = ar.sin(u * 3.0 + v) * ar.cos(v * 2.0 - u) + 0.5 * u * v
    s = ar.sin(w)
    return s * s - w * 0.3 + ar.exp(-w * w) + ar.tanh(u - v) / (1.0 + v * v)


@pytest.mark.parametrize("expr", [shader, smooth_chain])
@pytest.mark.parametrize("w", [0.02, 0.2])
def test_raa_aa_width_ratio_and_never_wider_than_ia(capsys, expr, w):
    b = boxes(width=w)
    ws = {}
    for kind in ("ia", "aa", "raa"):
        ar = arithmetic(kind)
        ws[kind] = width(ar, expr(ar, *ar.inputs(*b)))
    assert (ws["raa"] <= ws["ia"] * (1 + 1e-12)).all()
    assert (ws["aa"] <= ws["ia"] * (1 + 1e-12)).all()
    ratio = np.mean(ws["raa"]) / np.mean(ws["aa"])
    with capsys.disabled():
        print(f"\n[aa_core] {expr.__name__} box {w}: mean width RAA/AA = {ratio:.3f}, "
              f"AA/IA = {np.mean(ws['aa']) / np.mean(ws['ia']):.3f}, "
              f"RAA/IA = {np.mean(ws['raa']) / np.mean(ws['ia']):.3f}")
    assert 0.98 <= ratio < 3.0
    gain = 0.95 if expr is smooth_chain else 0.995  # shader saturates in smoothstep
    assert np.mean(ws["aa"]) < gain * np.mean(ws["ia"])


def test_symbol_cap_condenses_and_stays_sound():
    b = boxes(n=500, width=0.05)
    ar = arithmetic("aa", symbol_cap=5)
    u, v = ar.inputs(*b)
    out = u
    for i in range(20):
        out = ar.sin(out + v * (0.1 * i)) + u * 0.5
    assert isinstance(out, Affine) and out.ids.size <= 5
    pt = arithmetic("point")
    rng = np.random.default_rng(3)
    lo, hi = ar.bounds(out)
    for _ in range(20):
        t = rng.random(b[0].shape)
        x = b[0] + t * (b[1] - b[0])
        pu, pv = pt.inputs(x)
        po = pu
        for i in range(20):
            po = pt.sin(po + pv * (0.1 * i)) + pu * 0.5
        assert ((po >= lo) & (po <= hi)).all()


@pytest.mark.parametrize("kind", ["ia", "aa", "raa"])
def test_unbounded_never_nan(kind):
    ar = arithmetic(kind)
    lo = np.array([[-1.0], [0.0], [2.0]])
    x, = ar.inputs(lo, lo + 1.0)
    inf = 1.0 / x  # unbounded where the box touches 0
    for f in (inf * 0.0, inf - inf, ar.sin(inf), inf * inf, ar.exp(inf), ar.log(inf),
              ar.select(ar.gt(x, 0.5), inf, x), ar.sqrt(inf), ar.tanh(inf) * inf,
              ar.fract(inf), ar.floor(inf), ar.const(0.0, 3) * inf):
        flo, fhi = ar.bounds(f)
        assert not np.isnan(flo).any() and not np.isnan(fhi).any()
        assert (flo <= fhi).all()
    lo_, hi_ = ar.bounds(inf)
    assert lo_[0] == -np.inf and hi_[0] == np.inf
    lo_, hi_ = ar.bounds(ar.sin(inf))
    assert lo_[0] >= -1.0 - 1e-6 and hi_[0] <= 1.0 + 1e-6
    lo_, hi_ = ar.bounds(ar.exp(ar.const(1000.0, 3)))
    assert (hi_ == np.inf).all() and not np.isnan(lo_).any()


@pytest.mark.parametrize("kind", ["ia", "aa", "raa"])
def test_select_decided_picks_exact_branch(kind):
    ar = arithmetic(kind)
    lo = np.array([[-2.0], [1.0], [-0.5]])
    x, = ar.inputs(lo, lo + 1.0)
    c = ar.gt(x, 0.0)
    assert isinstance(c, Truth)
    assert ar.decided(c).tolist() == [True, True, False]  # x in [-2, -1], [1, 2], [-0.5, 0.5]
    out = ar.select(c, x * 2.0, x - 10.0)
    olo, ohi = ar.bounds(out)
    assert olo[0] == pytest.approx(-12.0, rel=1e-5) and ohi[0] == pytest.approx(-11.0, rel=1e-5)
    assert olo[1] == pytest.approx(2.0, rel=1e-5) and ohi[1] == pytest.approx(4.0, rel=1e-5)
    assert olo[2] <= -10.5 and ohi[2] >= 1.0
    # correlation survives an undecided select in AA: (select - x) is narrower than select
    if kind == "aa":
        d = out - x
        assert width(ar, d)[2] < width(ar, out)[2]


@pytest.mark.parametrize("kind", ["ia", "aa", "raa"])
def test_fract_keeps_correlation_inside_a_cell(kind):
    ar = arithmetic(kind)
    b = boxes(n=200, dim=1, width=0.01)
    x, = ar.inputs(*b)
    f = ar.fract(x)
    same = np.floor(b[0][:, 0]) == np.floor(b[1][:, 0])
    lo, hi = ar.bounds(f - x)
    w = hi - lo
    bw = (b[1] - b[0])[:, 0]
    if kind == "ia":
        assert (w[same] >= 1.5 * bw[same]).all()
    else:
        assert (w[same] < 1e-5).all()


def test_logic_and_decided():
    ar = arithmetic("ia")
    x, = ar.inputs(np.array([[0.0], [2.0]]), np.array([[1.0], [3.0]]))
    t = ar.logical_and(ar.gt(x, -1.0), ar.lt(x, 2.5))
    assert ar.decided(t).tolist() == [True, False]
    assert t.surely_true.tolist() == [True, False]
    n = ar.logical_not(ar.logical_or(ar.lt(x, 0.5), ar.gt(x, 10.0)))
    assert n.maybe_true.tolist() == [True, True] and n.maybe_false.tolist() == [True, False]
    pt = arithmetic("point")
    assert pt.decided(pt.lt(np.zeros(2), 1.0)).all()


def test_point_matches_cycles_formulas():
    pt = arithmetic("point")
    a = np.array([-2.5, -0.5, 0.0, 0.3, 1.0, 7.25])
    assert pt.wrap(a, 1.0, 0.0).tolist() == pytest.approx(a - np.floor(a))
    assert pt.wrap(a, 2.0, 2.0).tolist() == [2.0] * 6
    assert pt.pingpong(np.array([0.25, 1.25, -0.25]), 1.0).tolist() == pytest.approx(
        [0.25, 0.75, 0.25])
    assert pt.pingpong(a, 0.0).tolist() == [0.0] * 6
    assert pt.snap(a, 0.5).tolist() == pytest.approx(np.floor(a / 0.5) * 0.5)
    assert pt.snap(a, 0.0).tolist() == [0.0] * 6
    assert pt.safe_pow(np.array([-2.0, -2.0, 4.0]), np.array([0.5, 3.0, 0.5])).tolist() == [
        0.0, -8.0, 2.0]
    assert pt.safe_log(np.array([8.0, -1.0, 8.0]), np.array([2.0, 2.0, 1.0])).tolist() == [
        3.0, 0.0, 0.0]
    assert pt.safe_modulo(np.array([-5.5, 5.5]), np.array([2.0, 0.0])).tolist() == [-1.5, 0.0]
    assert pt.safe_floored_modulo(np.array([-5.5]), np.array([2.0])).tolist() == [0.5]
    assert pt.sign(np.array([-3.0, 0.0, 2.0])).tolist() == [-1.0, 0.0, 1.0]
    assert pt.round(np.array([-0.5, 0.5, 1.49])).tolist() == [0.0, 1.0, 1.0]
    assert pt.trunc(np.array([-1.5, 1.5])).tolist() == [-1.0, 1.0]
    assert pt.compare(np.array([1.0, 1.0]), np.array([1.0 + 1e-8, 1.1]), 0.0).tolist() == [
        1.0, 0.0]
    assert pt.smoothstep(0.0, 1.0, np.array([-1.0, 0.5, 1.0])).tolist() == [0.0, 0.5, 1.0]
    assert pt.smootherstep(0.0, 2.0, np.array([1.0])).tolist() == [0.5]
    assert pt.inversesqrt(np.array([4.0, 0.0])).tolist() == [0.5, 0.0]
    assert pt.mix(1.0, 3.0, np.array([0.25])).tolist() == [1.5]
    n = pt.normalize((np.array([0.0, 3.0]), np.array([0.0, 4.0]), np.array([0.0, 0.0])))
    assert [c.tolist() for c in n] == [[0.0, 0.6], [0.0, 0.8], [0.0, 0.0]]


def test_arithmetic_factory_and_interface():
    with pytest.raises(ValueError):
        arithmetic("bogus")
    b = boxes(n=4)
    for kind in ("point", "ia", "aa", "raa"):
        ar = arithmetic(kind)
        u, v = ar.inputs(*b)
        w = ar.sin(u * 3.0 + v) / (1.0 + v * v)
        lo, hi = ar.bounds(w)
        m = ar.mid(w)
        assert lo.shape == (4,) and (lo <= m).all() and (m <= hi).all()
        k = np.arange(4.0)
        z = k + u * k - 2.0 * v + (k / (u * u + 1.0))
        assert ar.bounds(z)[0].shape == (4,)
        f = ar.linear(0.5, [(2.0, u), (k, v)], 0.1)
        flo, fhi = ar.bounds(f)
        if kind != "point":
            cut = flo + 0.25 * (fhi - flo)
            glo, ghi = ar.bounds(ar.intersect(f, cut, fhi))
            assert (glo >= cut).all() and (ghi <= fhi).all()
            r = ar.from_range(np.zeros(4), np.ones(4))
            rlo, rhi = ar.bounds(r)
            assert (rlo <= 0).all() and (rhi >= 1).all() and (rhi < 1 + 1e-5).all()
            c = ar.const(2.0, 4)
            assert ar.bounds(c)[0].tolist() == [2.0] * 4
            assert (fhi - flo >= 0.2).all()


@pytest.mark.parametrize("name", ["ia", "aa", "raa"])
def test_mod_integer_is_exact_for_single_integers_and_sound_across_them(name):
    ar = arithmetic(name)
    lo = np.array([[0.2], [1.5], [-3.7], [0.5]])
    hi = np.array([[0.3], [1.7], [-3.2], [3.5]])
    (x,) = ar.inputs(lo, hi)
    k = ar.floor(x) * 2.0 + ar.floor(x)  # an integer-valued chain: 3 floor(x)
    blo, bhi = ar.bounds(ar.mod_integer(k, 2.0))
    np.testing.assert_array_equal(blo[:3], [0.0, 1.0, 0.0])  # 3·0, 3·1, 3·(-4) mod 2
    np.testing.assert_array_equal(bhi[:3], [0.0, 1.0, 0.0])
    samples = np.linspace(0.5, 3.5, 1001)
    values = np.mod(3 * np.floor(samples), 2.0)
    assert blo[3] <= values.min() and values.max() <= bhi[3]
