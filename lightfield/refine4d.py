"""Adaptive refinement over (u, v, s, t) boxes, and the regular light field from it.

Boxes are split on the axis whose input symbol carries most of the bound until within
tolerance; view-independent boxes are evaluated once for every view. `regular()` reads
each texel of each view from its leaf's affine model. The rules: docs/lightfield.md,
"Refinement".
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .sampler4d import CHUNK_PAIRS, LightFieldSampler, PairModels, join_regions

CONVERGED, LIMIT, BUDGET = 1, 4, 8
BATCH_BOXES = 8192  # boxes per refinement step: several chunks of pairs for the workers
# The arithmetic that bounds a sampled texel-view at its point: there only rounding is
# uncertain, so intervals are about as tight as affine forms (on a glossy disc, 57 634
# against 55 545 texel-views over the tolerance) in less time (the job 6.0 s against
# 8.0 s; docs/lightfield.md, "Refinement").
POINT_BOUNDS = "ia"


@dataclass
class LightFieldLeaves:
    box_lo: np.ndarray          # (L, 4)
    box_hi: np.ndarray
    lo: np.ndarray              # (L, C)
    hi: np.ndarray
    view_independent: np.ndarray  # (L,) bool
    flags: np.ndarray           # (L,) uint8
    models: PairModels          # region = leaf index
    stats: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.flags)


def _split_axis(w: np.ndarray, width: np.ndarray, allowed: np.ndarray,
                finest: np.ndarray) -> np.ndarray:
    score = np.where(allowed, w, -1.0)
    best = np.argmax(score, axis=1)
    none = score.max(axis=1) <= 0.0  # no input symbol carries the bound: widest axis
    rel = np.where(allowed, width / finest, -1.0)
    best[none] = np.argmax(rel[none], axis=1)
    return best


def refine(sampler: LightFieldSampler, resolution: int, tolerance: float = 1e-3,
           view_tolerance: float | None = None, method: str = "aa", start_level: int = 2,
           max_area_samples: int | None = None, chunk: int = CHUNK_PAIRS,
           evaluate=None) -> LightFieldLeaves:
    """Adaptive 4D refinement of `sampler` for a `resolution`² texture per view."""
    steps = refine_steps(sampler, resolution, tolerance, view_tolerance, method, start_level,
                         max_area_samples, chunk, evaluate=evaluate)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


def refine_steps(sampler: LightFieldSampler, resolution: int, tolerance: float = 1e-3,
                 view_tolerance: float | None = None, method: str = "aa",
                 start_level: int = 2, max_area_samples: int | None = None,
                 chunk: int = CHUNK_PAIRS, batch: int = BATCH_BOXES, evaluate=None):
    """`refine` as a generator: processes at most `batch` boxes per step and yields the
    fraction of the 4D domain finished so far (boxes that became leaves or meet no face,
    by volume); its return value (StopIteration.value) is the LightFieldLeaves.
    `evaluate(lo4, hi4, method, chunk)` → PairModels is `sampler.evaluate_pairs` or one
    that gives the same on worker processes (`sampler4d.shared_pairs`); it counts the
    evaluations in `sampler.area_samples` either way."""
    t0 = time.perf_counter()
    view_tolerance = tolerance if view_tolerance is None else view_tolerance
    grid = sampler.grid
    C = sampler.channels
    g = 2 ** start_level
    iy, ix = np.divmod(np.arange(g * g), g)
    lo = np.stack([ix / g, iy / g, np.zeros(g * g), np.zeros(g * g)], axis=1)
    hi = np.stack([(ix + 1) / g, (iy + 1) / g, np.full(g * g, grid.s_range[1]),
                   np.full(g * g, grid.t_range[1])], axis=1)
    finest = np.array([1.0 / resolution, 1.0 / resolution, 1.0, 1.0])
    st_span = np.array([max(grid.s_range[1], 1.0), max(grid.t_range[1], 1.0)])
    eps = 1e-12
    evaluate = evaluate or sampler.evaluate_pairs
    start_samples = sampler.area_samples
    out_lo, out_hi, out_blo, out_bhi, out_vi, out_flags, out_models = [], [], [], [], [], [], []
    nleaves = 0
    levels = 0
    done_volume = 0.0

    def volume(blo, bhi):  # share of the domain; a box collapsed to a texel centre: a texel
        ext = bhi - blo
        uv = np.maximum(ext[:, 0], finest[0]) * np.maximum(ext[:, 1], finest[1])
        st = np.prod(np.where(st_span > 1.0, ext[:, 2:] / st_span, 1.0), axis=1)
        return uv * st

    while len(lo):
        levels += 1
        next_lo, next_hi = [], []
        for a in range(0, len(lo), batch):
            blo_box, bhi_box = lo[a:a + batch], hi[a:a + batch]
            pm = evaluate(blo_box, bhi_box, method, chunk)
            blo, bhi, w, dep = join_regions(pm, len(blo_box), C)
            has = ~np.isnan(blo[:, 0])
            half = np.max(0.5 * (bhi - blo), axis=1)
            conv = has & (half <= tolerance)
            vi = has & np.all(dep <= view_tolerance, axis=1)
            width = bhi_box - blo_box
            allowed = width > finest * (1.0 + eps) + eps
            allowed[:, 2:] &= ~vi[:, None]
            # the s/t finest size: stop once a box spans at most one view spacing
            fine_uv = np.all(width[:, :2] <= finest[:2] * (1.0 + eps) + eps, axis=1)
            collapsible = fine_uv & np.any(width[:, :2] > 0.0, axis=1)
            splittable = allowed.any(axis=1) | collapsible
            budget = (max_area_samples is not None
                      and sampler.area_samples - start_samples >= max_area_samples)
            leaf = has & (conv | ~splittable | budget)
            flags = np.where(conv, CONVERGED, 0) | np.where(~splittable & ~conv, LIMIT, 0)
            if budget:
                flags = flags | np.where(leaf & ~conv & splittable, BUDGET, 0)
            li = np.flatnonzero(leaf)
            if len(li):
                remap = np.full(len(blo_box), -1, dtype=np.int64)
                remap[li] = nleaves + np.arange(len(li))
                models = pm.take(leaf[pm.region])
                models.region, models.rem = remap[models.region], None
                out_models.append(models)
                out_lo.append(blo[li]), out_hi.append(bhi[li])
                out_blo.append(blo_box[li]), out_bhi.append(bhi_box[li])
                out_vi.append(vi[li]), out_flags.append(flags[li].astype(np.uint8))
                nleaves += len(li)
            finished = leaf | ~has
            done_volume += float(volume(blo_box[finished], bhi_box[finished]).sum())
            si = np.flatnonzero(has & ~leaf)
            if len(si):
                # a box one texel wide that has not converged: only its texel centre is
                # sampled, so it collapses to the centre in (u, v) (removing edge effects
                # at discontinuities on texel borders) before s and t are split further
                collapse = si[collapsible[si]]
                si = si[~collapsible[si]]
                clo, chi = blo_box[collapse].copy(), bhi_box[collapse].copy()
                cm = 0.5 * (clo[:, :2] + chi[:, :2])
                clo[:, :2], chi[:, :2] = cm, cm
                if len(si):
                    axis = _split_axis(w[si], width[si], allowed[si], finest)
                    plo, phi = blo_box[si], bhi_box[si]
                    rows = np.arange(len(si))
                    mid = 0.5 * (plo[rows, axis] + phi[rows, axis])
                    lo1, hi1 = plo.copy(), phi.copy()
                    lo2, hi2 = plo.copy(), phi.copy()
                    hi1[rows, axis] = mid
                    lo2[rows, axis] = mid
                    next_lo += [lo1, lo2]
                    next_hi += [hi1, hi2]
                next_lo.append(clo)
                next_hi.append(chi)
            yield min(done_volume, 1.0)
        lo = np.concatenate(next_lo) if next_lo else np.zeros((0, 4))
        hi = np.concatenate(next_hi) if next_hi else np.zeros((0, 4))

    def cat(parts, shape):
        return np.concatenate(parts) if parts else np.zeros(shape)

    leaves = LightFieldLeaves(
        cat(out_blo, (0, 4)), cat(out_bhi, (0, 4)), cat(out_lo, (0, C)), cat(out_hi, (0, C)),
        cat(out_vi, (0,)).astype(bool), cat(out_flags, (0,)).astype(np.uint8),
        PairModels.concat(out_models, C))
    leaves.stats = {"resolution": resolution}
    leaves.stats = _stats(leaves, grid, sampler.area_samples - start_samples, levels,
                          time.perf_counter() - t0, tolerance, view_tolerance)
    return leaves


def _stats(leaves: LightFieldLeaves, grid, area_samples: int, levels: int, wall: float,
           tolerance: float, view_tolerance: float) -> dict:
    ext = leaves.box_hi - leaves.box_lo
    st_total = max(grid.s_range[1], 1e-300) * max(grid.t_range[1], 1e-300)
    st_frac = np.where(st_total > 0, (np.maximum(ext[:, 2], 0) * np.maximum(ext[:, 3], 0))
                       / st_total, 1.0) if grid.views > 1 else np.ones(len(leaves))
    # a box collapsed to its texel centre stands for its texel
    fin = 1.0 / leaves.stats.get("resolution", 1) if leaves.stats else 0.0
    vol = np.maximum(ext[:, 0], fin) * np.maximum(ext[:, 1], fin) * st_frac
    total = vol.sum()
    vd = float(vol[~leaves.view_independent].sum() / total) if total > 0 else 0.0
    half = 0.5 * (leaves.hi - leaves.lo)
    return {"resolution": leaves.stats.get("resolution"), "leaves": int(len(leaves)),
            "levels": levels, "area_samples": int(area_samples),
            "view_dependent_fraction": vd,
            "view_independent_leaves": int(leaves.view_independent.sum()),
            "converged_leaves": int(np.count_nonzero(leaves.flags & CONVERGED)),
            "limit_leaves": int(np.count_nonzero(leaves.flags & LIMIT)),
            "budget_leaves": int(np.count_nonzero(leaves.flags & BUDGET)),
            "certified_max_error": float(half.max()) if len(half) else 0.0,
            "tolerance": tolerance, "view_tolerance": view_tolerance, "refine_wall_s": wall}


@dataclass
class RegularLightField:
    """values/lo/hi: (views, res, res, C) (row 0 at v = 0), coverage (res, res) bool; lo and
    hi are None for plain point sampling (no bounds). Texels outside the coverage are 0 in
    `values`, NaN in the bounds. Built by `regular_steps` as views of planar per-view
    storage (`_planar`), so the file writers stream each part from it without copies."""

    values: np.ndarray
    lo: np.ndarray | None
    hi: np.ndarray | None
    coverage: np.ndarray
    point_samples: int = 0


def storage_dtype(half: bool):
    """The in-memory (and file) type of the views' values: float16 with half, else
    float32."""
    return np.float16 if half else np.float32


def bound_dtype(dtype) -> type:
    """The bounds' type for values of `dtype`: float16 for half views (rounded outward, so
    still bounds: 12 instead of 24 bytes per view-texel), else float32."""
    return np.float16 if np.dtype(dtype) == np.float16 else np.float32


def _planar(views: int, res: int, channels: int, dtype):
    """(planes, array): storage laid out as the EXR parts are, planes[view, c] one channel
    with row 0 at the top (v = 1), contiguous, so each file part is written straight from
    it without a copy; `array` the (views, res, res, C), row 0 at v = 0, view of it.
    Uninitialised (every view is `_store`d in full), so memory is taken view by view."""
    planes = np.empty((views, channels, res, res), dtype=dtype)
    return planes, planes[:, :, ::-1, :].transpose(0, 2, 3, 1)


def _store(planes: np.ndarray, view: int, buf: np.ndarray, res: int) -> None:
    """One view's (res², C) buffer (row 0 at v = 0) into the planar storage."""
    planes[view] = buf.reshape(res, res, -1)[::-1].transpose(2, 0, 1)


