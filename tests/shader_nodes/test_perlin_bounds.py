"""Range bounds of Perlin noise (shader_nodes/nodes/perlin.py) against dense samples of
the float32 point evaluation, and the global-bound claims. No Blender needed."""

from __future__ import annotations

import itertools
import os

import numpy as np
import pytest

from affine_bake.aa_core import arithmetic
from affine_bake.shader_nodes.nodes import perlin

METHODS = ["ia", "aa", "raa"]


def _check(method: str, lo: np.ndarray, hi: np.ndarray, samples: int, seed: int = 0):
    """(violations, widths, sampled spans) of snoise bounds over boxes [lo, hi]."""
    ar = arithmetic(method)
    blo, bhi = ar.bounds(perlin.snoise(ar, ar.inputs(lo, hi)))
    rng = np.random.default_rng(seed)
    dims = lo.shape[1]
    t = rng.uniform(0.0, 1.0, (samples, lo.shape[0], dims))
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=dims)))
    t[: len(corners)] = corners[:, None, :]
    pts = (lo + t * (hi - lo)).astype(np.float32)
    vals = perlin.snoise_point([pts[..., i].ravel() for i in range(dims)])
    vals = vals.reshape(samples, -1).astype(np.float64)
    bad = int(((vals < blo) | (vals > bhi)).sum())
    return bad, bhi - blo, vals.max(axis=0) - vals.min(axis=0)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dims", [1, 2, 3, 4])
@pytest.mark.parametrize("width", [0.02, 0.3, 1.0, 2.5, 8.0])
def test_snoise_bounds_contain_dense_samples(method, dims, width):
    """>= 10^5 float32 samples per case inside boxes within, across and over many cells."""
    rng = np.random.default_rng(dims * 100 + int(width * 10))
    n = 200
    lo = rng.uniform(-30.0, 30.0, (n, dims))
    hi = lo + width * rng.uniform(0.1, 1.0, (n, dims))
    bad, widths, spans = _check(method, lo, hi, samples=600)
    assert bad == 0
    assert np.all(widths <= 2 * perlin.NOISE_BOUND[dims] + 1e-9)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dims", [1, 2, 3, 4])
def test_snoise_bounds_per_cell_are_tight(method, dims):
    """Inside one cell the bound is the cell polynomial's range, not the global one."""
    rng = np.random.default_rng(7 + dims)
    cell = rng.integers(-50, 50, (400, dims)).astype(np.float64)
    lo = cell + rng.uniform(0.0, 0.5, (400, dims))
    hi = lo + 0.1
    bad, widths, spans = _check(method, lo, hi, samples=300)
    assert bad == 0
    assert np.median(spans / widths) > {1: 0.9, 2: 0.85, 3: 0.75, 4: 0.6}[dims]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("centre", [99999.7, -99999.7, 100000.0, 250000.3, 999999.5, 1.0e6,
                                    -1.0e6, 3.2e6])
def test_snoise_bounds_across_precision_wrap(method, centre):
    """Boxes straddling fmod(p, 1e5) jumps and the +0.5 shift at |p| >= 1e6."""
    rng = np.random.default_rng(int(abs(centre)) % 1000)
    n = 64
    for dims in (1, 3):
        lo = centre + rng.uniform(-1.0, 0.5, (n, dims))
        hi = lo + rng.uniform(0.05, 1.0, (n, dims))
        bad, _, _ = _check(method, lo, hi, samples=400)
        assert bad == 0


def test_point_wrap_matches_kernel_formula():
    """fmod then +0.5 only where |p| >= 1e6 (Cycles >= 4.2 noise.h)."""
    p = np.array([5.25, 123456.5, -123456.5, 999999.0, 1000000.0, -2500000.25], np.float32)
    want = np.array([5.25, 23456.5, -23456.5, 99999.0, 0.5, -0.25 + 0.5], np.float32)
    assert np.array_equal(perlin.wrap_point(p), want)


# --------------------------------------------------------------------------- global bound
def _worst_gradient(dims: int, absd: np.ndarray) -> np.ndarray:
    """max over a corner's possible gradients of |g . d|, from |d| (dims, ...)."""
    if dims == 1:
        return 8.0 * absd[0]
    if dims == 2:
        return np.maximum(absd[0] + 2.0 * absd[1], 2.0 * absd[0] + absd[1])
    s = np.sort(absd, axis=0)
    return s[-1] + s[-2] + (s[-3] if dims == 4 else 0.0)


