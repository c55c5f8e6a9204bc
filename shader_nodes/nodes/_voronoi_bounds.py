"""Guaranteed bounds of one Voronoi octave over boxes of octave coordinates.

Per region, the box (interval hull of the coordinates) spans a few lattice cells. Within
each spanned cell C the kernel's candidates are the fixed points of C + offsets (3ⁿ, or 5ⁿ
for Smooth F1): per-cell constants, so every candidate's distance over the part of the box
inside C is an exact interval (distance from a box to a point, separable per axis). Then

* F1 / F2 are the first / second order statistics of those intervals (both are monotone in
  every candidate distance), Color and Position the hull over the candidates that can win;
* Smooth F1 runs the kernel's smooth-min recurrence in interval arithmetic; the step is
  monotone non-decreasing in both distances, so its bounds are the step of the bounds;
* Distance to Edge (≥ 2D) is, for a fixed closest point c, the minimum over the other
  candidates of dot(mid − x, n̂), affine in x and bounded exactly over the box; the result
  joins every c that can be closest;
* N-Sphere Radius is a per-cell constant of whichever point is closest.

The bounds over the spanned cells are joined. The spanned cells are handled together as an
extra batch axis (sub-cell × region), so loops only run over the fixed candidate offsets.
Regions spanning more than MAX_SPAN cells per axis (or with settings varying over the
region) get bounds valid for any position in any cell, from the same recurrences applied to
the candidates' ranges over all hash values.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ._constants import F32
from ._voronoi_kernel import Params, cell_color, cell_jitter, offsets, smoothstep

# cells a region may span per axis before the bounds fall back to cell-independent ones
MAX_SPAN = {1: 8, 2: 4, 3: 3, 4: 3}
# float64 elements a chunk of the batch may hold in its largest temporary
_BUDGET = 1 << 22
# slack covering Cycles' float32 rounding of coordinates (boxes) and of distances
_BOX_REL, _BOX_ABS = 2e-6, 1e-6
_EPS_REL, _EPS_ABS = 4e-6, 2e-6
# per-step slack of the smooth-min recurrence where a step can change the value
_STEP_REL = 6e-7

Bounds = tuple[np.ndarray, np.ndarray]


def pad(lo, hi, rel: float = _EPS_REL, ab: float = _EPS_ABS) -> Bounds:
    """Widen [lo, hi] outward by a float32-rounding slack."""
    return lo - (rel * np.abs(lo) + ab), hi + (rel * np.abs(hi) + ab)


# ------------------------------------------------------------------------------------------
# distances from boxes to (ranges of) points
# ------------------------------------------------------------------------------------------


def gap_range(a, b, plo, phi) -> Bounds:
    """Range of |x − p| for x ∈ [a, b], p ∈ [plo, phi], elementwise."""
    near = np.maximum(np.maximum(plo - b, a - phi), 0.0)
    far = np.maximum(np.abs(b - plo), np.abs(phi - a))
    return near, far


def metric_of_gaps(g: np.ndarray, metric: str, exponent) -> np.ndarray:
    """The node's metric of per-axis gaps g (n, ...), float64; monotone in every gap."""
    if g.shape[0] == 1:
        return g[0]
    if metric == "MANHATTAN":
        return g.sum(axis=0)
    if metric == "CHEBYCHEV":
        return g.max(axis=0)
    if metric == "MINKOWSKI":
        e = np.asarray(exponent, np.float64)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            return np.power(np.power(g, e).sum(axis=0), 1.0 / e)
    return np.sqrt((g * g).sum(axis=0))


def distance_range(a, b, plo, phi, metric: str, exponent) -> Bounds:
    """Interval of the metric distance between x ∈ [a, b] and p ∈ [plo, phi] (n, B)."""
    near, far = gap_range(a, b, plo, phi)
    return pad(metric_of_gaps(near, metric, exponent), metric_of_gaps(far, metric, exponent))


# ------------------------------------------------------------------------------------------
# candidate sets
# ------------------------------------------------------------------------------------------


