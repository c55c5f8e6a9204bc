"""The 4D sampler: a material's shaded radiance over (u, v, s, t), at points or with
certified bounds over boxes.

(u, v) is the bake UV (the spine's mesh domain: per (region, triangle) pair, every
attribute is affine in u, v), (s, t) continuous camera-grid coordinates (see
camera_plane): the camera position C(s, t) is affine in (s, t), so over a 4D box the
inputs are four affine forms `u, v, s, t = ar.inputs(lo4, hi4)` (symbols 0..3) and the view
vector I = normalize(C(s, t) − P(u, v)) correlates all four.

Dependency: in affine arithmetic an output form is c + Σ_k a_k ε_k + (fresh symbols,
error). The part that can vary with the view over a box is at most |a_s| + |a_t| + R,
R = the radius not carried by the four input symbols (it may mix all inputs, so it is
counted as view dependence: conservative). Where that is within tolerance the box is
view-independent: one value serves every view.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..aa_core import RANGE_METHODS as METHODS
from ..shader_nodes import ir, mesh
from ..shader_nodes.contract import Bounds
from ..shader_nodes.mesh import pixel_centres
from ..shader_nodes.program import Context
from . import shading
from .camera_plane import CameraGrid
from .shadows import Shadows

INPUT_SYMBOLS = 4  # u, v, s, t own symbols 0..3
# Pairs evaluated together: as fast as 4096 on the light-field benchmark, and a refinement
# step (refine4d.BATCH_BOXES) holds several chunks for the workers (shared_pairs).
CHUNK_PAIRS = 1024
PAIR_FIELDS = ("region", "tri", "box_lo", "box_hi", "c", "coef", "lo", "hi")


def _arithmetic(name: str) -> Any:
    from ..aa_core import arithmetic

    return arithmetic(name)


@dataclass
class PairModels:
    """Per evaluated (region, triangle) pair: the affine model of each channel,
    value ≈ c + Σ_i coef[..., i] · (x_i − mid_i) / half_i, clipped to [lo, hi]; `rem` the
    radius the input symbols do not carry (for the view dependence; None once not needed)."""

    region: np.ndarray   # (P,)
    tri: np.ndarray      # (P,) domain triangle
    box_lo: np.ndarray   # (P, 4) the box the pair was evaluated on (uv clipped to tri)
    box_hi: np.ndarray
    c: np.ndarray        # (P, C)
    coef: np.ndarray     # (P, C, 4)
    lo: np.ndarray       # (P, C)
    hi: np.ndarray
    rem: np.ndarray | None = None  # (P, C)

    def _fields(self) -> tuple[str, ...]:
        return PAIR_FIELDS if self.rem is None else PAIR_FIELDS + ("rem",)

    def take(self, mask) -> PairModels:
        return PairModels(*(getattr(self, f)[mask] for f in self._fields()))

    @staticmethod
    def concat(parts: list[PairModels], channels: int) -> PairModels:
        if not parts:
            z = np.zeros
            return PairModels(z(0, np.int64), z(0, np.int64), z((0, 4)), z((0, 4)),
                              z((0, channels)), z((0, channels, 4)), z((0, channels)),
                              z((0, channels)), z((0, channels)))
        return PairModels(*(np.concatenate([getattr(p, f) for p in parts])
                            for f in parts[0]._fields()))

    def value(self, idx: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Model values of pairs `idx` at 4D points x (len(idx), 4)."""
        mid = 0.5 * (self.box_lo[idx] + self.box_hi[idx])
        half = 0.5 * (self.box_hi[idx] - self.box_lo[idx])
        eps = np.where(half > 0, (x - mid) / np.where(half > 0, half, 1.0), 0.0)
        eps = np.clip(eps, -1.0, 1.0)
        val = self.c[idx] + np.einsum("pci,pi->pc", self.coef[idx], eps)
        return np.clip(val, self.lo[idx], self.hi[idx])


@dataclass(frozen=True)
class ViewBounds(Bounds):
    """Bounds over 4D boxes: ``axis_weights`` (N, 4) for u, v, s, t, and
    ``view_dependence`` (N, C), the bound on each channel's view-dependent deviation
    |a_s| + |a_t| + R (see the module docstring)."""

    view_dependence: np.ndarray | None = None


