"""Voronoi Texture, as Cycles 5.0 computes it (intern/cycles/kernel/svm/voronoi.h).

Fractal Voronoi (Blender ≥ 4.1) sums octaves like fBm noise: octave i is evaluated at
p · scale · lacunarityⁱ with weight roughnessⁱ (a fractional Detail blends one more octave
in by its fraction); Distance and Color are weighted sums (Normalize divides by the summed
weights and the largest possible distance), Position is lerped towards each octave's
point (divided by the octave's frequency) and finally divided by Scale. Distance to Edge
keeps a lerped running minimum instead; N-Sphere Radius is a single octave.

One octave: `_voronoi_kernel` (float32 point evaluation that mirrors the kernel, Blender
5.0's PCG cell hash from 2D up) and `_voronoi_bounds` (per region, per spanned lattice cell,
exact candidate-distance intervals joined; see there). The fractal sums run in the
arithmetic `ar` itself, so octaves combine with the arithmetic's own rules.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..registry import node
from ._voronoi_bounds import chunked_octave_bounds
from ._voronoi_kernel import (
    F32,
    Params,
    point_distance_to_edge,
    point_n_sphere_radius,
    point_octave,
    read_params,
)

# ------------------------------------------------------------------------------------------
# one octave in any arithmetic
# ------------------------------------------------------------------------------------------


def _octave(ar, coords, prm: Params, n_batch: int) -> dict[str, Any]:
    """One octave's outputs as forms: distance, color (3), position (n) or radius."""
    if ar.name == "point":
        x = np.stack([np.asarray(c, F32) for c in coords])
        if prm.feature == "DISTANCE_TO_EDGE":
            return {"distance": point_distance_to_edge(x, prm).astype(np.float64)}
        if prm.feature == "N_SPHERE_RADIUS":
            return {"radius": point_n_sphere_radius(x, prm).astype(np.float64)}
        d, c, p = point_octave(x, prm)
        return {"distance": d.astype(np.float64), "color": list(c.astype(np.float64)),
                "position": list(p.astype(np.float64))}
    bounds = [ar.bounds(c) for c in coords]
    lo = np.stack([np.broadcast_to(np.asarray(b[0], np.float64), (n_batch,)) for b in bounds])
    hi = np.stack([np.broadcast_to(np.asarray(b[1], np.float64), (n_batch,)) for b in bounds])
    res = chunked_octave_bounds(prm, lo, hi)
    out = {}
    for key, (blo, bhi) in res.items():
        if blo.ndim == 1:
            out[key] = ar.from_range(blo, bhi)
        else:
            out[key] = [ar.from_range(blo[i], bhi[i]) for i in range(len(blo))]
    return out


# ------------------------------------------------------------------------------------------
# fractal sums and the node
# ------------------------------------------------------------------------------------------


def octave_weights(prm: Params):
    """Per-octave weights (N,) of fractal Voronoi: roughnessⁱ for whole octaves, the
    fractional Detail times that for the last one (Cycles' lerp by the remainder), 0 after;
    with Detail 0 or Roughness 0 only octave 0, weight 1."""
    detail = np.where(prm.varying, 0, prm.detail)
    count = int(np.ceil(detail.max())) + 1 if detail.size else 1
    amp = np.ones_like(prm.detail)
    remainder = detail - np.floor(detail)
    out = []
    for i in range(count):
        full = i <= detail
        part = ~full & (i == np.ceil(detail))
        out.append(np.where(full, amp, np.where(part, remainder * amp, F32(0))))
        amp = amp * prm.roughness
    return out


def _scaled_coords(ar, inp, prm: Params):
    """(vector, w) · scale in the arithmetic, reduced to the node's dimensions; in point
    arithmetic rounded to float32 as the kernel computes them."""
    scale = inp["Scale"]
    vec = [inp["Vector"][i] for i in range(min(prm.n, 3))] if prm.n >= 2 else []
    raw = vec + ([inp["W"]] if prm.n in (1, 4) else [])
    if ar.name == "point":
        s32 = np.asarray(scale, F32)
        return [(np.asarray(c, F32) * s32).astype(np.float64) for c in raw]
    return [c * scale for c in raw]


def _octave_coords(ar, coords, factor: np.ndarray):
    if ar.name == "point":
        return [(np.asarray(c, F32) * factor).astype(np.float64) for c in coords]
    return [c * factor.astype(np.float64) for c in coords]


def _position4(n: int, pos):
    """voronoi_position: where an nD point lands in (x, y, z, w)."""
    if n == 1:
        return [None, None, None, pos[0]]
    return list(pos) + [None] * (4 - n)


