"""The bake entry point: ``bake_texture`` and the map baker ``BakeJob`` behind it.

``BakeJob`` is a sliced job (bake.sliced.SlicedJob): a modal operator calls
``job.step(budget_s)`` on timer events, everything else calls ``bake_texture``,
which runs the job to the end. Nothing is written until the bake is complete; a
cancelled bake raises ``BakeCancelled`` and writes nothing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..aa_core import BAKE_METHODS
from ..shader_nodes.contract import UVSampler
from . import outputs, tiles
from .cluster import ClusterTiles
from .errorplot import error_plot
from .pool import PooledBounds, SharedWorkers, WorkerPool, resolve_jobs
from .refine import LIMIT, Leaves, Refiner, RefineStats, corner_cover, evaluate_bounds, grid_roots
from .sliced import SlicedJob
from .texels import (
    Texels,
    auto_resolution,
    detail_report,
    fill_margin,
    finer_area_share,
    leaves_to_deepen,
    mc_texels,
    rasterize,
    stopped_texels,
    under_resolved,
)

REFINE_SHARE = 0.85  # progress fraction given to refinement / sampling
DEEPEN_SHARE = 0.1  # the part of REFINE_SHARE shown for refining deeper at the depth limit
DEEPEST_SUBTEXEL = 6  # default depth limit where the tolerance needs it: 1/64 texel
DEEPEN_MIN_GAIN = 0.1  # a deeper level must certify this share of the texels over
DEEPEN_TRIAL = 7  # the first deeper level is tried on one texel in this many
UNDER_RESOLVED_SHARE = 0.01  # area share of sub-texel detail that earns a warning


@dataclass
class BakeResult:
    """Arrays are row 0 at v = 0. ``value`` has the margin filled; ``lo``/``hi`` and
    ``error`` are NaN off faces; ``files`` maps output keys to absolute paths."""

    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    coverage: np.ndarray
    error: np.ndarray
    resolution: tuple[int, int]
    stats: dict
    files: dict[str, str] = field(default_factory=dict)
    leaves: Leaves | None = None


@dataclass
class BakeSettings:
    """Everything ``bake_texture`` takes besides the sampler and callbacks."""

    resolution: int | tuple[int, int] | str = "auto"
    tolerance: float = 1.0 / 256.0
    method: str = "aa"
    max_depth: int | None = None  # per-axis level: smallest leaf edge 2^-max_depth in UV
    margin: int = 16
    out_dir: str | Path | None = None
    overwrite: bool = False
    name: str | None = None
    samples: int = 16  # MC samples per texel
    png_bits: int = 8
    half_float: bool = False  # the texture EXR in half floats (the error counts the rounding)
    colorspace: str = "auto"  # "auto" | "srgb" | "linear"
    auto_cap: int = 4096
    auto_floor: int = 16
    start_level: int = 3
    subtexel_levels: int = 3
    chunk: int = 16384
    max_regions: int = 4_000_000
    simplify: bool = True  # tape simplification: children evaluate the pruned program
    linear: bool = True  # a box certifies the texels it covers from its linear part
    jobs: int | None = 1  # worker processes refining tiles (None or 0: one per core)
    scheduler: str | None = None  # a Dask scheduler's address: tiles go to its cluster

    def check(self) -> None:
        if self.method not in BAKE_METHODS:
            raise ValueError(f"method must be one of {BAKE_METHODS}, not {self.method!r}")
        if not self.tolerance > 0:
            raise ValueError("tolerance must be > 0")
        if self.resolution != "auto" and min(_size(self.resolution)) < 1:
            raise ValueError(f"bad resolution {self.resolution!r}")
        if self.method == "mc" and self.resolution == "auto":
            raise ValueError("method 'mc' needs an explicit resolution (no bound to size by)")
        if self.png_bits not in (8, 16):
            raise ValueError("png_bits must be 8 or 16")
        if self.jobs is not None and self.jobs < 0:
            raise ValueError(f"jobs must be >= 0 (0: one per core), not {self.jobs}")


def _size(resolution) -> tuple[int, int]:
    if isinstance(resolution, int | np.integer):
        return int(resolution), int(resolution)
    w, h = resolution
    return int(w), int(h)


def _texel_level(size: tuple[int, int]) -> tuple[int, int] | None:
    """Per-axis level from which a dyadic box lies in one texel; None unless both sizes
    are powers of two (other texels cut boxes)."""
    if any(n & (n - 1) for n in size):
        return None
    return (int(size[0]).bit_length() - 1, int(size[1]).bit_length() - 1)


def _log2_ceil(n: int) -> int:
    return max(0, math.ceil(math.log2(max(n, 1))))


class BakeJob(SlicedJob):
    """One map baked in chunks: ``while not job.step(): ...`` then ``job.result()``.

    A chunk is one batch chunk of region bounds, one chunk of MC texels or one
    finishing stage; ``progress`` and ``message`` describe where the bake is.

    With ``jobs`` > 1 a refinement is split into tiles of its roots (bake.tiles) refined by
    worker processes (bake.pool), its chunk a poll of their progress; the leaves and so
    the texture are bit-identical to ``jobs`` 1. A refinement that would spend the
    evaluation budget is done in this process instead (the budget is shared by all roots).
    ``worker_pids``: every worker process this job started; ``shared``: a SharedWorkers
    pool to use (and leave running) instead of a pool of its own.
    """

    RUN_SLICE_S = 0.0  # bake_texture reports progress and polls cancel after every chunk

    def __init__(self, sampler: UVSampler, settings: BakeSettings | None = None, *,
                 shared: SharedWorkers | None = None, **kw) -> None:
        self.sampler = sampler
        self._shared = shared
        self.settings = settings or BakeSettings(**kw)
        self.settings.check()
        sampler.set_texel_size(_bump_texel(self.settings))
        self.paths = self._paths()
        if self.paths:
            outputs.refuse_existing(self.paths, self.settings.overwrite)
        self.jobs = resolve_jobs(self.settings.jobs)
        self.worker_pids: list[int] = []
        self._pool: WorkerPool | ClusterTiles | None = None
        if self.settings.scheduler:  # connect up front: a bad address fails before work
            self._pool = ClusterTiles(self.settings.scheduler, sampler.worker_parts())
            self.jobs = max(2, self._pool.workers)
        self._worker_peak = 0
        self._pooled: PooledBounds | None = None  # once the budget binds (`_go_serial`)
        self._begin()

    # stages -----------------------------------------------------------------------
    def _work(self) -> Iterator[tuple[float, str]]:
        try:
            return (yield from self._stages())
        except BaseException:  # an error, or cancel: a shared pool's work in hand stops too
            self._stop_shared()
            raise
        finally:
            self._close_pool()

    def _stages(self) -> Iterator[tuple[float, str]]:
        s = self.settings
        counters = {"area_samples": 0, "band_samples": 0, "point_samples": 0, "leaves": 0,
                    "max_depth_reached": 0}
        leaves, texels, size, extra = None, None, None, {}
        if s.method == "mc":
            size = self._mc_size()
            texels = yield from self._mc(size, counters)
        else:
            leaves, texels = yield from self._refine(counters, extra)
            size = self._aa_size(leaves, extra)
            if texels is None:
                yield (REFINE_SHARE + 0.02,
                       f"rasterising {len(leaves)} leaves at {size[0]}x{size[1]}")
                texels = rasterize(leaves, *size)
        yield REFINE_SHARE + 0.05, f"margin {s.margin} px"
        value, _ = fill_margin(texels.value, texels.covered, s.margin)
        result = self._result(texels, value, size, leaves, counters, extra)
        if self.paths:
            yield REFINE_SHARE + 0.08, "writing files"
            self._write(result)
        return result

    def _levels(self, n: int) -> tuple[int, int]:
        """(max_level, edge_level) for n texels across: the tolerance may refine to
        max_depth (default log2 n + subtexel_levels, i.e. 1/8 texel, deepened by `_deepen`),
        the edge test
        only to log2 n + subtexel_levels (and never past max_depth)."""
        s = self.settings
        edge = _log2_ceil(n) + s.subtexel_levels
        if s.max_depth is not None:
            return int(s.max_depth), min(edge, int(s.max_depth))
        return edge, edge

    def _refine(self, counters: dict, extra: dict):
        """Explicit size: one refinement with the edge test. Auto: refine without it,
        choose the size, then refine the island-edge leaves down to below a texel. Then
        deeper where the tolerance needs it (`_deepen`). (leaves, their Texels at the bake
        size, or None when not rasterised yet)."""
        s = self.settings
        auto = s.resolution == "auto"
        scale = (1.0, 1.0) if auto else tuple(float(x) for x in _size(s.resolution))
        max_level, edge_level = (
            (int(s.max_depth) if s.max_depth is not None else _log2_ceil(s.auto_cap),) * 2
            if auto else self._levels(int(max(scale))))
        kw = dict(tolerance=s.tolerance, method=s.method, max_level=max_level,
                  start_level=s.start_level, texel_scale=scale, chunk=s.chunk,
                  max_regions=s.max_regions, detect_edges=not auto, edge_level=edge_level,
                  simplify=s.simplify, linear=s.linear, linear_share=0.5 if auto else 1.0,
                  texel_level=None if auto else _texel_level(_size(s.resolution)))
        share = REFINE_SHARE - DEEPEN_SHARE
        main = share * (0.8 if auto else 1.0)
        leaves, stats = yield from self._refinement(kw, None, 0.0, main, "refining")
        self._count(stats, counters)
        caps = self.sampler.capabilities
        extra.update(max_level=max_level, edge_level=edge_level, levels=stats.levels,
                     axis_weights=caps.axis_weights, simplify=s.simplify and caps.tape)
        if auto:
            extra["detail"] = detail_report(leaves, tolerance=s.tolerance)
            self._auto_n = auto_resolution(leaves, s.auto_cap, s.auto_floor, s.tolerance)
            leaves, kw = yield from self._refine_edges(leaves, counters, main, share, extra)
        leaves, texels = yield from self._deepen(leaves, kw, counters, share, extra)
        counters.update(leaves=len(leaves),
                        max_depth_reached=int(leaves.level.max()) if len(leaves) else 0)
        self._close_pool()
        extra["workers"] = {"jobs": resolve_jobs(s.jobs), "tiled": self.jobs > 1,
                            "pooled_rows": self._pooled.rows if self._pooled else 0,
                            "scheduler": s.scheduler,
                            "worker_peak_rss": self._worker_peak}
        return leaves, texels

    def _refine_edges(self, leaves: Leaves, counters: dict, start: float, end: float,
                      extra: dict):
        """(leaves, kw): the island-edge leaves refined at the chosen size."""
        s = self.settings
        cover = corner_cover(self.sampler, leaves.box_lo, leaves.box_hi)
        edge = cover < 1.0
        _, level = self._levels(self._auto_n)
        extra["edge_level"] = level
        room = max(s.max_regions - counters["area_samples"], 0)
        kw = dict(tolerance=s.tolerance, method=s.method, max_level=level,
                  start_level=s.start_level, texel_scale=(float(self._auto_n),) * 2,
                  chunk=s.chunk, max_regions=room, detect_edges=True, simplify=s.simplify,
                  linear=s.linear, texel_level=_texel_level((self._auto_n,) * 2))
        roots = (leaves.box_lo[edge], leaves.box_hi[edge], leaves.level[edge])
        edges, stats = yield from self._refinement(kw, roots, start, end,
                                                   "refining island edges")
        self._count(stats, counters)
        return Leaves.concat([leaves.take(~edge), edges]), kw

    def _deepen(self, leaves: Leaves, kw: dict, counters: dict, start: float, extra: dict):
        """The depth follows the tolerance: while texels stay over it where leaves stopped
        at the depth limit, those leaves are refined one level deeper (a jump's share of a
        texel halves per level; `leaves_to_deepen` picks them), to DEEPEST_SUBTEXEL levels
        below the texel, while the region budget lasts and while a level certifies at
        least DEEPEN_MIN_GAIN of the texels it worked on (the first is tried on one texel
        in DEEPEN_TRIAL where many are over). Each level is in the stats' ``deepened``. An
        explicit max_depth is kept as the limit. (leaves, the Texels of the last level's
        rasterisation when the leaves have not changed since, else None)."""
        s = self.settings
        size = _size(s.resolution) if s.resolution != "auto" else (self._auto_n,) * 2
        level, deepest = kw["max_level"], _log2_ceil(max(size)) + DEEPEST_SUBTEXEL
        step = DEEPEN_SHARE / (max(deepest - level, 1) + 1)  # the levels, and a trial
        rounds, before, scope, texels = [], None, None, None
        while s.max_depth is None and level < deepest:
            texels = rasterize(leaves, *size)
            excess = texels.error - s.tolerance
            over = excess > 0.0
            if rounds and before - (over & scope).sum() < DEEPEN_MIN_GAIN * before:
                break  # the jumps left are too steep for the depth (or not jumps)
            # the first level is tried on every DEEPEN_TRIAL-th texel where there are many
            trial = not rounds and over.sum() >= 16 * DEEPEN_TRIAL
            scope = np.ones_like(over)
            if trial:
                scope = np.zeros_like(over)
                scope.flat[::DEEPEN_TRIAL] = True
            after_trial = bool(rounds) and rounds[-1]["trial"]  # the rest, at its level
            to = level if after_trial else level + 1
            stopped = ((leaves.flags & LIMIT) != 0) & (leaves.level.max(axis=1) < to)
            deeper = leaves_to_deepen(leaves, stopped, np.where(scope, excess, np.nan),
                                      deepest - to + 1)
            room = s.max_regions - counters["area_samples"]
            if not deeper.any() or room <= 0:
                break
            level, before = to, int((over & scope).sum())
            count = int(over.sum())
            roots = (leaves.box_lo[deeper], leaves.box_hi[deeper], leaves.level[deeper])
            at, end = (start + step * k for k in (len(rounds), len(rounds) + 1))
            more, stats = yield from self._refinement(
                dict(kw, max_level=level, max_regions=room), roots, at, end,
                f"refining to depth {level} where the tolerance needs it ({count} texels)")
            self._count(stats, counters)
            rounds.append({"level": level, "texels_over": count, "leaves": int(deeper.sum()),
                           "evaluations": stats.area_samples, "trial": bool(trial)})
            leaves, texels = Leaves.concat([leaves.take(~deeper), more]), None
        extra["max_level"] = max(extra["max_level"], level)
        extra["deepened"] = rounds
        return leaves, texels

    def _refinement(self, kw: dict, roots, start: float, end: float, what: str):
        """(leaves, RefineStats) of one refinement: in tiles on the workers when there are
        several, else (or when it would spend the budget) in this process."""
        if self.jobs > 1:
            if roots is None:
                roots = grid_roots(self.sampler, kw["start_level"], kw["max_level"])
            done = yield from self._tiled(kw, roots, start, end, what)
            if done is not None:
                return done
        ref = Refiner(self.sampler, roots=roots, evaluate=self._pooled or evaluate_bounds,
                      **kw)
        yield from self._drive(ref, start, end, what)
        return ref.leaves(), ref.stats

    def _tiled(self, kw: dict, roots, start: float, end: float, what: str):
        parts = getattr(self.sampler, "worker_parts", None)
        work = tiles.split(roots, tiles.TILES_PER_WORKER * self.jobs, kw)
        if parts is None or len(work) < 2:
            return None
        total = max(sum(t.area for t in work), 1e-300)
        run = self._workers(parts).run(work)
        while True:
            try:
                area, evaluations, certain = next(run)
            except StopIteration as finished:
                results = finished.value
                break
            if tiles.over_budget(certain, work):
                return self._go_serial()
            where = "cluster workers" if self.settings.scheduler else "workers"
            yield start + (end - start) * area / total, (
                f"{what} on {self.jobs} {where}: {evaluations} regions, "
                f"{area / total:.0%} of the UV area settled")
        if tiles.over_budget(sum(r.stats.area_samples for r in results), work, results):
            return self._go_serial()
        return tiles.merge(results)

    def _workers(self, parts) -> WorkerPool | ClusterTiles:
        if self._pool is None and self._shared is not None:
            self._pool = self._shared.pool(parts(), self.jobs)
            self.worker_pids = list(self._shared.pids)
        elif self._pool is None:
            self._pool = WorkerPool(parts(), self.jobs)
            self.worker_pids += self._pool.pids
        return self._pool

    def _go_serial(self) -> None:
        """The budget binds: it is shared level by level by all roots, so the rest of the
        bake refines in this process (the result is that of jobs 1), its chunks evaluated
        on fresh workers (those in hand are still refining this bake's tiles)."""
        cluster = isinstance(self._pool, ClusterTiles)
        self._stop_shared()
        self._close_pool()
        if not cluster:
            self._pooled = PooledBounds(self._workers(self.sampler.worker_parts))
        self.jobs = 1

    def _stop_shared(self) -> None:
        if self._shared is not None and self._pool is not None:
            self._shared.close()

    def _close_pool(self) -> None:
        """Done with the pool: closed if it is this job's own, left running if shared."""
        if self._pool is not None:
            self._worker_peak = max(self._worker_peak, self._pool.peak_rss)
            if self._shared is None or isinstance(self._pool, ClusterTiles):
                self._pool.close()
            self._pool = None

    @staticmethod
    def _drive(ref: Refiner, start: float, end: float, what: str):
        for fraction in ref.steps():
            st = ref.stats
            yield start + (end - start) * fraction, (
                f"{what}: level {st.levels}, {st.area_samples} regions, "
                f"{fraction:.0%} of the UV area settled")

    @staticmethod
    def _count(stats: RefineStats, counters: dict) -> None:
        counters["area_samples"] += stats.area_samples
        counters["band_samples"] += stats.band_samples
        counters["point_samples"] += stats.point_samples

    def _aa_size(self, leaves: Leaves, extra: dict) -> tuple[int, int]:
        s = self.settings
        if s.resolution != "auto":
            extra["detail"] = detail_report(leaves)
            return _size(s.resolution)
        n = self._auto_n
        extra["auto"] = {"rule": "coarsest power of two whose texels nest in resolved "
                                 "leaves, except within a texel of an unresolved leaf",
                         "cap": s.auto_cap, "floor": s.auto_floor, "chosen": n,
                         "finer_area_share": finer_area_share(leaves, n, s.tolerance)}
        return n, n

    def _mc_size(self) -> tuple[int, int]:
        return _size(self.settings.resolution)

    def _mc(self, size, counters: dict):
        texels = None
        for fraction, out, points in mc_texels(self.sampler, *size, self.settings.samples):
            counters["point_samples"] += points
            texels = out if out is not None else texels
            yield REFINE_SHARE * fraction, f"sampling texels ({fraction:.0%})"
        return texels

    # results ------------------------------------------------------------------------
    def _srgb(self) -> bool:
        c = self.settings.colorspace
        if c != "auto":
            return c == "srgb"
        return self.sampler.channels == 3 and bool(self.sampler.is_colour)

    def _under_resolved(self, leaves, size) -> dict | None:
        """`texels.under_resolved` of a certified bake (stats "under_resolved")."""
        if leaves is None or not len(leaves) or self.settings.method == "mc":
            return None
        return under_resolved(leaves, size[0], size[1])

    @staticmethod
    def _resolution_warnings(u: dict | None, size) -> list[str]:
        """A warning when the texture is coarser than the shader's detail on more than
        UNDER_RESOLVED_SHARE of the area: how much, what certifying those means cost, and
        the size that shows the detail."""
        if u is None or u["area_share"] <= UNDER_RESOLVED_SHARE:
            return []
        return [f"{size[0]}×{size[1]} under-resolves the shader on {u['area_share']:.1%} of "
                f"the UV area: it varies more within a texel there than one region's bound "
                f"follows, so each of those texels took {u['leaves_per_texel']:.0f} regions to "
                f"certify its mean ({u['leaf_share']:.0%} of the bake's regions). At "
                f"{u['needs']}² they would be texels of their own (the detail shows); to bake "
                "faster, raise the tolerance or simplify the detail (fewer noise octaves, a "
                "smaller scale)"]

    def _limit_warnings(self, leaves, error, covered, extra) -> list[str]:
        """One warning per limit that left texels over the tolerance: which limit, how
        many texels, how to lift it."""
        if leaves is None or not len(leaves):
            return []
        s = self.settings
        over = covered & (error > s.tolerance)
        if not over.any():
            return []
        counts = stopped_texels(leaves, over)
        out = []
        if counts["depth"]:
            level = extra.get("max_level")
            out.append(f"{counts['depth']} texels stayed over the tolerance where refinement "
                       f"reached the maximum depth (level {level}, regions of 1/{2**level} UV):"
                       f" raise max_depth (--max-depth) above {level}, or the tolerance "
                       "(a jump or detail finer than a texel needs depth for its share)")
        if counts["budget"]:
            out.append(f"{counts['budget']} texels stayed over the tolerance where the region "
                       f"budget ({s.max_regions} evaluations) ran out: raise max_regions "
                       "(--max-regions), "
                       "lower the resolution or raise the tolerance")
        return out

    def _result(self, tx: Texels, value, size, leaves, counters, extra) -> BakeResult:
        s = self.settings
        certified = s.method != "mc"
        error = tx.error
        covered = tx.covered
        if s.half_float:  # the file holds half floats: certify those
            value = value.astype(np.float16).astype(np.float64)
            with np.errstate(invalid="ignore"):
                error = np.max(np.maximum(value - tx.lo, tx.hi - value), axis=-1)
            error[~covered] = np.nan
        cov_err = error[covered]
        stats = {
            "resolution": list(size), "tolerance": s.tolerance, "method": s.method,
            "target": self.sampler.target, "certified": certified,
            "wall_s": time.perf_counter() - (self._started or time.perf_counter()),
            "compute_s": self._busy_s, **counters,
            "certified_max_error": float(cov_err.max()) if certified and cov_err.size else None,
            "pixels_over_tolerance": int((cov_err > s.tolerance).sum()) if certified else None,
            "mc_max_spread": None if certified or not cov_err.size else float(cov_err.max()),
            "covered_texels": int(covered.sum()), "margin": s.margin,
            "colorspace": "srgb" if self._srgb() else "linear",
            "area_samples_per_texel": counters["area_samples"] / (size[0] * size[1]),
            "files": {k: str(p) for k, p in self.paths.items()}, **extra,
        }
        unresolved = self._under_resolved(leaves, size)
        if unresolved is not None:
            stats["under_resolved"] = unresolved
        stats["warnings"] = [*self.sampler.bake_warnings(tuple(size)),
                             *self._resolution_warnings(unresolved, size),
                             *self._limit_warnings(leaves, error, covered, extra)]
        return BakeResult(value, tx.lo, tx.hi, tx.coverage, error, size, stats,
                          dict(stats["files"]), leaves)

    def _paths(self) -> dict[str, Path]:
        s = self.settings
        if s.out_dir is None:
            return {}
        return outputs.output_paths(s.out_dir, s.name or self.sampler.name or "bake")

    def _write(self, r: BakeResult) -> None:
        p, s = self.paths, self.settings
        srgb = self._srgb()
        r.stats["wall_s"] = time.perf_counter() - (self._started or time.perf_counter())
        plot = error_plot(r.error, s.tolerance, certified=s.method != "mc")
        outputs.write_atomic({
            p["texture"]: outputs.texture_planes(r.value, r.coverage, s.half_float),
            p["bounds"]: outputs.bound_planes(r.lo, r.hi),
            p["png"]: outputs.png_bytes(r.value, srgb, s.png_bits),
            p["error_plot"]: outputs.png_bytes(plot, srgb=False),
            p["preview"]: outputs.png_bytes(outputs.preview(r.value), srgb),
            p["stats"]: outputs.json_safe(r.stats),
        })


def _bump_texel(s: BakeSettings) -> tuple[float, float]:
    """The UV texel size Bump nodes differentiate over, as Cycles' bake does; an auto bake
    uses the finest texel it may choose (1 / cap), the limit of finer bakes."""
    w, h = (s.auto_cap, s.auto_cap) if s.resolution == "auto" else _size(s.resolution)
    return 1.0 / w, 1.0 / h


def bake_texture(sampler: UVSampler, resolution: int | tuple[int, int] | str = "auto",
                 tolerance: float = 1.0 / 256.0, method: str = "aa",
                 max_depth: int | None = None, margin: int = 16,
                 out_dir: str | Path | None = None, overwrite: bool = False,
                 progress: Callable[[float, str], None] | None = None,
                 cancel: Callable[[], bool] | None = None, **kw) -> BakeResult:
    """Bake ``sampler`` into a texture with certified per-texel bounds.

    ``resolution`` is "auto", an int or (width, height); ``method`` "aa", "raa",
    "ia" (certified) or "mc" (stratified samples, ``samples`` per texel, not
    certified); ``max_depth`` is the largest per-axis refinement level (leaf
    edge 2^-max_depth in UV). Further keywords are BakeSettings fields (name,
    samples, png_bits, colorspace, auto_cap, chunk, max_regions, ...).
    Files are written only when ``out_dir`` is given; existing outputs are
    refused unless ``overwrite``. ``cancel()`` returning True raises
    BakeCancelled and writes nothing.
    """
    settings = BakeSettings(resolution=resolution, tolerance=tolerance, method=method,
                            max_depth=max_depth, margin=margin, out_dir=out_dir,
                            overwrite=overwrite, **kw)
    return BakeJob(sampler, settings).run(progress, cancel)
