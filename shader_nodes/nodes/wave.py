"""Wave Texture (Cycles kernel/svm/wave.h): bands or rings through a sine, saw or triangle.

The coordinate part (bands, rings, phase, fBm distortion) is continuous and goes
through the arithmetic; the saw and triangle profiles' jumps and kinks come from
`ar.fract` / `ar.round`, affine where a region avoids them and a union where it
straddles one.
"""

from __future__ import annotations

from typing import Any

from ..errors import UnsupportedOptionError
from ..registry import node
from ._constants import HALF_PI_F, TAU_F


def _bands(ar, p, direction: str):
    """20 · axis, or 10 · (x + y + z) for Diagonal."""
    x, y, z = p
    axes = {"X": x, "Y": y, "Z": z}
    if direction in axes:
        return axes[direction] * 20.0
    if direction == "DIAGONAL":
        return (x + y + z) * 10.0
    raise UnsupportedOptionError(f"bands direction {direction!r} is not supported")


def _rings(ar, p, direction: str):
    """20 · the distance from the ring axis (or from the origin for Spherical)."""
    x, y, z = p
    dropped = {"X": (y, z), "Y": (x, z), "Z": (x, y), "SPHERICAL": (x, y, z)}
    if direction not in dropped:
        raise UnsupportedOptionError(f"rings direction {direction!r} is not supported")
    comps = dropped[direction]
    sq = comps[0] * comps[0]
    for c in comps[1:]:
        sq = sq + c * c
    return ar.sqrt(sq) * 20.0


def _distortion_term(ar, p, inp):
    """distortion · (2 · fBm(p · detail scale) − 1), the normalised 3D fBm Cycles uses."""
    distortion = inp["Distortion"]
    lo, hi = ar.bounds(distortion)
    if not (lo.any() or hi.any()):
        return None
    from .noise import fbm3  # the Noise family's normalised 3D fBm

    dscale = inp["Detail Scale"]
    q = tuple(c * dscale for c in p)
    fbm = fbm3(ar, q, inp["Detail"], inp["Detail Roughness"], 2.0, True)
    return distortion * (fbm * 2.0 - 1.0)


def _profile(ar, n, profile: str):
    """Sine 0.5 + 0.5 sin(n − π/2); Saw frac(n / 2π); Triangle 2 |n / 2π − round(n / 2π)|."""
    if profile == "SIN":
        return 0.5 + 0.5 * ar.sin(n - HALF_PI_F)
    t = n / TAU_F
    if profile == "SAW":
        return ar.fract(t)
    if profile == "TRI":
        return ar.abs(t - ar.floor(t + 0.5)) * 2.0
    raise UnsupportedOptionError(f"wave profile {profile!r} is not supported")


@node("ShaderNodeTexWave")
def wave_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Fac = profile(bands-or-rings(p) + phase + distortion); Color = (Fac, Fac, Fac)."""
    props = node.props
    scale = inp["Scale"]
    p = tuple((c * scale + 1e-6) * 0.999999 for c in inp["Vector"])
    if props.get("wave_type", "BANDS") == "BANDS":
        n = _bands(ar, p, props.get("bands_direction", "X"))
    else:
        n = _rings(ar, p, props.get("rings_direction", "X"))
    n = n + inp["Phase Offset"]
    term = _distortion_term(ar, p, inp)
    if term is not None:
        n = n + term
    f = _profile(ar, n, props.get("wave_profile", "SIN"))
    return {"Fac": f, "Color": (f, f, f)}


# the distortion fBm's octave inputs (noise._scalar): probed at Sampler construction
wave_texture.range_checked_inputs = ("Detail", "Detail Roughness")