def _non_finite_where(ar, mask: np.ndarray, x, ctx):
    """x, but NaN (point) or unbounded (ranges, the rows marked in ctx) where mask: a value
    Cycles computes as non-finite (its film writes 0 for it: values.cycles_finite)."""
    if not mask.any():
        return x
    n = mask.shape[0]
    if ar.name == "point":
        return np.where(mask, np.nan, x)
    ctx.mark_non_finite(mask)
    return ar.select(mask, ar.from_range(np.full(n, -np.inf), np.full(n, np.inf)), x)


def fractal_fx(ar, coords, prm: Params, n_batch: int, ctx):
    """fractal_voronoi_x_fx: weighted Distance and Color sums, Position lerped per octave."""
    dist, color, pos = ar.const(0.0, n_batch), [ar.const(0.0, n_batch)] * 3, [None] * 4
    total = np.zeros(n_batch)
    factor = np.ones(n_batch, F32)
    for w in octave_weights(prm):
        if w.any():
            out = _octave(ar, _octave_coords(ar, coords, factor), prm, n_batch)
            wf = w.astype(np.float64)
            dist = dist + out["distance"] * wf
            if "color" in prm.outputs:
                color = [c + o * wf for c, o in zip(color, out["color"], strict=True)]
            if "position" in prm.outputs:
                pos = _lerp_position(ar, pos, out["position"], prm.n, factor, w, ctx)
            total = total + wf
        factor = factor * prm.lacunarity
    if prm.normalize:
        dist = dist / (total * prm.max_distance().astype(np.float64))
        color = [c / total for c in color]
    return dist, color, pos


def _lerp_position(ar, pos: list, octave: list, n: int, factor: np.ndarray, w: np.ndarray,
                   ctx) -> list:
    """Position (x, y, z, w) lerped towards one octave's point over its frequency."""
    wf = w.astype(np.float64)
    # Lacunarity 0: an octave scale of 0, Position / 0 is not finite in Cycles
    lost = (factor == 0) & (w != 0)
    inv = 1.0 / np.where(lost, 1.0, factor.astype(np.float64))
    out = list(pos)
    for k, p in enumerate(_position4(n, octave)):
        if p is not None:
            prev = pos[k] if pos[k] is not None else ar.const(0.0, len(wf))
            out[k] = _non_finite_where(ar, lost, prev + (p * inv - prev) * wf, ctx)
    return out


def fractal_distance_to_edge(ar, coords, prm: Params, n_batch: int):
    """fractal_voronoi_distance_to_edge: a lerped running minimum of octave distances."""
    maxd = prm.max_distance().astype(np.float64)
    dist = ar.const(8.0, n_batch)
    total = maxd.copy()
    factor = np.ones(n_batch, F32)
    for w in octave_weights(prm):
        if w.any():
            out = _octave(ar, _octave_coords(ar, coords, factor), prm, n_batch)
            wf = w.astype(np.float64)
            with np.errstate(divide="ignore", invalid="ignore"):  # Lacunarity 0: as Cycles
                inv = 1.0 / factor.astype(np.float64)
                total = total + (maxd * inv - total) * wf
            dist = dist + (ar.min(dist, out["distance"] * inv) - dist) * wf
        factor = factor * prm.lacunarity
    if prm.normalize:
        dist = dist / total
    return dist


def _batch_size(ar, inp) -> int:
    for value in (inp["Scale"], *inp["Vector"], inp["W"]):
        if not isinstance(value, (int, float)):
            return int(np.shape(ar.bounds(value)[0])[0])
    return 1


@node("ShaderNodeTexVoronoi")
def voronoi_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Voronoi Texture: Distance, Color, Position, W (F1, F2, Smooth F1), Distance (Distance
    to Edge) or Radius (N-Sphere Radius); the other outputs are 0, as in Cycles, and so
    are Color and Position/W where nothing reads them (`Node.reads`)."""
    n_batch = _batch_size(ar, inp)
    reads = {"color": ("Color",), "position": ("Position", "W")}
    prm = read_params(ar, node.props, inp, n_batch, frozenset(
        key for key, outputs in reads.items() if any(map(node.reads, outputs))))
    coords = _scaled_coords(ar, inp, prm)
    zero = ar.const(0.0, n_batch)
    out = {"Distance": zero, "Color": (zero, zero, zero), "Position": (zero, zero, zero),
           "W": zero, "Radius": zero}
    if prm.feature == "DISTANCE_TO_EDGE":
        out["Distance"] = fractal_distance_to_edge(ar, coords, prm, n_batch)
    elif prm.feature == "N_SPHERE_RADIUS":
        out["Radius"] = _octave(ar, coords, prm, n_batch)["radius"]
    else:
        dist, color, pos = fractal_fx(ar, coords, prm, n_batch, ctx)
        scale = inp["Scale"]
        pos = [zero if p is None else ar.safe_divide(p, scale) for p in pos]
        out.update(Distance=dist, Color=tuple(color), Position=tuple(pos[:3]), W=pos[3])
    return out
