"""From leaves to texels: area-weighted rasterisation, resolution choice, margin, MC.

A texel's value is the area-weighted mean of the midpoints of the leaves over
its footprint and its bound the area-weighted bound, averaged over the covered
part only; coverage is the covered fraction of the texel. Since each leaf's
bound contains the shader over the leaf, the texel bound contains the mean of
the shader over the covered part of the texel (see docs/baking.md for the
island-edge caveat). Each texel sums over its own leaves only, so an unbounded
leaf makes only its texels' bounds infinite; where the midpoint is not a float32
number the value takes each leaf's bound point nearest 0 (Cycles bakes 0 for a
non-finite sample), so the texture is always finite.

Arrays are row-major with row 0 at v = 0 (as Cycles bakes and Blender's pixels).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from .refine import BUDGET, CONVERGED, EDGE, FORCED, LIMIT, LINEAR, Leaves

COVERED_MIN = 1e-9  # coverage below this counts as no coverage (float noise)


@dataclass
class Texels:
    """Per-texel results, each (H, W[, C]) float64; lo/hi NaN where not covered."""

    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    coverage: np.ndarray

    @property
    def covered(self) -> np.ndarray:
        return self.coverage > COVERED_MIN

    @property
    def error(self) -> np.ndarray:
        """(H, W) largest channel half-width of the bound; NaN where not covered."""
        return 0.5 * np.max(self.hi - self.lo, axis=-1)


# rasterisation ----------------------------------------------------------------
PAIR_CHUNK = 1 << 21  # (leaf, texel) overlaps per accumulation pass (memory ~ 100 B each)
_U = 2.0**-53  # float64 unit roundoff
FLT_MAX = float(np.finfo(np.float32).max)  # texture values are stored as float32


def _axis_spans(a: np.ndarray, b: np.ndarray, n: int):
    """Clipped [a, b] (texel units) and the first and last texel it overlaps."""
    a = np.clip(a, 0.0, n)
    b = np.clip(b, a, n)
    i0 = np.clip(np.floor(a), 0, n - 1).astype(np.int64)
    i1 = np.clip(np.ceil(b) - 1, i0, n - 1).astype(np.int64)
    return a, b, i0, i1


def _overlaps(leaves: Leaves, width: int, height: int, chunk: int = PAIR_CHUNK,
              offsets: bool = False):
    """Chunks of (leaf, texel, area, offset): each leaf's overlap area (in texels, times
    its cover) with each texel it meets, and with ``offsets`` the overlap's centre minus
    the leaf's (P, 2) in UV units (else None). Leaves go in order of their first row, so a
    chunk's texels span few rows; a leaf larger than a chunk is split across chunks."""
    ax, bx, x0, x1 = _axis_spans(leaves.box_lo[:, 0] * width, leaves.box_hi[:, 0] * width,
                                 width)
    ay, by, y0, y1 = _axis_spans(leaves.box_lo[:, 1] * height,
                                 leaves.box_hi[:, 1] * height, height)
    nx = x1 - x0 + 1
    order = np.argsort(y0, kind="stable")
    end = np.cumsum((nx * (y1 - y0 + 1))[order])
    start = end - (nx * (y1 - y0 + 1))[order]
    total = int(end[-1]) if len(end) else 0
    for p0 in range(0, total, chunk):  # a loop over chunks of overlaps
        p1 = min(p0 + chunk, total)
        ids = np.arange(np.searchsorted(end, p0, "right"), np.searchsorted(start, p1, "left"))
        rep = np.repeat(ids, np.minimum(end[ids], p1) - np.maximum(start[ids], p0))
        k = np.arange(p0, p1) - start[rep]
        leaf = order[rep]
        i = x0[leaf] + k % nx[leaf]
        j = y0[leaf] + k // nx[leaf]
        ox = np.minimum(bx[leaf], i + 1) - np.maximum(ax[leaf], i)
        oy = np.minimum(by[leaf], j + 1) - np.maximum(ay[leaf], j)
        area = ox * oy * leaves.cover[leaf]
        keep = area > 0.0  # no 0 * inf
        offset = None
        if offsets:
            leaf, i, j = leaf[keep], i[keep], j[keep]
            offset = np.stack([
                (0.5 * (np.maximum(ax[leaf], i) + np.minimum(bx[leaf], i + 1))
                 - 0.5 * (ax[leaf] + bx[leaf])) / width,
                (0.5 * (np.maximum(ay[leaf], j) + np.minimum(by[leaf], j + 1))
                 - 0.5 * (ay[leaf] + by[leaf])) / height], axis=1)
            yield leaf, j * width + i, area[keep], offset
            continue
        yield leaf[keep], (j * width + i)[keep], area[keep], offset


