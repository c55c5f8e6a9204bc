"""Cycles 5.0's Voronoi kernel for one octave (intern/cycles/kernel/svm/voronoi.h), as a
float32 numpy point evaluation, plus the settings and cell hashes the bounds share.

Each lattice cell holds one feature point, cell + hash(cell) · randomness: lookup3 of the
float cell in 1D (hash.py), PCG of the integer cell from 2D up (_voronoi_hash.py; Blender
5.0 switched hashes). A sample looks only at the 3ⁿ cells around its own cell (5ⁿ for
Smooth F1), so the result is the best *candidate* of that limited search, not the true
nearest point. Loops run over the fixed neighbour offsets in Cycles' order (x fastest),
with strict `<` so ties keep the first candidate, exactly as the kernel.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _voronoi_hash as P
from . import hash as H
from ._constants import F32

DIMENSIONS = {"1D": 1, "2D": 2, "3D": 3, "4D": 4}


# ------------------------------------------------------------------------------------------
# parameters
# ------------------------------------------------------------------------------------------


@dataclass
class Params:
    """The kernel's VoronoiParams for a batch, after Cycles' clamps: (N,) float32 arrays."""

    n: int
    feature: str
    metric: str
    normalize: bool
    detail: np.ndarray
    roughness: np.ndarray
    lacunarity: np.ndarray
    smoothness: np.ndarray
    exponent: np.ndarray
    randomness: np.ndarray
    varying: np.ndarray  # range arithmetics: a setting is not constant over the region
    outputs: frozenset[str] = frozenset({"color", "position"})  # bounded beside the distance

    @property
    def smooth(self) -> np.ndarray:
        """Where Smooth F1 really smooths (Cycles falls back to F1 for smoothness 0)."""
        return (self.smoothness != 0.0) if self.feature == "SMOOTH_F1" else np.zeros_like(
            self.varying)

    def max_distance(self) -> np.ndarray:
        """Cycles' params.max_distance, the Normalize divisor of the distance."""
        half = F32(0.5) + F32(0.5) * self.randomness
        if self.feature == "DISTANCE_TO_EDGE":
            return half
        f2 = F32(2.0) if self.feature == "F2" else F32(1.0)
        if self.n == 1:
            return half * f2
        vec = np.broadcast_to(half, (self.n,) + half.shape)
        return metric_f32(vec, self.metric, self.exponent) * f2