def bound_halfwidths(lf: RegularLightField, tolerance: float
                     ) -> tuple[np.ndarray, int, float]:
    """(worst, over, largest) of the texel bounds' half-widths, a view at a time (no
    full-grid float64 temporaries): per texel the largest over the views ((res, res), row
    0 at v = 0, NaN off the mesh: the error plot), the covered texel-views over
    `tolerance`, and the largest of all (0 without bounds)."""
    worst = np.full(lf.coverage.shape, np.nan)
    if lf.lo is None or not lf.coverage.any():
        return worst, 0, 0.0
    ok = lf.coverage
    over = 0
    for view in range(lf.lo.shape[0]):
        half = 0.5 * (lf.hi[view].astype(np.float64) - lf.lo[view]).max(axis=-1)
        half = np.where(np.isnan(half), np.inf, half)  # no bound: as wide as can be
        over += int(np.count_nonzero(half[ok] > tolerance))
        worst[ok] = np.fmax(worst[ok], half[ok])
    return worst, over, float(worst[ok].max())


def _texel_ranges(blo: np.ndarray, bhi: np.ndarray, res: int):
    i0 = np.clip(np.ceil(blo * res - 0.5 - 1e-9), 0, res - 1).astype(np.int64)
    i1 = np.clip(np.floor(bhi * res - 0.5 + 1e-9), -1, res - 1).astype(np.int64)
    return i0, i1


