"""Gabor Texture (Cycles kernel/svm/gabor.h, Blender 4.3+), 2D and 3D.

The noise is a sum of windowed Gabor kernels ("impulses"): every lattice cell holds 8, each
with a hashed centre in the cell, a hashed ±1 weight and (unless Anisotropy is 1) a hashed
turn of the orientation. A kernel is the phasor exp(-π d²) · (½ + ½ cos π d²) · e^{i·angle}
with angle = 2π · frequency · (offset · direction), and vanishes from d² = 1 on, so only the
impulses of the 3ⁿ cells around a point count. Value is the imaginary part, Phase its
argument and Intensity its modulus, all over 6 × Cycles' standard deviation.

Points follow the kernel in float32 (lookup3 hashes of the float cell and impulse index).
Ranges: per region, the impulses whose centre may lie within unit distance of the region's
box are gathered (a loop over the fixed candidate cells and the 8 impulses, vectorised over
the batch), and each one's phasor goes through the arithmetic `ar` in absolute coordinates,
so affine forms keep the correlation between neighbouring kernels; a margin covers the
kernel's float32 cell-local offsets. Regions spanning more than MAX_SPAN cells per axis get
the proven global range |phasor| ≤ 8 · 3ⁿ (no more impulses can be within unit distance).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from ..registry import node
from . import hash as H
from ._constants import F32, PI_F

IMPULSES = 8
MAX_SPAN = 4  # cells per axis a region may span before it gets the global range
_TWO_PI_F = F32(2.0) * PI_F
_STD = {2: np.sqrt(F32(IMPULSES) * F32(0.5) * F32(0.25)),
        3: np.sqrt(F32(IMPULSES) * F32(0.5) * (F32(1.0) / (F32(4.0) * F32(np.sqrt(2.0)))))}
NORMALIZATION = {d: float(F32(6.0) * F32(s)) for d, s in _STD.items()}
OFFSET_ERROR = 2.0**-20  # bound on the float32 error of a kernel's cell-local offset


# ------------------------------------------------------------------------------------------
# hashes shared by points and ranges
# ------------------------------------------------------------------------------------------


def _seed(cell: list[np.ndarray], k: float) -> list[np.ndarray]:
    return [*cell, np.full(np.shape(cell[0]), k, F32)]


def _impulse(cell: list[np.ndarray], i: int):
    """Impulse i of a float32 cell: (orientation hash(es), centre in the cell, weight ±1)."""
    so, sc, sw = (_seed(cell, F32(i * 3 + k)) for k in range(3))
    if len(cell) == 2:
        turn = ((H.hash_float3_to_float(*so) - F32(0.5)) * PI_F,)
        centre = (H.hash_float3_to_float(*sc), H.hash_float3_to_float(sc[2], sc[0], sc[1]))
        weight = np.where(H.hash_float3_to_float(*sw) < F32(0.5), F32(-1.0), F32(1.0))
    else:
        x, y, z, w = so
        turn = (H.hash_float4_to_float(x, y, z, w) * PI_F,
                H.hash_float4_to_float(z, x, w, y) * PI_F)
        centre = H.hash_float4_to_float3(*sc)
        weight = np.where(H.hash_float4_to_float(*sw) < F32(0.5), F32(-1.0), F32(1.0))
    return turn, centre, weight


# ------------------------------------------------------------------------------------------
# points: the kernel in float32
# ------------------------------------------------------------------------------------------


def _direction_3d(base, isotropy, turn):
    """Cycles' compute_3d_orientation: the base direction turned in spherical coordinates."""
    bx, by, bz = base
    inclination = np.arccos(bz)
    azimuth = np.where(by < F32(0.0), F32(-1.0), F32(1.0)) * np.arccos(
        bx / np.sqrt(bx * bx + by * by))
    inclination = inclination + turn[0] * isotropy
    azimuth = azimuth + turn[1] * isotropy
    turned = (np.sin(inclination) * np.cos(azimuth), np.sin(inclination) * np.sin(azimuth),
              np.cos(inclination))
    fixed = isotropy == F32(0.0)
    return tuple(np.where(fixed, b, t) for b, t in zip(base, turned, strict=True))