@dataclass
class Candidates:
    """The kernel's candidates for a flat batch of B boxes, in the kernel's loop order.

    `a`, `b` are the boxes relative to their cell (n, B). `point(k)` / `color(k)` give
    candidate k's point relative to the box's cell (lo, hi: (n, B)) and colour (lo, hi:
    (3, B)), gathered from the window on demand (`win`, `idx`: (S, m) window indices per
    sub-cell); without a window, any hash value (a point anywhere in o + [0, r]ⁿ, any
    colour in [0, 1]).
    """

    a: np.ndarray
    b: np.ndarray
    offs: np.ndarray                  # (m, n) offsets from the box's cell
    randomness: np.ndarray            # (B,)
    win: Window | None = None
    idx: np.ndarray | None = None

    @property
    def m(self) -> int:
        return len(self.offs)

    def _gather(self, table: np.ndarray, k: int) -> np.ndarray:
        g = table[self.idx[:, k]]                                   # (S, c, N)
        return g.transpose(1, 0, 2).reshape(g.shape[1], -1)

    def point(self, k: int) -> Bounds:
        o = self.offs[k].astype(np.float64)[:, None]
        if self.win is None:
            return o + 0.0 * self.randomness, o + self.randomness
        p = o + self._gather(self.win.jitter, k)
        return p, p

    def color(self, k: int) -> Bounds:
        if self.win is None:
            return np.zeros((3,) + self.a.shape[1:]), np.ones((3,) + self.a.shape[1:])
        c = self._gather(self.win.colors, k)
        return c, c

    def output(self, key: str, k: int) -> Bounds:
        """Candidate k's "color" or "position" (its point)."""
        return self.color(k) if key == "color" else self.point(k)

    def distances(self, metric: str, exponent) -> Bounds:
        """(m, B) intervals of every candidate's distance over its box."""
        out = [distance_range(self.a, self.b, *self.point(k), metric, exponent)
               for k in range(self.m)]
        return np.stack([o[0] for o in out]), np.stack([o[1] for o in out])


def hull_where(get, m: int, possible: np.ndarray) -> Bounds:
    """Hull of get(k) = (lo, hi) over the candidates k where possible[k] (B,)."""
    lo = hi = None
    for k in range(m):
        vlo, vhi = get(k)
        sel = possible[k]
        vlo = np.where(sel, vlo, np.inf)
        vhi = np.where(sel, vhi, -np.inf)
        lo = vlo if lo is None else np.minimum(lo, vlo)
        hi = vhi if hi is None else np.maximum(hi, vhi)
    return lo, hi


def _eps(x):
    return _EPS_REL * np.abs(x) + _EPS_ABS


# ------------------------------------------------------------------------------------------
# features over candidate sets
# ------------------------------------------------------------------------------------------


def bound_f1(c: Candidates, prm: Params, exponent) -> dict[str, Bounds]:
    """F1: [min of lower bounds, min of upper bounds]; colour/position of possible winners."""
    dlo, dhi = c.distances(prm.metric, exponent)
    top = dhi.min(axis=0)
    possible = dlo <= top + _eps(top)
    return {"distance": (dlo.min(axis=0), top), **_winners(c, prm, possible)}


def _winners(c: Candidates, prm: Params, possible: np.ndarray) -> dict[str, Bounds]:
    """Hulls of the colour and position (those in prm.outputs) of the possible winners."""
    return {key: hull_where(lambda k, key=key: c.output(key, k), c.m, possible)
            for key in sorted(prm.outputs)}


def bound_f2(c: Candidates, prm: Params, exponent) -> dict[str, Bounds]:
    """F2: second order statistics. Candidate k can be second if at most one other is surely
    closer (dlo_k ≤ second-smallest dhi of the others) and some other can be at least as
    close (smallest dlo of the others ≤ dhi_k)."""
    dlo, dhi = c.distances(prm.metric, exponent)
    k = np.arange(c.m)[:, None]
    order = np.argsort(dhi, axis=0, kind="stable")
    s = np.take_along_axis(dhi, order[:3], axis=0)
    second_other = np.where((k == order[0]) | (k == order[1]), s[2], s[1])
    lorder = np.argsort(dlo, axis=0, kind="stable")
    ls = np.take_along_axis(dlo, lorder[:2], axis=0)
    first_other = np.where(k == lorder[0], ls[1], ls[0])
    possible = (dlo <= second_other + _eps(second_other)) & (first_other <= dhi + _eps(dhi))
    return {"distance": (np.partition(dlo, 1, axis=0)[1], s[1]), **_winners(c, prm, possible)}