def _form_parts(ar: Any, form: Any, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray, np.ndarray]:
    """(lo, hi, centre, coef (n, 4) of the input symbols, remainder radius)."""
    lo, hi = ar.bounds(form)
    lo = np.broadcast_to(np.asarray(lo, dtype=np.float64), (n,))
    hi = np.broadcast_to(np.asarray(hi, dtype=np.float64), (n,))
    coef = np.zeros((n, INPUT_SYMBOLS))
    ids = getattr(form, "ids", None)
    if ids is None:  # a constant, or interval arithmetic: no symbol attribution
        centre = 0.5 * (lo + hi)
        rem = 0.5 * (hi - lo)
        return lo, hi, centre, coef, np.nan_to_num(rem, nan=np.inf, posinf=np.inf)
    ids = np.asarray(ids)
    for k in range(INPUT_SYMBOLS):
        rows = np.flatnonzero(ids == k)
        if len(rows):
            coef[:, k] = np.asarray(form.coef)[rows].sum(axis=0)
    rad = np.broadcast_to(np.asarray(form.rad, dtype=np.float64), (n,))
    centre = np.broadcast_to(np.asarray(form.c, dtype=np.float64), (n,))
    rem = np.maximum(rad - np.abs(coef).sum(axis=1), 0.0)
    rem = np.where(np.isfinite(hi - lo), rem, np.inf)
    return lo, hi, centre, coef, rem


