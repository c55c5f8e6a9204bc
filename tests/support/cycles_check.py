"""Shared checks of our evaluation against Cycles' 1-spp EMIT bake (the oracle).

Node tests build a material in bpy, put it on a mesh, and call these with the
public `api.Sampler`, so every node family is judged the same way.
"""

from __future__ import annotations

import json
import os
import warnings

import numpy as np

from affine_bake.tests.support import oracle

METHODS = ("aa", "raa", "ia")
TOL = 1e-4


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
                     material=None, unbounded: int | dict = 0):
    """Count Cycles samples that fall outside our bounds over a regions×regions UV grid.

    Cycles is baked at regions*per_region texels; each region's box contains
    per_region² of its sample points. Returns (violations, widths) where widths are
    the bound widths (regions, regions, C). A bound of infinite width contains every
    sample but certifies nothing: at most `unbounded` region-channels over covered
    samples may have one (the caller states how many its case needs, or one count per
    method), else AssertionError.
    """
    from affine_bake import api

    sampler = api.Sampler(obj, target=target, material=material)
    res = regions * per_region
    cycles = oracle.bake_emit(obj, resolution=res)[..., : sampler.channels].astype(np.float64)
    covered = oracle.bake_coverage(obj, res)
    return region_violations(sampler, cycles, covered, method, regions, unbounded)


def region_violations(sampler, cycles, covered, method: str, regions: int,
                      unbounded: int | dict = 0) -> tuple[int, np.ndarray]:
    """bound_violations on a given Cycles bake `cycles` (H, W, C) and its coverage (H, W)."""
    if isinstance(unbounded, dict):
        unbounded = unbounded.get(method, 0)
    per_region = cycles.shape[0] // regions
    edges = np.linspace(0.0, 1.0, regions + 1)
    gu, gv = np.meshgrid(edges[:-1], edges[:-1])
    lo = np.stack([gu.ravel(), gv.ravel()], axis=1)
    blo, bhi = sampler.bounds(lo, lo + 1.0 / regions, method=method)
    blo = blo.reshape(regions, regions, -1)
    bhi = bhi.reshape(regions, regions, -1)
    # each texel (j, i) of the dense bake lies in region (j // per_region, i // per_region)
    rl = np.repeat(np.repeat(blo, per_region, 0), per_region, 1)
    rh = np.repeat(np.repeat(bhi, per_region, 0), per_region, 1)
    bad = ((cycles < rl) | (cycles > rh) | np.isnan(rl)) & covered[..., None]
    widths = bhi - blo
    region_covered = covered.reshape(regions, per_region, regions, per_region).any(axis=(1, 3))
    with np.errstate(invalid="ignore"):
        infinite = np.isinf(widths) & region_covered[..., None]
    assert infinite.sum() <= unbounded, (
        f"{method}: {int(infinite.sum())} region-channels with an unbounded bound (allowed "
        f"{unbounded})")
    return int(bad.sum()), widths


MAX_JUMP_FRACTION = 0.01  # share of texels whose sample may sit on the other side of a jump


def assert_points_match(ours, cycles, valid, tol: float = 1e-4, jumps=False,
                        relative: bool = True) -> dict:
    """Our points against Cycles' at its sample positions; arrays (H, W, C), `valid` (H, W).

    Every channel within `tol` (relative above magnitude 1 when `relative`: float32) on every
    texel, except in channels whose operation jumps or has a pole (`jumps`: True, or one bool
    per channel): there float32 may move a sample across the jump, on at most
    MAX_JUMP_FRACTION of the texels and by no more than the jump: the error is at most how
    far Cycles' value moves to a neighbouring texel. Returns the max error of the matching
    texels and the share of texels off."""
    scale = np.maximum(np.abs(cycles), 1.0) if relative else np.ones_like(cycles)
    err = np.where(valid[..., None], np.abs(ours - cycles) / scale, 0.0)
    off = err > tol
    may_jump = np.broadcast_to(np.asarray(jumps, dtype=bool), (cycles.shape[-1],))
    where = np.argwhere(off & ~may_jump)
    assert len(where) == 0, f"{len(where)} texel-channels off by > {tol} in a continuous " \
        f"channel, e.g. (row, col, channel) {where[:3].tolist()}: err {err[off & ~may_jump][:3]}"
    frac = float(off.any(axis=-1)[valid].mean())
    assert frac <= MAX_JUMP_FRACTION, f"{frac:.2%} texels off by > {tol} at jumps"
    beyond = off & (np.abs(ours - cycles) > _neighbour_step(cycles, valid) + tol * scale)
    assert not beyond.any(), f"{int(beyond.sum())} texel-channels off by more than the jump " \
        f"to a neighbouring texel, e.g. {np.argwhere(beyond)[:3].tolist()}"
    return {"max_err": float(err[valid[..., None] & ~off].max(initial=0.0)), "off": frac}


def _neighbour_step(values, valid):
    """Per texel and channel: the largest |values(neighbour) - values(texel)| over its valid
    3 × 3 neighbours (0 where it has none)."""
    v = np.where(valid[..., None], values, np.nan)
    pad = np.pad(v, ((1, 1), (1, 1), (0, 0)), constant_values=np.nan)
    h, w = valid.shape
    steps = np.stack([np.abs(pad[dy:dy + h, dx:dx + w] - v)
                      for dy in range(3) for dx in range(3)])
    with warnings.catch_warnings():  # texels off the mesh have no valid neighbour
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nan_to_num(np.nanmax(steps, axis=0), nan=0.0)


def check_bounds(obj, regions: int = 8, per_region: int = 4,
                 unbounded: int | dict = 0) -> dict[str, float]:
    """Zero violations for every method (at most `unbounded` unbounded region-channels);
    returns the median bound width per method."""
    widths = {}
    for method in METHODS:
        bad, w = bound_violations(obj, method, regions=regions, per_region=per_region,
                                  unbounded=unbounded)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"
        widths[method] = float(np.nanmedian(w))
    return widths


def assert_matches(obj, bounds: bool = True, jumps=False, unbounded: int | dict = 0) -> None:
    """Points within TOL of Cycles (assert_points_match; `jumps` where the operation has
    one), and bounds that contain every Cycles sample (check_bounds).

    With AFFINE_BAKE_NODE_STATS set to a file path, appends the measurements as JSON."""
    ours, cycles, covered = point_errors(obj)
    stats = assert_points_match(ours, cycles, covered, TOL, jumps)
    widths = check_bounds(obj, unbounded=unbounded) if bounds else {}
    record_stats({"err": stats["max_err"], "off": stats["off"], **widths})


def record_stats(stats: dict) -> None:
    """With AFFINE_BAKE_NODE_STATS set to a file path, append a case's measurements as JSON."""
    path = os.environ.get("AFFINE_BAKE_NODE_STATS")
    if path:
        case = os.environ.get("PYTEST_CURRENT_TEST", "").split(" ")[0]
        with open(path, "a") as fh:
            fh.write(json.dumps({"case": case, **stats}) + "\n")