def _phi(dims: int, a: np.ndarray, b: np.ndarray):
    """Upper bound over boxes and exact value at centres of
    Phi(f) = sum_c W_c(f) max_g |g . (f - c)|, the largest |raw noise| at f."""
    fa, fb = perlin._fade(a), perlin._fade(b)
    m = 0.5 * (a + b)
    fm = perlin._fade(m)
    ub = 0.0
    val = 0.0
    for off in perlin._corners(dims):
        whi, wm, dh, dm = 1.0, 1.0, [], []
        for i, o in enumerate(off):
            whi = whi * (fb[i] if o else 1.0 - fa[i])
            wm = wm * (fm[i] if o else 1.0 - fm[i])
            dh.append(1.0 - a[i] if o else b[i])
            dm.append(np.abs(m[i] - o))
        ub = ub + whi * _worst_gradient(dims, np.stack(dh))
        val = val + wm * _worst_gradient(dims, np.stack(dm))
    return ub, val


def _sorted_ok(a, b):
    run = a[0]
    ok = np.ones(a.shape[1], bool)
    for i in range(1, a.shape[0]):
        run = np.maximum(run, a[i])
        ok &= run <= b[i]
    return ok


def prove_global_bound(dims: int, target: float, max_boxes: int = 3_000_000):
    """Branch and bound: True if Phi <= target on the whole cell, False if a point
    exceeds it, None if the box budget ran out. Uses Phi's symmetries (f_i -> 1 - f_i,
    axis permutations) to search only sorted points of [0, 0.5]^d."""
    init = 8
    grid = np.array(list(itertools.product(range(init), repeat=dims))).T
    a = grid * (0.5 / init)
    b = a + 0.5 / init
    keep = _sorted_ok(a, b)
    a, b = a[:, keep], b[:, keep]
    best = 0.0
    while True:
        ub, val = _phi(dims, a, b)
        best = max(best, float(val.max()))
        if best > target:
            return False, best
        keep = ub > target
        if not keep.any():
            return True, best
        a, b = a[:, keep], b[:, keep]
        m = 0.5 * (a + b)
        na, nb = [], []
        for halves in itertools.product((0, 1), repeat=dims):
            h = np.array(halves)[:, None]
            na.append(np.where(h, m, a))
            nb.append(np.where(h, b, m))
        a, b = np.concatenate(na, 1), np.concatenate(nb, 1)
        keep = _sorted_ok(a, b)
        a, b = a[:, keep], b[:, keep]
        if a.shape[1] > max_boxes:
            return None, best


@pytest.mark.parametrize("dims", [1, 2, 3])
def test_global_bound_claims_proven(dims):
    """NOISE_BOUND holds everywhere, proven by branch and bound (3D takes a few seconds)."""
    ok, best = prove_global_bound(dims, perlin.NOISE_BOUND[dims] / perlin.NOISE_SCALE[dims])
    assert ok is True
    # the brute-force maxima of the notes, reproduced
    want = {1: 1.0, 2: 0.99979, 3: 1.01770}[dims]
    assert abs(best * perlin.NOISE_SCALE[dims] - want) < 2e-4


def test_global_bound_4d_not_exceeded():
    """4D: no point of a dense sweep exceeds NOISE_BOUND[4]. The proof,
    prove_global_bound(4, 1.30 / 0.8344), completes in about 40 s with 3M boxes, over this
    file's budget, so it runs only with AFFINE_BAKE_SLOW=1."""
    if os.environ.get("AFFINE_BAKE_SLOW"):
        assert prove_global_bound(4, perlin.NOISE_BOUND[4] / perlin.NOISE_SCALE[4])[0] is True
    rng = np.random.default_rng(4)
    f = rng.uniform(0.0, 1.0, (4, 400_000))
    f[:, :2] = 0.5
    _, val = _phi(4, f, f)
    assert val.max() * perlin.NOISE_SCALE[4] <= perlin.NOISE_BOUND[4]
    raw = perlin.snoise_point([c.astype(np.float32) for c in rng.uniform(-1e3, 1e3, (4, 400_000))])
    assert np.abs(raw).max() <= perlin.NOISE_BOUND[4]


@pytest.mark.parametrize("dims", [1, 2, 3, 4])
def test_point_noise_within_global_bound(dims):
    rng = np.random.default_rng(dims)
    pts = rng.uniform(-500.0, 500.0, (dims, 300_000)).astype(np.float32)
    assert np.abs(perlin.snoise_point(list(pts))).max() <= perlin.NOISE_BOUND[dims]