def regular(leaves: LightFieldLeaves, sampler: LightFieldSampler, resolution: int,
            dtype=np.float32, views: list[int] | None = None) -> RegularLightField:
    """The regular array (views × texels) from the hierarchy (see the module docstring)."""
    steps = regular_steps(leaves, sampler, resolution, dtype, views)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


def regular_steps(leaves: LightFieldLeaves, sampler: LightFieldSampler, resolution: int,
                  dtype=np.float32, views: list[int] | None = None, shared=None):
    """`regular` as a generator: one view per step, yielding the fraction of views done;
    returns (StopIteration.value) the RegularLightField. `shared(texels, views)`, when
    given, yields `texels.view(v)` of each view in order, computed in other processes
    too (as `view_texels` builds them there)."""
    res = resolution
    texels = ViewTexels(leaves, sampler, res, dtype)
    C = sampler.channels
    views = list(range(sampler.grid.views)) if views is None else list(views)
    pv_all, values = _planar(len(views), res, C, dtype)
    plo_all, lo_all = _planar(len(views), res, C, texels.bound_type)
    phi_all, hi_all = _planar(len(views), res, C, texels.bound_type)
    points = 0
    buffers = map(texels.view, views) if shared is None else shared(texels, views)
    for vi, (vals, blo_out, bhi_out, evaluated) in enumerate(buffers):
        _store(pv_all, vi, vals, res)
        _store(plo_all, vi, blo_out, res)
        _store(phi_all, vi, bhi_out, res)
        points += evaluated
        yield (vi + 1) / len(views)
    return RegularLightField(values, lo_all, hi_all, texels.cover.reshape(res, res), points)


