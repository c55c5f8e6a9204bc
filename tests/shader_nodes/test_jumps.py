"""Bounds split at a jump of floor() (shader_nodes.jumps): they contain the shader's points
on both sides, are never wider than the plain bounds, and are much tighter where a smooth
function follows fract(); two jumps, or a second floor of the same value, stay sound."""

from __future__ import annotations

import numpy as np
import pytest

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


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("after", ["fract", "square", "sine", "with_x", "twice"])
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


@pytest.mark.parametrize("after,pays", [("sine", True), ("step", False)])
def test_the_probe_splits_where_it_tightens_the_bounds(after, pays):
    """Left to decide (split_jumps None), a sampler splits when its probe boxes across a
    jump get much tighter (sin after fract), not when the two sides differ anyway (a step
    after fract: 1 on one side, 0 on the other)."""
    s = _sampler(after)
    s.split_jumps = None
    s.set_texel_size((1 / 128, 1 / 128))
    assert s._splits() is pays
    assert s.worker_parts()[-1] is pays  # workers split alike
