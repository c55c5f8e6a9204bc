"""Stability catalogue, singular operations over ranges (docs/stability.md §2): safe
division through 0, sqrt/log/pow at their domain edges, tan at a pole, asin/acos outside
[-1, 1], atan2 at the origin, normalize and inverse sqrt at 0.

Range methods must stay conservative (dense samples inside), never give NaN (an unbounded
result is (-inf, inf)), and be unbounded only in boxes that touch the singularity. Cycles'
1-spp samples lie inside. The baker keeps NaN out of textures.
"""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.aa_core import arithmetic
from affine_bake.tests.support import stability_cases as sc
from affine_bake.tests.support import stability_util as su
from affine_bake.tests.support.stability_util import math, uv_components

pytestmark = pytest.mark.bpy

# where each case is singular, in u (all cases use x = 2u - 1 or tan(3.2 u))
SINGULAR_U = {"tan_pole": np.pi / 2 / 3.2}
BOUNDED = {"sqrt", "pow_half", "asin", "acos", "atan2_origin"}  # never unbounded


@pytest.fixture(params=sorted(sc.SINGULAR))
def case(request):
    obj = su.fresh_plane()
    su.emit_material(obj, sc.SINGULAR[request.param])
    return request.param, obj, su.sampler(obj)


def test_bounds_hold_dense_samples(case):
    name, _, s = case
    for n in (16, 15):  # 16: x = 0 on box edges; 15: x = 0 inside the middle column
        blo, bhi = su.grid_boxes(n)
        meas = su.measure(s, blo, bhi, k=9)
        su.assert_sound(meas)
        assert meas.point_nan == 0, "point evaluation gave NaN (Cycles' safe ops never do)"
        u0 = SINGULAR_U.get(name, 0.5)
        touches = (blo[:, 0] <= u0 + 1e-12) & (bhi[:, 0] >= u0 - 1e-12)  # the singular column
        for m in su.METHODS:
            lo, hi = s.bounds(blo, bhi, m)
            unbounded = ~np.isfinite(hi - lo).all(axis=1)
            assert not (unbounded & ~touches).any(), f"{name} {m}: unbounded off the singularity"
            if name in BOUNDED:
                assert not unbounded.any(), f"{name} {m}"


# region-channels (of 8 × 8 × 3) whose bound is unbounded in every method: the regions the
# singularity runs through (measured)
UNBOUNDED = {"divide_self": 48, "divide_zero": 48, "inverse_sqrt": 48, "log": 48,
             "normalize_zero": 8, "pow_minus2": 48, "pow_varying": 30, "tan_pole": 24}


@pytest.mark.cycles
@pytest.mark.parametrize("method", su.METHODS)
def test_cycles_samples_inside(case, method):
    name, obj, _ = case
    bad, _ = su.cycles_violations(obj, method, regions=8, per_region=4,
                                  unbounded=UNBOUNDED.get(name, 0))
    assert bad == 0, f"{name}: {bad} Cycles samples outside the {method} bounds"


def test_bounded_results_keep_their_range():
    """Clamped and safe functions keep the range of the function even over boxes through
    the domain edge: sqrt >= 0, asin in [-pi/2, pi/2], acos in [0, pi], atan2 in [-pi, pi]."""
    box = (np.array([[0.3, 0.3]]), np.array([[0.8, 0.8]]))  # x = 2u - 1 in [-0.4, 0.6]
    big = (np.array([[0.0, 0.0]]), np.array([[1.0, 1.0]]))
    limits = {"sqrt": (0.0, 1.0), "pow_half": (0.0, 1.0), "asin": (-np.pi / 2, np.pi / 2),
              "acos": (0.0, np.pi), "atan2_origin": (-np.pi, np.pi)}
    for name, (a, b) in limits.items():
        obj = su.fresh_plane()
        su.emit_material(obj, sc.SINGULAR[name])
        s = su.sampler(obj)
        for lo, hi in (box, big):
            for m in su.METHODS:
                blo, bhi = s.bounds(lo, hi, m)
                slack = 1e-5 * (1 + abs(b))
                assert blo.min() >= a - slack and bhi.max() <= b + slack, (name, m, blo, bhi)