def _setting(ar, value, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A scalar input as a float32 (N,) value plus a mask where it varies over a region."""
    if isinstance(value, (int, float)):
        return np.full(n, value, F32), np.zeros(n, bool)
    lo, hi = ar.bounds(value)
    lo = np.broadcast_to(np.asarray(lo, np.float64), (n,))
    hi = np.broadcast_to(np.asarray(hi, np.float64), (n,))
    return lo.astype(F32), ~(lo == hi)


def read_params(ar, props: dict[str, Any], inp: dict[str, Any], n_batch: int,
                outputs: frozenset[str] = Params.outputs) -> Params:
    """Read the node's settings and inputs, clamped the way svm_node_tex_voronoi does;
    `outputs`: which of "color" and "position" the range arithmetics bound."""
    vals, varying = {}, np.zeros(n_batch, bool)
    for key in ("Detail", "Roughness", "Lacunarity", "Smoothness", "Exponent", "Randomness"):
        vals[key], var = _setting(ar, inp[key], n_batch)
        varying |= var
    return Params(
        n=DIMENSIONS[props.get("voronoi_dimensions", "3D")],
        feature=props.get("feature", "F1"),
        metric=props.get("distance", "EUCLIDEAN"),
        normalize=bool(props.get("normalize", False)),
        detail=np.clip(vals["Detail"], F32(0), F32(15)),
        roughness=np.clip(vals["Roughness"], F32(0), F32(1)),
        lacunarity=vals["Lacunarity"],
        smoothness=np.clip(vals["Smoothness"] / F32(2), F32(0), F32(0.5)),
        exponent=vals["Exponent"],
        randomness=np.clip(vals["Randomness"], F32(0), F32(1)),
        varying=varying,
        outputs=outputs,
    )


# ------------------------------------------------------------------------------------------
# hashes and metrics (float32, as the kernel)
# ------------------------------------------------------------------------------------------


def offsets(n: int, reach: int) -> np.ndarray:
    """Neighbour cell offsets in Cycles' loop order (x fastest): (count, n) ints."""
    rng = range(-reach, reach + 1)
    return np.array([t[::-1] for t in itertools.product(rng, repeat=n)], dtype=np.int64)


def cell_jitter(n: int, cell: np.ndarray) -> np.ndarray:
    """hash(cell) ∈ [0, 1]ⁿ: the feature point's offset inside the cell before randomness
    (lookup3 of the float cell in 1D, PCG of the integer cell from 2D up, as Blender 5.0)."""
    if n == 1:
        return H.hash_float_to_float(cell[0])[None]
    fn = {2: P.hash_int2_to_float2, 3: P.hash_int3_to_float3, 4: P.hash_int4_to_float4}[n]
    return np.stack(fn(*cell))


def cell_color(n: int, cell: np.ndarray) -> np.ndarray:
    """The cell's Color output: a 3-component hash of the cell coordinates."""
    fn = {1: H.hash_float_to_float3, 2: P.hash_int2_to_float3, 3: P.hash_int3_to_float3,
          4: P.hash_int4_to_float3}[n]
    return np.stack(fn(*cell))


def metric_f32(d: np.ndarray, metric: str, exponent) -> np.ndarray:
    """voronoi_distance of difference vectors d (n, ...) in float32 (1D is |d| always)."""
    a = np.abs(d.astype(F32))
    if a.shape[0] == 1:
        return a[0]
    if metric == "MANHATTAN":
        return _fsum(a)
    if metric == "CHEBYCHEV":
        return a.max(axis=0)
    if metric == "MINKOWSKI":
        e = np.asarray(exponent, F32)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            return np.power(_fsum(np.power(a, e)), F32(1) / e)
    return np.sqrt(_fsum(a * a))


def _fsum(a: np.ndarray) -> np.ndarray:
    """Left-to-right float32 sum over the first axis (Cycles' reduce_add / dot order)."""
    out = a[0].copy()
    for k in range(1, a.shape[0]):
        out = out + a[k]
    return out


def smoothstep(x):
    t = np.clip(x, 0.0, 1.0)
    return (3 - 2 * t) * (t * t)

# ------------------------------------------------------------------------------------------
# point evaluation of one octave (float32 fast path)
# ------------------------------------------------------------------------------------------


def _point_f1(x, prm: Params):
    """F1: the closest candidate (first on ties), its distance, colour and position."""
    n = prm.n
    cell = np.floor(x)
    local = x - cell
    best = np.full(x.shape[1:], np.inf, F32)
    toff = np.zeros_like(x)
    tpos = np.zeros_like(x)
    for o in offsets(n, 1):
        o32 = o.astype(F32)[:, None]
        pp = o32 + cell_jitter(n, cell + o32) * prm.randomness
        d = metric_f32(pp - local, prm.metric, prm.exponent)
        win = d < best
        best = np.where(win, d, best)
        toff = np.where(win, o32, toff)
        tpos = np.where(win, pp, tpos)
    return best, cell_color(n, cell + toff), tpos + cell


def _point_f2(x, prm: Params):
    """F2: the second closest candidate's distance, colour and position."""
    n = prm.n
    cell = np.floor(x)
    local = x - cell
    d1 = np.full(x.shape[1:], np.inf, F32)
    d2 = d1.copy()
    off1, pos1 = np.zeros_like(x), np.zeros_like(x)
    off2, pos2 = np.zeros_like(x), np.zeros_like(x)
    for o in offsets(n, 1):
        o32 = o.astype(F32)[:, None]
        pp = o32 + cell_jitter(n, cell + o32) * prm.randomness
        d = metric_f32(pp - local, prm.metric, prm.exponent)
        first = d < d1
        second = ~first & (d < d2)
        d2 = np.where(first, d1, np.where(second, d, d2))
        off2 = np.where(first, off1, np.where(second, o32, off2))
        pos2 = np.where(first, pos1, np.where(second, pp, pos2))
        d1 = np.where(first, d, d1)
        off1 = np.where(first, o32, off1)
        pos1 = np.where(first, pp, pos1)
    return d2, cell_color(n, cell + off2), pos2 + cell


def _point_smooth_f1(x, prm: Params):
    """Smooth F1: a smooth minimum over the 5ⁿ candidates, blending colours and points."""
    n = prm.n
    cell = np.floor(x)
    local = x - cell
    s = prm.smoothness
    sd = np.zeros(x.shape[1:], F32)
    sc = np.zeros((3,) + x.shape[1:], F32)
    sp = np.zeros_like(x)
    for k, o in enumerate(offsets(n, 2)):
        o32 = o.astype(F32)[:, None]
        pp = o32 + cell_jitter(n, cell + o32) * prm.randomness
        d = metric_f32(pp - local, prm.metric, prm.exponent)
        with np.errstate(divide="ignore", invalid="ignore"):
            h = F32(1) if k == 0 else smoothstep(F32(0.5) + F32(0.5) * (sd - d) / s)
        corr = s * h * (F32(1) - h)
        sd = sd + h * (d - sd) - corr
        corr = corr / (F32(1) + F32(3) * s)
        sc = sc + h * (cell_color(n, cell + o32) - sc) - corr
        sp = sp + h * (pp - sp) - corr
    return sd, sc, sp + cell


def point_octave(x, prm: Params):
    """One octave of F1 / F2 / Smooth F1 at float32 coordinates x (n, N)."""
    if prm.feature == "F2":
        return _point_f2(x, prm)
    if prm.feature == "SMOOTH_F1":
        smooth = prm.smooth
        if smooth.all():
            return _point_smooth_f1(x, prm)
        a, b = _point_f1(x, prm), _point_smooth_f1(x, prm)
        return tuple(np.where(smooth, q, p) for p, q in zip(a, b, strict=True))
    return _point_f1(x, prm)


def point_distance_to_edge(x, prm: Params):
    """Distance from x to the nearest edge of its (candidate) Voronoi cell."""
    n = prm.n
    cell = np.floor(x)
    local = x - cell
    if n == 1:
        r = prm.randomness
        mid = cell_jitter(1, cell)[0] * r
        left = F32(-1) + cell_jitter(1, cell - F32(1))[0] * r
        right = F32(1) + cell_jitter(1, cell + F32(1))[0] * r
        dl = np.abs((mid + left) / F32(2) - local[0])
        dr = np.abs((mid + right) / F32(2) - local[0])
        return np.minimum(dl, dr)
    vecs = []
    best = np.full(x.shape[1:], np.inf, F32)
    closest = np.zeros_like(x)
    for o in offsets(n, 1):
        o32 = o.astype(F32)[:, None]
        v = o32 + cell_jitter(n, cell + o32) * prm.randomness - local
        vecs.append(v)
        dd = _fsum(v * v)
        win = dd < best
        best = np.where(win, dd, best)
        closest = np.where(win, v, closest)
    out = np.full(x.shape[1:], np.inf, F32)
    for v in vecs:
        perp = v - closest
        pp = _fsum(perp * perp)
        with np.errstate(divide="ignore", invalid="ignore"):
            e = _fsum((closest + v) / F32(2) * (perp / np.sqrt(pp)))
        out = np.where(pp > F32(1e-4), np.minimum(out, e), out)
    return out


def point_n_sphere_radius(x, prm: Params):
    """Half the distance from the closest point to its own nearest neighbouring point."""
    n = prm.n
    cell = np.floor(x)
    local = x - cell
    r = prm.randomness
    best = np.full(x.shape[1:], np.inf, F32)
    cpos = np.zeros_like(x)
    coff = np.zeros_like(x)
    for o in offsets(n, 1):
        o32 = o.astype(F32)[:, None]
        pp = o32 + cell_jitter(n, cell + o32) * r
        d = metric_f32(pp - local, "EUCLIDEAN", None)
        win = d < best
        best = np.where(win, d, best)
        cpos = np.where(win, pp, cpos)
        coff = np.where(win, o32, coff)
    best = np.full(x.shape[1:], np.inf, F32)
    for o in offsets(n, 1):
        if not o.any():
            continue
        off = o.astype(F32)[:, None] + coff
        pp = off + cell_jitter(n, cell + off) * r
        best = np.minimum(best, metric_f32(cpos - pp, "EUCLIDEAN", None))
    return best / F32(2)