class ViewTexels:
    """The regular array one view at a time: what every view reads (the texel centres,
    the (leaf, triangle) lookup, the view-wide models) is set up once; `view(v)` gives a
    view's buffers. A texel-view whose leaf did not converge is sampled at its point and
    bounded there (one point and one interval evaluation). Built the same in a worker
    process (`view_texels`)."""

    def __init__(self, leaves: LightFieldLeaves, sampler: LightFieldSampler,
                 resolution: int, dtype=np.float32) -> None:
        res = resolution
        self.leaves, self.sampler, self.res, self.dtype = leaves, sampler, res, dtype
        self.bound_type = bound_dtype(dtype)
        yy, xx = np.divmod(np.arange(res * res), res)
        self.uv = np.stack([(xx + 0.5) / res, (yy + 0.5) / res], axis=1)
        self.tri, _ = sampler.domain.locate(self.uv)
        self.cover = self.tri >= 0
        self.T = max(sampler.domain.triangles, 1)
        m = leaves.models
        keys = m.region * self.T + m.tri
        order = np.argsort(keys, kind="stable")
        self.lookup = (order, keys[order])
        self.ranges = _texel_ranges(leaves.box_lo[:, :2], leaves.box_hi[:, :2], res)
        self.static = _StaticTexels(leaves, sampler.grid, self.lookup, self.T, self.tri,
                                    self.uv, self.ranges, res, self.bound_type)

    def view(self, view: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """(values, lo, hi) of `view`, each (res², C) with row 0 at v = 0, and the point
        evaluations they took."""
        leaves, sampler, m = self.leaves, self.sampler, self.leaves.models
        res, dtype, bt, T = self.res, self.dtype, self.bound_type, self.T
        uv, tri, cover, lookup = self.uv, self.tri, self.cover, self.lookup
        C = sampler.channels
        before = sampler.point_samples
        vals = np.zeros((res * res, C), dtype=dtype)
        blo_out = np.full((res * res, C), np.nan, dtype=bt)
        bhi_out = np.full((res * res, C), np.nan, dtype=bt)
        s, t = sampler.grid.grid_coords()[view]
        cand = np.flatnonzero((leaves.box_lo[:, 2] <= s + 1e-9) & (leaves.box_hi[:, 2] >= s - 1e-9)
                              & (leaves.box_lo[:, 3] <= t + 1e-9)
                              & (leaves.box_hi[:, 3] >= t - 1e-9))
        leaf_of = _leaf_of_texels(cand, *self.ranges, res)
        here = self.static.leaf_is(leaf_of)  # texels the view-wide models give at once
        idx = np.flatnonzero(cover & (leaf_of >= 0) & ~here)
        x = np.concatenate([uv[idx], np.tile([[s, t]], (len(idx), 1))], axis=1)
        pair, found = _find_pairs(lookup, leaf_of[idx] * T + tri[idx])
        conv = (leaves.flags[leaf_of[idx]] & CONVERGED) != 0
        limit_idx = idx[found & ~conv]  # unconverged leaf: its model may be off; evaluate
        found &= conv
        pair = pair[found]
        vals[idx[found]] = m.value(pair, x[found]).astype(dtype)
        blo_out[idx[found]] = _down(m.lo[pair], bt)
        bhi_out[idx[found]] = _up(m.hi[pair], bt)
        missing = np.concatenate([idx[~found], np.flatnonzero(cover & (leaf_of < 0))])
        missing = missing[~np.isin(missing, limit_idx)]
        point = np.concatenate([limit_idx, missing])
        if len(point):
            x = np.concatenate([uv[point], np.tile([[s, t]], (len(point), 1))], axis=1)
            vals[point] = sampler.points(x).astype(dtype)
            lo, hi = self._point_bounds(x, leaf_of, limit_idx, missing)
            blo_out[point], bhi_out[point] = _down(lo, bt), _up(hi, bt)
        self.static.fill(here, s, t, vals, blo_out, bhi_out)
        return vals, blo_out, bhi_out, sampler.point_samples - before

    def _point_bounds(self, x: np.ndarray, leaf_of: np.ndarray, limit_idx: np.ndarray,
                      missing: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the sampled texel-views (the texels `limit_idx`, then `missing`, at the
        4D points x): at the point (POINT_BOUNDS) within their leaf's bound (an unconverged
        leaf's pair, else the leaf's): both hold the value, so their overlap does."""
        leaves, m, C = self.leaves, self.leaves.models, self.sampler.channels
        near = self.sampler.bounds(x, x, POINT_BOUNDS)
        lo, hi = np.full((len(x), C), -np.inf), np.full((len(x), C), np.inf)
        key = leaf_of[limit_idx] * self.T + self.tri[limit_idx]
        pair = _find_pairs(self.lookup, key)[0]
        lo[:len(limit_idx)], hi[:len(limit_idx)] = m.lo[pair], m.hi[pair]
        leaf = leaf_of[missing]
        rows = len(limit_idx) + np.flatnonzero(leaf >= 0)
        lo[rows], hi[rows] = leaves.lo[leaf[leaf >= 0]], leaves.hi[leaf[leaf >= 0]]
        lo, hi = np.fmax(lo, near.lo), np.fmin(hi, near.hi)
        lo[~np.isfinite(lo) & ~np.isfinite(hi)] = np.nan  # no bound at all
        return lo, hi


def view_texels(sampler: LightFieldSampler, leaves: LightFieldLeaves, resolution: int,
                dtype) -> Callable[[int], tuple]:
    """A worker process's `ViewTexels(...).view` (bake.pool's "setup")."""
    return ViewTexels(leaves, sampler, resolution, dtype).view


def _leaf_of_texels(leaves: np.ndarray, i0: np.ndarray, i1: np.ndarray, res: int) -> np.ndarray:
    """res² leaf index per texel: each of `leaves` written on the texels whose centres its
    (u, v) box holds (texel ranges i0..i1), later leaves over earlier ones; −1 elsewhere."""
    leaf_of = np.full(res * res, -1, dtype=np.int64)
    w = np.maximum(i1[leaves, 0] - i0[leaves, 0] + 1, 0)
    h = np.maximum(i1[leaves, 1] - i0[leaves, 1] + 1, 0)
    cnt = w * h
    item = np.repeat(np.arange(len(leaves)), cnt)
    k = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    px = i0[leaves[item], 0] + k % w[item]
    py = i0[leaves[item], 1] + k // w[item]
    leaf_of[py * res + px] = leaves[item]
    return leaf_of


def _find_pairs(lookup: tuple, key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(pair index, found) of (leaf, triangle) keys in the models sorted by key
    (`lookup` = (order, sorted keys))."""
    order, skeys = lookup
    if not len(skeys):
        return np.zeros(len(key), np.int64), np.zeros(len(key), bool)
    pos = np.minimum(np.searchsorted(skeys, key), len(skeys) - 1)
    return order[pos], skeys[pos] == key