# --------------------------------------------------------------------------- aa_core level
EDGE_CASES = {  # name: (f(ar, x), lo, hi)
    "safe_divide(1, x) through 0": (lambda ar, x: ar.safe_divide(x * 0.0 + 1.0, x), -1.0, 1.0),
    "safe_divide(1, x) from 0": (lambda ar, x: ar.safe_divide(x * 0.0 + 1.0, x), 0.0, 1.0),
    "safe_divide(x, x)": (lambda ar, x: ar.safe_divide(x, x), -1.0, 1.0),
    "safe_sqrt": (lambda ar, x: ar.safe_sqrt(x), -1.0, 1.0),
    "sqrt [0, 1e-9]": (lambda ar, x: ar.safe_sqrt(x), 0.0, 1e-9),
    "safe_log": (lambda ar, x: ar.safe_log(x), -1.0, 1.0),
    "log [1e-300, 1]": (lambda ar, x: ar.log(x), 1e-300, 1.0),
    "safe_pow(x, 0.5)": (lambda ar, x: ar.safe_pow(x, 0.5), -1.0, 1.0),
    "safe_pow(x, -1)": (lambda ar, x: ar.safe_pow(x, -1.0), -1.0, 1.0),
    "safe_pow(x, 2.5)": (lambda ar, x: ar.safe_pow(x, 2.5), -2.0, 2.0),
    "safe_pow(x, 3)": (lambda ar, x: ar.safe_pow(x, 3.0), -2.0, 2.0),
    "tan across pi/2": (lambda ar, x: ar.tan(x), 1.5, 1.6),
    "tan below pi/2": (lambda ar, x: ar.tan(x), 1.5, 1.57),
    "tan over [-10, 10]": (lambda ar, x: ar.tan(x), -10.0, 10.0),
    "safe_asin [-2, 2]": (lambda ar, x: ar.safe_asin(x), -2.0, 2.0),
    "safe_acos [0.5, 3]": (lambda ar, x: ar.safe_acos(x), 0.5, 3.0),
    "atan2(x, x/2)": (lambda ar, x: ar.atan2(x, x * 0.5), -1.0, 1.0),
    "inversesqrt": (lambda ar, x: ar.inversesqrt(x), -1.0, 1.0),
    "exp overflow": (lambda ar, x: ar.exp(x), 700.0, 720.0),
    "sinh overflow": (lambda ar, x: ar.sinh(x), 700.0, 720.0),
    "x * x * 1e300": (lambda ar, x: x * x * 1e300, 1e3, 1e5),
}


@pytest.mark.parametrize("name", sorted(EDGE_CASES))
def test_arithmetic_domain_edges(name):
    """The engine alone: each method's bound over [lo, hi] holds 20001 point values (point
    arithmetic, float64) and is never NaN; the NaN-free rule holds for overflow too."""
    fn, lo, hi = EDGE_CASES[name]
    xs = np.linspace(lo, hi, 20001)
    pa = arithmetic("point")
    (x,) = pa.inputs(xs[:, None], xs[:, None])
    with np.errstate(all="ignore"):
        ys = np.asarray(fn(pa, x), dtype=np.float64)
    for m in su.METHODS:
        ar = arithmetic(m)
        (x,) = ar.inputs(np.array([[lo]]), np.array([[hi]]))
        blo, bhi = ar.bounds(fn(ar, x))
        assert not np.isnan(blo).any() and not np.isnan(bhi).any(), (name, m)
        ok = np.isnan(ys) | ((ys >= blo[0]) & (ys <= bhi[0]))
        assert ok.all(), (name, m, blo, bhi, ys[~ok][:3])


# --------------------------------------------------------------------------- the baker
@pytest.mark.parametrize("name", ["tan_pole", "divide_zero", "log"])
def test_bake_keeps_nan_out(name):
    from affine_bake.bake import bake_texture

    obj = su.fresh_plane()
    su.emit_material(obj, sc.SINGULAR[name])
    s = su.sampler(obj)
    r = bake_texture(s, resolution=16, method="aa", margin=0)
    chk = su.check_bake(s, r)
    assert chk["nan_value"] == 0 and chk["nan_bounds"] == 0, chk
    # the texels touching the singular column are unbounded: reported, not hidden
    assert r.stats["pixels_over_tolerance"] >= 16
    assert np.isfinite(r.stats["certified_max_error"]) or r.stats["certified_max_error"] == np.inf


def _narrow_peak(nt, eps: float = 1e-24):
    """1 / ((u - 0.5)² + eps): finite everywhere, up to 1e24 at u = 0.5."""
    u, _ = uv_components(nt)
    d = math(nt, "SUBTRACT", u, 0.5)
    return math(nt, "DIVIDE", 1.0, math(nt, "ADD", math(nt, "MULTIPLY", d, d), eps))


