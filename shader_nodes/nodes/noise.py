"""Noise Texture and White Noise Texture (Cycles kernel/svm/fractal_noise.h,
noisetex.h, white_noise.h), 1D-4D, in every arithmetic.

The fractal sums are written once against `ar`, octave by octave, so affine
arithmetic keeps the correlation between octaves that share the input; each octave's
Perlin noise is bounded per lattice cell by `perlin.snoise`. In point arithmetic the
coordinates are rounded to float32 at every step, as the kernel computes them, so
high octaves land on the same lattice points as Cycles.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from ..errors import UnsupportedOptionError
from ..registry import node
from . import hash as chash
from ._constants import F32
from .perlin import snoise

DIMS = {"1D": 1, "2D": 2, "3D": 3, "4D": 4}
# Seeds of the distortion offsets and of the Color output's two extra channels.
_DISTORT_SEEDS = {1: (0,), 2: (0, 1), 3: (0, 1, 2), 4: (0, 1, 2, 3)}
_COLOR_SEEDS = {1: (1, 2), 2: (2, 3), 3: (3, 4), 4: (4, 5)}


# --------------------------------------------------------------------------- helpers
def _r32(ar: Any, x: Any) -> Any:
    """Round a point coordinate to float32 as the kernel holds it (no-op for ranges)."""
    if ar.name != "point":
        return x
    return np.asarray(x, dtype=F32).astype(getattr(ar, "dtype", np.float64))


def _vround(ar: Any, p: list[Any]) -> list[Any]:
    return [_r32(ar, c) for c in p]


def _scale(ar: Any, p: list[Any], k: Any) -> list[Any]:
    return _vround(ar, [c * k for c in p])


def _noise(ar: Any, p: list[Any]) -> Any:
    return snoise(ar, list(p))


def _scalar(ar: Any, x: Any, name: str) -> float:
    """A parameter that sets the octave structure must be one number for the batch; it is
    used as the float32 the kernel reads. The same range on every row, no wider than
    CONSTANT_HALO (relative), counts as its midpoint: range arithmetic keeps a rounding
    halo of 2^-21 per operation around a constant subgraph's value (e.g. Value × 2),
    which point arithmetic and Cycles' constant folding give exactly."""
    if isinstance(x, (int, float, np.floating)):
        return float(F32(x))
    lo, hi = ar.bounds(x)
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    if lo.size and np.all(lo == lo.flat[0]) and np.all(hi == hi.flat[0]):
        a, b = float(lo.flat[0]), float(hi.flat[0])
        mid = 0.5 * (a + b)
        if np.isfinite(mid) and b - a <= CONSTANT_HALO * max(1.0, abs(mid)):
            return float(F32(mid))
    raise UnsupportedOptionError(f"a varying (linked) {name} input is not supported")


CONSTANT_HALO = 2.0**-18  # the halo of a chain of about 8 operations


def random_offset(seed: float, dims: int, fused: bool = False) -> list[float]:
    """Cycles' random_floatN_offset: per-axis offsets 100 + 100 * hash in [100, 200].

    fused: one rounding to float32 (a fused multiply-add, as Blender 5.1+ computes it)
    instead of two; they differ by one ulp on some axes, which high octaves magnify."""
    if dims == 1:
        hashes = [chash.hash_float_to_float(F32(seed))]
    else:
        hashes = [chash.hash_float2_to_float(F32(seed), F32(axis)) for axis in range(dims)]
    if fused:  # float64 holds 100 * hash + 100 exactly, so rounding it once is the fma
        return [float(F32(100.0 + float(h) * 100.0)) for h in hashes]
    return [float(F32(100.0) + F32(h) * F32(100.0)) for h in hashes]


def _octaves(detail: float) -> tuple[int, float]:
    """Whole octave count int(detail) + 1 and the fractional remainder."""
    return int(detail) + 1, float(F32(detail) - np.floor(F32(detail)))