class _StaticTexels:
    """The texels whose centre lies in a converged leaf spanning every view: their models'
    (u, v) part is gathered once, so a view costs two multiply-adds per texel there (the
    models' s and t terms), not a gather of the whole model."""

    def __init__(self, leaves: LightFieldLeaves, grid, lookup: tuple, T: int,
                 tri: np.ndarray, uv: np.ndarray, ranges: tuple, res: int,
                 bound_type) -> None:
        eps = 1e-9
        blo, bhi = leaves.box_lo, leaves.box_hi
        full = ((blo[:, 2] <= eps) & (bhi[:, 2] >= grid.s_range[1] - eps)
                & (blo[:, 3] <= eps) & (bhi[:, 3] >= grid.t_range[1] - eps)
                & ((leaves.flags & CONVERGED) != 0))
        self.leaf = _leaf_of_texels(np.flatnonzero(full), *ranges, res)
        texel = np.flatnonzero((self.leaf >= 0) & (tri >= 0))
        pair, found = _find_pairs(lookup, self.leaf[texel] * T + tri[texel])
        self.leaf[texel[~found]] = -1
        texel, pair = texel[found], pair[found]
        m = leaves.models
        mid = 0.5 * (m.box_lo[pair] + m.box_hi[pair])
        half = 0.5 * (m.box_hi[pair] - m.box_lo[pair])
        inv = np.where(half > 0, 1.0 / np.where(half > 0, half, 1.0), 0.0)
        e_uv = np.clip((uv[texel] - mid[:, :2]) * inv[:, :2], -1.0, 1.0)
        coef = m.coef[pair]
        self.texel = texel
        self.base = m.c[pair] + coef[:, :, 0] * e_uv[:, :1] + coef[:, :, 1] * e_uv[:, 1:]
        self.coef_st = coef[:, :, 2:]
        self.mid_st, self.inv_st = mid[:, 2:], inv[:, 2:]
        self.lo, self.hi = m.lo[pair], m.hi[pair]
        self.lo_out, self.hi_out = _down(self.lo, bound_type), _up(self.hi, bound_type)

    def leaf_is(self, leaf_of: np.ndarray) -> np.ndarray:
        """Texels this view reads from their view-wide leaf (res² bool)."""
        return (self.leaf >= 0) & (leaf_of == self.leaf)

    def fill(self, here: np.ndarray, s: float, t: float, vals, blo_out, bhi_out) -> None:
        """The texels `here` at view (s, t): the models' values and their pair bounds."""
        rows = here[self.texel]
        every = bool(rows.all())
        if not (every or rows.any()):
            return
        pick = slice(None) if every else rows  # a slice, not a gather, in the usual case
        e = np.clip((np.array([s, t]) - self.mid_st[pick]) * self.inv_st[pick], -1.0, 1.0)
        coef = self.coef_st[pick]
        val = self.base[pick] + coef[:, :, 0] * e[:, :1]
        val += coef[:, :, 1] * e[:, 1:]
        np.clip(val, self.lo[pick], self.hi[pick], out=val)
        dest = self.texel[pick]
        vals[dest] = val
        blo_out[dest] = self.lo_out[pick]
        bhi_out[dest] = self.hi_out[pick]


