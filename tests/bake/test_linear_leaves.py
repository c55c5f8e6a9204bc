"""LINEAR leaves: a box whose rest beside its exact linear part is within the tolerance
certifies every texel it covers, each from the linear part over its footprint. Checked
against texel means known in closed form (sin(a u) cos(b v), whose box means integrate
exactly), at power-of-two and other sizes, against the same bake without them."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.bake import bake_texture
from affine_bake.bake.refine import LINEAR
from affine_bake.tests.support.stability_util import ir_math, ir_uv_graph, ir_value_sampler

A, B = 5.0, 3.0  # radians across the UV square


def _wave_sampler():
    """sin(A u) cos(B v) + 0.5 as an emission value."""
    g, u, v = ir_uv_graph("linear")
    s = ir_math(g, "S", "SINE", ir_math(g, "Au", "MULTIPLY", u, A))
    c = ir_math(g, "C", "COSINE", ir_math(g, "Bv", "MULTIPLY", v, B))
    return ir_value_sampler(g, ir_math(g, "Out", "ADD", ir_math(g, "SC", "MULTIPLY", s, c), 0.5))


def _exact_means(width: int, height: int) -> np.ndarray:
    """(H, W) exact texel means of sin(A u) cos(B v) + 0.5 (row 0 at v = 0)."""
    u = np.arange(width + 1) / width
    v = np.arange(height + 1) / height
    su = -(np.cos(A * u[1:]) - np.cos(A * u[:-1])) / A * width
    cv = (np.sin(B * v[1:]) - np.sin(B * v[:-1])) / B * height
    return cv[:, None] * su[None, :] + 0.5


@pytest.mark.parametrize("size", [(64, 64), (48, 40)])
def test_linear_leaves_certify_exact_texel_means(size):
    sampler = _wave_sampler()
    tol = 1 / 256
    result = bake_texture(sampler, size, tolerance=tol, margin=0)
    exact = _exact_means(*size)
    lo, hi = result.lo[..., 0], result.hi[..., 0]
    assert np.all(lo <= exact) and np.all(exact <= hi)
    assert np.all(result.error <= tol * (1 + 1e-9))
    leaves = result.leaves
    linear = (leaves.flags & LINEAR) != 0
    texel = 1.0 / np.asarray(size, dtype=float)
    spans = np.any(leaves.box_hi - leaves.box_lo > texel, axis=1)
    assert (linear & spans).sum() > 10  # boxes that certified several texels at once
    assert np.all(result.value[..., 0] >= lo) and np.all(result.value[..., 0] <= hi)


def test_linear_leaves_need_fewer_regions_for_the_same_certificate():
    sampler = _wave_sampler()
    on = bake_texture(sampler, 128, tolerance=1 / 256, margin=0)
    off = bake_texture(sampler, 128, tolerance=1 / 256, margin=0, linear=False)
    assert on.stats["area_samples"] < 0.5 * off.stats["area_samples"]
    exact = _exact_means(128, 128)
    for r in (on, off):
        assert np.all(r.lo[..., 0] <= exact) and np.all(exact <= r.hi[..., 0])
        assert np.nanmax(r.error) <= 1 / 256 * (1 + 1e-9)
    assert np.abs(on.value - off.value).max() < 2 / 256


def test_auto_resolution_from_linear_leaves_reproduces_the_shader_pointwise():
    """With --resolution auto a LINEAR leaf's rest takes at most half the tolerance and its
    linear part's change across half a texel the other half: the chosen size reproduces
    sin(5u) cos(3v) + 0.5 within the tolerance at every point (dense samples), with far
    fewer regions than the same auto bake without LINEAR leaves."""
    sampler = _wave_sampler()
    tol = 1 / 32
    on = bake_texture(sampler, "auto", tolerance=tol, margin=0)
    off = bake_texture(sampler, "auto", tolerance=tol, margin=0, linear=False)
    n = on.resolution[0]
    assert 16 <= n <= off.resolution[0]
    assert on.stats["area_samples"] < 0.5 * off.stats["area_samples"]
    k = 8  # samples per texel edge
    t = (np.arange(n * k) + 0.5) / (n * k)
    uu, vv = np.meshgrid(t, t)
    dense = (np.sin(A * uu) * np.cos(B * vv) + 0.5).reshape(n, k, n, k)
    value = on.value[..., 0][:, None, :, None]
    assert np.abs(dense - value).max() <= tol
    assert np.all(on.lo[..., 0] <= _exact_means(n, n)) and np.all(
        _exact_means(n, n) <= on.hi[..., 0])