def smin_step(a, b, s):
    """The kernel's smooth-min step mix(a, b, h) − s·h·(1 − h), h = smoothstep(½ + ½(a − b)/s);
    monotone non-decreasing in a and in b, and never above min(a, b)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        h = smoothstep(0.5 + 0.5 * (a - b) / s)
    return a + h * (b - a) - s * h * (1.0 - h)


def blend_range(c: Bounds, ck: Bounds, h: Bounds, q) -> Bounds:
    """Range of c + h (ck − c) − q h (1 − h) over c, ck, h intervals (h ⊂ [0, 1], q ≥ 0):
    increasing in c and ck; convex in h, so the minimum may sit at the clipped vertex."""
    (clo, chi), (klo, khi), (hlo, hhi) = c, ck, h
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.clip(np.where(q > 0, (clo + q - klo) / (2 * q), hlo), hlo, hhi)
    lo = np.full(np.broadcast(clo, hlo).shape, np.inf)
    hi = -lo
    for hh in (hlo, hhi, vertex):
        lo = np.minimum(lo, clo + hh * (klo - clo) - q * hh * (1.0 - hh))
    for hh in (hlo, hhi):
        hi = np.maximum(hi, chi + hh * (khi - chi) - q * hh * (1.0 - hh))
    return lo, hi


def _step_pad(x: Bounds, active) -> Bounds:
    slack = np.where(active, _STEP_REL * (1.0 + np.maximum(np.abs(x[0]), np.abs(x[1]))), 0.0)
    return x[0] - slack, x[1] + slack


def bound_smooth(c: Candidates, prm: Params, exponent) -> dict[str, Bounds]:
    """Smooth F1: the kernel's recurrence over the 5ⁿ candidates in interval arithmetic."""
    s = prm.smoothness.astype(np.float64)
    q = s / (1.0 + 3.0 * s)
    d = distance_range(c.a, c.b, *c.point(0), prm.metric, exponent)
    blended = {key: c.output(key, 0) for key in prm.outputs}
    for k in range(1, c.m):
        dk = distance_range(c.a, c.b, *c.point(k), prm.metric, exponent)
        with np.errstate(divide="ignore", invalid="ignore"):
            hlo = smoothstep(0.5 + 0.5 * (d[0] - dk[1]) / s)
            hhi = smoothstep(0.5 + 0.5 * (d[1] - dk[0]) / s)
        active = hhi > 0
        h = (np.clip(hlo - 1e-6, 0.0, 1.0), np.where(active, np.clip(hhi + 1e-6, 0, 1), 0.0))
        d = _step_pad((smin_step(d[0], dk[0], s), smin_step(d[1], dk[1], s)), active)
        for key, x in blended.items():
            blended[key] = _step_pad(blend_range(x, c.output(key, k), h, q), active)
    return {"distance": d, **blended}


def bound_edge(c: Candidates) -> Bounds:
    """Distance to Edge (≥ 2D): for each possibly-closest c, min over the other candidates p
    (|p − c|² > 1e-4, as the kernel) of the exact range of dot(mid − x, n̂) over the box.
    Only the few possibly-closest candidates of each box are visited (slots of `first`)."""
    pts = np.stack([c.point(k)[0] for k in range(c.m)])          # (m, n, B)
    near, far = gap_range(c.a[None], c.b[None], pts, pts)
    d2lo, d2hi = pad((near * near).sum(axis=1), (far * far).sum(axis=1))
    possible = d2lo <= d2hi.min(axis=0)                          # (m, B)
    order = np.argsort(~possible, axis=0, kind="stable")        # possible ones first
    lo = np.full(c.a.shape[1:], np.inf)
    hi = np.full(c.a.shape[1:], -np.inf)
    cols = np.arange(pts.shape[2])
    for slot in range(int(possible.sum(axis=0).max())):
        k = order[slot]
        use = possible[k, cols]
        ck = pts[k, :, cols].T                                   # (n, B)
        diff = pts - ck
        sep = (diff * diff).sum(axis=1)                          # (m, B)
        with np.errstate(divide="ignore", invalid="ignore"):
            unit = diff / np.sqrt(sep)[:, None]
        base = (0.5 * (pts + ck) * unit).sum(axis=1)
        x_lo = np.minimum(unit * c.a, unit * c.b).sum(axis=1)
        x_hi = np.maximum(unit * c.a, unit * c.b).sum(axis=1)
        vlo, vhi = pad(base - x_hi, base - x_lo, 1e-5, 1e-5)
        lo_k = np.where(sep > 1e-4 * (1 - 1e-3), vlo, np.inf).min(axis=0)
        hi_k = np.where(sep > 1e-4 * (1 + 1e-3), vhi, np.inf).min(axis=0)
        lo = np.where(use, np.minimum(lo, lo_k), lo)
        hi = np.where(use, np.maximum(hi, hi_k), hi)
    return np.maximum(lo, -1e-5), hi