# --------------------------------------------------------------------------- region ranges
@pytest.mark.parametrize("dims", [1, 2, 3, 4])
@pytest.mark.parametrize("width", [1 / 64, 1 / 16, 0.3, 1.0])
def test_region_range_fast_vs_reference(dims, width):
    """The Taylor-form `_region_range` against the subdivision method
    (`_region_range_ref`): both enclose dense samples of the range and of the
    linearisation's residual; the final width (range, or linear form, whichever is
    tighter) is at most 1.5x the reference's in the median for small boxes."""
    rng = np.random.default_rng(dims * 7 + int(1 / width))
    n = 300
    lo = rng.uniform(-40.0, 40.0, (n, dims))
    hi = lo + width * rng.uniform(0.5, 1.0, (n, dims))
    qlo = [lo[:, i] for i in range(dims)]
    qhi = [hi[:, i] for i in range(dims)]
    ok = np.ones(n, bool)
    samples = 200
    t = rng.uniform(0.0, 1.0, (samples, n, dims))
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=dims)))
    t[: len(corners)] = corners[:, None, :]
    pts = lo + t * (hi - lo)
    vals = perlin.NOISE_SCALE[dims] * perlin.raw_noise_f64(
        [pts[..., i].ravel() for i in range(dims)]).reshape(samples, n)
    widths = []
    for fn in (perlin._region_range, perlin._region_range_ref):
        rlo, rhi, slope, elo, ehi, small = fn(qlo, qhi, ok)
        assert np.all(vals >= rlo) and np.all(vals <= rhi)
        res = vals - (slope.T[None] * (pts - 0.5 * (lo + hi))).sum(-1)
        assert np.all(res[:, small] >= elo[small]) and np.all(res[:, small] <= ehi[small])
        aff = (np.abs(slope) * (hi - lo).T).sum(axis=0) + (ehi - elo)
        widths.append(np.where(small, np.minimum(rhi - rlo, aff), rhi - rlo))
    ratio = np.median(widths[0] / widths[1])
    assert ratio <= (1.1 if width < 0.1 else 1.5)


# --------------------------------------------------------------------------- linearised fade
@pytest.mark.parametrize("width", [0.0, 1e-3, 0.05, 0.2, 0.5, 1.0])
def test_fade_linearisation_error_is_exact(width):
    """fade(f) - alpha - beta (f - m) stays within +-delta on dense samples, and delta is
    attained (it is the exact range, not a bound), and is second order in the width."""
    rng = np.random.default_rng(int(width * 1000) + 3)
    n = 2000
    a = rng.uniform(0.0, 1.0 - width, n)
    b = a + width
    alpha, beta, delta = perlin.fade_linearisation(a, b)
    t = np.linspace(0.0, 1.0, 4001)[:, None]
    f = a + t * (b - a)
    e = perlin._fade(f) - alpha - beta * (f - 0.5 * (a + b))
    assert np.all(np.abs(e) <= delta + 1e-14)
    assert np.all(np.abs(e).max(axis=0) >= delta * (1.0 - 1e-5) - 1e-15)
    # |fade''| <= 10 / sqrt(3): the secant error of a C2 function is <= max|f''| w^2 / 8,
    # and recentring halves its spread
    assert np.all(delta <= 10.0 / np.sqrt(3.0) * width ** 2 / 16.0 + 1e-15)


@pytest.mark.parametrize("dims", [1, 2, 3, 4])
@pytest.mark.parametrize("width", [0.0, 1e-4, 0.02, 0.1, 0.2, 0.5, 1.0])
def test_cell_taylor_lin_encloses_cell_polynomial(dims, width):
    """cell_taylor_lin: noise(f) - v - g.(f - m) in [qlo, qhi] and noise(f) - v in
    [wlo, whi] on dense samples (corners included) of boxes inside one cell; v and g
    tend to the exact centre values, and the remainder is second order."""
    rng = np.random.default_rng(dims * 37 + int(width * 1000))
    n = 300
    cells = rng.integers(-1000, 1000, (dims, n))
    grads = perlin.cell_gradients(list(cells))
    a = rng.uniform(0.0, 1.0 - width, (dims, n))
    b = a + width * rng.uniform(0.5, 1.0, (dims, n))
    m, v, g, qlo, qhi, wlo, whi = perlin.cell_taylor_lin(grads, a, b)
    if width == 0.0:
        assert np.allclose(v, perlin.cell_value(grads, m), rtol=0, atol=1e-12)
        assert np.all(qhi - qlo <= 1e-12)
    samples = 400
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=dims))).T
    t = rng.uniform(0.0, 1.0, (samples, dims, n))
    t[: corners.shape[1]] = corners.T[:, :, None]
    for k in range(samples):
        f = a + t[k] * (b - a)
        val = perlin.cell_value(grads, f)
        res = val - v - (g * (f - m)).sum(axis=0)
        assert np.all(res >= qlo - 1e-12) and np.all(res <= qhi + 1e-12)
        assert np.all(val - v >= wlo - 1e-12) and np.all(val - v <= whi + 1e-12)
    if 0.0 < width <= 0.1:
        *_, qlo2, qhi2, _, _ = perlin.cell_taylor_lin(grads, m - 0.25 * (b - a),
                                                      m + 0.25 * (b - a))
        # delta is not exactly quadratic in the width (fade'' varies): 0.2502 at most
        assert np.all(qhi2 - qlo2 <= 0.26 * (qhi - qlo) + 1e-12)
        assert np.median((qhi2 - qlo2) / (qhi - qlo)) <= 0.25


