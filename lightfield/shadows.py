"""Shadows the object casts on itself: whether the segment from a surface point to a light
meets one of the object's own triangles, decided for whole regions.

A region's points lie in a box [P_lo, P_hi] (the bounds of its position forms). An
occluder triangle T' with unit normal n' and plane offset d' blocks a point X when the
segment from X to the light crosses T''s plane (σ (n'·X − d') < 0, σ the side the light
is on) and X is inside the three planes through T''s edges and the light (the cone from
the light through T'). Each test is a linear function of X, so its range over the box is
exact: centre value ± |w|·half-width. A region is *lit* when every occluder fails one test
over the whole box, *shadowed* when one occluder passes all of them over the whole box,
and otherwise undecided: its visibility is [0, 1] and the refinement goes on. A pair test
per (triangle, occluder) drops occluders that lie wholly behind the triangle's own plane
as seen from the light, so a convex mesh costs nothing. docs/lightfield.md, "Shadows".
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..shader_nodes.mesh import MeshData
from .shading import LightFieldWarning

MARGIN_REL = 2.0 ** -20  # of the mesh's size: the rounding of Cycles' float32 geometry
PAIR_CHUNK = 1 << 20     # (row, occluder) pairs per numpy pass
MAX_TRIANGLES = 20_000   # beyond this the (triangle, occluder) table is not built


@dataclass
class LightShadow:
    """One light's occluder tests: plane (T,3)+(T,), the light's side sign (T,), edge
    planes (T,3,3)+(T,3) (unit normals, oriented inward), and per self triangle the
    occluders that may block it, as CSR (indptr (T+1,), indices)."""

    sign: np.ndarray
    edge_normal: np.ndarray
    edge_offset: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    neighbour: np.ndarray  # per CSR entry: the occluder shares a vertex with the triangle


class Shadows:
    """The self-shadow tests of a mesh under a light list, built once per sampler."""

    def __init__(self, data: MeshData, lights: list) -> None:
        loops = data.tri_loops
        m = np.asarray(data.matrix_world, dtype=np.float64)
        self.verts = data.loop_vert[loops]  # (T, 3) vertex indices
        self.world = data.co[self.verts] @ m[:3, :3].T + m[:3, 3]  # (T, 3, 3)
        self.smooth = np.asarray(data.smooth, dtype=bool)
        size = float(np.ptp(self.world.reshape(-1, 3), axis=0).max()) if len(loops) else 1.0
        self.margin = MARGIN_REL * max(size, 1e-30)
        n = np.cross(self.world[:, 1] - self.world[:, 0], self.world[:, 2] - self.world[:, 0])
        length = np.linalg.norm(n, axis=1)
        self.live = length > 1e-30 * max(size, 1e-30) ** 2  # zero-area triangles block nothing
        self.normal = n / np.where(self.live, length, 1.0)[:, None]
        self.offset = np.einsum("ij,ij->i", self.normal, self.world[:, 0])
        enabled = len(loops) <= MAX_TRIANGLES
        if not enabled:
            warnings.warn(LightFieldWarning(
                f"object {data.name!r}: {len(loops)} triangles, more than {MAX_TRIANGLES}; "
                "its shadows on itself are not modelled (every light reaches every point)"),
                stacklevel=2)
        self.lights = [self._light(light) if enabled else None for light in lights]

    # ----------------------------------------------------------------- per light
    def _towards(self, light: Any, x: np.ndarray) -> np.ndarray:
        """The direction from points x (..., 3) towards the light (not normalised)."""
        if light.kind == "SUN":
            return np.broadcast_to(np.asarray(light.direction, dtype=np.float64), x.shape)
        return np.asarray(light.position, dtype=np.float64) - x

    def _side(self, light: Any) -> np.ndarray:
        """Per triangle, σ: +1 where the light is on the side of its normal, −1 behind, 0
        edge-on (within the margin)."""
        if light.kind == "SUN":
            side = self.normal @ np.asarray(light.direction, dtype=np.float64)
            tol = MARGIN_REL
        else:
            side = self.normal @ np.asarray(light.position, dtype=np.float64) - self.offset
            tol = self.margin
        return np.where(side > tol, 1.0, np.where(side < -tol, -1.0, 0.0))

    def _light(self, light: Any) -> LightShadow:
        w = self.world
        sign = self._side(light)
        normals, offsets = np.empty((len(w), 3, 3)), np.empty((len(w), 3))
        for e in range(3):
            a, b, c = w[:, e], w[:, (e + 1) % 3], w[:, (e + 2) % 3]
            mn = np.cross(b - a, self._towards(light, a))
            flip = np.einsum("ij,ij->i", mn, c - a) < 0
            mn[flip] *= -1.0
            ln = np.linalg.norm(mn, axis=1)
            normals[:, e] = mn / np.where(ln > 0, ln, 1.0)[:, None]
            offsets[:, e] = np.einsum("ij,ij->i", normals[:, e], a)
        indptr, indices, neighbour = self._may_block(sign, normals, offsets)
        return LightShadow(sign, normals, offsets, indptr, indices, neighbour)

    def _may_block(self, sign: np.ndarray, edge_normal: np.ndarray,
                   edge_offset: np.ndarray) -> tuple:
        """CSR of the occluders that may block some point of each triangle T: not itself,
        not degenerate, not wholly on the far side of T's plane from the light (a segment
        from T to the light stays on the light's side of that plane), and not wholly
        outside one of the planes through T's edges and the light (the segments from T to
        the light stay inside them)."""
        t = len(self.world)
        chunk = max(1, PAIR_CHUNK // max(8 * t, 1))
        rows, cols, near = [], [], []
        for a in range(0, t, chunk):
            sl = slice(a, min(a + chunk, t))
            g = np.einsum("ij,tkj->itk", self.normal[sl], self.world) - self.offset[sl, None, None]
            s = sign[sl, None, None]
            behind = np.all(s * g <= self.margin, axis=2) & (s[..., 0] != 0)
            e = (np.einsum("iej,tkj->ietk", edge_normal[sl], self.world)
                 - edge_offset[sl, :, None, None])
            outside = np.any(np.all(e < -self.margin, axis=3), axis=1)
            may = ~behind & ~outside & self.live[None, :]
            idx = np.arange(sl.start, sl.stop)
            may[idx - a, idx] = False
            r, c = np.nonzero(may)
            rows.append(r + a)
            cols.append(c)
            shared = (self.verts[r + a][:, :, None] == self.verts[c][:, None, :]).any(axis=(1, 2))
            near.append(shared)
        r = np.concatenate(rows) if rows else np.zeros(0, np.int64)
        c = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        indptr = np.zeros(t + 1, dtype=np.int64)
        np.add.at(indptr, r + 1, 1)
        return (np.cumsum(indptr), c.astype(np.int64),
                np.concatenate(near) if near else np.zeros(0, bool))

    # ----------------------------------------------------------------- per batch
    def visibility(self, index: int, p_lo: np.ndarray, p_hi: np.ndarray,
                   tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Light `index`'s visibility over boxes [p_lo, p_hi] (N, 3) on mesh triangles
        `tri` (N,): (lo, hi) each (N,), 1 lit, 0 shadowed, (0, 1) undecided. On a smooth
        triangle the occluders that share a vertex with it never count as a certain hit
        (Cycles moves a smooth surface's shadow-ray origin off the flat triangle)."""
        n = len(tri)
        ls = self.lights[index]
        count = (ls.indptr[tri + 1] - ls.indptr[tri]) if ls is not None else np.zeros(n, int)
        total = int(count.sum())
        if not total:
            return np.ones(n), np.ones(n)
        start = np.repeat(ls.indptr[tri] - np.cumsum(count) + count, count)
        row_all = np.repeat(np.arange(n), count)
        entry_all = start + np.arange(total)
        mid, half = 0.5 * (p_lo + p_hi), 0.5 * (p_hi - p_lo)
        maybe = np.zeros(n, dtype=bool)
        hit = np.zeros(n, dtype=bool)
        mu = self.margin
        for a in range(0, total, PAIR_CHUNK):
            row, entry = row_all[a:a + PAIR_CHUNK], entry_all[a:a + PAIR_CHUNK]
            occ = ls.indices[entry]
            c, h = mid[row], half[row]
            s = ls.sign[occ]
            f = s * (np.einsum("ij,ij->i", self.normal[occ], c) - self.offset[occ])
            fr = np.einsum("ij,ij->i", np.abs(self.normal[occ]), h)
            en = ls.edge_normal[occ]  # (P, 3, 3)
            e = np.einsum("ikj,ij->ik", en, c) - ls.edge_offset[occ]
            er = np.einsum("ikj,ij->ik", np.abs(en), h)
            clear = (f - fr >= -mu) | np.any(e + er < -mu, axis=1)
            sure = (s != 0) & (f + fr < -mu) & np.all(e - er > mu, axis=1)
            sure &= ~(ls.neighbour[entry] & self.smooth[tri[row]])
            maybe[row[~clear]] = True
            hit[row[sure]] = True
        lo = np.where(maybe, 0.0, 1.0)
        hi = np.where(hit, 0.0, 1.0)
        return lo, hi

    def factor(self, ar: Any, index: int, P: tuple, tri: np.ndarray) -> Any | None:
        """Light `index`'s visibility as a form of `ar` over the rows' positions P (3
        forms) on mesh triangles `tri`: None where every row is lit for certain; points
        are lit unless shadowed for certain."""
        ls = self.lights[index]
        if ls is None or not len(ls.indices):  # no table, or no occluder at all: all lit
            return None
        bounds = [ar.bounds(x) for x in P]
        n = len(tri)
        p_lo = np.stack([np.broadcast_to(np.asarray(b[0], dtype=np.float64), (n,)) for b in bounds],
                        axis=1)
        p_hi = np.stack([np.broadcast_to(np.asarray(b[1], dtype=np.float64), (n,)) for b in bounds],
                        axis=1)
        lo, hi = self.visibility(index, p_lo, p_hi, tri)
        if ar.name == "point":
            lo = hi
        if np.all(lo == 1.0):
            return None
        return ar.from_range(lo, hi)