def bound_edge_1d(c: Candidates) -> Bounds:
    """1D Distance to Edge: the nearer of the midpoints between the cell's own point and its
    left and right neighbours' points (candidates 0, 1, 2 are offsets −1, 0, +1)."""
    left, own, right = (c.point(k)[0][0] for k in range(3))
    out = [pad(*gap_range(c.a[0], c.b[0], m, m)) for m in ((own + left) / 2, (own + right) / 2)]
    return np.minimum(out[0][0], out[1][0]), np.minimum(out[0][1], out[1][1])


def bound_radius(c: Candidates, radii: np.ndarray) -> Bounds:
    """N-Sphere Radius: the hull of the constant radii (m, B) of the possibly-closest points."""
    dlo, dhi = c.distances("EUCLIDEAN", None)
    possible = dlo <= dhi.min(axis=0)
    return pad(np.where(possible, radii, np.inf).min(axis=0),
               np.where(possible, radii, -np.inf).max(axis=0))


# ------------------------------------------------------------------------------------------
# the lattice window around a batch of boxes
# ------------------------------------------------------------------------------------------


@dataclass
class Window:
    """Every cell a search from a spanned cell can reach: c0 + rel, rel_i ∈ [−reach,
    cap_i − 1 + reach] (cap_i: the most cells any box of the batch spans along axis i)."""

    c0: np.ndarray       # (n, N) float32, the lowest spanned cell
    cap: np.ndarray      # (n,) spanned cells handled per axis
    reach: int
    jitter: np.ndarray   # (W, n, N) hash(cell) · randomness, float64 of the float32 product
    colors: np.ndarray | None

    def index(self, rel: np.ndarray) -> np.ndarray:
        """Window index of cells at offsets rel (..., n) from c0 (x fastest)."""
        size = self.cap + 2 * self.reach
        weights = np.concatenate([[1], np.cumprod(size)[:-1]])
        return ((np.asarray(rel) + self.reach) * weights).sum(axis=-1)


def rel_grid(lo, hi) -> np.ndarray:
    """All integer offsets with lo_i ≤ rel_i ≤ hi_i, x fastest: (count, n)."""
    axes = [range(int(a), int(b) + 1) for a, b in zip(lo, hi, strict=True)]
    return np.array([t[::-1] for t in itertools.product(*axes[::-1])])


def make_window(prm: Params, c0: np.ndarray, cap: np.ndarray, reach: int,
                colors: bool) -> Window:
    """Hash every window cell for the batch at once."""
    n = prm.n
    rels = rel_grid(-reach + 0 * cap, cap - 1 + reach)               # (W, n)
    cells = c0[:, None, :] + rels.T.astype(F32)[:, :, None]           # (n, W, N)
    jit = (cell_jitter(n, cells) * prm.randomness).astype(np.float64)  # (n, W, N)
    cols = cell_color(n, cells).astype(np.float64).transpose(1, 0, 2) if colors else None
    return Window(c0, cap, reach, jit.transpose(1, 0, 2), cols)


def cell_radii(win: Window, n: int) -> np.ndarray:
    """N-Sphere radius of every window cell whose whole neighbourhood is in the window (W, N):
    half the distance from its point to the nearest point of its 3ⁿ − 1 neighbours."""
    inner = rel_grid(-win.reach + 1 + 0 * win.cap, win.cap - 2 + win.reach)
    idx = win.index(inner)
    base = win.jitter[idx] + inner[:, :, None]
    best = np.full((len(idx),) + win.jitter.shape[2:], np.inf)
    for o in offsets(n, 1):
        if not o.any():
            continue
        nb = win.jitter[win.index(inner + o)] + (inner + o)[:, :, None]
        diff = nb - base
        best = np.minimum(best, np.sqrt((diff * diff).sum(axis=1)))
    radii = np.full(win.jitter.shape[:1] + win.jitter.shape[2:], np.nan)
    radii[idx] = best / 2
    return radii


# ------------------------------------------------------------------------------------------
# one octave over a batch of boxes
# ------------------------------------------------------------------------------------------


def reach_of(prm: Params) -> int:
    smooth = prm.feature == "SMOOTH_F1" and bool(prm.smooth.any())
    return 2 if smooth or prm.feature == "N_SPHERE_RADIUS" else 1


