"""Samplers over analytic functions of (u, v), evaluated with aa_core arithmetics.

They implement the sampler contract (``shader_nodes.contract.UVSampler``) as
``api.Sampler`` does and are real range evaluations (the bound of ``fn`` computed by
the arithmetic over each box), so the bake core can be tested and benchmarked without Blender.
An optional disk "island" makes boxes off the disk NaN, like UV space off faces.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..aa_core import arithmetic
from ..shader_nodes.contract import Bounds, Capabilities

Fn = Callable[..., list]  # fn(ar, u, v) -> list of forms, one per channel
COLOUR_TARGETS = ("emit", "diffuse", "base_color", "color", "albedo")


class FunctionSampler:
    """``fn(ar, u, v)`` as a sampler; ``disk=(cu, cv, r)`` limits it to a disk island.
    Colour data (sRGB) when ``target`` names a colour bake ("emit", "diffuse", ...)."""

    capabilities = Capabilities()

    def __init__(self, fn: Fn, channels: int, disk: tuple[float, float, float] | None = None,
                 target: str = "emit", name: str = "synthetic") -> None:
        self.fn, self.channels, self.disk = fn, channels, disk
        self.target, self.name = target, name
        self.is_colour = target in COLOUR_TARGETS

    def uv_island_bboxes(self) -> np.ndarray:
        if self.disk is None:
            return np.array([[0.0, 0.0, 1.0, 1.0]])
        cu, cv, r = self.disk
        return np.array([[cu - r, cv - r, cu + r, cv + r]])

    def set_texel_size(self, size: tuple[float, float]) -> None:
        """No derivative nodes: the texel size changes nothing."""

    def bake_warnings(self, resolution: tuple[int, int]) -> list[str]:
        return []

    def on_faces(self, uv: np.ndarray) -> np.ndarray:
        return self._on_disk(np.asarray(uv, dtype=np.float64).reshape(-1, 2))

    def _on_disk(self, uv: np.ndarray) -> np.ndarray:
        if self.disk is None:
            return np.ones(len(uv), dtype=bool)
        cu, cv, r = self.disk
        return (uv[:, 0] - cu) ** 2 + (uv[:, 1] - cv) ** 2 <= r * r

    def _touches_disk(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        if self.disk is None:
            return np.ones(len(lo), dtype=bool)
        cu, cv, r = self.disk
        near = np.clip(np.array([cu, cv]), lo, hi)
        return ((near - [cu, cv]) ** 2).sum(axis=1) <= r * r

    def _evaluate(self, method: str, lo: np.ndarray, hi: np.ndarray):
        ar = arithmetic(method)
        u, v = ar.inputs(lo, hi)
        return [ar.bounds(x) for x in self.fn(ar, u, v)]

    def points(self, uv: np.ndarray) -> np.ndarray:
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        out = np.stack([b[0] for b in self._evaluate("point", uv, uv)], axis=1)
        out[~self._on_disk(uv)] = np.nan
        return out

    def bounds(self, uv_lo: np.ndarray, uv_hi: np.ndarray, method: str = "aa", *,
               with_axis_weights: bool = False, with_mean: bool = False,
               with_tape: bool = False, parent_tape=None) -> Bounds:
        """lo and hi only: no capabilities (the other requests are ignored)."""
        return Bounds(*self._range(uv_lo, uv_hi, method))

    def _range(self, uv_lo, uv_hi, method: str) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = np.asarray(uv_lo, np.float64), np.asarray(uv_hi, np.float64)
        parts = self._evaluate(method, lo, hi)
        blo = np.stack([np.broadcast_to(p[0], len(lo)) for p in parts], axis=1).copy()
        bhi = np.stack([np.broadcast_to(p[1], len(lo)) for p in parts], axis=1).copy()
        off = ~self._touches_disk(lo, hi)
        blo[off], bhi[off] = np.nan, np.nan
        return blo, bhi


class WeightedFunctionSampler(FunctionSampler):
    """Also gives per-axis weights: the summed half-width with the other axis pinned."""

    capabilities = Capabilities(axis_weights=True)

    def bounds(self, uv_lo, uv_hi, method: str = "aa", *, with_axis_weights: bool = False,
               with_mean: bool = False, with_tape: bool = False, parent_tape=None) -> Bounds:
        blo, bhi = self._range(uv_lo, uv_hi, method)
        if not with_axis_weights:
            return Bounds(blo, bhi)
        lo, hi = np.asarray(uv_lo, np.float64), np.asarray(uv_hi, np.float64)
        mid = 0.5 * (lo + hi)
        w = np.zeros((len(lo), 2))
        for axis in (0, 1):  # pin the other axis to its midpoint
            plo, phi = lo.copy(), hi.copy()
            plo[:, 1 - axis] = phi[:, 1 - axis] = mid[:, 1 - axis]
            a, b = self._range(plo, phi, method)
            w[:, axis] = np.nan_to_num(0.5 * (b - a), nan=0.0).sum(axis=1)
        return Bounds(blo, bhi, axis_weights=w)
