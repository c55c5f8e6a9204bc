"""UDIM tiles: a mesh whose bake UVs span several unit squares bakes tile by tile.

Tile (i, j) is the UV square [i, i+1) x [j, j+1), numbered 1001 + i + 10 j, i in 0..9
(Blender's BKE_image_get_tile_from_pos). Blender's bake draws every triangle into every
tile of the image with the tile's offset subtracted, so a tile's domain is every triangle
whose UV box overlaps the tile, its bake UVs shifted into [0, 1]^2; the shader still reads
the unshifted UVs. The tiles baked are those some triangle overlaps.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .mesh import MeshData

FIRST = 1001
LAST = 2000  # Blender's largest UDIM tile number
TOKEN = "<UDIM>"  # Blender's file-name token for a tile number
# A triangle reaching less than this far into a tile (UV rounding at a tile border, far
# below a texel of an 8K tile) does not put that tile in the bake.
SLIVER = 1e-5


@dataclass(frozen=True)
class TileLayout:
    """The UDIM tiles a mesh's bake UVs cover and the triangles outside every tile."""

    tiles: tuple[int, ...]
    outside: int  # triangles reaching outside the UDIM range (u < 0, u > 10, v < 0)

    @property
    def tiled(self) -> bool:
        """Whether the bake is a tiled image (UVs beyond tile 1001)."""
        return self.tiles != (FIRST,) and bool(self.tiles)

    def warnings(self) -> list[str]:
        if not self.outside:
            return []
        return [f"{self.outside} triangle(s) reach outside the UDIM range (u from 0 to 10, "
                "v from 0 to 100), where nothing is baked: move their UVs into the tiles"]


def offset(tile: int) -> tuple[int, int]:
    """The UV offset (i, j) of tile number `tile`."""
    k = tile - FIRST
    return k % 10, k // 10


def layout(data: MeshData) -> TileLayout:
    """The tiles some triangle overlaps with positive area (sorted), and how many triangles
    reach outside the UDIM range."""
    tri, i, j = _overlaps(data)
    inside = _in_range(i, j)
    numbers = np.unique(FIRST + i[inside] + 10 * j[inside])
    return TileLayout(tuple(int(n) for n in numbers), len(np.unique(tri[~inside])))


def tile_data(data: MeshData, tile: int) -> MeshData:
    """`data` restricted to the triangles overlapping `tile`, baked through a copy of the
    bake UV map shifted by the tile's offset (the render map, which the shader reads, and
    every other map are unchanged)."""
    ti, tj = offset(tile)
    tri, i, j = _overlaps(data)
    keep = np.unique(tri[(i == ti) & (j == tj)])
    uv = data.uvs[data.bake_uv]
    name = f"{data.bake_uv}{TOKEN}{tile}"
    tangents = dict(data.tangents)
    if data.bake_uv in tangents:  # a shift leaves the tangent frames as they are
        tangents[name] = tangents[data.bake_uv]
    return replace(data, tri_loops=data.tri_loops[keep], smooth=data.smooth[keep],
                   uvs={**data.uvs, name: uv - np.array([ti, tj], dtype=uv.dtype)},
                   bake_uv=name, tangents=tangents)


def _in_range(i: np.ndarray, j: np.ndarray) -> np.ndarray:
    return (i >= 0) & (i < 10) & (j >= 0) & (FIRST + i + 10 * j <= LAST)


def _overlaps(data: MeshData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(triangle, i, j) for every non-degenerate triangle and unit UV square (i, j) whose
    interiors overlap: the squares its UV box reaches more than SLIVER into, less those an
    edge's line separates from it."""
    uv = np.asarray(data.uvs[data.bake_uv], dtype=np.float64)[data.tri_loops]  # (T, 3, 2)
    e1, e2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    area = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    tris = np.flatnonzero(np.abs(area) > 1e-14)
    i0 = np.floor(uv[tris].min(axis=1) + SLIVER).astype(np.int64)
    i1 = np.ceil(uv[tris].max(axis=1) - SLIVER).astype(np.int64) - 1
    span = np.maximum(i1 - i0 + 1, 1)
    count = span[:, 0] * span[:, 1]
    tri = np.repeat(tris, count)
    k = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    row = np.repeat(np.arange(len(tris)), count)
    i = i0[row, 0] + k % span[row, 0]
    j = i0[row, 1] + k // span[row, 0]
    corners = np.stack([i, j], axis=1)[:, None, :] + np.array([[0, 0], [1, 0], [0, 1], [1, 1]])
    p, sign = uv[tri], np.sign(area[tri])[:, None]
    separated = np.zeros(len(tri), dtype=bool)
    for a in range(3):  # a loop over the triangle's 3 edges
        b = (a + 1) % 3
        edge = p[:, b] - p[:, a]
        rel = corners - p[:, a, None, :]
        inner = sign * (edge[:, None, 0] * rel[..., 1] - edge[:, None, 1] * rel[..., 0])
        separated |= np.all(inner <= 0.0, axis=1)
    return tri[~separated], i[~separated], j[~separated]


def tokenized(path: str, tile: int) -> str:
    """A tile's file path with its number replaced by Blender's <UDIM> token."""
    head, sep, tail = str(path).rpartition(f".{tile}.")
    return f"{head}.{TOKEN}.{tail}" if sep else str(path)