FLAT_CASES = [(2, (1,)), (3, (2,)), (3, (0, 2)), (4, (3,)), (4, (2, 3)), (4, (0, 1, 3))]


@pytest.mark.parametrize("dims,flat", FLAT_CASES)
@pytest.mark.parametrize("flat_width", [0.0, 1e-5, 2e-3])
def test_taylor_batch_folds_flat_axes_soundly(dims, flat, flat_width):
    """Axes of (near) zero width are folded away (`fold_flat_axes`): the batch's ranges
    still enclose the cell polynomial on dense samples, corners included; on exactly flat
    axes v and the live gradient equal the unfolded kernel's and no range is wider; a
    flat axis' slope is the exact derivative at the centre."""
    rng = np.random.default_rng(dims * 11 + len(flat) + int(flat_width * 1e5))
    n = 400
    cells = rng.integers(-1000, 1000, (dims, n))
    grads = perlin.cell_gradients(list(cells))
    a = rng.uniform(0.0, 0.8, (dims, n))
    b = a + rng.uniform(2 * perlin.FLAT_WIDTH, 0.2, (dims, n))  # live axes stay live
    axes = list(flat)
    b[axes] = a[axes] + flat_width
    m, v, g, rq = perlin._taylor_batch(grads, a, b)
    live = [i for i in range(dims) if i not in flat]
    for z in flat:  # a flat axis' slope is the exact derivative at the centre
        step = np.zeros((dims, 1))
        step[z] = 1e-6
        fd = (perlin.cell_value(grads, m + step) - perlin.cell_value(grads, m - step)) / 2e-6
        assert np.allclose(g[z], fd, rtol=0, atol=1e-6)
    if flat_width == 0.0:  # v and the live gradient are the unfolded kernel's
        fm, fv, fg, *full = perlin.cell_taylor_lin(grads, a, b)
        assert np.allclose(v, fv, rtol=0, atol=1e-12)
        assert np.allclose(g[live], fg[live], rtol=0, atol=1e-12)
        assert np.all(rq[0] >= full[0] - 1e-12) and np.all(rq[1] <= full[1] + 1e-12)
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=dims))).T
    t = rng.uniform(0.0, 1.0, (300, dims, n))
    t[: corners.shape[1]] = corners.T[:, :, None]
    for k in range(t.shape[0]):
        f = a + t[k] * (b - a)
        val = perlin.cell_value(grads, f)
        res = val - v - (g * (f - m)).sum(axis=0)
        assert np.all(res >= rq[0] - 1e-12) and np.all(res <= rq[1] + 1e-12)
        assert np.all(val - v >= rq[2] - 1e-12) and np.all(val - v <= rq[3] + 1e-12)


@pytest.mark.parametrize("dims", [2, 3, 4])
def test_taylor_batch_gives_each_piece_the_same_form_in_any_batch(dims):
    """A piece's form does not depend on the pieces beside it (which axes fold is decided
    per piece), so tiles on workers bake the bytes of one process."""
    rng = np.random.default_rng(dims)
    n = 600
    grads = perlin.cell_gradients(list(rng.integers(-1000, 1000, (dims, n))))
    a = rng.uniform(0.0, 0.8, (dims, n))
    b = a + rng.choice([0.0, 1e-3, 0.05, 0.2], (dims, n)) * rng.uniform(0.5, 1.0, (dims, n))
    whole = perlin._taylor_batch(grads, a, b)
    for part in (np.arange(0, n, 7), np.arange(n)[::-1][:50], np.array([3])):
        alone = perlin._taylor_batch(grads[:, :, part], a[:, part], b[:, part])
        for x, y in zip(whole, alone, strict=True):
            assert np.array_equal(x[..., part], y)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dims,flat", FLAT_CASES)
def test_snoise_bounds_with_constant_coordinates_contain_samples(method, dims, flat):
    """A noise whose coordinate is constant over every box (a plane's z, a constant W):
    float32 samples stay inside the bounds, which stay tight within a cell."""
    rng = np.random.default_rng(dims * 5 + len(flat))
    n = 300
    lo = rng.uniform(-40.0, 40.0, (n, dims))
    hi = lo + rng.uniform(0.01, 0.6, (n, dims))
    hi[:, list(flat)] = lo[:, list(flat)]
    bad, widths, spans = _check(method, lo, hi, samples=400)
    assert bad == 0
    if method != "ia":
        assert np.median(spans / widths) > 0.6