class LightFieldSampler:
    """Shaded radiance of a material on a mesh, seen from a camera grid, under fixed light.

    `points(uvst)`: (N, 4) → (N, C), NaN off the mesh. `bounds(lo4, hi4)`: certified
    (lo, hi) per box with per-axis weights (N, 4) and the view-dependence bound (N, C), a
    `ViewBounds`. Counters: `area_samples` ((region, triangle) pair evaluations), `point_samples`.
    """

    def __init__(self, graph: ir.Graph, data: mesh.MeshData, grid: CameraGrid,
                 lighting: shading.Lighting, warn: bool = True):
        self.graph, self.grid, self.lighting, self.data = graph, grid, lighting, data
        self.program = shading.light_field_program(graph, warn=warn)
        self.domain = mesh.MeshDomain(data)
        self.shadows = Shadows(data, lighting.lights)
        self.c0, self.ks, self.kt = grid.affine_position()
        self.area_samples = 0
        self.point_samples = 0
        self._probe()

    @property
    def channels(self) -> int:
        return self.program.channels

    def worker_parts(self) -> tuple:
        """Plain data that ``from_worker_parts`` rebuilds this sampler from in a worker
        process (bake.pool): graph, mesh arrays, grid and lights pickle."""
        return (LightFieldSampler, self.graph, self.data, self.grid, self.lighting)

    @staticmethod
    def from_worker_parts(parts: tuple) -> LightFieldSampler:
        cls, graph, data, grid, lighting = parts
        return cls(graph, data, grid, lighting, warn=False)

    def depths(self) -> np.ndarray:
        """Depth along the grid's view direction of every mesh vertex (world space)."""
        m = np.asarray(self.data.matrix_world, dtype=np.float64)
        world = self.data.co @ m[:3, :3].T + m[:3, 3]
        return (world - self.grid.center) @ self.grid.forward

    def _probe(self) -> None:
        if self.domain.triangles == 0:
            return
        centre = self.domain.uv[:1].mean(axis=1)
        x = np.concatenate([centre, [[0.0, 0.0]]], axis=1)
        self._run(_arithmetic("point"), np.zeros(1, dtype=np.int64), x, x)

    # ----------------------------------------------------------------- evaluation
    def context(self, ar: Any, tri: np.ndarray, u, v, s, t) -> Context:
        ctx = self.domain.context(ar, tri, u, v,
                                  object_info={"lf:ambient": tuple(self.lighting.ambient)})
        c0, ks, kt = self.c0, self.ks, self.kt

        def camera() -> tuple:
            return tuple(s * float(ks[k]) + t * float(kt[k]) + float(c0[k]) for k in range(3))

        def view() -> tuple:
            C, P = camera(), ctx.attr("P")
            return tuple(ar.normalize(tuple(C[k] - P[k] for k in range(3))))

        ctx.providers["lf:camera"] = camera
        ctx.providers["I"] = view
        mesh_tri = self.domain.tri[tri]

        def lights() -> list:
            P = ctx.attr("P")
            return shading.incident(ar, self.lighting, P, ctx.n,
                                    lambda k: self.shadows.factor(ar, k, P, mesh_tri))

        ctx.providers["lf:lights"] = lights
        return ctx

    def _run(self, ar: Any, tri: np.ndarray, lo4: np.ndarray, hi4: np.ndarray) -> list:
        u, v, s, t = ar.inputs(lo4, hi4)
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return self.program.run_channels(ar, self.context(ar, tri, u, v, s, t))

    def points(self, uvst: np.ndarray) -> np.ndarray:
        """Radiance at each (u, v, s, t): (N, 4) → (N, C) float64, NaN off the mesh."""
        x = np.asarray(uvst, dtype=np.float64).reshape(-1, 4)
        tri, _ = self.domain.locate(x[:, :2])
        out = np.full((len(x), self.channels), np.nan)
        hit = np.flatnonzero(tri >= 0)
        if len(hit):
            vals = self._run(_arithmetic("point"), tri[hit], x[hit], x[hit])
            out[hit] = np.stack([np.broadcast_to(np.asarray(c, dtype=np.float64), (len(hit),))
                                 for c in vals], axis=1)
            self.point_samples += len(hit)
        return out

    def view_texture(self, view: int, resolution: int, offset=(0.5, 0.5)) -> np.ndarray:
        """Point-evaluated UV texture of one view: (res, res, C), row 0 at v = 0."""
        s, t = self.grid.grid_coords()[view]
        uv = pixel_centres(resolution, resolution, offset)
        x = np.concatenate([uv, np.tile([[s, t]], (len(uv), 1))], axis=1)
        return self.points(x).reshape(resolution, resolution, self.channels)

    def pair_boxes(self, lo4: np.ndarray, hi4: np.ndarray) -> tuple:
        """(region, tri, box_lo, box_hi) of every (region, triangle) pair of the boxes [lo4,
        hi4] (N, 4): their (u, v) part clipped to the triangle's bounding box."""
        region, tri, clo, chi = self.domain.pairs(lo4[:, :2], hi4[:, :2])
        return (region, tri, np.concatenate([clo, lo4[region, 2:]], axis=1),
                np.concatenate([chi, hi4[region, 2:]], axis=1))

    def evaluate_chunk(self, region: np.ndarray, tri: np.ndarray, blo: np.ndarray,
                       bhi: np.ndarray, method: str) -> PairModels:
        """One chunk of pairs (`pair_boxes`) evaluated in `method` together: bounds and
        affine models. Affine arithmetic condenses symbols over a chunk's rows, so a pair's
        result depends on its chunk; chunks are therefore cut the same way wherever they
        are evaluated (`pair_chunks`)."""
        ar = _arithmetic(method)
        m, C = len(region), self.channels
        forms = self._run(ar, tri, blo, bhi)
        lo, hi, c = np.empty((m, C)), np.empty((m, C)), np.empty((m, C))
        coef = np.empty((m, C, 4))
        rem = np.empty((m, C))
        for k, f in enumerate(forms):
            lo[:, k], hi[:, k], c[:, k], coef[:, k], rem[:, k] = _form_parts(ar, f, m)
        self.area_samples += m
        return PairModels(region, tri, blo, bhi, c, coef, lo, hi, rem)

    def pair_chunks(self, lo4: np.ndarray, hi4: np.ndarray, method: str,
                    chunk: int = CHUNK_PAIRS) -> list[tuple]:
        """The `evaluate_chunk` arguments of the boxes [lo4, hi4]: their pairs, `chunk` at a
        time in (region, triangle) order."""
        if method not in METHODS:
            raise ValueError(f"method {method!r} is not one of {METHODS}")
        lo4 = np.asarray(lo4, dtype=np.float64).reshape(-1, 4)
        hi4 = np.asarray(hi4, dtype=np.float64).reshape(-1, 4)
        pairs = self.pair_boxes(lo4, hi4)
        return [tuple(x[a:a + chunk] for x in pairs) + (method,)
                for a in range(0, len(pairs[0]), chunk)]

    def evaluate_pairs(self, lo4: np.ndarray, hi4: np.ndarray, method: str = "aa",
                       chunk: int = CHUNK_PAIRS) -> PairModels:
        """Every (region, triangle) pair of the boxes [lo4, hi4] evaluated in `method`:
        bounds and affine models, `chunk` pairs at a time."""
        chunks = self.pair_chunks(lo4, hi4, method, chunk)
        return PairModels.concat([self.evaluate_chunk(*c) for c in chunks], self.channels)

    def bounds(self, lo4: np.ndarray, hi4: np.ndarray, method: str = "aa",
               chunk: int = CHUNK_PAIRS) -> ViewBounds:
        """Certified bounds of the radiance over each 4D box: lo, hi each (N, C), NaN
        where the box meets no face; axis_weights (N, 4), the summed |coefficient| of the
        u, v, s, t symbols over channels (max over the box's triangles); view_dependence
        (N, C), the bound on the view-dependent deviation |a_s| + |a_t| + R per channel
        (see the module docstring)."""
        lo4 = np.asarray(lo4, dtype=np.float64).reshape(-1, 4)
        pm = self.evaluate_pairs(lo4, hi4, method, chunk)
        lo, hi, w, dep = join_regions(pm, len(lo4), self.channels)
        return ViewBounds(lo, hi, axis_weights=w, view_dependence=dep)


