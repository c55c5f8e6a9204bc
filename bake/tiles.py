"""Tiles of a refinement: groups of its roots refined on their own and merged again.

Every region's bound depends on that region alone, so refining the roots in groups gives
the same leaves as refining them all at once; ``Refiner.leaf_order`` keys put the merged
leaves back in the single refinement's order, so a rasteriser sums them in the same order
and the texture is bit-identical. Only the evaluation budget couples the roots (it is shared
level by level): a single refinement spends it iff its total number of region evaluations
exceeds it, which the tiles' summed evaluations tell (``over_budget``), and then the
caller refines on one core instead. Plain Python and numpy, no processes (bake.pool).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .refine import BUDGET, Leaves, Refiner, RefineStats, merge_order

TILES_PER_WORKER = 2  # tiles are handed out as workers free up: a slow tile delays less


@dataclass
class Tile:
    """Roots (lo, hi, level) with their indices among all roots, and the Refiner keywords
    (besides sampler and roots) that every tile of one refinement shares."""

    lo: np.ndarray
    hi: np.ndarray
    level: np.ndarray
    ids: np.ndarray
    refiner: dict

    @property
    def area(self) -> float:
        return float(np.prod(self.hi - self.lo, axis=1).sum())


@dataclass
class TileResult:
    """A refined tile: its leaves with their order keys, its counters, and the peak
    resident memory and whether bpy was loaded in the process that refined it."""

    leaves: Leaves
    order: np.ndarray
    stats: RefineStats
    peak_rss: int
    bpy_loaded: bool


def split(roots: tuple[np.ndarray, np.ndarray, np.ndarray], count: int,
          refiner: dict) -> list[Tile]:
    """At most ``count`` tiles of the roots, root i in tile i mod count (neighbouring roots
    cost alike, so each tile gets a share of every part of the UV square)."""
    lo, hi, level = roots
    count = max(1, min(count, len(lo)))
    tiles = []
    for k in range(count):
        ids = np.arange(k, len(lo), count)
        tiles.append(Tile(lo[ids], hi[ids], level[ids], ids, refiner))
    return tiles


def refine(sampler, tile: Tile, report: Callable[[float, int, int], None] | None = None
           ) -> TileResult:
    """Refine one tile; ``report(settled_area, region_evaluations, certain_evaluations)``
    after every chunk (``Refiner.certain_evaluations``)."""
    ref = Refiner(sampler, roots=(tile.lo, tile.hi, tile.level), root_ids=tile.ids,
                  **tile.refiner)
    for _ in ref.steps():
        if report:
            report(ref.stats.done_area, ref.stats.area_samples, ref.certain_evaluations)
    return TileResult(ref.leaves(), ref.leaf_order(), ref.stats, peak_rss(),
                      "bpy" in sys.modules)


def merge(results: list[TileResult]) -> tuple[Leaves, RefineStats]:
    """The leaves (in the single refinement's order) and counters of all tiles."""
    leaves = Leaves.concat([r.leaves for r in results])
    leaves = leaves.take(merge_order(np.concatenate([r.order for r in results])))
    stats = RefineStats(
        area_samples=sum(r.stats.area_samples for r in results),
        band_samples=sum(r.stats.band_samples for r in results),
        point_samples=sum(r.stats.point_samples for r in results),
        levels=max(r.stats.levels for r in results),
        dropped_area=sum(r.stats.dropped_area for r in results),
        root_area=sum(r.stats.root_area for r in results),
        done_area=sum(r.stats.done_area for r in results))
    return leaves, stats


def over_budget(evaluations: int, tiles: list[Tile],
                results: list[TileResult] | None = None) -> bool:
    """Whether one refinement of all the tiles' roots would spend its budget: the tiles
    evaluate more regions than it allows (`evaluations`: made, or certain to be made), or
    one of them spent it alone."""
    spent = any((r.leaves.flags & BUDGET).any() for r in results or ())
    return spent or evaluations > tiles[0].refiner["max_regions"]


def peak_rss() -> int:
    """This process's peak resident memory in bytes (0 where `resource` is missing)."""
    try:
        import resource
    except ImportError:  # Windows
        return 0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)
