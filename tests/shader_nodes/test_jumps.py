"""Bounds split at a jump of floor() or a comparison (shader_nodes.jumps): they contain the
shader's points on both sides, are never wider than the plain bounds, and are much tighter
where a smooth function follows fract(); two jumps, or a second floor of the same value,
stay sound. The means from the split's area shares contain the box means, and certify a
box across a step between flat sides."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.shader_nodes.contract import JUMP_AT_LIMIT, JUMP_BY_MEAN
from affine_bake.shader_nodes.jumps import mean_across, moments, shares
from affine_bake.tests.support.stability_util import (
    dense_points,
    ir_math,
    ir_uv_graph,
    ir_value_sampler,
)

METHODS = ("aa", "raa", "ia")


def _sampler(after: str):
    """fract(7.3 u + 3.1 v + 0.05), then `after` of it (and of the ramp x itself)."""
    g, u, v = ir_uv_graph("Jumps")
    x = ir_math(g, "X", "MULTIPLY_ADD", u, 7.3, ir_math(g, "X2", "MULTIPLY_ADD", v, 3.1, 0.05))
    f = ir_math(g, "F", "FRACT", x)
    if after == "square":
        out = ir_math(g, "Out", "MULTIPLY", f, f)
    elif after == "sine":
        out = ir_math(g, "Out", "SINE", ir_math(g, "S", "MULTIPLY", f, 2.5))
    elif after == "with_x":  # the jump's value beside the value it jumps in
        out = ir_math(g, "Out", "ADD", f, ir_math(g, "Xs", "MULTIPLY", x, 0.01))
    elif after == "twice":  # a second fract of a shifted copy: its own jump elsewhere
        out = ir_math(g, "Out", "ADD", f, ir_math(g, "G", "FRACT",
                                                  ir_math(g, "Y", "ADD", x, 0.5)))
    elif after == "fast":  # sin(40 fract(x)): the sides themselves swing within a texel
        out = ir_math(g, "Out", "SINE", ir_math(g, "S", "MULTIPLY", f, 40.0))
    elif after == "step":  # fract(x) > 0.5: 1 just below the jump, 0 just above
        out = ir_math(g, "Out", "GREATER_THAN", f, 0.5)
    else:
        out = f
    sampler = ir_value_sampler(g, out)
    sampler.split_jumps = True
    return sampler


def _boxes(size: float, n: int = 300, seed: int = 0):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0.0, 1.0 - size, (n, 2))
    return lo, lo + size


AFTER = ["fract", "square", "sine", "with_x", "twice", "step"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("after", AFTER)
@pytest.mark.parametrize("size", [1 / 16, 1 / 64, 1 / 512])
def test_split_bounds_contain_the_points_and_are_never_wider(method, after, size):
    s = _sampler(after)
    blo, bhi = _boxes(size)
    split = s.bounds(blo, bhi, method)
    s.split_jumps = False
    plain = s.bounds(blo, bhi, method)
    pts = dense_points(blo, bhi, 17)
    vals = s.points(pts.reshape(-1, 2)).reshape(len(blo), -1)
    assert np.all(vals >= split.lo - 1e-12) and np.all(vals <= split.hi + 1e-12)
    assert np.all(split.lo >= plain.lo) and np.all(split.hi <= plain.hi)


def test_a_smooth_function_of_fract_is_tight_across_its_jump():
    """sin(2.5 fract(x)) is near 0 just above the jump and near 0.6 just below: the plain
    bound takes fract's hull [0, 1) and so sin's whole [0, 1]."""
    s = _sampler("sine")
    blo, bhi = _boxes(1 / 256, n=2000, seed=3)
    split = s.bounds(blo, bhi, "aa")
    s.split_jumps = False
    plain = s.bounds(blo, bhi, "aa")
    jump = (plain.hi - plain.lo)[:, 0] > 0.9
    assert jump.sum() > 20
    w_split = (split.hi - split.lo)[jump, 0]
    assert np.median(w_split) < 0.7


@pytest.mark.parametrize("after,kinds", [("fast", JUMP_AT_LIMIT),
                                         ("sine", JUMP_AT_LIMIT | JUMP_BY_MEAN),
                                         ("step", JUMP_AT_LIMIT | JUMP_BY_MEAN)])
def test_the_probe_splits_where_it_tightens_the_bounds(after, kinds):
    """Left to decide (split_jumps None), a sampler splits the boxes it keeps when its probe
    boxes across a jump get much tighter, and the boxes inside a texel too when their mean
    does: sin(2.5 fract(x)) (each side linear over a texel) and a step after fract (1 on
    one side, 0 on the other: no tighter pointwise, but flat sides); not sin(40 fract(x)),
    whose sides swing within a texel."""
    s = _sampler(after)
    s.split_jumps = None
    s.set_texel_size((1 / 128, 1 / 128))
    assert s.split_kinds() == kinds
    assert s.worker_parts()[-1] == kinds  # workers split alike


def _box_means(s, blo, bhi, k: int = 201) -> np.ndarray:
    """(N,) each box's mean from a k × k midpoint grid, and the grid's error bound: the
    share of cells a jump line may cut (<= 2 per row and column) times the value range."""
    t = (np.arange(k) + 0.5) / k
    tu, tv = np.meshgrid(t, t)
    off = np.stack([tu.ravel(), tv.ravel()], axis=1)
    pts = blo[:, None, :] + off[None] * (bhi - blo)[:, None, :]
    return s.points(pts.reshape(-1, 2)).reshape(len(blo), -1).mean(axis=1)


@pytest.mark.parametrize("method", ["aa", "raa"])
@pytest.mark.parametrize("after", AFTER)
def test_means_across_a_jump_contain_the_box_means(method, after):
    """Boxes of about a texel at 128, across fract's jump and the step's: the mean bounds
    hold each box's mean (a midpoint grid of 201² points, off by at most a few cells the
    jump lines cut) and are never wider than the plain mean bounds."""
    s = _sampler(after)
    blo, bhi = _boxes(1 / 128, n=200, seed=5)
    split = s.bounds(blo, bhi, method, with_mean=True)
    s.split_jumps = False
    plain = s.bounds(blo, bhi, method, with_mean=True)
    lo, hi = split.mean_lo[:, 0], split.mean_hi[:, 0]
    grid = _box_means(s, blo, bhi)
    slack = 4 * 2 / 201 * (plain.hi - plain.lo)[:, 0] + 1e-12  # cut cells' share x range
    assert np.all(grid >= lo - slack) and np.all(grid <= hi + slack)
    assert np.all(lo >= plain.mean_lo[:, 0]) and np.all(hi <= plain.mean_hi[:, 0])


def _texel_boxes(after: str, seed: int):
    """(split, plain) bounds with means of 400 boxes of 1/128, and which boxes lie inside
    one triangle (the plane's diagonal u = v splits the others)."""
    s = _sampler(after)
    blo, bhi = _boxes(1 / 128, n=400, seed=seed)
    split = s.bounds(blo, bhi, "aa", with_mean=True)
    s.split_jumps = False
    plain = s.bounds(blo, bhi, "aa", with_mean=True)
    return split, plain, (blo[:, 0] >= bhi[:, 1]) | (bhi[:, 0] <= blo[:, 1])


def test_a_step_between_flat_sides_is_certified_by_its_mean():
    """fract(x) > 0.5 across its step: every box inside one triangle (the plane's diagonal
    u = v splits the others) gets a mean bound narrower than 2e-3 (the step's share of the
    box is known up to the rest of x's form: Cycles' UV rounding), where the plain mean
    bound is [0, 1]."""
    split, plain, one_triangle = _texel_boxes("step", seed=7)
    across = one_triangle & ((plain.mean_hi - plain.mean_lo)[:, 0] > 0.5)
    assert across.sum() > 30
    assert np.all((split.mean_hi - split.mean_lo)[across, 0] < 2e-3)


def test_shares_are_the_area_of_a_half_plane_in_a_box():
    """shares(a, b, t) = P(a X + b Y < t), X, Y uniform on [-1, 1]: against a fine grid,
    including a = 0, b = 0 and the step where both are 0."""
    rng = np.random.default_rng(2)
    a = np.r_[rng.uniform(0, 2, 300), 0.0, 0.7, 0.0, 0.0]
    b = np.r_[rng.uniform(0, 2, 300), 0.4, 0.0, 0.0, 0.0]
    t = np.r_[rng.uniform(-3, 3, 300), 0.1, -0.3, 0.0, 0.2]
    k = 1000
    x = (np.arange(k) + 0.5) / k * 2 - 1
    z = a[:, None, None] * x[None, :, None] + b[:, None, None] * x[None, None, :]
    grid = (z < t[:, None, None]).mean(axis=(1, 2))
    cut = 2.0 / k * 2 + 1e-12  # the cells a line can cut: <= 2 per row and column
    got = shares(a, b, t, closed=False)
    assert np.all(np.abs(got[:-2] - grid[:-2]) <= cut)
    assert got[-2] == 0.0 and got[-1] == 1.0  # P(0 < 0), P(0 < 0.2)
    assert shares(a[-2:], b[-2:], t[-2:], closed=True)[0] == 1.0  # P(0 <= 0)


def test_mean_across_is_the_hull_over_the_shares():
    """s f1 + (1 - s) f2 over s in [0.2, 0.3], f1 in [1, 2], f2 in [-1, 0]: [-0.6, 0.6]
    (outward by rounding only); unbounded where a side is."""
    lo, hi = mean_across(np.array([0.2, 0.2]), np.array([0.3, 0.3]),
                         (np.array([1.0, -np.inf]), np.array([2.0, 2.0])),
                         (np.array([-1.0, -1.0]), np.array([0.0, 0.0])))
    assert lo[0] == pytest.approx(-0.6, abs=1e-14) and lo[0] <= -0.6
    assert hi[0] == pytest.approx(0.6, abs=1e-14) and hi[0] >= 0.6
    assert lo[1] == -np.inf


def test_moments_are_the_first_moment_of_a_half_plane_in_a_box():
    """moments(a, b, t) = E[X 1{a X + b Y < t}], X, Y uniform on [-1, 1]: against a fine
    grid, with b = 0, b tiny beside a, and a = 0 (no moment along X)."""
    rng = np.random.default_rng(4)
    a = np.r_[rng.uniform(0, 2, 300), 0.7, 0.7, 0.0]
    b = np.r_[rng.uniform(0, 2, 300), 0.0, 1e-10, 0.5]
    t = np.r_[rng.uniform(-3, 3, 300), 0.2, -0.3, 0.1]
    k = 1000
    x = (np.arange(k) + 0.5) / k * 2 - 1
    z = a[:, None, None] * x[None, :, None] + b[:, None, None] * x[None, None, :]
    grid = (x[None, :, None] * (z < t[:, None, None])).mean(axis=(1, 2))
    assert np.all(np.abs(moments(a, b, t) - grid) <= 2.0 / k * 2 + 1e-8)


def test_a_smooth_function_of_fract_has_a_tight_mean_across_its_jump():
    """sin(2.5 fract(x)) over boxes of a texel at 128 across its jump: each side's linear
    part, weighted by the side's share and first moment, bounds the mean to a fraction of
    the sides' pointwise hull, and to well under the plain mean bound."""
    split, plain, one_triangle = _texel_boxes("sine", seed=9)
    across = one_triangle & ((plain.hi - plain.lo)[:, 0] > 0.9)
    assert across.sum() > 20
    w_mean = (split.mean_hi - split.mean_lo)[across, 0]
    w_sides = (split.hi - split.lo)[across, 0]
    assert np.median(w_mean / w_sides) < 0.2
    assert np.median(w_mean) < 0.1 * np.median((plain.mean_hi - plain.mean_lo)[across, 0])