def _point_phasor(coords, frequency, isotropy, orientation):
    """The summed phasor (real, imaginary) at float32 coordinates (dims, N)."""
    dims = len(coords)
    cell0 = [np.floor(c) for c in coords]
    local = [c - f for c, f in zip(coords, cell0, strict=True)]
    re = np.zeros_like(coords[0])
    im = np.zeros_like(coords[0])
    for offset in itertools.product((-1, 0, 1), repeat=dims):
        offset = offset[::-1]  # x fastest, as the kernel's loops
        cell = [f + F32(o) for f, o in zip(cell0, offset, strict=True)]
        pos = [p - F32(o) for p, o in zip(local, offset, strict=True)]
        for i in range(IMPULSES):
            turn, centre, weight = _impulse(cell, i)
            d = [p - c for p, c in zip(pos, centre, strict=True)]
            d2 = d[0] * d[0] + d[1] * d[1] + (d[2] * d[2] if dims == 3 else F32(0.0))
            if dims == 2:
                angle0 = orientation + turn[0] * isotropy
                direction = (np.cos(angle0), np.sin(angle0))
            else:
                direction = _direction_3d(orientation, isotropy, turn)
            env = np.exp(-PI_F * d2) * (F32(0.5) + F32(0.5) * np.cos(PI_F * d2))
            fv = [frequency * u for u in direction]
            dot = d[0] * fv[0] + d[1] * fv[1] + (d[2] * fv[2] if dims == 3 else F32(0.0))
            angle = _TWO_PI_F * dot
            inside = d2 < F32(1.0)
            re = re + np.where(inside, weight * (env * np.cos(angle)), F32(0.0))
            im = im + np.where(inside, weight * (env * np.sin(angle)), F32(0.0))
    return re, im


def _f32(x, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(x, dtype=F32), (n,)).copy()


def _point_outputs(inp: dict, dims: int, n: int, dtype) -> dict[str, Any]:
    scale = _f32(inp["Scale"], n)
    coords = [_f32(c, n) * scale for c in inp["Vector"][:dims]]
    isotropy = F32(1.0) - np.clip(_f32(inp["Anisotropy"], n), F32(0.0), F32(1.0))
    frequency = np.maximum(F32(0.001), _f32(inp["Frequency"], n))
    if dims == 2:
        orientation = _f32(inp["Orientation 2D"], n)
    else:
        o = [_f32(c, n) for c in inp["Orientation 3D"]]
        with np.errstate(all="ignore"):  # a zero vector gives NaN, as in Cycles
            length = np.sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
            orientation = tuple(c / length for c in o)
    with np.errstate(all="ignore"):
        re, im = _point_phasor(coords, frequency, isotropy, orientation)
        norm = F32(NORMALIZATION[dims])
        value = (im / norm) * F32(0.5) + F32(0.5)
        phase = (np.arctan2(im, re) + PI_F) / _TWO_PI_F
        intensity = np.sqrt(re * re + im * im) / norm
    return {"Value": value.astype(dtype), "Phase": phase.astype(dtype),
            "Intensity": intensity.astype(dtype)}


# ------------------------------------------------------------------------------------------
# ranges: the impulses near each region, through the arithmetic
# ------------------------------------------------------------------------------------------


