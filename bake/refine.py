"""Adaptive refinement: split UV boxes until each box's certified bound is within tolerance.

The refinement works level by level. All regions of a level are one batch whose
bounds are asked of the sampler in chunks (so memory stays bounded and a modal
operator can interleave timer events). A region is

* dropped when its bound is NaN (no face in the box);
* a leaf when its bound half-width is within the tolerance in every channel and
  it is not on an island edge (its corners, located on the faces without evaluating
  the target), or when it cannot be split any more (maximum
  level on both axes, or the evaluation budget is spent); or when the rest beside its
  exact linear part is within its share of the tolerance (all of it at a given size,
  half in the first pass of an auto size) (flag LINEAR: every texel it covers gets its
  mean from that linear part, so a box spanning many texels of a smooth shader need
  not be split down to each texel);
* split in two otherwise, along the axis that contributes most to its bound.

Boxes are dyadic: the roots are cells of a 2^start_level grid over [0, 1]^2 that
touch the UV islands' bounding boxes, and a split halves one axis, so a box's
edge along an axis is exactly 2^-level. Power-of-two textures therefore nest
into leaves (or leaves into texels) without fractional overlaps.

The sampler is a ``shader_nodes.contract.UVSampler`` (see docs/baking.md): its
``bounds`` give lo/hi, and what its ``capabilities`` declare: axis weights steer the
split axis (else 4 point probes estimate them), tapes are handed from each region to
its two children (tape simplification), and a box nested in one texel only needs its
mean within tolerance (the texel's mean is the area-weighted mean of its leaves' means),
so it converges on that bound (flag MEAN). ``points`` serves the edge test and
``uv_island_bboxes`` the roots.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ..shader_nodes.contract import JUMP_AT_LIMIT, JUMP_BY_MEAN, UVSampler

MAX_BATCHES = 64  # levels of one refinement: the order keys' split path has 64 bits

# leaf flags
CONVERGED = 1  # bound half-width <= tolerance in every channel
EDGE = 2  # a corner of the box is off every face (island edge): refined to max level
LIMIT = 4  # kept because both axes reached the maximum level
BUDGET = 8  # kept because the evaluation budget was spent
FORCED = 16  # an ancestor was within tolerance and split only for the edge test
MEAN = 32  # nested in one texel: lo/hi bound the box's mean only (Bounds.mean_lo/hi)
LINEAR = 64  # the mean over any sub-box S is in [lo, hi] + grad . (centre(S) - centre)

EDGE_INSET = 1e-6  # corner probes sit this fraction of the box edge inside the box
# the boundary band of a texel-wide box whose mean is bounded without it (UV units): wider
# than the rounding a UV coordinate carries into the shader (Cycles' float32 barycentric
# interpolation: up to 5e-6 in the mesh model at u = 1), so the inner box cannot reach
# the edge; its share of a box of edge e is about 4 BAND_INSET / e
BAND_INSET = 2.0**-16


@dataclass
class Leaves:
    """The refinement's result: one row per leaf box.

    ``box_lo``/``box_hi`` (L, 2) UV corners, ``lo``/``hi`` (L, C) the certified
    channel bounds over the box, ``level`` (L, 2) int edge exponents (edge =
    2^-level), ``flags`` (L,) uint8 of CONVERGED | EDGE | LIMIT | BUDGET | FORCED,
    ``cover`` (L,) the estimated share of the box on faces (1 inside islands,
    the share of the corner probes on a face for edge leaves), ``grad`` (L, C, 2) the
    linear part per UV unit of LINEAR leaves (0 for the others): there the mean over any
    sub-box S lies in [lo, hi] + grad . (centre(S) - centre(box)).
    """

    box_lo: np.ndarray
    box_hi: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    level: np.ndarray
    flags: np.ndarray
    cover: np.ndarray
    grad: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.grad is None:
            self.grad = np.zeros(self.lo.shape + (2,))

    def __len__(self) -> int:
        return len(self.flags)

    def take(self, mask: np.ndarray) -> Leaves:
        """The leaves selected by a bool mask or index array."""
        return Leaves(*(getattr(self, f)[mask] for f in _LEAF_FIELDS))

    @staticmethod
    def concat(parts: list[Leaves]) -> Leaves:
        return Leaves(*(np.concatenate([getattr(p, f) for p in parts]) for f in _LEAF_FIELDS))

    @property
    def area(self) -> np.ndarray:
        """(L,) UV area of each leaf."""
        return np.prod(self.box_hi - self.box_lo, axis=1)


_LEAF_FIELDS = ("box_lo", "box_hi", "lo", "hi", "level", "flags", "cover", "grad")


@dataclass
class RefineStats:
    """Counters reported in stats.json."""

    area_samples: int = 0  # region bound evaluations (band_samples included)
    band_samples: int = 0  # of which inner boxes of the boundary band
    point_samples: int = 0  # point evaluations of the target (split-axis probes)
    levels: int = 0  # batches processed
    dropped_area: float = 0.0  # UV area found to have no face
    root_area: float = 0.0
    done_area: float = 0.0  # area of leaves and dropped regions so far


# roots --------------------------------------------------------------------
def island_bboxes(sampler: UVSampler) -> np.ndarray:
    """(I, 4) UV boxes (umin, vmin, umax, vmax) to start from: the sampler's UV islands'
    bounding boxes clipped to [0, 1]^2."""
    boxes = np.asarray(sampler.uv_island_bboxes(), dtype=np.float64).reshape(-1, 4)
    boxes = np.clip(boxes, 0.0, 1.0)
    return boxes[(boxes[:, 2] >= boxes[:, 0]) & (boxes[:, 3] >= boxes[:, 1])]


def root_cells(bboxes: np.ndarray, start_level: int) -> tuple[np.ndarray, np.ndarray]:
    """Cells of the 2^start_level grid touching any bbox: (lo, hi), each (R, 2)."""
    n = 2**start_level
    mask = np.zeros((n, n), dtype=bool)  # [iv, iu]
    for umin, vmin, umax, vmax in bboxes:  # a loop over islands, not regions
        i0, i1 = _cell_range(umin, umax, n)
        j0, j1 = _cell_range(vmin, vmax, n)
        mask[j0:j1, i0:i1] = True
    jv, iu = np.nonzero(mask)
    lo = np.stack([iu, jv], axis=1) / n
    return lo, lo + 1.0 / n


def grid_roots(sampler: UVSampler, start_level: int, max_level: int
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi, level) of the root cells over the sampler's islands (level start_level,
    capped at max_level)."""
    start = min(start_level, max_level)
    lo, hi = root_cells(island_bboxes(sampler), start)
    return lo, hi, np.full((len(lo), 2), start, dtype=np.int16)