def test_bake_bounds_survive_huge_neighbours():
    from affine_bake.bake import bake_texture

    obj = su.fresh_plane()
    su.emit_material(obj, _narrow_peak)
    s = su.sampler(obj)
    r = bake_texture(s, resolution=16, method="aa", margin=0, tolerance=1e-3)
    far = np.ones((16, 16), dtype=bool)
    far[:, 6:10] = False  # texels away from the peak: smooth, the 32² midpoint mean is exact
    chk = su.check_bake(s, r, k=32, range_slack=0.0, rel_slack=1e-3, mask=far)
    assert chk["nan_value"] == 0 and chk["outside"] == 0, chk


def test_bake_unbounded_region_bounds_api():
    """Below the baker, Sampler.bounds marks the singular boxes (-inf, inf), never NaN, and
    leaves the rest finite: the information the baker needs to report them."""
    obj = su.fresh_plane()
    su.emit_material(obj, sc.tan_pole)
    s = su.sampler(obj)
    blo, bhi = su.grid_boxes(32)
    for m in su.METHODS:
        lo, hi = s.bounds(blo, bhi, m)
        assert not np.isnan(lo).any() and not np.isnan(hi).any()
        inf = ~np.isfinite(hi - lo).any(axis=1)
        col = (blo[:, 0] <= SINGULAR_U["tan_pole"]) & (bhi[:, 0] >= SINGULAR_U["tan_pole"])
        assert (inf == col).all(), m


# ---------------------------------------------------------- found by test_random_graphs
@pytest.mark.parametrize("method", ["aa", "raa"])
def test_noise_of_unbounded_coordinates(method):
    from affine_bake.shader_nodes.nodes import perlin

    ar = arithmetic(method)
    x = ar.from_range(np.array([-np.inf, 1.0, 0.0]), np.array([np.inf, np.inf, 1.0]))
    for coords in ([x], [x, x * 2.0, x + 1.0]):
        lo, hi = ar.bounds(perlin.snoise(ar, coords))
        assert not np.isnan(lo).any() and not np.isnan(hi).any()
        assert (lo >= -1.03).all() and (hi <= 1.03).all()


def _noise_unbounded_scale(nt):
    u, _ = uv_components(nt)
    t = nt.nodes.new("ShaderNodeTexNoise")
    nt.links.new(math(nt, "DIVIDE", 1.0, math(nt, "SUBTRACT", u, 0.5)), su.socket(t, "Scale"))
    nt.links.new(su.uv_vector(nt), su.socket(t, "Vector"))
    return su.socket(t, "Color", outputs=True)


def test_noise_with_unbounded_scale_material():
    obj = su.fresh_plane()
    su.emit_material(obj, _noise_unbounded_scale)
    su.assert_sound(su.measure(su.sampler(obj), *su.grid_boxes(4), k=5))


def _voronoi_zero_lacunarity(dims: str, feature: str, output: str):
    def build(nt):
        t = nt.nodes.new("ShaderNodeTexVoronoi")
        t.voronoi_dimensions, t.feature = dims, feature
        su.socket(t, "Lacunarity").default_value = 0.0
        su.socket(t, "Detail").default_value = 2.0
        su.socket(t, "Scale").default_value = 5.0
        nt.links.new(su.uv_vector(nt), su.socket(t, "Vector"))
        u, _ = uv_components(nt)
        nt.links.new(u, su.socket(t, "W"))
        return su.socket(t, output, outputs=True)
    return build


@pytest.mark.cycles
@pytest.mark.parametrize("dims,feature,output", [("2D", "F1", "Position"),
                                                 ("1D", "SMOOTH_F1", "W")])
def test_voronoi_zero_lacunarity_matches_cycles(dims, feature, output):
    from affine_bake.tests.support import cycles_check

    obj = su.fresh_plane()
    su.emit_material(obj, _voronoi_zero_lacunarity(dims, feature, output))
    ours, cycles, covered = cycles_check.point_errors(obj, resolution=4)
    assert not np.isnan(ours).any()
    assert np.abs(ours - cycles)[covered].max() < 1e-4


def _random_leaves(seed: int, depth: int = 8):
    """A random quadtree of leaves over the unit square (1/2 .. 2^-depth wide), with
    random bounds in [-1, 1]: a bpy-free input for the rasteriser."""
    from affine_bake.bake.refine import Leaves

    rng = np.random.default_rng(seed)
    lo, size = np.zeros((1, 2)), np.ones(1)
    out_lo, out_size = [], []
    for level in range(depth + 1):
        split = (rng.random(len(size)) < 0.8) & (level < depth) | (level == 0)
        out_lo.append(lo[~split])
        out_size.append(size[~split])
        h = size[split] / 2
        lo = np.concatenate([lo[split] + np.array(d) * h[:, None]
                             for d in ((0, 0), (1, 0), (0, 1), (1, 1))])
        size = np.tile(h, 4)
    box_lo, s = np.concatenate(out_lo), np.concatenate(out_size)
    n = len(s)
    a, b = rng.uniform(-1, 1, (2, n, 3))
    level = np.repeat(-np.log2(s)[:, None], 2, axis=1).astype(np.int16)
    return Leaves(box_lo, box_lo + s[:, None], np.minimum(a, b), np.maximum(a, b), level,
                  np.zeros(n, np.uint8), rng.choice([1.0, 0.5, 0.25], n, p=[0.8, 0.1, 0.1]))