def shared_pairs(sampler: LightFieldSampler, call, lo4: np.ndarray, hi4: np.ndarray,
                 method: str = "aa", chunk: int = CHUNK_PAIRS) -> PairModels:
    """`sampler.evaluate_pairs` with its chunks shared out: `call(chunks)` runs
    `evaluate_chunk` on each (on worker processes' copies of the sampler, bake.pool's
    "pairs", and here) and returns the models in order. Chunks are cut as in one process,
    so the result is that of one process, bit for bit; a single chunk is evaluated here."""
    chunks = sampler.pair_chunks(lo4, hi4, method, chunk)
    if len(chunks) < 2:
        models = [sampler.evaluate_chunk(*c) for c in chunks]
    else:
        before = sampler.area_samples  # chunks evaluated here count themselves
        models = call(chunks)
        sampler.area_samples = before + sum(len(m.region) for m in models)
    return PairModels.concat(models, sampler.channels)


def join_regions(pm: PairModels, n: int, C: int):
    """Per region: union of the pairs' bounds, max of their axis weights and view
    dependence; NaN bounds (and zero weights) where a region has no pair."""
    lo = np.full((n, C), np.inf)
    hi = np.full((n, C), -np.inf)
    w = np.zeros((n, 4))
    dep = np.zeros((n, C))
    for k in range(C):
        np.minimum.at(lo[:, k], pm.region, pm.lo[:, k])
        np.maximum.at(hi[:, k], pm.region, pm.hi[:, k])
    if len(pm.region):
        aw = np.abs(pm.coef).sum(axis=1)  # (P, 4)
        for i in range(4):
            np.maximum.at(w[:, i], pm.region, aw[:, i])
        d = np.abs(pm.coef[:, :, 2]) + np.abs(pm.coef[:, :, 3]) + pm.rem
        # no value in the box differs from another by more than the bound's width: this
        # caps the remainder R when it is infinite or huge although the bound is tight
        # (e.g. a Mix Shader whose factor is exactly 0 over the box, times a glossy lobe
        # whose AA form blew up over a wide (s, t) range)
        d = np.minimum(d, np.where(pm.hi >= pm.lo, pm.hi - pm.lo, np.inf))
        for k in range(C):
            np.maximum.at(dep[:, k], pm.region, d[:, k])
    empty = lo > hi
    lo[empty], hi[empty] = np.nan, np.nan
    return lo, hi, w, dep
