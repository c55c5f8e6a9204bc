"""Magic Texture (Cycles kernel/svm/magic.h): nested sines and cosines of the coordinate.

Everything is smooth except the fmod(p, 2π) wrap, so the whole node goes through the
arithmetic and affine forms keep the correlation between the three channels.
"""

from __future__ import annotations

from typing import Any

from ..registry import node
from ._constants import TAU_F


def _turbulence(ar, x, y, z, depth: int, d):
    """The depth-many distortion steps of Cycles' svm_magic, in its order."""
    if depth <= 0:
        return x, y, z
    x, y, z = x * d, y * d, z * d
    y = -ar.cos(x - y + z) * d
    steps = [  # (channel, function of (x, y, z)) for depth 2..10
        ("x", lambda x, y, z: ar.cos(x - y - z)),
        ("z", lambda x, y, z: ar.sin(-x - y - z)),
        ("x", lambda x, y, z: -ar.cos(-x + y - z)),
        ("y", lambda x, y, z: -ar.sin(-x + y + z)),
        ("y", lambda x, y, z: -ar.cos(-x + y + z)),
        ("x", lambda x, y, z: ar.cos(x + y + z)),
        ("z", lambda x, y, z: ar.sin(x + y - z)),
        ("x", lambda x, y, z: -ar.cos(-x - y + z)),
        ("y", lambda x, y, z: -ar.sin(x - y + z)),
    ]
    for channel, fn in steps[: depth - 1]:
        value = fn(x, y, z) * d
        x, y, z = (value if channel == "x" else x, value if channel == "y" else y,
                   value if channel == "z" else z)
    return x, y, z


def magic(ar, p, scale, depth: int, distortion):
    """Cycles' svm_magic: the colour 0.5 − (x, y, z) / (2 · distortion)."""
    px, py, pz = (ar.fmod(c, TAU_F) for c in p)
    x = ar.sin((px + py + pz) * 5.0 * scale)
    y = ar.cos((-px + py - pz) * 5.0 * scale)
    z = -ar.cos((-px - py + pz) * 5.0 * scale)
    x, y, z = _turbulence(ar, x, y, z, depth, distortion)
    zero = ar.eq(distortion, 0.0)
    two_d = distortion * 2.0
    x, y, z = (ar.select(zero, c, ar.safe_divide(c, two_d)) for c in (x, y, z))
    return 0.5 - x, 0.5 - y, 0.5 - z


@node("ShaderNodeTexMagic")
def magic_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Color = magic(p, scale, depth, distortion); Fac = the channel average."""
    depth = int(node.props.get("turbulence_depth", 2))
    color = magic(ar, inp["Vector"], inp["Scale"], depth, inp["Distortion"])
    return {"Color": color, "Fac": (color[0] + color[1] + color[2]) * (1.0 / 3.0)}