# --------------------------------------------------------------------------- fractals
def fractal_fbm(ar: Any, p: list[Any], detail: Any, roughness: Any, lacunarity: Any,
                normalize: bool) -> Any:
    """Fractal Brownian motion: sum of roughness^i * snoise(lacunarity^i * p).

    p: 1-4 forms (the dimension is len(p)); detail clamped to [0, 15] by the caller
    (the Noise node) or here; a fractional detail blends in one more octave. With
    normalize the sum is divided by the amplitude total and mapped to [0, 1].
    Used by the Wave texture's distortion as well.
    """
    detail = min(max(_scalar(ar, detail, "Detail"), 0.0), 15.0)
    roughness = max(_scalar(ar, roughness, "Roughness"), 0.0)
    lacunarity = _scalar(ar, lacunarity, "Lacunarity")
    whole, rmd = _octaves(detail)
    fscale, amp, maxamp = F32(1.0), F32(1.0), F32(0.0)
    total = None
    for _ in range(whole):
        t = _noise(ar, _scale(ar, p, float(fscale)))
        total = t * float(amp) if total is None else total + t * float(amp)
        maxamp = F32(maxamp + amp)
        amp = F32(amp * F32(roughness))
        fscale = F32(fscale * F32(lacunarity))
    if rmd == 0.0:
        return total * (0.5 / float(maxamp)) + 0.5 if normalize else total
    t = _noise(ar, _scale(ar, p, float(fscale)))
    total2 = total + t * float(amp)
    if normalize:
        a = total * (0.5 / float(maxamp)) + 0.5
        b = total2 * (0.5 / float(F32(maxamp + amp))) + 0.5
        return a + (b - a) * rmd
    return total + (total2 - total) * rmd


def fbm3(ar: Any, p: tuple, detail: Any, roughness: Any, lacunarity: Any,
         normalize: bool) -> Any:
    """3D fBm of a 3-tuple of forms (the Wave texture's distortion)."""
    return fractal_fbm(ar, list(p), detail, roughness, lacunarity, normalize)


def fractal_multi(ar: Any, p: list[Any], detail: float, roughness: float,
                  lacunarity: float) -> Any:
    """Multifractal: product of (roughness^i * snoise(lacunarity^i p) + 1)."""
    whole, rmd = _octaves(detail)
    pwr = F32(1.0)
    value = None
    for _ in range(whole):
        factor = _noise(ar, p) * float(pwr) + 1.0
        value = factor if value is None else value * factor
        pwr = F32(pwr * F32(roughness))
        p = _scale(ar, p, lacunarity)
    if rmd != 0.0:
        value = value * (_noise(ar, p) * float(F32(F32(rmd) * pwr)) + 1.0)
    return value


def fractal_hetero(ar: Any, p: list[Any], detail: float, roughness: float,
                   lacunarity: float, offset: float) -> Any:
    """Heterogeneous terrain: each octave adds (snoise + offset) * amp * value so far."""
    whole, rmd = _octaves(detail)
    pwr = F32(roughness)
    value = _noise(ar, p) + offset
    p = _scale(ar, p, lacunarity)
    for _ in range(1, whole):
        value = value + (_noise(ar, p) + offset) * float(pwr) * value
        pwr = F32(pwr * F32(roughness))
        p = _scale(ar, p, lacunarity)
    if rmd != 0.0:
        value = value + (_noise(ar, p) + offset) * float(pwr) * value * rmd
    return value


def fractal_hybrid(ar: Any, p: list[Any], detail: float, roughness: float,
                   lacunarity: float, offset: float, gain: float) -> Any:
    """Hybrid multifractal: octaves weighted by the previous signal (clamped to 1); an
    octave is skipped, and all after it, once the weight falls to 0.001 or below."""
    whole, rmd = _octaves(detail)
    n = _batch(ar, p)
    pwr = F32(1.0)
    value = ar.const(0.0, n)
    weight = ar.const(1.0, n)
    for _ in range(whole):
        active = ar.gt(weight, 0.001)
        w1 = ar.min(weight, 1.0)
        signal = (_noise(ar, p) + offset) * float(pwr)
        pwr = F32(pwr * F32(roughness))
        value = ar.select(active, value + w1 * signal, value)
        weight = ar.select(active, w1 * (signal * gain), weight)
        p = _scale(ar, p, lacunarity)
    if rmd != 0.0:
        active = ar.gt(weight, 0.001)
        signal = (_noise(ar, p) + offset) * float(pwr)
        value = ar.select(active, value + ar.min(weight, 1.0) * signal * rmd, value)
    return value


