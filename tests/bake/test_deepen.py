"""The depth follows the tolerance: texels still over it where the refinement stopped at
the default depth (1/8 texel) are refined deeper, level by level, where their jump's share
of the texel can still shrink enough; an explicit max_depth stays the limit."""

from __future__ import annotations

import numpy as np

from affine_bake.bake import bake_texture
from affine_bake.tests.support.stability_util import ir_math, ir_uv_graph, ir_value_sampler

RES = 64
TOL = 1 / 256
SLOPE, V_SLOPE, OFFSET, HEIGHT = 7.3, 3.1, 0.05, 0.1


def _sawtooth():
    """HEIGHT fract(SLOPE u + V_SLOPE v + OFFSET): jumps of HEIGHT along slanted lines,
    too high for the default depth to certify the texels they cross when boxes are not
    bounded across the jump (split_jumps False: the depth alone must do it; with the
    split, each side's linear part certifies these texels at the default depth)."""
    g, u, v = ir_uv_graph("saw")
    x = ir_math(g, "X", "MULTIPLY_ADD", u, SLOPE,
                ir_math(g, "X2", "MULTIPLY_ADD", v, V_SLOPE, OFFSET))
    sampler = ir_value_sampler(g, ir_math(g, "Out", "MULTIPLY",
                                          ir_math(g, "F", "FRACT", x), HEIGHT))
    sampler.split_jumps = False
    return sampler


def _exact_means(res: int, rows: int = 512) -> np.ndarray:
    """(res, res) texel means: exact along u (the integral of fract is floor/2 +
    fract^2/2), a midpoint rule of `rows` rows along v (continuous after the u-integral)."""
    def integral(x):
        return 0.5 * np.floor(x) + 0.5 * np.mod(x, 1.0) ** 2

    a = np.arange(res) / res
    v = (np.arange(res * rows) + 0.5) / (res * rows)
    c = V_SLOPE * v[:, None] + OFFSET
    mean_u = (integral(SLOPE * (a + 1 / res) + c) - integral(SLOPE * a + c)) * res / SLOPE
    return HEIGHT * mean_u.reshape(res, rows, res).mean(axis=1)


def test_texels_over_at_the_default_depth_are_refined_deeper():
    fixed = bake_texture(_sawtooth(), RES, tolerance=TOL, margin=0,
                         max_depth=int(np.log2(RES)) + 3)
    result = bake_texture(_sawtooth(), RES, tolerance=TOL, margin=0)
    exact = _exact_means(RES)
    for r in (fixed, result):
        assert np.all(r.lo[..., 0] <= exact + 1e-9) and np.all(exact <= r.hi[..., 0] + 1e-9)
    assert fixed.stats["pixels_over_tolerance"] > 300  # the default depth leaves them
    assert fixed.stats["deepened"] == []  # an explicit max_depth is the limit
    levels = sorted({d["level"] for d in result.stats["deepened"]})  # a trial, then the rest
    assert levels and levels == list(range(levels[0], levels[0] + len(levels)))
    assert levels[0] == int(np.log2(RES)) + 4
    assert result.stats["pixels_over_tolerance"] <= 0.02 * fixed.stats["pixels_over_tolerance"]
    assert result.stats["max_depth_reached"] > fixed.stats["max_depth_reached"]
    # only the texels over the tolerance were worked on: far fewer evaluations than a
    # bake whose every leaf went as deep
    extra = result.stats["area_samples"] - fixed.stats["area_samples"]
    assert 0 < extra < 4 * fixed.stats["area_samples"]


def test_a_warning_names_the_depth_reached():
    result = bake_texture(_sawtooth(), RES, tolerance=TOL, margin=0)
    over = result.stats["pixels_over_tolerance"]
    depth = [w for w in result.stats["warnings"] if "maximum depth" in w]
    if over:
        assert depth and f"level {result.stats['deepened'][-1]['level']}" in depth[0]
    else:
        assert not depth