def _near_impulses(lo: np.ndarray, hi: np.ndarray, far: np.ndarray):
    """Per row, the impulses that may be within unit distance of the box [lo, hi] (dims, N),
    compacted into columns: (count K, absolute centres (K, dims, N), turn hashes (K, t, N),
    weights (K, N), 0 where a row has fewer than K). Rows in `far` get none."""
    dims, n = lo.shape
    turns = 1 if dims == 2 else 2
    first = np.floor(lo) - 1.0
    last = np.floor(hi) + 1.0
    span = np.where(far, 0, last - first).max(axis=1).astype(int) if n else np.zeros(dims, int)
    count = np.zeros(n, dtype=np.int64)
    store = np.zeros((8, dims + turns + 1, n))
    for offset in itertools.product(*(range(s + 1) for s in span)):
        cell = first + np.asarray(offset, dtype=np.float64)[:, None]
        in_range = ~far & np.all(cell <= last, axis=0)
        if not in_range.any():
            continue
        cell32 = [c.astype(F32) for c in cell]
        for i in range(IMPULSES):
            turn, centre, weight = _impulse(cell32, i)
            absolute = cell + np.stack(centre).astype(np.float64)
            gap = np.maximum(0.0, np.maximum(lo - absolute, absolute - hi))
            rows = np.nonzero(in_range & ((gap * gap).sum(axis=0) < 1.0 + 1e-3))[0]
            if rows.size == 0:
                continue
            slot = count[rows]
            while slot.max() >= store.shape[0]:
                store = np.concatenate([store, np.zeros_like(store)])
            parts = np.concatenate([absolute, np.stack(turn), weight[None]]).astype(np.float64)
            store[slot, :, rows] = parts[:, rows].T
            count[rows] += 1
    k = int(count.max(initial=0))
    return k, store[:k, :dims], store[:k, dims:dims + turns], store[:k, -1]


