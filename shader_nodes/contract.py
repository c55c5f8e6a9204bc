"""The sampler contract: what the texture baker (`bake/`) asks of a bake target.

`UVSampler` is the protocol; `Bounds` is the one result type of `bounds()` (the light-field
sampler returns it too); `Capabilities` declares which optional parts of a `Bounds` a
sampler fills in, so that callers ask for them without probing signatures.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

JUMP_AT_LIMIT = 1  # split_rows kinds: a box the refiner keeps as it is
JUMP_BY_MEAN = 2  # a box inside one texel, which converges when its mean does
JUMP_ANY = JUMP_AT_LIMIT | JUMP_BY_MEAN


@dataclass(frozen=True)
class Capabilities:
    """What a sampler's ``bounds()`` can give besides lo and hi.

    axis_weights: per-box weights of the u and v axes (which split halves the bound most);
    mean: bounds on each box's mean (a box inside one texel needs only those);
    tape: a per-box tape to hand to sub-boxes (tape simplification);
    linear: each box's exact linear part and the bound of the rest (a box that spans
    texels certifies each one's mean from it);
    jumps: ``split_rows`` (N,) uint8 of JUMP_AT_LIMIT | JUMP_BY_MEAN: boxes to bound side
    by side across a jump, at two more evaluations each, where the sampler finds that it
    pays for that kind: the boxes the refiner will not split again (their pointwise
    bound), and those inside one texel (their mean bound).
    """

    axis_weights: bool = False
    mean: bool = False
    tape: bool = False
    linear: bool = False
    jumps: bool = False


@dataclass(frozen=True)
class Bounds:
    """Certified bounds over N boxes. ``lo``/``hi`` (N, C), NaN where a box meets no face;
    the optional parts are None unless asked for (and the sampler declares them):

    axis_weights: (N, D) >= 0 the part of the summed channel half-widths that is linear in
    each input axis (None for "ia", which has no symbols); mean_lo/mean_hi: (N, C) bounds
    on each box's mean; tape: the boxes' own tape (row per box) for their sub-boxes;
    linear_lo/linear_hi (N, C) and gradient (N, C, 2): the mean of the target over any
    sub-box S of box B lies in [linear_lo, linear_hi] + gradient . (centre(S) - centre(B)),
    the centres computed as 0.5 lo + 0.5 hi (gradient per UV unit); where a box has no
    such part (several triangles, unbounded) linear_lo/hi are -inf/inf and gradient 0.

    Unpacks as its two bounds: ``lo, hi = sampler.bounds(...)``.
    """

    lo: np.ndarray
    hi: np.ndarray
    axis_weights: np.ndarray | None = None
    mean_lo: np.ndarray | None = None
    mean_hi: np.ndarray | None = None
    tape: Any = None
    linear_lo: np.ndarray | None = None
    linear_hi: np.ndarray | None = None
    gradient: np.ndarray | None = None

    def __iter__(self):
        return iter((self.lo, self.hi))


@runtime_checkable
class UVSampler(Protocol):
    """A bake target over UV space, as the texture baker uses it.

    channels: values per point; name: the default file stem; target: what is baked (e.g.
    "emit", "Node:Input"); is_colour: colour data (saved as sRGB) rather than vectors or
    floats; capabilities: the optional parts ``bounds()`` gives.
    """

    channels: int
    name: str
    target: str
    is_colour: bool
    capabilities: Capabilities

    def points(self, uv: np.ndarray) -> np.ndarray:
        """The target at each UV point: (N, 2) -> (N, channels), NaN off the faces."""
        ...

    def on_faces(self, uv: np.ndarray) -> np.ndarray:
        """(N,) bool: the UV point lies on a face (where ``points`` is not NaN), found
        without evaluating the target."""
        ...

    def bounds(self, uv_lo: np.ndarray, uv_hi: np.ndarray, method: str = "aa", *,
               with_axis_weights: bool = False, with_mean: bool = False,
               with_tape: bool = False, parent_tape: Any = None,
               with_linear: bool = False) -> Bounds:
        """Bounds over each box [uv_lo, uv_hi] (each (N, 2)); ``parent_tape``: rows of the
        tape of boxes containing these (used when the sampler declares tapes)."""
        ...

    def uv_island_bboxes(self) -> np.ndarray:
        """(I, 4) (umin, vmin, umax, vmax) of the UV islands to bake."""
        ...

    def set_texel_size(self, size: tuple[float, float]) -> None:
        """The UV size of one texel of the bake: derivative nodes (Bump) differentiate over
        it, as Cycles' bake does with its ray differentials."""
        ...

    def bake_warnings(self, resolution: tuple[int, int]) -> list[str]:
        """Warnings about the target itself for a bake at this resolution."""
        ...
