"""Bake core: refinement, rasterisation, resolution, margin, MC, stepping.

The samplers are analytic functions of (u, v) evaluated with aa_core's real
range arithmetics (bake.synthetic), so every bound here is a genuine range
evaluation; the Blender-backed Sampler is exercised in test_bake_blender.py.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from affine_bake.bake import BakeJob, Leaves, bake_texture, fill_margin, rasterize
from affine_bake.bake.refine import BUDGET, Refiner, choose_axis, root_cells
from affine_bake.bake.synthetic import FunctionSampler, WeightedFunctionSampler
from affine_bake.shader_nodes.contract import Capabilities, UVSampler

TOL = 1.0 / 256.0
METHODS = ["ia", "aa"]


def wave(ar, u, v):
    """Smooth colour: 0.5 + 0.4 sin(6u) cos(4v), a ramp, a constant."""
    return [0.5 + 0.4 * ar.sin(u * 6.0) * ar.cos(v * 4.0), 0.3 + 0.5 * u * v, u * 0.0 + 0.25]


def wave_box_mean(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Exact mean of wave's red channel over boxes (closed-form integral)."""
    iu = -(np.cos(6 * hi[:, 0]) - np.cos(6 * lo[:, 0])) / 6.0
    iv = (np.sin(4 * hi[:, 1]) - np.sin(4 * lo[:, 1])) / 4.0
    area = np.prod(hi - lo, axis=1)
    return 0.5 + 0.4 * iu * iv / area


def texel_boxes(n: int):
    j, i = np.mgrid[0:n, 0:n]
    lo = np.stack([i.ravel(), j.ravel()], axis=1) / n
    return lo, lo + 1.0 / n


def dense_uv(n: int, k: int) -> np.ndarray:
    """(n, n, k*k, 2) UVs of k x k points inside each texel, rows from v = 0."""
    t = (np.arange(k) + 0.5) / k
    ou, ov = np.meshgrid(t, t)
    j, i = np.mgrid[0:n, 0:n]
    u = (i[..., None] + ou.ravel()) / n
    v = (j[..., None] + ov.ravel()) / n
    return np.stack([u, v], axis=-1)


# refinement -------------------------------------------------------------------------
def test_root_cells_cover_bboxes():
    lo, hi = root_cells(np.array([[0.1, 0.1, 0.3, 0.2], [0.7, 0.7, 0.8, 0.9]]), 3)
    assert (lo >= 0).all() and (hi <= 1).all()
    assert len(lo) == 3 * 2 + 2 * 3  # u cells 0..2 x v cells 0..1, then u 5..6 x v 5..7
    assert np.allclose(hi - lo, 0.125)


def test_choose_axis_follows_weights_and_length():
    edges = np.array([[1.0, 1.0], [4.0, 1.0], [1.0, 1.0]])
    half = np.array([[1.0], [1.0], [1.0]])
    w = np.array([[0.0, 0.9], [0.0, 0.0], [0.9, 0.0]])
    assert choose_axis(edges, half, w).tolist() == [1, 0, 0]
    assert choose_axis(edges, half, None).tolist() == [0, 0, 0]


@pytest.mark.parametrize("method", METHODS)
def test_refinement_stops_at_budget(method):
    hard = FunctionSampler(lambda ar, u, v: [ar.sin(u * 300.0) * ar.cos(v * 300.0)], 1)
    ref = Refiner(hard, TOL, method, max_level=14, max_regions=3000, chunk=500)
    leaves = ref.run()
    assert ref.stats.area_samples <= 3000
    assert ((leaves.flags & BUDGET) != 0).any()
    assert np.isclose(leaves.area.sum(), 1.0)  # the leaves tile the unit square
    uv = np.random.default_rng(1).random((2000, 2))
    inside = _leaf_of(leaves, uv)
    val = hard.points(uv)[:, 0]
    assert ((val >= leaves.lo[inside, 0]) & (val <= leaves.hi[inside, 0])).all()


def _leaf_of(leaves: Leaves, uv: np.ndarray) -> np.ndarray:
    hit = ((uv[:, None, :] >= leaves.box_lo[None]) & (uv[:, None, :] < leaves.box_hi[None]))
    return np.argmax(hit.all(axis=2), axis=1)