def fractal_ridged(ar: Any, p: list[Any], detail: float, roughness: float,
                   lacunarity: float, offset: float, gain: float) -> Any:
    """Ridged multifractal: (offset - |snoise|)^2 octaves weighted by the previous signal
    times gain (saturated); no fractional octave."""
    whole, _ = _octaves(detail)
    pwr = F32(roughness)
    signal = ar.powi(offset - ar.abs(_noise(ar, p)), 2)
    value = signal
    for _ in range(1, whole):
        p = _scale(ar, p, lacunarity)
        weight = ar.clamp(signal * gain, 0.0, 1.0)
        signal = ar.powi(offset - ar.abs(_noise(ar, p)), 2) * weight
        value = value + signal * float(pwr)
        pwr = F32(pwr * F32(roughness))
    return value


def _batch(ar: Any, p: list[Any]) -> int:
    return int(np.shape(ar.bounds(p[0])[0])[0])


def noise_select(ar: Any, p: list[Any], kind: str, detail: float, roughness: float,
                 lacunarity: float, offset: float, gain: float, normalize: bool) -> Any:
    """The fractal of the Noise node's type."""
    if kind == "FBM":
        return fractal_fbm(ar, p, detail, roughness, lacunarity, normalize)
    if kind == "MULTIFRACTAL":
        return fractal_multi(ar, p, detail, roughness, lacunarity)
    if kind == "HETERO_TERRAIN":
        return fractal_hetero(ar, p, detail, roughness, lacunarity, offset)
    if kind == "HYBRID_MULTIFRACTAL":
        return fractal_hybrid(ar, p, detail, roughness, lacunarity, offset, gain)
    if kind == "RIDGED_MULTIFRACTAL":
        return fractal_ridged(ar, p, detail, roughness, lacunarity, offset, gain)
    raise UnsupportedOptionError(f"noise type {kind!r} is not supported")


# --------------------------------------------------------------------------- nodes
def _coords(ar: Any, inp: dict, dims: int, scale: Any) -> list[Any]:
    """The node's lookup point (vector and/or W) times Scale, as float32 in point mode."""
    x, y, z = inp["Vector"]
    w = inp.get("W", 0.0)
    pick = {1: [w], 2: [x, y], 3: [x, y, z], 4: [x, y, z, w]}[dims]
    if scale is None:
        return _vround(ar, pick)
    return _scale(ar, _vround(ar, pick), scale)


def _distort(ar: Any, p: list[Any], distortion: Any, fused: bool) -> list[Any]:
    """p + distortion * (snoise(p + o_0), ..., snoise(p + o_{d-1})) with seeded offsets."""
    if isinstance(distortion, (int, float)) and distortion == 0.0:
        return p
    lo, hi = ar.bounds(distortion) if not isinstance(distortion, (int, float)) else (
        np.asarray([distortion]), np.asarray([distortion]))
    if not (np.any(lo != 0.0) or np.any(hi != 0.0)):
        return p
    dims = len(p)
    out = []
    for axis, seed in enumerate(_DISTORT_SEEDS[dims]):
        off = random_offset(seed, dims, fused)
        shifted = _vround(ar, [c + o for c, o in zip(p, off, strict=False)])
        out.append(_r32(ar, p[axis] + _r32(ar, _noise(ar, shifted) * distortion)))
    return out