def _lattice(prm: Params, lo, hi):
    """Padded boxes, the regions the lattice search covers, the span cap and lowest cells."""
    lo, hi = pad(lo, hi, _BOX_REL, _BOX_ABS)
    finite = np.isfinite(lo).all(axis=0) & np.isfinite(hi).all(axis=0)
    lo, hi = np.where(finite, lo, 0.0), np.where(finite, hi, 0.0)
    span = np.floor(hi) - np.floor(lo) + 1
    ok = finite & ~prm.varying & (span.max(axis=0) <= MAX_SPAN[prm.n])
    widest = span[:, ok].max(axis=1) if ok.any() else np.ones(prm.n)
    cap = np.clip(widest, 1, MAX_SPAN[prm.n]).astype(np.int64)
    lo, hi = np.where(ok, lo, 0.0), np.where(ok, hi, 0.0)
    return lo, hi, ok, cap, span


def _flat_params(prm: Params, reps: int) -> Params:
    """The settings repeated for a (sub-cell × region) flat batch."""
    fields = {k: (np.tile(v, reps) if isinstance(v, np.ndarray) else v)
              for k, v in vars(prm).items()}
    return Params(**fields)


def _feature_bounds(prm: Params, c: Candidates, radii=None) -> dict[str, Bounds]:
    exponent = prm.exponent.astype(np.float64)
    feature = prm.feature
    if feature == "DISTANCE_TO_EDGE":
        return {"distance": bound_edge_1d(c) if prm.n == 1 else bound_edge(c)}
    if feature == "N_SPHERE_RADIUS":
        return {"radius": bound_radius(c, radii)}
    if feature == "F2":
        return bound_f2(c, prm, exponent)
    return bound_f1(c, prm, exponent)


def octave_bounds(prm: Params, lo: np.ndarray, hi: np.ndarray) -> dict[str, Bounds]:
    """Bounds of one octave's outputs over boxes lo, hi (n, N) of octave coordinates.

    Keys: "distance", "color" (3, N), "position" (n, N) absolute, "radius"."""
    n, n_batch = prm.n, lo.shape[1]
    blo, bhi, ok, cap, span = _lattice(prm, lo, hi)
    reach = reach_of(prm)
    c0 = np.floor(blo).astype(F32)
    win = make_window(prm, c0, cap, reach, prm.feature in ("F1", "F2", "SMOOTH_F1"))
    subs = rel_grid(0 * cap, cap - 1)                                 # (S, n)
    cells = c0[None].astype(np.float64) + subs[:, :, None]            # (S, n, N)
    valid = (subs[:, :, None] < span[None]).all(axis=1) & ok[None]    # (S, N)
    a = np.maximum(blo[None], cells) - cells
    b = np.minimum(bhi[None], cells + 1.0) - cells
    flat = _flat_params(prm, len(subs))

    def candidates(r: int) -> Candidates:
        offs = offsets(n, r)
        return Candidates(_flatten(a.transpose(1, 0, 2)), _flatten(b.transpose(1, 0, 2)),
                          offs, flat.randomness.astype(np.float64), win,
                          win.index(subs[:, None, :] + offs[None]))

    if prm.feature == "N_SPHERE_RADIUS":
        radii = cell_radii(win, n)
        idx = win.index(subs[:, None, :] + offsets(n, 1)[None])
        res = _feature_bounds(flat, candidates(1), _flatten(radii[idx].transpose(1, 0, 2)))
    elif prm.feature == "SMOOTH_F1":
        res = _smooth_or_f1(flat, candidates)
    else:
        res = _feature_bounds(flat, candidates(1))
    if "position" in res:
        shift = _flatten(np.broadcast_to(subs.T[:, :, None], (n, len(subs), n_batch)))
        res["position"] = tuple(p + shift for p in res["position"])
    res = {key: _join_subcells(v, len(subs), n_batch, valid) for key, v in res.items()}
    if "position" in res:
        res["position"] = tuple(p + c0.astype(np.float64) for p in res["position"])
    _fill_fallback(prm, lo, hi, ~ok, res)
    return res


def _smooth_or_f1(flat: Params, candidates) -> dict[str, Bounds]:
    """Smooth F1 where smoothness > 0, plain F1 where the kernel falls back to it."""
    smooth = flat.smooth
    exponent = flat.exponent.astype(np.float64)
    if smooth.all():
        return bound_smooth(candidates(2), flat, exponent)
    f1 = bound_f1(candidates(1), flat, exponent)
    if not smooth.any():
        return f1
    sm = bound_smooth(candidates(2), flat, exponent)
    return {k: (np.where(smooth, sm[k][0], f1[k][0]), np.where(smooth, sm[k][1], f1[k][1]))
            for k in f1}