def test_axis_weights_save_evaluations():
    plain = bake_texture(FunctionSampler(wave, 3), resolution=32, method="ia", margin=0,
                         max_depth=10)
    weighted = bake_texture(WeightedFunctionSampler(wave, 3), resolution=32, method="ia",
                            margin=0, max_depth=10)
    assert weighted.stats["axis_weights"] and not plain.stats["axis_weights"]
    assert weighted.stats["area_samples"] < plain.stats["area_samples"]
    assert weighted.stats["certified_max_error"] <= TOL


def test_no_face_regions_dropped():
    s = FunctionSampler(wave, 3, disk=(0.5, 0.5, 0.3))
    r = bake_texture(s, resolution=32, method="ia", margin=0)
    leaves = r.leaves
    centre = 0.5 * (leaves.box_lo + leaves.box_hi)
    # every kept leaf touches the disk
    near = np.clip([0.5, 0.5], leaves.box_lo, leaves.box_hi)
    assert (((near - 0.5) ** 2).sum(1) <= 0.09 + 1e-12).all()
    assert len(centre) and np.isnan(r.lo[0, 0]).all() and r.coverage[0, 0] == 0


# texels ---------------------------------------------------------------------------------
def _brute_raster(leaves: Leaves, w: int, h: int):
    cov = np.zeros((h, w))
    acc = np.zeros((h, w))
    for k in range(len(leaves)):  # reference implementation: a loop is fine in a test
        for j in range(h):
            for i in range(w):
                ox = max(0, min(leaves.box_hi[k, 0] * w, i + 1) - max(leaves.box_lo[k, 0] * w, i))
                oy = max(0, min(leaves.box_hi[k, 1] * h, j + 1) - max(leaves.box_lo[k, 1] * h, j))
                cov[j, i] += ox * oy
                acc[j, i] += ox * oy * leaves.lo[k, 0]
    return cov, acc


def test_rasterize_matches_brute_force_on_unaligned_boxes():
    rng = np.random.default_rng(3)
    cu = np.concatenate([[0.05], np.sort(rng.random(6)) * 0.9 + 0.05, [0.95]])
    cv = np.concatenate([[0.0], np.sort(rng.random(4)), [1.0]])
    gu, gv = np.meshgrid(np.arange(len(cu) - 1), np.arange(len(cv) - 1))
    keep = rng.random(gu.size) < 0.8  # a tiling with holes, cuts off the texel grid
    i, j = gu.ravel()[keep], gv.ravel()[keep]
    lo, hi = np.stack([cu[i], cv[j]], 1), np.stack([cu[i + 1], cv[j + 1]], 1)
    n_leaf = len(lo)
    vals = rng.random((n_leaf, 1))
    leaves = Leaves(lo, hi, vals, vals + 0.1, np.zeros((n_leaf, 2), np.int16),
                    np.ones(n_leaf, np.uint8), np.ones(n_leaf))
    tx = rasterize(leaves, 7, 5)
    cov, acc = _brute_raster(leaves, 7, 5)
    assert np.allclose(cov, tx.coverage, atol=1e-12)
    seen = cov > 1e-9
    assert np.allclose(tx.lo[..., 0][seen], (acc / np.where(seen, cov, 1))[seen], atol=1e-9)
    assert np.isnan(tx.lo[~seen]).all()


@pytest.mark.parametrize("method", METHODS)
def test_texel_bounds_contain_exact_means(method):
    n = 16
    r = bake_texture(FunctionSampler(wave, 3), resolution=n, method=method, margin=0,
                     max_depth=10)
    mean = wave_box_mean(*texel_boxes(n)).reshape(n, n)
    assert ((mean >= r.lo[..., 0]) & (mean <= r.hi[..., 0])).all()
    assert r.stats["certified_max_error"] <= TOL
    assert r.stats["pixels_over_tolerance"] == 0


@pytest.mark.parametrize("method", METHODS)
def test_smooth_shader_certified_at_default_depth(method):
    gentle = FunctionSampler(lambda ar, u, v: [0.5 + 0.2 * ar.sin(u * 2.0) * ar.cos(v * 2.0)], 1)
    r = bake_texture(gentle, resolution=64, method=method, margin=0)
    assert r.stats["certified_max_error"] <= TOL and r.stats["pixels_over_tolerance"] == 0
    assert r.stats["max_depth_reached"] <= 6 + 3


def test_steep_shader_reports_pixels_over_tolerance():
    r = bake_texture(FunctionSampler(wave, 3), resolution=16, method="ia", margin=0)
    over = (r.error > TOL).sum()
    assert r.stats["pixels_over_tolerance"] == over > 0
    assert r.stats["certified_max_error"] == pytest.approx(np.nanmax(r.error))