@node("ShaderNodeTexNoise")
def tex_noise(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """Noise Texture: a fractal of Perlin noise at (Vector, W) * Scale, optionally distorted;
    Color adds two more fractals at seeded offsets (`fused_offsets`: Blender 5.1+'s
    rounding of them, set by the translator)."""
    dims = DIMS[nd.props.get("noise_dimensions", "3D")]
    kind = nd.props.get("noise_type", "FBM")
    normalize = bool(nd.props.get("normalize", True))
    detail = min(max(_scalar(ar, inp["Detail"], "Detail"), 0.0), 15.0)
    roughness = max(_scalar(ar, inp["Roughness"], "Roughness"), 0.0)
    lacunarity = _scalar(ar, inp["Lacunarity"], "Lacunarity")
    offset = _scalar(ar, inp["Offset"], "Offset")
    gain = _scalar(ar, inp["Gain"], "Gain")
    p = _coords(ar, inp, dims, inp["Scale"])
    fused = bool(nd.props.get("fused_offsets", False))
    p = _distort(ar, p, inp["Distortion"], fused)
    args = (kind, detail, roughness, lacunarity, offset, gain, normalize)
    value = noise_select(ar, p, *args)
    if not nd.reads("Color"):  # two more fractals that nothing reads
        return {"Fac": value}
    color = [value]
    for seed in _COLOR_SEEDS[dims]:
        off = random_offset(seed, dims, fused)
        shifted = _vround(ar, [c + o for c, o in zip(p, off, strict=True)])
        color.append(noise_select(ar, shifted, *args))
    return {"Fac": value, "Color": tuple(color)}


# Inputs whose range can make the node refuse (`_scalar`): a Sampler with one of them
# linked probes the whole domain in IA at construction, so the refusal is not mid-bake
tex_noise.range_checked_inputs = ("Detail", "Roughness", "Lacunarity", "Offset", "Gain")


# --------------------------------------------------------------------------- white noise
def _white_point(dims: int, p: list[np.ndarray]) -> tuple[np.ndarray, tuple]:
    """Cycles' white noise hashes of the float32 bit patterns: value and colour."""
    value = {1: chash.hash_float_to_float, 2: chash.hash_float2_to_float,
             3: chash.hash_float3_to_float, 4: chash.hash_float4_to_float}[dims](*p)
    color = {1: chash.hash_float_to_float3, 2: chash.hash_float2_to_float3,
             3: chash.hash_float3_to_float3, 4: chash.hash_float4_to_float3}[dims](*p)
    return value, color


@node("ShaderNodeTexWhiteNoise")
def tex_white_noise(ar: Any, nd: Any, inp: dict, ctx: Any) -> dict[str, Any]:
    """White Noise: a hash of the input's float bits, in [0, 1].

    It changes between any two distinct floats, so a region bounds as [0, 1] unless its
    box holds a single float32 point, where the hash is exact.
    """
    dims = DIMS[nd.props.get("noise_dimensions", "3D")]
    p = _coords(ar, inp, dims, None)
    if ar.name == "point":
        value, color = _white_point(dims, [np.asarray(c, dtype=F32) for c in p])
        dt = getattr(ar, "dtype", np.float64)
        return {"Value": value.astype(dt), "Color": tuple(c.astype(dt) for c in color)}
    los, his = zip(*[ar.bounds(c) for c in p], strict=False)
    lo32 = [np.asarray(a, dtype=F32) for a in los]
    exact = np.all(np.stack([np.asarray(a, dtype=F32) == np.asarray(b, dtype=F32)
                             for a, b in zip(los, his, strict=False)]), axis=0)
    # a range cannot tell +0 from -0, whose bits (and so hashes) differ: join every sign
    outs = [_white_point(dims, [np.where(c == 0, F32(s), c) for c, s in zip(lo32, signs,
                                                                            strict=True)])
            for signs in itertools.product((0.0, -0.0), repeat=len(lo32))]
    values = np.stack([np.stack([o[0], *o[1]]) for o in outs]).astype(np.float64)
    vmin, vmax = values.min(axis=0), values.max(axis=0)

    def bound(k):
        return ar.from_range(np.where(exact, vmin[k], 0.0), np.where(exact, vmax[k], 1.0))

    return {"Value": bound(0), "Color": tuple(bound(k) for k in (1, 2, 3))}
