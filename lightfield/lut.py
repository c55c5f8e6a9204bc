"""Cycles' lookup tables read in any arithmetic.

`read(table, coords)` is Cycles' `lookup_table_read` / `_2D` / `_3D` at points: each
coordinate saturated, scaled by (size − 1), multilinear between the two nearest nodes.
`table` is laid out as Cycles stores it (the first coordinate varies fastest), so a 3D
table is indexed [z, y, x] and read with coords (x, y, z).

`enclose(ar, table, values)` gives a rigorous enclosure over the input ranges: the secant
of the read across the box along each axis (the gradient part of an affine form, keeping
correlation with the inputs) plus the exact range of the remainder read − Σ slope·x. The
read is multilinear inside each cell cut by the grid planes (and constant beyond 0 and
1), so its extremes over a box lie on the vertices of the box cut by those planes; those
vertices are all evaluated, so no extreme is missed.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def read(table: np.ndarray, coords: list) -> np.ndarray:
    """Multilinear read of `table` at `coords` (one array per table axis, broadcast)."""
    d = table.ndim
    sizes = [table.shape[d - 1 - k] for k in range(d)]
    scaled = [np.clip(np.asarray(v, dtype=np.float64), 0.0, 1.0) * (s - 1)
              for v, s in zip(coords, sizes, strict=True)]
    scaled = np.broadcast_arrays(*scaled)
    idx = [np.minimum(np.floor(c).astype(np.int64), s - 1) for c, s in zip(scaled, sizes,
                                                                           strict=True)]
    nxt = [np.minimum(i + 1, s - 1) for i, s in zip(idx, sizes, strict=True)]
    frac = [c - i for c, i in zip(scaled, idx, strict=True)]
    out = np.zeros(scaled[0].shape, dtype=np.float64)
    for corner in range(1 << d):
        w = 1.0
        key = []
        for k in range(d):
            up = (corner >> k) & 1
            key.append(nxt[k] if up else idx[k])
            w = w * (frac[k] if up else 1.0 - frac[k])
        out = out + w * table[tuple(reversed(key))]
    return out


def _candidates(lo: np.ndarray, hi: np.ndarray, size: int) -> np.ndarray:
    """(N, 2 + m) coordinates per region: its ends and the grid planes k/(size−1) inside,
    m the most planes any region holds (the rest repeat an end: harmless)."""
    k0 = np.ceil(np.clip(lo, 0.0, 1.0) * (size - 1) - 1e-12)
    k1 = np.floor(np.clip(hi, 0.0, 1.0) * (size - 1) + 1e-12)
    m = int(np.clip(k1 - k0 + 1, 0, size).max()) if lo.size else 0
    planes = np.clip((k0[:, None] + np.arange(m)[None, :]) / (size - 1), lo[:, None],
                     hi[:, None])
    return np.concatenate([lo[:, None], hi[:, None], planes], axis=1)


def _ranges(ar: Any, values: list) -> tuple[list, list, np.ndarray, int]:
    bounds = [tuple(np.asarray(b, dtype=np.float64) for b in ar.bounds(v)) for v in values]
    n = max(np.size(lo) for lo, _ in bounds)
    los = [np.broadcast_to(lo, (n,)).copy() for lo, _ in bounds]
    his = [np.broadcast_to(hi, (n,)).copy() for _, hi in bounds]
    bad = ~np.all([np.isfinite(a) & np.isfinite(b) for a, b in zip(los, his, strict=True)],
                  axis=0)
    for a, b in zip(los, his, strict=True):
        a[bad], b[bad] = 0.0, 1.0
    return los, his, bad, n


def enclose(ar: Any, table: np.ndarray, values: list) -> Any:
    """The read of `table` at `values` in arithmetic `ar` (exact at points, else a
    rigorous enclosure as an affine form in the inputs)."""
    if ar.name == "point":
        return read(table, values)
    d = table.ndim
    sizes = [table.shape[d - 1 - k] for k in range(d)]
    los, his, bad, n = _ranges(ar, values)
    mid = [0.5 * (a + b) for a, b in zip(los, his, strict=True)]
    width = [b - a for a, b in zip(los, his, strict=True)]
    wide = [w > 0 for w in width]
    slopes = []
    for k in range(d):
        a, b = list(mid), list(mid)
        a[k], b[k] = los[k], his[k]
        diff = read(table, b) - read(table, a)
        slopes.append(np.where(wide[k], diff / np.where(wide[k], width[k], 1.0), 0.0))
    cand = [_candidates(a, b, s) if np.any(w) else a[:, None]
            for w, a, b, s in zip(wide, los, his, sizes, strict=True)]
    grids = []
    for k, c in enumerate(cand):
        shape = [n] + [1] * d
        shape[1 + k] = c.shape[1]
        grids.append(c.reshape(shape))
    vals = read(table, grids)
    lin = sum(s.reshape([n] + [1] * d) * g for s, g in zip(slopes, grids, strict=True))
    rem = (vals - lin).reshape(n, -1)
    rmin, rmax = rem.min(axis=1), rem.max(axis=1)
    slack = 1e-6 + 1e-7 * (np.abs(rmin) + np.abs(rmax))
    tmin, tmax = float(table.min()), float(table.max())
    c0 = np.where(bad, 0.5 * (tmin + tmax), 0.5 * (rmin + rmax))
    radius = np.where(bad, 0.5 * (tmax - tmin), 0.5 * (rmax - rmin)) + slack
    terms = [(np.where(bad, 0.0, s), v) for s, v, w in zip(slopes, values, wide, strict=True)
             if np.any(w & ~bad)]
    return ar.linear(c0, terms, radius)