def _flatten(x: np.ndarray) -> np.ndarray:
    """Merge the last two axes (sub-cell, region) into one flat batch axis."""
    return x.reshape(x.shape[:-2] + (-1,))


def _join_subcells(v: Bounds, n_sub: int, n_batch: int, valid: np.ndarray) -> Bounds:
    """Hull over the spanned sub-cells (flat S·N → N), ignoring cells a box does not span."""
    lo = v[0].reshape(v[0].shape[:-1] + (n_sub, n_batch))
    hi = v[1].reshape(v[1].shape[:-1] + (n_sub, n_batch))
    return (np.where(valid, lo, np.inf).min(axis=-2), np.where(valid, hi, -np.inf).max(axis=-2))


# ------------------------------------------------------------------------------------------
# cell-independent bounds for regions the lattice search does not cover
# ------------------------------------------------------------------------------------------


def _any_cell(prm: Params, reach: int) -> Candidates:
    """Candidates for a position anywhere in any cell, with any hash values."""
    zeros = np.zeros((prm.n,) + prm.randomness.shape)
    return Candidates(zeros, zeros + 1.0, offsets(prm.n, reach),
                      prm.randomness.astype(np.float64))


def _cell_free_bounds(prm: Params) -> dict[str, Bounds]:
    """Bounds valid at every position: position relative to the position's own cell."""
    n, r = prm.n, prm.randomness.astype(np.float64)
    if prm.feature == "DISTANCE_TO_EDGE":
        return {"distance": (np.full(r.shape, -1e-5),
                             np.full(r.shape, (np.sqrt(n) + np.sqrt(n + 3)) / 2 + 1e-5))}
    if prm.feature == "N_SPHERE_RADIUS":
        far = np.sqrt((1 + r) ** 2 + (n - 1) * r * r) / 2
        return {"radius": pad(np.maximum(1 - r, 0) / 2, far)}
    if prm.feature == "SMOOTH_F1":
        return _smooth_or_f1(prm, lambda reach: _any_cell(prm, reach))
    return _feature_bounds(prm, _any_cell(prm, 1))


def _fill_fallback(prm: Params, lo, hi, where: np.ndarray, res: dict) -> None:
    """Replace the bounds of `where` regions by cell-independent ones (in place)."""
    if not where.any():
        return
    free = _cell_free_bounds(prm)
    with np.errstate(invalid="ignore"):
        plo, phi = pad(lo, hi, _BOX_REL, _BOX_ABS)
        cell_lo, cell_hi = np.floor(plo), np.floor(phi)
    if "position" in free:
        plo, phi = free["position"]
        free["position"] = (cell_lo + plo, cell_hi + phi)
    for key, (flo, fhi) in free.items():
        rlo, rhi = res[key]
        flo = np.where(prm.varying, -np.inf, np.nan_to_num(flo, nan=-np.inf))
        fhi = np.where(prm.varying, np.inf, np.nan_to_num(fhi, nan=np.inf))
        res[key] = (np.where(where, flo, rlo), np.where(where, fhi, rhi))


# ------------------------------------------------------------------------------------------
# chunking
# ------------------------------------------------------------------------------------------


def _cost(prm: Params) -> int:
    """Largest temporary per region, in float64 elements (window, or candidate tables)."""
    n = prm.n
    reach = reach_of(prm)
    window = (MAX_SPAN[n] + 2 * reach) ** n * (n + 3)
    m = 3 ** n
    per_sub = m * n * 4 if prm.feature == "DISTANCE_TO_EDGE" else m * 4 + (n + 3) * 8
    return max(window, MAX_SPAN[n] ** n * per_sub)


def chunked_octave_bounds(prm: Params, lo: np.ndarray, hi: np.ndarray) -> dict[str, Bounds]:
    """octave_bounds over the batch in chunks that keep temporaries within the budget."""
    n_batch = lo.shape[1]
    step = max(16, _BUDGET // _cost(prm))
    if n_batch <= step:
        return octave_bounds(prm, lo, hi)
    parts = []
    for start in range(0, n_batch, step):
        sl = slice(start, start + step)
        sub = Params(**{k: (v[sl] if isinstance(v, np.ndarray) else v)
                        for k, v in vars(prm).items()})
        parts.append(octave_bounds(sub, lo[:, sl], hi[:, sl]))
    return {k: tuple(np.concatenate([p[k][i] for p in parts], axis=-1) for i in (0, 1))
            for k in parts[0]}