def _texels_of(leaves, k: int, n: int) -> np.ndarray:
    """(T,) flat indices of the n × n texels that leaf k overlaps with positive area."""
    a, b = leaves.box_lo[k] * n, leaves.box_hi[k] * n
    i = np.arange(int(np.floor(a[0])), int(np.ceil(b[0])))
    j = np.arange(int(np.floor(a[1])), int(np.ceil(b[1])))
    return (j[:, None] * n + i[None, :]).ravel()


def test_rasterize_texels_see_only_their_leaves():
    """A leaf made unbounded (-inf, inf) or huge (±1e300) changes only the texels it
    overlaps: the others keep exactly the bounds of the clean raster; no value is NaN or
    beyond float32, the unbounded texels are (-inf, inf)."""
    from affine_bake.bake.texels import rasterize

    n = 32
    leaves = _random_leaves(3)
    clean = rasterize(leaves, n, n)
    big = np.argsort(leaves.area)[-3:]  # the largest leaves: several texels each
    leaves.lo[big[0]], leaves.hi[big[0]] = -np.inf, np.inf
    leaves.lo[big[1]], leaves.hi[big[1]] = -1e300, 1e300
    leaves.hi[big[2], 1] = np.inf
    tx = rasterize(leaves, n, n)
    touched = np.zeros(n * n, dtype=bool)
    for k in big:
        touched[_texels_of(leaves, k, n)] = True
    touched = touched.reshape(n, n)
    for name in ("lo", "hi", "value"):
        assert np.array_equal(getattr(tx, name)[~touched], getattr(clean, name)[~touched]), name
    cov = tx.covered
    assert not np.isnan(tx.value[cov]).any() and not np.isnan(tx.lo[cov]).any()
    assert (np.abs(tx.value[cov]) <= np.finfo(np.float32).max).all()
    inf = _texels_of(leaves, big[0], n)
    assert np.isinf(tx.lo.reshape(n * n, 3)[inf]).all()
    assert np.isinf(tx.hi.reshape(n * n, 3)[inf]).all()
    assert np.isinf(tx.error[touched]).sum() >= len(inf)


def test_rasterize_bounds_hold_exact_texel_means():
    """Each texel's bound holds the exact (rational) area-weighted mean of its leaves'
    bounds — the mean over the texel of any function inside the leaf bounds — with leaf
    bounds of mixed magnitude (1e-3 .. 1e12) next to each other."""
    from fractions import Fraction

    from affine_bake.bake.texels import rasterize

    n = 16
    leaves = _random_leaves(5, depth=7)
    scale = 10.0 ** np.random.default_rng(0).integers(-3, 13, len(leaves))
    leaves.lo *= scale[:, None]
    leaves.hi *= scale[:, None]
    tx = rasterize(leaves, n, n)
    for t in range(0, n * n, 7):
        j, i = divmod(t, n)
        total, lo_sum, hi_sum = Fraction(0), [Fraction(0)] * 3, [Fraction(0)] * 3
        near = ((leaves.box_lo[:, 0] * n < i + 1) & (leaves.box_hi[:, 0] * n > i)
                & (leaves.box_lo[:, 1] * n < j + 1) & (leaves.box_hi[:, 1] * n > j))
        for k in np.flatnonzero(near).tolist():
            a = [Fraction(x) * n for x in leaves.box_lo[k]]
            b = [Fraction(x) * n for x in leaves.box_hi[k]]
            ox = min(b[0], i + 1) - max(a[0], i)
            oy = min(b[1], j + 1) - max(a[1], j)
            if ox <= 0 or oy <= 0:
                continue
            w = ox * oy * Fraction(leaves.cover[k])
            total += w
            lo_sum = [s + w * Fraction(leaves.lo[k, c]) for c, s in enumerate(lo_sum)]
            hi_sum = [s + w * Fraction(leaves.hi[k, c]) for c, s in enumerate(hi_sum)]
        for c in range(3):
            assert Fraction(tx.lo[j, i, c]) <= lo_sum[c] / total, (j, i, c)
            assert Fraction(tx.hi[j, i, c]) >= hi_sum[c] / total, (j, i, c)
