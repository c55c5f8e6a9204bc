"""Jumps on texel edges: a lattice whose holes start and end on texel boundaries (a
UV-aligned pattern at a power-of-two scale) has every texel's mean exact, and the bake
certifies each one at the texel level from the mean over the texel less a thin boundary
band, instead of refining the edges down to the maximum depth."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.bake import bake_texture
from affine_bake.bake.refine import LIMIT
from affine_bake.tests.support.stability_util import ir_math, ir_uv_graph, ir_value_sampler

PERIOD = 8  # holes per UV unit: edges at multiples of 1/16


def _lattice(offset: float = 0.0):
    """A hole (value 1) where fract(PERIOD u + offset) and fract(PERIOD v + offset) both
    exceed 0.5, else 0.25."""
    g, u, v = ir_uv_graph("lattice")
    holes = [ir_math(g, f"{k}h", "GREATER_THAN",
                     ir_math(g, f"{k}f", "FRACT",
                             ir_math(g, f"{k}s", "MULTIPLY_ADD", x, PERIOD, offset)), 0.5)
             for k, x in (("X", u), ("Y", v))]
    hole = ir_math(g, "hole", "MULTIPLY", *holes)
    return ir_value_sampler(g, ir_math(g, "out", "MULTIPLY_ADD", hole, 0.75, 0.25))


def _exact(res: int) -> np.ndarray:
    """(res, res) texel means: each texel lies in one cell (edges on texel boundaries)."""
    c = (np.arange(res) + 0.5) / res
    hole = (np.mod(PERIOD * c, 1.0) > 0.5).astype(float)
    return 0.25 + 0.75 * hole[:, None] * hole[None, :]


@pytest.mark.parametrize("res", [64, 128])
def test_aligned_lattice_is_certified_at_the_texel_level(res):
    tol = 1 / 256
    result = bake_texture(_lattice(), res, tolerance=tol, margin=0)
    exact = _exact(res)
    assert np.all(result.lo[..., 0] <= exact) and np.all(exact <= result.hi[..., 0])
    assert np.nanmax(result.error) <= tol
    assert result.stats["pixels_over_tolerance"] == 0
    assert not (result.leaves.flags & LIMIT).any()  # nothing chased to the maximum depth
    assert result.stats["area_samples"] < 3 * res * res
    assert np.abs(result.value[..., 0] - exact).max() <= tol


def test_a_jump_inside_the_texels_is_not_hidden_by_the_band():
    """The same lattice shifted by a quarter texel: its edges cross texels, whose means
    are not constant; the band does not certify them, the refinement still bounds them."""
    res = 64
    shift = 0.25 / res * PERIOD
    result = bake_texture(_lattice(shift), res, tolerance=1 / 256, margin=0)
    c = (np.arange(res * 64) + 0.5) / (res * 64)
    hole = (np.mod(PERIOD * c + shift, 1.0) > 0.5).astype(float)
    fine = 0.25 + 0.75 * hole[:, None] * hole[None, :]
    exact = fine.reshape(res, 64, res, 64).mean(axis=(1, 3))  # exact: edges on the grid
    assert np.all(result.lo[..., 0] <= exact + 1e-12)
    assert np.all(exact <= result.hi[..., 0] + 1e-12)
    assert (result.leaves.flags & LIMIT).any()