@pytest.mark.parametrize("method", METHODS)
def test_auto_texels_contain_dense_points(method):
    s = FunctionSampler(wave, 3)
    r = bake_texture(s, resolution="auto", method=method, margin=0, tolerance=1 / 64)
    n = r.resolution[0]
    assert n & (n - 1) == 0 and 16 <= n <= 4096
    assert r.stats["auto"]["chosen"] == n
    pts = s.points(dense_uv(n, 3).reshape(-1, 2)).reshape(n, n, 9, 3)
    assert np.abs(pts - r.value[:, :, None]).max() <= 1 / 64 + 1e-9
    # texels nest in single leaves (their bounds hold every point) except where a
    # sliver finer than a texel lies: at most its share of the area
    inside = ((pts >= r.lo[:, :, None]) & (pts <= r.hi[:, :, None])).all(axis=(2, 3))
    share = r.stats["auto"]["finer_area_share"]
    assert 1.0 - inside.mean() <= share <= 0.01
    assert r.stats["detail"]["max"] >= n


def test_auto_is_not_driven_to_the_cap_by_a_jump():
    """Leaves beside a discontinuity converge at every level; they must not pick the cap."""
    steps = FunctionSampler(lambda ar, u, v: [ar.floor(u * 3.0) * 0.25 + v * 0.1], 1)
    r = bake_texture(steps, resolution="auto", method="aa", margin=0, tolerance=1 / 64)
    n = r.resolution[0]
    assert n <= 64 < r.stats["detail"]["max"] and r.stats["auto"]["finer_area_share"] > 0
    pts = steps.points(dense_uv(n, 3).reshape(-1, 2)).reshape(n, n, 9, 1)
    off = (np.abs(pts - r.value[:, :, None]) > 1 / 64).any(axis=(0, 2, 3))  # per column
    jumps = np.array([0.0, 1 / 3, 2 / 3, 1.0])  # floor(3u), and the domain ends (rounding)
    centre = (np.arange(n) + 0.5) / n
    near_jump = (np.abs(centre[:, None] - jumps) <= 1.5 / n).any(axis=1)
    assert off.any() and not (off & ~near_jump).any()


def test_auto_is_coarse_for_constant_and_reports_detail():
    flat = FunctionSampler(lambda ar, u, v: [u * 0.0 + 0.5], 1, target="roughness")
    r = bake_texture(flat, resolution="auto", method="ia", margin=0)
    assert r.resolution == (16, 16) and r.stats["colorspace"] == "linear"
    steep = FunctionSampler(lambda ar, u, v: [ar.sin(u * 8.0) * 0.5], 1)
    r = bake_texture(steep, resolution="auto", method="aa", margin=0, tolerance=1 / 64)
    d = r.stats["detail"]
    assert 16 <= d["min"] < d["max"] == r.resolution[0]  # flat tiles need less


def test_partial_texels_average_covered_part_and_margin():
    s = FunctionSampler(wave, 3, disk=(0.5, 0.5, 0.3))
    r = bake_texture(s, resolution=32, method="aa", margin=2, max_depth=10)
    cov = r.coverage
    assert ((cov > 0) & (cov < 1)).any() and cov.max() <= 1.0
    disk_area = np.pi * 0.09 * 32 * 32
    assert abs(cov.sum() - disk_area) / disk_area < 0.01
    assert r.stats["certified_max_error"] <= TOL
    filled = fill_margin(r.value, cov > 0, 2)[1]
    ring = filled & (cov == 0)
    assert ring.any() and np.isfinite(r.value[ring]).all() and (r.value[ring] > 0).all()
    assert (r.value[~filled] == 0).all()


def test_margin_extends_nearest_value():
    value = np.zeros((5, 5, 1))
    value[2, 2] = 7.0
    covered = np.zeros((5, 5), bool)
    covered[2, 2] = True
    out, filled = fill_margin(value, covered, 1)
    assert filled[1:4, 1:4].all() and not filled[0].any()
    assert (out[1:4, 1:4] == 7.0).all() and out[0, 0] == 0