def sample_regular_steps(sampler: LightFieldSampler, resolution: int, dtype=np.float32,
                         views: list[int] | None = None):
    """Plain point sampling at every texel centre of every view (the regular baseline;
    no bounds: `lo` and `hi` are None), one view per step like `regular_steps`."""
    res = resolution
    grid = sampler.grid
    views = list(range(grid.views)) if views is None else list(views)
    yy, xx = np.divmod(np.arange(res * res), res)
    uv = np.stack([(xx + 0.5) / res, (yy + 0.5) / res], axis=1)
    tri, _ = sampler.domain.locate(uv)
    cover = tri >= 0
    planes, values = _planar(len(views), res, sampler.channels, dtype)
    st_all = grid.grid_coords()
    before = sampler.point_samples
    for vi, view in enumerate(views):
        x = np.concatenate([uv[cover], np.tile(st_all[view], (int(cover.sum()), 1))], axis=1)
        vals = np.zeros((res * res, sampler.channels), dtype=dtype)
        vals[cover] = sampler.points(x).astype(dtype)
        _store(planes, vi, vals, res)
        yield (vi + 1) / len(views)
    return RegularLightField(values, None, None, cover.reshape(res, res),
                             sampler.point_samples - before)


def auto_resolution(leaves: LightFieldLeaves, cap: int = 256, floor: int = 16) -> int:
    """The coarsest power-of-two texture size whose texels nest in the leaves the
    tolerance resolved (converged, not stopped at the finest size or by the budget, not
    collapsed to a texel centre) — the texture bake's rule (bake.texels.auto_resolution)
    over the (u, v) extent of 4D leaves; clamped to [floor, cap]."""
    ext = leaves.box_hi[:, :2] - leaves.box_lo[:, :2]
    ok = (((leaves.flags & CONVERGED) != 0) & ((leaves.flags & (LIMIT | BUDGET)) == 0)
          & np.all(ext > 0, axis=1))
    if not ok.any():
        return int(floor)
    level = int(np.ceil(np.log2(1.0 / ext[ok].min()) - 1e-9))
    return int(min(max(2 ** level, floor), cap))


def _down(x: np.ndarray, dtype=np.float32) -> np.ndarray:
    """float64 → `dtype` rounded toward −inf (bounds stay bounds; beyond half's range
    the cast gives ±inf, still a bound)."""
    with np.errstate(over="ignore"):
        f = np.asarray(x, dtype=dtype)
    return np.where(f.astype(np.float64) > x, np.nextafter(f, dtype(-np.inf)), f)


def _up(x: np.ndarray, dtype=np.float32) -> np.ndarray:
    with np.errstate(over="ignore"):
        f = np.asarray(x, dtype=dtype)
    return np.where(f.astype(np.float64) < x, np.nextafter(f, dtype(np.inf)), f)


def regular_evaluations(grid, coverage: np.ndarray) -> int:
    """Point evaluations a regular views × texels grid needs."""
    return int(grid.views * np.count_nonzero(coverage))