def _bounds(ar, x, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of a form, array or number, as (N,) float64 arrays."""
    lo, hi = ar.bounds(x) if ar.is_form(x) else (x, x)
    return (np.broadcast_to(np.asarray(lo, np.float64), (n,)),
            np.broadcast_to(np.asarray(hi, np.float64), (n,)))


def _lift(ar, x, n: int):
    """A form for an unlinked (number) input, so every operation below sees forms."""
    return x if ar.is_form(x) else ar.const(x, n)


def _range_direction(ar, inp: dict, dims: int, isotropy, turn):
    """The kernel's direction for one impulse as forms (2D: from the angle; 3D: turned)."""
    if dims == 2:
        angle = inp["Orientation 2D"] + isotropy * turn[0]
        return ar.cos(angle), ar.sin(angle)
    base, spherical = inp["_base3d"], inp["_spherical"]
    if spherical is None:
        return base
    inclination0, azimuth0 = spherical
    inclination = inclination0 + isotropy * turn[0]
    azimuth = azimuth0 + isotropy * turn[1]
    s = ar.sin(inclination)
    turned = (s * ar.cos(azimuth), s * ar.sin(azimuth), ar.cos(inclination))
    fixed = ar.eq(isotropy, 0.0)
    return tuple(ar.select(fixed, b, t) for b, t in zip(base, turned, strict=True))


def _base_3d(ar, inp: dict, isotropy):
    """normalize(Orientation 3D) and, unless isotropy is surely 0, its spherical angles."""
    o = inp["Orientation 3D"]
    length = ar.sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
    base = tuple(c / length for c in o)
    lo, hi = _bounds(ar, isotropy, len(np.atleast_1d(ar.bounds(o[0])[0])))
    if not (np.any(lo != 0.0) or np.any(hi != 0.0)):
        return base, None
    bx, by, bz = base
    planar = ar.acos(bx / ar.sqrt(bx * bx + by * by))
    azimuth = ar.select(ar.lt(by, 0.0), -planar, planar)
    return base, (ar.acos(bz), azimuth)


def _range_phasor(ar, inp: dict, dims: int, coords, frequency, isotropy):
    """(real, imaginary) forms of the summed phasor over each region."""
    bounds = [ar.bounds(c) for c in coords]
    n = int(np.shape(bounds[0][0])[0])
    lo = np.stack([np.broadcast_to(np.asarray(b[0], np.float64), (n,)) for b in bounds])
    hi = np.stack([np.broadcast_to(np.asarray(b[1], np.float64), (n,)) for b in bounds])
    far = ~np.all(np.isfinite(lo) & np.isfinite(hi), axis=0)
    far |= np.any(np.floor(hi) - np.floor(lo) > MAX_SPAN, axis=0)
    k, centres, turns, weights = _near_impulses(lo, hi, far)
    if dims == 3:
        inp = {**inp}
        inp["_base3d"], inp["_spherical"] = _base_3d(ar, inp, isotropy)
    re = im = ar.const(0.0, n)
    f_hi = _bounds(ar, frequency, n)[1]
    margin = np.zeros(n)
    for j in range(k):
        d = [c - centres[j, a] for a, c in enumerate(coords)]
        d2 = d[0] * d[0]
        for c in d[1:]:
            d2 = d2 + c * c
        env = ar.exp(d2 * -PI_F) * (ar.cos(d2 * PI_F) * 0.5 + 0.5)
        direction = _range_direction(ar, inp, dims, isotropy, turns[j])
        fv = [u * frequency for u in direction]
        dot = d[0] * fv[0]
        for c, u in zip(d[1:], fv[1:], strict=True):
            dot = dot + c * u
        angle = dot * float(_TWO_PI_F)
        inside = ar.lt(d2, 1.0)
        zero = ar.const(0.0, n)
        w = weights[j]
        re = re + ar.select(inside, ar.mul(env * ar.cos(angle), w), zero)
        im = im + ar.select(inside, ar.mul(env * ar.sin(angle), w), zero)
        margin += np.where(w != 0.0, OFFSET_ERROR * np.sqrt(dims) * (12.0 + 7.0 * f_hi), 0.0)
    margin = np.where(far, IMPULSES * 3.0**dims, margin)
    slack = ar.from_range(-margin, margin)
    return re + slack, im + slack


def _range_outputs(ar, inp: dict, dims: int, ctx) -> dict[str, Any]:
    n = len(np.atleast_1d(ar.bounds(inp["Vector"][0])[0]))
    inp = {k: (tuple(_lift(ar, c, n) for c in v) if isinstance(v, tuple) else _lift(ar, v, n))
           for k, v in inp.items()}
    scale = inp["Scale"]
    coords = [c * scale for c in inp["Vector"][:dims]]
    isotropy = 1.0 - ar.clamp(inp["Anisotropy"], 0.0, 1.0)
    frequency = ar.max(inp["Frequency"], 0.001)
    re, im = _range_phasor(ar, inp, dims, coords, frequency, isotropy)
    norm = NORMALIZATION[dims]
    value = (im / norm) * 0.5 + 0.5
    # float32 atan2 lies in [−π_f, π_f], so the kernel's phase is in [0, 1] exactly
    phase = ar.intersect((ar.atan2(im, re) + float(PI_F)) / float(_TWO_PI_F), 0.0, 1.0)
    intensity = ar.sqrt(re * re + im * im) / norm
    outputs = {"Value": value, "Phase": phase, "Intensity": intensity}
    if dims == 3:
        nan = _direction_may_be_nan(ar, inp["Orientation 3D"], isotropy, n)
        if nan.any():
            ctx.mark_non_finite(nan)
            anything = ar.from_range(np.where(nan, -np.inf, 0.0), np.where(nan, np.inf, 0.0))
            outputs = {k: v + anything for k, v in outputs.items()}
    return outputs


def _direction_may_be_nan(ar, orientation, isotropy, n: int) -> np.ndarray:
    """Rows where Cycles' 3D direction may be NaN: normalize() of a (float32) zero vector,
    or, with some isotropy, the azimuth acos(x / |(x, y)|) of a direction along ±z (0 / 0,
    or z / |o| rounding above 1)."""
    def least(lo, hi):
        return np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(np.abs(lo), np.abs(hi)))

    (xl, xh), (yl, yh), (zl, zh) = (_bounds(ar, c, n) for c in orientation)
    planar = np.hypot(least(xl, xh), least(yl, yh))
    length = np.hypot(planar, least(zl, zh))
    z_most = np.maximum(np.abs(zl), np.abs(zh))
    turned = _bounds(ar, isotropy, n)[1] > 0.0
    return (length < 1e-18) | (turned & (planar <= np.maximum(1e-18, 2.0**-11 * z_most)))


@node("ShaderNodeTexGabor")
def gabor_texture(ar, nd, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Value, Phase and Intensity of 2D or 3D Gabor noise at Vector · Scale."""
    dims = 3 if nd.props.get("gabor_type", "2D") == "3D" else 2
    if ar.name == "point":
        n = int(np.shape(np.asarray(inp["Vector"][0]))[0])
        return _point_outputs(inp, dims, n, getattr(ar, "dtype", np.float64))
    return _range_outputs(ar, inp, dims, ctx)