def test_mc_is_close_and_labelled_uncertified():
    s = FunctionSampler(wave, 3, disk=(0.5, 0.5, 0.4))
    mc = bake_texture(s, resolution=16, method="mc", samples=16, margin=0)
    aa = bake_texture(s, resolution=16, method="aa", margin=0)
    inner = aa.coverage == 1
    assert mc.stats["certified"] is False and mc.stats["certified_max_error"] is None
    assert mc.stats["point_samples"] == 16 * 16 * 16
    assert np.abs(mc.value[inner] - aa.value[inner]).max() < 1e-2
    on = mc.coverage > 0
    assert ((mc.lo[on] <= mc.value[on]) & (mc.value[on] <= mc.hi[on])).all()
    assert np.nanmax(np.abs(mc.coverage - aa.coverage)) < 0.5


def test_mc_needs_explicit_resolution():
    with pytest.raises(ValueError, match="explicit resolution"):
        bake_texture(FunctionSampler(wave, 3), resolution="auto", method="mc")


def test_job_steps_match_bake_texture():
    s = FunctionSampler(wave, 3, disk=(0.5, 0.5, 0.4))
    job = BakeJob(s, resolution=32, method="aa", margin=2, chunk=256)
    fractions = []
    while not job.step():
        fractions.append(job.progress)
    ref = bake_texture(s, resolution=32, method="aa", margin=2)
    assert len(fractions) > 5 and fractions == sorted(fractions)
    assert np.array_equal(job.result().value, ref.value)


# sampler contract: colour space, tapes ------------------------------------------------
def test_is_colour_decides_srgb():
    s = FunctionSampler(wave, 3)  # target "emit": sRGB by name
    assert bake_texture(s, resolution=16, method="ia", margin=0).stats["colorspace"] == "srgb"
    s.is_colour = False  # e.g. a normal or vector socket target
    assert bake_texture(s, resolution=16, method="ia", margin=0).stats["colorspace"] == "linear"


class _TapeSampler(WeightedFunctionSampler):
    """Returns each box itself as its 'tape' and checks that every child arrives with the
    tape of a box that contains it."""

    capabilities = Capabilities(axis_weights=True, tape=True)

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.checked = 0

    def bounds(self, uv_lo, uv_hi, method="aa", *, with_axis_weights=False, with_mean=False,
               with_tape=False, parent_tape=None):
        lo, hi = np.asarray(uv_lo), np.asarray(uv_hi)
        if parent_tape is not None:
            plo, phi = parent_tape[:, :2], parent_tape[:, 2:]
            assert ((plo <= lo + 1e-15) & (hi <= phi + 1e-15)).all()
            self.checked += len(lo)
        out = super().bounds(uv_lo, uv_hi, method, with_axis_weights=with_axis_weights)
        if not with_tape:
            return out
        return replace(out, tape=_BoxTape(np.concatenate([lo, hi], axis=1)))


class _BoxTape(np.ndarray):
    def __new__(cls, a):
        return np.asarray(a).view(cls)

    def take(self, index):  # noqa: D102 - the Tape protocol: rows follow regions
        return _BoxTape(np.asarray(self)[index])

    @staticmethod
    def concat(parts):
        return _BoxTape(np.concatenate([np.asarray(p) for p in parts]))


def test_refiner_hands_each_child_its_parents_tape():
    s = _TapeSampler(wave, 3)
    r = bake_texture(s, resolution=16, method="aa", margin=0, chunk=100)
    assert r.stats["simplify"] and s.checked > 0
    off = bake_texture(_TapeSampler(wave, 3), resolution=16, method="aa", margin=0,
                       simplify=False)
    assert not off.stats["simplify"]
    assert np.array_equal(off.value, r.value)


@pytest.mark.parametrize("make", [lambda: FunctionSampler(wave, 3),
                                  lambda: WeightedFunctionSampler(wave, 3),
                                  lambda: _TapeSampler(wave, 3)])
def test_samplers_give_what_their_capabilities_declare(make):
    s = make()
    assert isinstance(s, UVSampler)
    lo, hi = np.array([[0.1, 0.2], [0.5, 0.5]]), np.array([[0.2, 0.6], [0.9, 0.6]])
    b = s.bounds(lo, hi, "aa", with_axis_weights=True, with_mean=True, with_tape=True)
    caps = s.capabilities
    assert b.lo.shape == b.hi.shape == (2, 3) and (b.lo <= b.hi).all()
    assert (b.axis_weights is not None) == caps.axis_weights
    assert (b.mean_lo is not None) == (b.mean_hi is not None) == caps.mean
    assert (b.tape is not None) == caps.tape
    plain = s.bounds(lo, hi, "aa")
    assert plain.axis_weights is None and plain.mean_lo is None and plain.tape is None
