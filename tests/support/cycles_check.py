"""Shared checks of our evaluation against Cycles' 1-spp EMIT bake (the oracle).

Node tests build a material in bpy, put it on a mesh, and call these with the
public `api.Sampler`, so every node family is judged the same way.
"""

from __future__ import annotations

import numpy as np

from affine_bake.tests.support import oracle


def point_errors(obj, resolution: int = 32, target: str = "emit", material=None):
    """(ours, cycles, covered) at Cycles' sample positions; arrays (H, W, C)."""
    from affine_bake import api

    sampler = api.Sampler(obj, target=target, material=material)
    uv = oracle.bake_sample_uvs(resolution)
    ours = sampler.points(uv).reshape(resolution, resolution, sampler.channels)
    cycles = oracle.bake_emit(obj, resolution=resolution)[..., : sampler.channels]
    covered = ~np.isnan(ours).any(axis=-1)
    return ours, cycles.astype(np.float64), covered


def bound_violations(obj, method: str, regions: int = 8, per_region: int = 8, target="emit",
                     material=None):
    """Count Cycles samples that fall outside our bounds over a regions×regions UV grid.

    Cycles is baked at regions*per_region texels; each region's box contains
    per_region² of its sample points. Returns (violations, widths) where widths are
    the bound widths (regions, regions, C).
    """
    from affine_bake import api

    sampler = api.Sampler(obj, target=target, material=material)
    res = regions * per_region
    cycles = oracle.bake_emit(obj, resolution=res)[..., : sampler.channels].astype(np.float64)
    covered = oracle.bake_coverage(obj, res)
    edges = np.linspace(0.0, 1.0, regions + 1)
    gu, gv = np.meshgrid(edges[:-1], edges[:-1])
    lo = np.stack([gu.ravel(), gv.ravel()], axis=1)
    hi = lo + 1.0 / regions
    blo, bhi = sampler.bounds(lo, hi, method=method)
    blo = blo.reshape(regions, regions, -1)
    bhi = bhi.reshape(regions, regions, -1)
    # each texel (j, i) of the dense bake lies in region (j // per_region, i // per_region)
    rl = np.repeat(np.repeat(blo, per_region, 0), per_region, 1)
    rh = np.repeat(np.repeat(bhi, per_region, 0), per_region, 1)
    bad = ((cycles < rl) | (cycles > rh) | np.isnan(rl)) & covered[..., None]
    return int(bad.sum()), bhi - blo