def _cell_range(a: float, b: float, n: int) -> tuple[int, int]:
    i0 = min(int(np.floor(a * n)), n - 1)
    i1 = max(int(np.ceil(b * n)), i0 + 1)
    return i0, min(i1, n)


# sampler adaptors -----------------------------------------------------------
def _as_2d(x: np.ndarray, n: int) -> np.ndarray:
    return np.asarray(x, dtype=np.float64).reshape(n, -1)


def evaluate_bounds(sampler: UVSampler, lo: np.ndarray, hi: np.ndarray, method: str,
                    weights: bool, tape=None, want_tape: bool = False, mean: bool = False,
                    linear: bool = False, split_rows: np.ndarray | None = None):
    """(blo, bhi, w, tape, mean, lin) for the boxes; w is None unless ``weights`` (and None
    for "ia"); tape is the boxes' own tape (for their children) when ``want_tape``, else
    None; mean is (mean_lo, mean_hi) when ``mean``, lin (linear_lo, linear_hi, gradient)
    when ``linear`` (and the method has them), else None. ``tape``: the parents' tape rows;
    ``split_rows`` (N,) uint8: the kinds of box each one is (JUMP_AT_LIMIT | JUMP_BY_MEAN),
    for a sampler with the jumps capability to bound across a jump where that pays.
    Ask only for what the sampler's capabilities declare."""
    n = len(lo)
    extra = {"with_linear": True} if linear else {}
    if split_rows is not None:
        extra["split_rows"] = split_rows
    b = sampler.bounds(lo, hi, method, with_axis_weights=weights, with_mean=mean,
                       with_tape=want_tape, parent_tape=tape, **extra)
    w = None if b.axis_weights is None else np.asarray(b.axis_weights,
                                                       dtype=np.float64).reshape(n, 2)
    means = (_as_2d(b.mean_lo, n), _as_2d(b.mean_hi, n)) if mean else None
    lin = None
    if linear and b.gradient is not None:
        lin = (_as_2d(b.linear_lo, n), _as_2d(b.linear_hi, n),
               np.asarray(b.gradient, dtype=np.float64).reshape(n, -1, 2))
    return _as_2d(b.lo, n), _as_2d(b.hi, n), w, b.tape if want_tape else None, means, lin