def _finite_abs(x: np.ndarray) -> np.ndarray:
    return np.where(np.isfinite(x), np.abs(x), 0.0)


def _leaf_mid(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Each leaf's value for the texture: the bound's midpoint, or where that is not a
    float32 number the point of the bound nearest 0 (Cycles bakes 0 for non-finite)."""
    with np.errstate(invalid="ignore", over="ignore"):
        mid = 0.5 * lo + 0.5 * hi
    bad = ~(np.abs(mid) <= FLT_MAX)
    return np.where(bad, np.clip(0.0, lo, hi), mid)


def _sums(leaves: Leaves, width: int, height: int, with_mid: bool) -> dict:
    """Per-texel sums over the overlapping leaves only: area, count, sum of leaf |bound|,
    and per channel the area-weighted lo, hi, |bound| (and midpoint when ``with_mid``).
    A LINEAR leaf adds its linear part at each overlap's centre (``Leaves.grad``), and
    that part's magnitude and coordinate rounding to |bound|."""
    size, c = width * height, leaves.lo.shape[1]
    lo, hi = leaves.lo, leaves.hi
    mag = np.maximum(_finite_abs(lo), _finite_abs(hi))
    per_leaf = {"lo": lo, "hi": hi, "mag": mag}
    if with_mid:
        per_leaf["mid"] = _leaf_mid(lo, hi)
    sloped = bool(np.any(leaves.grad))
    out = {k: np.zeros((size, c)) for k in per_leaf}
    out.update(area=np.zeros(size), count=np.zeros(size), mag_any=np.zeros(size))
    passes = 0
    chunk = PAIR_CHUNK // 4 if sloped else PAIR_CHUNK  # a sloped overlap holds more arrays
    with np.errstate(invalid="ignore", over="ignore"):
        for leaf, texel, area, offset in _overlaps(leaves, width, height, chunk, sloped):
            passes += 1
            t0, t1 = (int(texel.min()), int(texel.max()) + 1) if len(texel) else (0, 0)
            t, sl = texel - t0, slice(t0, t1)
            out["area"][sl] += np.bincount(t, area, t1 - t0)
            out["count"][sl] += np.bincount(t, None, t1 - t0)
            mag_any = np.zeros(len(leaf))
            for ch in range(c):  # a loop over channels
                off, off_mag = (_linear_offset(leaves.grad[leaf, ch], offset) if sloped
                                else (0.0, 0.0))
                for key, v in per_leaf.items():
                    vals = v[leaf, ch] + (off_mag if key == "mag" else off)
                    out[key][sl, ch] += np.bincount(t, area * vals, t1 - t0)
                    if key == "mag":
                        mag_any = np.maximum(mag_any, vals)
            out["mag_any"][sl] += np.bincount(t, mag_any, t1 - t0)
    out["count"] += passes  # one more rounding per pass
    return out


def _linear_offset(grad: np.ndarray, offset: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A LINEAR leaf's linear part at each overlap's centre, grad (P, 2) . offset (P, 2),
    and what it adds to the overlap's magnitude: its own size and the rounding of the
    coordinates it was computed from (offsets within 1 UV unit)."""
    off = grad[:, 0] * offset[:, 0] + grad[:, 1] * offset[:, 1]
    rounding = (np.abs(grad[:, 0]) * (np.abs(offset[:, 0]) + 1.0)
                + np.abs(grad[:, 1]) * (np.abs(offset[:, 1]) + 1.0))
    return off, np.abs(off) + rounding


def _texel_bounds(s: dict, width: int, height: int):
    """Texel lo/hi = area-weighted mean of leaf bounds, widened by a rigorous bound on the
    rounding of the sums and of the overlap areas, relative to the texel's own leaves."""
    area, n = s["area"][:, None], s["count"][:, None]
    safe = np.where(area > COVERED_MIN, area, 1.0)
    delta = 2.0**-51 * max(width, height)  # overlap-area error per leaf (coordinate ulps)
    with np.errstate(invalid="ignore", over="ignore"):
        mean_mag = s["mag"] / safe
        slack = ((2 * n + 8) * _U * s["mag"]
                 + 2 * delta * (s["mag_any"][:, None] + n * mean_mag)) / safe
        lo = s["lo"] / safe - slack
        hi = s["hi"] / safe + slack
        lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
        bad = ~(hi - lo >= 0.0)  # NaN from inf - inf, or inf == inf: unbounded
    lo[bad], hi[bad] = -np.inf, np.inf
    return lo, hi, safe


def rasterize(leaves: Leaves, width: int, height: int) -> Texels:
    """Area-weighted texels from leaves, without a Python loop over leaves.

    Each texel sums over the leaves that overlap it only (a scatter-add of overlap
    areas), so an unbounded or huge leaf affects its own texels and no others."""
    channels = leaves.lo.shape[1]
    bounded = np.isfinite(leaves.lo).all() and np.isfinite(leaves.hi).all()
    small = bounded and float(np.abs(np.concatenate([leaves.lo, leaves.hi])).max(initial=0)
                              + np.abs(leaves.grad).sum(axis=-1).max(initial=0)) <= FLT_MAX
    s = _sums(leaves, width, height, with_mid=not small)
    lo, hi, safe = _texel_bounds(s, width, height)
    with np.errstate(invalid="ignore", over="ignore"):
        value = 0.5 * lo + 0.5 * hi
        if not small:
            fallback = ~(np.abs(value) <= FLT_MAX)
            value = np.where(fallback, np.clip(s["mid"] / safe, -FLT_MAX, FLT_MAX), value)
    covered = s["area"] > COVERED_MIN
    shape = (height, width, channels)
    lo[~covered], hi[~covered], value[~covered] = np.nan, np.nan, np.nan
    coverage = np.where(covered, np.clip(s["area"], 0.0, 1.0), 0.0).reshape(height, width)
    return Texels(value.reshape(shape), lo.reshape(shape), hi.reshape(shape), coverage)


# resolution ----------------------------------------------------------------------
def resolved_leaves(leaves: Leaves) -> np.ndarray:
    """(L,) bool: leaves whose size the tolerance chose (converged, interior, in budget)."""
    f = leaves.flags
    return ((f & CONVERGED) != 0) & ((f & (EDGE | LIMIT | BUDGET | FORCED)) == 0)


def size_levels(leaves: Leaves, tolerance: float | None = None) -> np.ndarray:
    """(L,) the level whose texels each leaf needs to reproduce the shader pointwise: its
    own level (its texels nest in it), and for a LINEAR leaf (with ``tolerance``) at least
    the level at which its rest plus its linear part's change over half a texel stays
    within the tolerance (n >= (|g_u| + |g_v|) / 2 / (tolerance - rest), per channel;
    inf where none does)."""
    level = leaves.level.max(axis=1).astype(np.float64)
    linear = (leaves.flags & LINEAR) != 0
    if tolerance is None or not linear.any():
        return level
    rest = 0.5 * (leaves.hi[linear] - leaves.lo[linear])
    slope = np.abs(leaves.grad[linear]).sum(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        need = np.where(rest < tolerance, 0.5 * slope / (tolerance - rest), np.inf)
    need = need.max(axis=1)
    slope_level = np.where(need > 1.0, np.ceil(np.log2(np.maximum(need, 1.0))), 0.0)
    level[linear] = np.maximum(level[linear], slope_level)
    return level


def auto_resolution(leaves: Leaves, cap: int = 4096, floor: int = 16,
                    tolerance: float | None = None) -> int:
    """The coarsest power-of-two size whose texels nest inside resolved leaves, except
    beside unresolved ones.

    A texel nested in a leaf whose bound is within tolerance is within tolerance
    of the shader at every point of the texel, so the texture reproduces the
    shader to the tolerance there. Leaves that never converged (a discontinuity,
    detail beyond the maximum level, the budget) do not drive the size, and nor do
    the slivers that converge beside them, ever finer while the jump is chased
    down: a texel within one texel of an unresolved leaf cannot reproduce the
    shader pointwise at any size (its mean is certified like any other; the share
    is `finer_area_share`). A LINEAR leaf needs the size of `size_levels`. Clamped to
    [floor, cap].
    """
    resolved = resolved_leaves(leaves)
    level = size_levels(leaves, tolerance)
    n = int(floor)
    while n < cap:
        fine = resolved & (2.0**level > n)
        if not fine.any() or _beside_unresolved(leaves, ~resolved, fine, n).all():
            return n
        n *= 2
    return int(cap)


def _beside_unresolved(leaves: Leaves, unresolved: np.ndarray, fine: np.ndarray,
                       n: int) -> np.ndarray:
    """(F,) bool: whether each fine leaf's centre texel (n × n) lies within one texel of
    an unresolved leaf's box."""
    grid = np.zeros((n + 1, n + 1), dtype=np.int64)
    lo = np.clip(np.floor(leaves.box_lo[unresolved] * n).astype(np.int64) - 1, 0, n)
    hi = np.clip(np.ceil(leaves.box_hi[unresolved] * n).astype(np.int64) + 1, 0, n)
    for (x, y), sign in (((lo[:, 0], lo[:, 1]), 1), ((hi[:, 0], lo[:, 1]), -1),
                         ((lo[:, 0], hi[:, 1]), -1), ((hi[:, 0], hi[:, 1]), 1)):
        np.add.at(grid, (y, x), sign)
    marked = grid.cumsum(axis=0).cumsum(axis=1)[:n, :n] > 0
    centre = 0.5 * (leaves.box_lo[fine] + leaves.box_hi[fine])
    ix = np.clip((centre * n).astype(np.int64), 0, n - 1)
    return marked[ix[:, 1], ix[:, 0]]


def finer_area_share(leaves: Leaves, n: int, tolerance: float | None = None) -> float:
    """Share of the resolved UV area in leaves that need finer texels than n × n."""
    mask = resolved_leaves(leaves)
    area = leaves.area[mask]
    finer = 2.0 ** size_levels(leaves, tolerance)[mask] > n
    return float(area[finer].sum() / area.sum()) if area.size else 0.0


def detail_report(leaves: Leaves, tiles: int = 8, tolerance: float | None = None) -> dict:
    """Per-tile resolution each UV tile alone would need, and unresolved areas.

    ``resolution[j][i]`` is for tile (row j from v = 0, column i); 0 where the
    tile has no resolved leaf.
    """
    mask = resolved_leaves(leaves)
    centre = 0.5 * (leaves.box_lo + leaves.box_hi)
    tile = np.clip((centre * tiles).astype(int), 0, tiles - 1)
    need = np.zeros((tiles, tiles), dtype=np.int64)
    lvl = np.minimum(size_levels(leaves, tolerance), 62).astype(np.int64)
    np.maximum.at(need, (tile[mask, 1], tile[mask, 0]), 2 ** lvl[mask])
    area = leaves.area
    total = max(float(area.sum()), 1e-300)
    hard = (leaves.flags & (LIMIT | BUDGET)) != 0
    nonzero = need[need > 0]
    return {
        "tiles": [tiles, tiles],
        "resolution": need.tolist(),
        "min": int(nonzero.min()) if nonzero.size else 0,
        "max": int(nonzero.max()) if nonzero.size else 0,
        "unresolved_area_fraction": float(area[hard & ~((leaves.flags & EDGE) != 0)].sum()
                                          / total),
        "edge_area_fraction": float(area[(leaves.flags & EDGE) != 0].sum() / total),
        "budget_leaves": int(((leaves.flags & BUDGET) != 0).sum()),
    }


UNRESOLVED_DETAIL = 0.1
SMALL_LEAF = 0.07  # texels: a leaf two levels below the texel on both axes (1/16) or finer


def under_resolved(leaves: Leaves, width: int, height: int) -> dict:
    """Detail finer than the texture: leaves of 1/16 texel or less (SMALL_LEAF: a texel
    needed 16 or more to certify its mean) that converged away from unresolved leaves (the
    slivers beside a jump are not detail), and leaves stopped at the maximum depth when
    they cover UNRESOLVED_DETAIL of the area (a jump's along a line never do). Their
    texels are certified as means, at the cost of these leaves. Returns the shares of the
    UV area and of the leaves, leaves per texel there, and the size the detail needs."""
    area = leaves.area
    small = area < SMALL_LEAF / (width * height)
    resolved = resolved_leaves(leaves)
    detail = small & resolved
    if detail.any():
        near = _beside_unresolved(leaves, ~resolved, detail, max(width, height))
        detail[np.flatnonzero(detail)[near]] = False
    total = max(float(area.sum()), 1e-300)
    stopped = small & ((leaves.flags & LIMIT) != 0)
    if area[stopped].sum() / total >= UNRESOLVED_DETAIL:
        detail |= stopped
    share = float(area[detail].sum() / total)
    texels = share * width * height
    count = int(detail.sum())
    return {"area_share": share, "leaves": count,
            "leaf_share": count / max(len(leaves), 1),
            "leaves_per_texel": count / texels if texels > 0 else 0.0,
            "needs": int(2 ** leaves.level[detail].max()) if count else 0}




def leaves_to_deepen(leaves: Leaves, candidates: np.ndarray, excess: np.ndarray,
                     levels: int) -> np.ndarray:
    """(L,) bool: of the ``candidates`` (L,) bool, in each texel the fewest, largest
    contributions first, whose split one level deeper is expected to take ``excess``
    (H, W; the error over the tolerance, <= 0 or NaN where within it) off the texel's
    error. A level is counted as removing half of a leaf's share of the error (a jump's
    share of the texel halves per level), and a texel whose candidates cannot remove its
    excess in ``levels`` more levels gets none (a jump too steep for the depth left)."""
    height, width = excess.shape
    ids = np.flatnonzero(candidates)
    sub = leaves.take(candidates)
    half = 0.5 * np.max(sub.hi - sub.lo, axis=1)
    need = np.nan_to_num(excess, nan=0.0, posinf=1e300).ravel()
    pairs = [(leaf, texel, np.nan_to_num(0.5 * area * half[leaf], posinf=1e300))
             for leaf, texel, area, _ in _overlaps(sub, width, height)]
    pick = np.zeros(len(leaves), dtype=bool)
    if not pairs:
        return pick
    leaf, texel, gain = (np.concatenate(x) for x in zip(*pairs, strict=True))
    reach = np.bincount(texel, weights=2.0 * gain, minlength=len(need))
    keep = (need[texel] > 0.0) & (reach[texel] * (1.0 - 0.5**levels) >= need[texel])
    leaf, texel, gain = leaf[keep], texel[keep], gain[keep]
    order = np.lexsort((-gain, texel))
    leaf, texel, gain = leaf[order], texel[order], gain[order]
    total = np.cumsum(gain)
    first = np.r_[True, texel[1:] != texel[:-1]]
    before = (total - gain) - np.maximum.accumulate(np.where(first, total - gain, 0.0))
    pick[ids[leaf[before < need[texel]]]] = True
    return pick


def stopped_texels(leaves: Leaves, over: np.ndarray) -> dict[str, int]:
    """Texels over the tolerance (``over`` (H, W) bool) that a leaf stopped by a limit
    overlaps: {"depth": LIMIT leaves' texels, "budget": BUDGET leaves'}."""
    height, width = over.shape
    out = {}
    for name, flag in (("depth", LIMIT), ("budget", BUDGET)):
        hit = np.zeros(width * height, dtype=bool)
        stopped = leaves.take((leaves.flags & flag) != 0)
        for _, texel, _, _ in _overlaps(stopped, width, height):
            hit[texel] = True
        out[name] = int((hit.reshape(height, width) & over).sum())
    return out


# margin ---------------------------------------------------------------------------
_NEIGHBOURS = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0)]


def _shifted(a: np.ndarray, dy: int, dx: int, fill) -> np.ndarray:
    """a shifted so out[j, i] = a[j + dy, i + dx] (fill outside)."""
    out = np.full_like(a, fill)
    h, w = a.shape[:2]
    out[max(-dy, 0):h - max(dy, 0), max(-dx, 0):w - max(dx, 0)] = \
        a[max(dy, 0):h - max(-dy, 0), max(dx, 0):w - max(-dx, 0)]
    return out


def fill_margin(value: np.ndarray, covered: np.ndarray, margin: int):
    """Extend island texels outward by up to ``margin`` texels.

    Each round, every empty texel next to filled ones takes the mean of its
    filled 8-neighbours (extension from the nearest island texels). Returns
    (value with the margin filled, filled mask); texels farther out are 0. Only
    each round's frontier is gathered, so the cost follows the islands' outline,
    not the texture's area.
    """
    h, w = covered.shape
    out = np.where(covered[..., None], value, 0.0)
    filled = covered.copy()
    for _ in range(max(int(margin), 0)):
        near = np.zeros_like(filled)
        for dy, dx in _NEIGHBOURS:
            near |= _shifted(filled, dy, dx, False)
        ys, xs = np.nonzero(near & ~filled)
        if not len(ys):
            break
        acc = np.zeros((len(ys), out.shape[-1]))
        count = np.zeros(len(ys))
        for dy, dx in _NEIGHBOURS:
            y, x = ys + dy, xs + dx
            inside = (y >= 0) & (y < h) & (x >= 0) & (x < w)
            y, x = np.clip(y, 0, h - 1), np.clip(x, 0, w - 1)
            f = inside & filled[y, x]
            acc += np.where(f[:, None], out[y, x], 0.0)
            count += f
        out[ys, xs] = acc / count[:, None]
        filled[ys, xs] = True
    return out, filled


# Monte Carlo (not certified) -------------------------------------------------------
def stratified_offsets(samples: int, seed: int = 0) -> np.ndarray:
    """(k*k, 2) jittered offsets in [0, 1)^2, k = round(sqrt(samples)) >= 1."""
    k = max(1, int(round(np.sqrt(samples))))
    rng = np.random.default_rng(seed)
    j, i = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    cells = np.stack([i.ravel(), j.ravel()], axis=1).astype(np.float64)
    return (cells + rng.random(cells.shape)) / k


def mc_texels(sampler, width: int, height: int, samples: int = 16, chunk: int = 262144,
              seed: int = 0) -> Iterator[tuple[float, Texels | None, int]]:
    """Stratified point samples per texel; yields (fraction, Texels or None, points).

    The last item carries the Texels: value = mean of the samples on a face,
    coverage = share of samples on a face, lo/hi = sample min/max (NOT a
    certified bound).
    """
    offsets = stratified_offsets(samples, seed)
    per = len(offsets)
    n = width * height
    step = max(1, chunk // per)
    parts: list[np.ndarray] = []
    for start in range(0, n, step):  # a loop over chunks of texels
        t = np.arange(start, min(start + step, n))
        base = np.stack([t % width, t // width], axis=1).astype(np.float64)
        uv = (base[:, None, :] + offsets[None]) / np.array([width, height])
        vals = np.asarray(sampler.points(uv.reshape(-1, 2)), dtype=np.float64)
        parts.append(vals.reshape(len(t), per, -1))
        yield min(1.0, (start + step) / n), None, len(t) * per
    yield 1.0, _mc_reduce(np.concatenate(parts), width, height), 0


def _mc_reduce(vals: np.ndarray, width: int, height: int) -> Texels:
    on = ~np.isnan(vals).any(axis=2)
    coverage = on.mean(axis=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        value = np.nanmean(vals, axis=1)
        lo, hi = np.nanmin(vals, axis=1), np.nanmax(vals, axis=1)
    c = vals.shape[2]
    shape = (height, width, c)
    return Texels(value.reshape(shape), lo.reshape(shape), hi.reshape(shape),
                  coverage.reshape(height, width))