def box_corners(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(4N, 2) the corners of boxes [a, b], corner-major: (a_u, a_v), (b_u, a_v),
    (a_u, b_v), (b_u, b_v)."""
    return np.concatenate([a, np.stack([b[:, 0], a[:, 1]], 1), np.stack([a[:, 0], b[:, 1]], 1),
                           b])


def corner_cover(sampler, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(N,) share of the 4 box corners (inset by EDGE_INSET) that lie on a face."""
    if not len(lo):
        return np.ones(0)
    inset = (hi - lo) * EDGE_INSET
    corners = box_corners(lo + inset, hi - inset)
    return np.asarray(sampler.on_faces(corners), dtype=bool).reshape(4, len(lo)).mean(axis=0)


def point_axis_weights(sampler, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(N, 2) estimated linear share of each axis: half the change of the summed
    channels across the box along u and along v, from 4 points on the mid-lines.

    Only steers the split axis (never a bound), for samplers without axis weights.
    """
    if not len(lo):
        return np.zeros((0, 2))
    mid = 0.5 * (lo + hi)
    pairs = [(lo[:, 0], mid[:, 1]), (hi[:, 0], mid[:, 1]), (mid[:, 0], lo[:, 1]),
             (mid[:, 0], hi[:, 1])]
    probes = np.concatenate([np.stack(p, axis=1) for p in pairs])
    f = np.asarray(sampler.points(probes), dtype=np.float64).reshape(4, len(lo), -1)
    du = np.nan_to_num(0.5 * np.abs(f[1] - f[0]), nan=0.0).sum(axis=1)
    dv = np.nan_to_num(0.5 * np.abs(f[3] - f[2]), nan=0.0).sum(axis=1)
    return np.stack([du, dv], axis=1)


# split axis -----------------------------------------------------------------
def choose_axis(edge_texels: np.ndarray, half_width: np.ndarray, w: np.ndarray | None):
    """(N,) 0 = split u, 1 = split v.

    Score each axis by its linear share of the bound (``w``) plus the rest of the
    half-width shared in proportion to the edge length in texels; without
    weights this is "split the longer axis in texel units".
    """
    total = np.nan_to_num(half_width.sum(axis=1), nan=np.inf)
    share = edge_texels / np.maximum(edge_texels.sum(axis=1, keepdims=True), 1e-300)
    if w is None:
        score = share
    else:
        w = np.where(np.isfinite(w), np.maximum(w, 0.0), 0.0)
        rest = np.maximum(total - w.sum(axis=1), 0.0)
        rest = np.where(np.isfinite(rest), rest, 1.0)  # unbounded: fall back to length
        score = w + rest[:, None] * share
        score = np.where(np.isfinite(total)[:, None], score, share)
    return (score[:, 1] > score[:, 0]).astype(np.int8)


def split_boxes(lo, hi, level, axis):
    """Halve every box along its axis: children (lo, hi, level), 2N rows."""
    rows = np.arange(len(lo))
    mid = 0.5 * (lo[rows, axis] + hi[rows, axis])
    hi_a, lo_b = hi.copy(), lo.copy()
    hi_a[rows, axis] = mid
    lo_b[rows, axis] = mid
    lvl = level.copy()
    lvl[rows, axis] += 1
    return np.concatenate([lo, lo_b]), np.concatenate([hi_a, hi]), np.concatenate([lvl, lvl])


# the refiner ------------------------------------------------------------------
@dataclass
class _Batch:
    lo: np.ndarray
    hi: np.ndarray
    level: np.ndarray
    forced: np.ndarray  # (N,) bool: FORCED inherited from the parent
    root: np.ndarray  # (N,) int64 index of each region's root (the order key's last part)
    path: np.ndarray  # (N,) uint64 bit k-1 set for the second half of the split into batch k
    pos: int = 0
    tape: object = None  # the parents' tapes, row per region (tape simplification)


@dataclass
class _Chunk:
    """One evaluated chunk: boxes, bounds and the decisions taken on them."""

    lo: np.ndarray
    hi: np.ndarray
    level: np.ndarray
    blo: np.ndarray
    bhi: np.ndarray
    flags: np.ndarray
    cover: np.ndarray
    grad: np.ndarray

    def take(self, mask) -> tuple:
        """The rows as a leaf tuple (Leaves field order)."""
        return (self.lo[mask], self.hi[mask], self.blo[mask], self.bhi[mask],
                self.level[mask], self.flags[mask], self.cover[mask], self.grad[mask])


@dataclass
class Refiner:
    """Level-by-level refinement driven in chunks by ``step()`` (or ``run()``).

    ``texel_scale`` (2,) converts UV edges to texel edges for the split rule;
    ``max_level`` is the largest per-axis level (edge 2^-max_level in UV) for
    splits demanded by the tolerance, ``edge_level`` (default ``max_level``) the
    largest for splits demanded only by the edge test; ``max_regions`` caps
    region evaluations (beyond it, regions become leaves). ``roots`` (lo, hi,
    level) replaces the grid cells over the islands' bounding boxes.
    ``probe_axes``: without sampler axis weights, estimate them from 4 points per
    split region (steers the split only). ``texel_level`` (2,): the per-axis level
    from which a box lies inside one texel (power-of-two sizes); such boxes converge
    when the bound on their mean is within tolerance (when the sampler gives it).
    ``linear``: boxes also converge when the rest beside their linear part is within
    ``linear_share`` of the tolerance (LINEAR leaves: every texel they cover is certified
    from their linear part; a share below 1 leaves room for that part's change across a
    texel, which `texels.size_levels` turns into the size the leaf needs).
    ``uses_axis_weights``, ``uses_tapes``, ``uses_means``: which of the sampler's
    capabilities this refinement uses. ``leaf_order()`` gives each leaf's place in the
    order this refiner emits them, the same whatever subset of the roots it refines (with
    ``root_ids`` their indices in the whole), so refinements of parts of the roots merge
    into exactly the leaves, in the order, of one refinement of them all.
    """

    sampler: UVSampler
    tolerance: float
    method: str = "aa"
    max_level: int = 12
    start_level: int = 3
    texel_scale: tuple[float, float] = (1.0, 1.0)
    chunk: int = 16384
    max_regions: int = 4_000_000
    detect_edges: bool = True
    roots: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
    edge_level: int | None = None
    probe_axes: bool = True  # estimate axis weights from points when the sampler has none
    simplify: bool = True  # pass each region's tape to its children (when supported)
    texel_level: tuple[int, int] | None = None
    linear: bool = False
    linear_share: float = 1.0  # the share of the tolerance a LINEAR leaf's rest may take
    root_ids: np.ndarray | None = None  # (R,) the roots' indices in the order key (arange)
    evaluate: Callable = evaluate_bounds  # or one with the same results (pool.PooledBounds)
    stats: RefineStats = field(default_factory=RefineStats)

    def __post_init__(self) -> None:
        caps = self.sampler.capabilities
        self.uses_axis_weights = caps.axis_weights
        self.uses_tapes = self.simplify and caps.tape
        self.uses_means = self.texel_level is not None and caps.mean
        self.uses_linear = self.linear and caps.linear and self.method != "ia"
        self.uses_jumps = caps.jumps
        self._split_tapes: list = []
        self._leaves: list[tuple] = []
        self._orders: list[np.ndarray] = []
        self._split: list[tuple] = []
        self.edge_level = self.max_level if self.edge_level is None else self.edge_level
        roots = (grid_roots(self.sampler, self.start_level, self.max_level) if self.roots is None
                 else self.roots)
        lo, hi, level = (np.asarray(x) for x in roots)
        root = (np.arange(len(lo)) if self.root_ids is None else self.root_ids).astype(np.int64)
        self._batch: _Batch | None = _Batch(lo, hi, level.astype(np.int16),
                                            forced=np.zeros(len(lo), dtype=bool), root=root,
                                            path=np.zeros(len(lo), dtype=np.uint64))
        self.stats.root_area = float(np.prod(hi - lo, axis=1).sum())
        if not len(lo):
            self._batch = None

    @property
    def done(self) -> bool:
        return self._batch is None

    @property
    def certain_evaluations(self) -> int:
        """The region evaluations made so far plus those an unlimited budget makes whatever
        follows: the rows left in this batch and two per box already marked for splitting
        (a lower bound on the whole refinement's count, so a budget check can come early)."""
        left = 0 if self._batch is None else max(len(self._batch.lo) - self._batch.pos, 0)
        return self.stats.area_samples + left + 2 * sum(len(s[0]) for s in self._split)

    @property
    def fraction(self) -> float:
        """Share of the root area already settled (leaves or dropped)."""
        return 1.0 if self.done else self.stats.done_area / max(self.stats.root_area, 1e-300)

    def run(self) -> Leaves:
        for _ in self.steps():
            pass
        return self.leaves()

    def steps(self) -> Iterator[float]:
        """Yield the settled fraction after every evaluated chunk."""
        while not self.done:
            self.step()
            yield self.fraction

    def step(self) -> None:
        """Evaluate one chunk of the current level; start the next level when done."""
        b = self._batch
        if b is None:
            return
        sl = slice(b.pos, b.pos + self.chunk)
        tape = None if b.tape is None else b.tape.take(sl)
        self._classify(b.lo[sl], b.hi[sl], b.level[sl], b.forced[sl], tape, b.root[sl],
                       b.path[sl])
        b.pos += self.chunk
        if b.pos >= len(b.lo):
            self._next_level()

    # one chunk --------------------------------------------------------------
    def _classify(self, lo, hi, level, forced, tape, root, path) -> None:
        if not len(lo):
            return
        nested = (np.all(level >= np.asarray(self.texel_level), axis=1) if self.uses_means
                  else np.zeros(len(lo), dtype=bool))
        parent_tape = tape
        can_tol = (level < self.max_level).any(axis=1)
        blo, bhi, w, tape, means, lin = self.evaluate(
            self.sampler, lo, hi, self.method, self.uses_axis_weights, tape, self.uses_tapes,
            nested.any(), self.uses_linear,  # a jump split pays on boxes that may stay:
            (~can_tol * JUMP_AT_LIMIT | nested * JUMP_BY_MEAN).astype(np.uint8)
            if self.uses_jumps else None)
        self.stats.area_samples += len(lo)
        area = np.prod(hi - lo, axis=1)
        empty = np.isnan(blo).any(axis=1) | np.isnan(bhi).any(axis=1)
        self._settle(float(area[empty].sum()), dropped=True)
        half = 0.5 * (bhi - blo)
        ok = ~empty & (half <= self.tolerance).all(axis=1)
        by_mean = np.zeros(len(lo), dtype=bool)
        on_faces = np.zeros(len(lo), dtype=bool)  # corners already probed: all on faces
        if means is not None:  # a nested box needs only its mean within tolerance
            mhalf = 0.5 * (means[1] - means[0])
            by_mean = nested & ~empty & ~ok & (mhalf <= self.tolerance).all(axis=1)
            blo, bhi = (np.where(by_mean[:, None], m, b) for m, b in zip(means, (blo, bhi),
                                                                         strict=True))
            half = np.where(by_mean[:, None], mhalf, half)
            ok |= by_mean
            band = self._band_means(lo, hi, level, blo, bhi, nested & ~empty & ~ok,
                                    parent_tape)
            if band is not None:
                rows, mlo, mhi = band
                on_faces[rows] = True
                blo[rows], bhi[rows], half[rows] = mlo, mhi, 0.5 * (mhi - mlo)
                by_mean[rows] = True
                ok[rows] = True
        grad = np.zeros(blo.shape + (2,))
        by_linear = np.zeros(len(lo), dtype=bool)
        if lin is not None:  # the rest beside the linear part certifies every texel's mean
            llo, lhi, lgrad = lin
            lhalf = 0.5 * (lhi - llo)
            by_linear = ~empty & ~ok & (lhalf <= self.linear_share * self.tolerance).all(axis=1)
            blo, bhi = (np.where(by_linear[:, None], a, b) for a, b in ((llo, blo), (lhi, bhi)))
            grad[by_linear] = lgrad[by_linear]
            half = np.where(by_linear[:, None], lhalf, half)
            ok |= by_linear
        cover = self._cover(lo, hi, (ok | (~empty & ~can_tol)) & ~on_faces)
        edge = cover < 1.0
        can_edge = (level < self.edge_level).any(axis=1)
        done_ok = ok & (~edge | ~can_edge)
        leaf = ~empty & (done_ok | (~ok & ~can_tol))
        flags = (ok * CONVERGED | edge * EDGE | (~ok & ~can_tol) * LIMIT
                 | forced * FORCED | by_mean * MEAN | by_linear * LINEAR).astype(np.uint8)
        chunk = _Chunk(lo, hi, level, blo, bhi, flags, cover, grad)
        self._keep_leaves(chunk.take(leaf), self._order(root[leaf], path[leaf], self.stats.levels))
        split = ~empty & ~leaf
        if split.any():
            axis = self._axes(lo[split], hi[split], level[split], half[split], w, split, ok[split])
            self._split.append((*chunk.take(split), axis, half[split].max(axis=1), root[split],
                                path[split]))
            if tape is not None:
                self._split_tapes.append(tape.take(np.flatnonzero(split)))

    def _band_means(self, lo, hi, level, blo, bhi, candidates, parent_tape):
        """Boxes the size of a texel whose mean missed the tolerance, bounded again as the
        mean over the box less a boundary band BAND_INSET wide: a jump lying on the box's
        edge (a UV-aligned checker, lattice or brick at a power-of-two scale) has no
        area, and the band's share s of the box times the box's own bound is all it
        adds: mean in (1 - s) [inner mean] + s [blo, bhi]. Only boxes on faces (corner
        probes), where s is the band's share of what is covered. Returns (rows, lo, hi)
        of the boxes now within the tolerance, or None."""
        first = candidates & np.all(level == np.asarray(self.texel_level), axis=1)
        size = hi - lo
        share = 1.0 - np.prod(1.0 - 2.0 * BAND_INSET / size, axis=1)
        share = np.minimum(share * (1.0 + 1e-9) + 1e-15, 1.0)  # rounded up
        band_half = 0.5 * share[:, None] * (bhi - blo)
        first &= np.all(band_half < self.tolerance, axis=1)
        rows = np.flatnonzero(first)
        if len(rows):  # an interior that varies beyond the tolerance cannot certify
            rows = rows[corner_cover(self.sampler, lo[rows], hi[rows]) == 1.0]
        if len(rows):
            rows = rows[self._flat_inside(lo[rows], hi[rows])]
        if not len(rows) or self.stats.area_samples + len(rows) > self.max_regions:
            return None
        tape = None if parent_tape is None else parent_tape.take(rows)
        _, _, _, _, means, _ = evaluate_bounds(
            self.sampler, lo[rows] + BAND_INSET, hi[rows] - BAND_INSET, self.method,
            weights=False, tape=tape, want_tape=False, mean=True)
        self.stats.area_samples += len(rows)
        self.stats.band_samples += len(rows)
        s = share[rows, None]
        with np.errstate(invalid="ignore", over="ignore"):
            mlo = np.minimum(means[0], means[0] + s * (blo[rows] - means[0]))
            mhi = np.maximum(means[1], means[1] + s * (bhi[rows] - means[1]))
            mlo = mlo - (4 * 2.0**-53) * (np.abs(mlo) + np.abs(blo[rows])) - 1e-300
            mhi = mhi + (4 * 2.0**-53) * (np.abs(mhi) + np.abs(bhi[rows])) + 1e-300
        good = np.all(0.5 * (mhi - mlo) <= self.tolerance, axis=1)
        return rows[good], mlo[good], mhi[good]

    def _flat_inside(self, lo, hi) -> np.ndarray:
        """(N,) bool: the target at the centre and the four corners of the inner box
        spans at most twice the tolerance (5 point samples a box), a cheap sign that the
        box's mean misses the tolerance only because of its boundary band."""
        a, b = lo + BAND_INSET, hi - BAND_INSET
        probes = np.concatenate([box_corners(a, b), 0.5 * (a + b)])
        f = np.asarray(self.sampler.points(probes), dtype=np.float64).reshape(5, len(lo), -1)
        self.stats.point_samples += 5 * len(lo)
        spread = np.fmax.reduce(f, axis=0) - np.fmin.reduce(f, axis=0)  # NaN: off faces
        return np.all(spread <= 2.0 * self.tolerance, axis=1)

    def _cover(self, lo, hi, probe) -> np.ndarray:
        """Corner-probe cover of the regions in ``probe`` (1 elsewhere)."""
        cover = np.ones(len(lo))
        if self.detect_edges and probe.any():
            cover[probe] = corner_cover(self.sampler, lo[probe], hi[probe])
        return cover

    def _axes(self, lo, hi, level, half, w, split, ok) -> np.ndarray:
        edge_texels = (hi - lo) * np.asarray(self.texel_scale, dtype=np.float64)
        if self.uses_linear:  # split to shrink the rest, not the (exact) linear part
            w = None
        elif w is not None:
            w = w[split]
        elif self.probe_axes:
            w = point_axis_weights(self.sampler, lo, hi)
            self.stats.point_samples += 4 * len(lo)
        axis = choose_axis(edge_texels, half, w)
        limit = np.where(ok, self.edge_level, self.max_level)[:, None]
        can = level < limit
        axis = np.where(can[:, 0] & ~can[:, 1], 0, axis)
        return np.where(can[:, 1] & ~can[:, 0], 1, axis).astype(np.intp)

    def _settle(self, area: float, dropped: bool = False) -> None:
        self.stats.done_area += area
        if dropped:
            self.stats.dropped_area += area

    @staticmethod
    def _order(root, path, batch: int, budget: int = 0) -> np.ndarray:
        """(N, 4) uint64 order keys (batch, budget, path, root) of leaves kept now: leaves
        go batch by batch, a batch's budget-stopped parents after its leaves, and a batch
        lists the first halves of its parents' splits, then the second halves."""
        column = np.full(len(root), batch, dtype=np.uint64)
        return np.stack([column, np.full_like(column, budget), path, root.astype(np.uint64)],
                        axis=1)

    def _keep_leaves(self, parts: tuple, order: np.ndarray) -> None:
        if len(parts[0]):
            self._leaves.append(parts)
            self._orders.append(order)
            self._settle(float(np.prod(parts[1] - parts[0], axis=1).sum()))

    # level change ---------------------------------------------------------------
    def _next_level(self) -> None:
        self.stats.levels += 1
        if not self._split:
            self._batch = None
            return
        lo, hi, blo, bhi, level, flags, cover, grad, axis, worst, root, path = (
            np.concatenate(p) for p in zip(*self._split, strict=True))
        self._split = []
        tapes, self._split_tapes = self._split_tapes, []
        room = max(self.max_regions - self.stats.area_samples, 0) // 2
        go = np.zeros(len(lo), dtype=bool)
        go[np.argsort(-worst, kind="stable")[:room]] = True
        if (~go).any():  # budget spent: the parents become leaves
            self._keep_leaves((lo[~go], hi[~go], blo[~go], bhi[~go], level[~go],
                               flags[~go] | BUDGET, cover[~go], grad[~go]),
                              self._order(root[~go], path[~go], self.stats.levels - 1, 1))
        if not go.any():
            self._batch = None
            return
        if self.stats.levels > MAX_BATCHES:
            raise ValueError(f"refinement deeper than {MAX_BATCHES} splits (max_depth too large)")
        forced = (flags[go] & (CONVERGED | FORCED)) != 0
        root, path = root[go], path[go]
        second = path | np.uint64(1 << (self.stats.levels - 1))
        self._batch = _Batch(*split_boxes(lo[go], hi[go], level[go], axis[go]),
                             forced=np.concatenate([forced, forced]),
                             root=np.concatenate([root, root]),
                             path=np.concatenate([path, second]))
        if tapes:  # children inherit their parent's tape (split_boxes: [a-halves, b-halves])
            parent = type(tapes[0]).concat(tapes).take(np.flatnonzero(go))
            self._batch.tape = type(parent).concat([parent, parent])

    def leaves(self) -> Leaves:
        """All leaves found so far (complete once ``done``)."""
        if not self._leaves:
            z2 = np.zeros((0, 2))
            c = int(self.sampler.channels)
            return Leaves(z2, z2, np.zeros((0, c)), np.zeros((0, c)),
                          np.zeros((0, 2), np.int16), np.zeros(0, np.uint8), np.zeros(0),
                          np.zeros((0, c, 2)))
        parts = [np.concatenate(p) for p in zip(*self._leaves, strict=True)]
        self._leaves = [tuple(parts)]
        return Leaves(*parts)

    def leaf_order(self) -> np.ndarray:
        """(L, 4) uint64 order keys of ``leaves()``: sorting leaves of several refiners by
        them (``merge_order``) gives the order of one refiner over all their roots."""
        if not self._orders:
            return np.zeros((0, 4), dtype=np.uint64)
        self._orders = [np.concatenate(self._orders)]
        return self._orders[0]


def merge_order(keys: np.ndarray) -> np.ndarray:
    """The permutation that sorts leaves by their ``Refiner.leaf_order`` keys."""
    return np.lexsort(keys.T[::-1])
