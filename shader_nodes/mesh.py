"""The mesh is the domain: triangles in UV space carrying per-corner attributes.

Within one triangle every attribute Cycles interpolates (positions, generated coordinates,
UVs, colours, the unnormalised smooth normal) is an affine function of the bake UV (u, v),
so over a UV box clipped to a triangle it is exactly `ar.linear(c0, [(cu, u), (cv, v)])`.
Points are located in triangles, boxes paired with triangles, through a uniform grid of
triangle buckets over UV space (vectorised, no loop over points or regions).
bpy-free: `translate.extract_mesh` fills `MeshData` from Blender.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .program import Context

# Cycles interpolates attributes in float32 from float32 barycentrics: widen every
# interpolated attribute by this much relative to its largest corner magnitude.
INTERP_REL = 2e-6
# ... except a channel whose three corners hold one value that is Cycles' own float32 value
# at each vertex (`exact_channels`): its float32 interpolation, with weights that sum to 1
# within rounding, stays within 2 ulps of that value; this is twice that.
CONSTANT_REL = 2.0**-22
INSIDE_EPS = 1e-9


@dataclass
class MeshData:
    """Plain arrays of an evaluated mesh; loops are face corners.

    tri_loops (T, 3) loop indices of the triangles that use the baked material;
    smooth (T,); loop_vert (L,); co (V, 3) object-space positions; corner_normal (L, 3)
    object-space; uvs {name: (L, 2)}; colors {name: (L, 4)} linear RGBA; bake_uv the map
    points are given in; render_uv the map Cycles' "UV" outputs read; orco the
    undeformed positions (deform modifiers off) that generated coordinates use.
    """

    tri_loops: np.ndarray
    smooth: np.ndarray
    loop_vert: np.ndarray
    co: np.ndarray
    corner_normal: np.ndarray
    uvs: dict[str, np.ndarray]
    colors: dict[str, np.ndarray]
    bake_uv: str
    render_uv: str
    matrix_world: np.ndarray
    texspace_location: np.ndarray
    texspace_size: np.ndarray
    object_info: dict[str, Any] = field(default_factory=dict)
    name: str = ""
    orco: np.ndarray | None = None  # (V, 3) undeformed positions for generated coords
    # {uv map: (L, 4)} MikkTSpace tangent (object space) and bitangent sign per corner, over
    # the loop triangles as Cycles computes them
    tangents: dict[str, np.ndarray] = field(default_factory=dict)
    # (L, 4) the bake UV map's tangents as Blender computes them (quads given to MikkTSpace
    # whole), which its tangent-space normal bake converts with; None: as `tangents`
    bake_tangents: np.ndarray | None = None
    # the bake's barycentric differentials in texels (bake.cc bake_differentials): 0.5
    # before Blender 5.2, 1.0 from 5.2 (translate.bake_differential)
    bake_differential: float = 0.5
    # Cycles stores normals octahedral-packed in 2 x 16 bits (Blender 5.1+, packed_normals)
    packed_normals: bool = False
    default_color: str = ""  # the colour attribute an unnamed Color Attribute node reads


def _normalized(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(length > 0, length, 1.0)


def packed_normals(n: np.ndarray) -> np.ndarray:
    """Unit normals (..., 3) as Cycles stores and reads them from Blender 5.1: octahedral
    encoding in two 16-bit integers (util/types_normal.h packed_normal), float32 maths."""
    f = np.float32
    v = np.asarray(n, dtype=f)
    mu = f(65535.0)
    hmu = f(mu / f(2.0))
    inv_l1 = f(1.0) / (np.abs(v[..., 0]) + np.abs(v[..., 1]) + np.abs(v[..., 2]) + f(1e-6))
    vx, vy = v[..., 0] * inv_l1, v[..., 1] * inv_l1
    wrapx = (f(1.0) - np.abs(vy)) * np.copysign(f(1.0), vx)
    wrapy = (f(1.0) - np.abs(vx)) * np.copysign(f(1.0), vy)
    upper = v[..., 2] >= 0
    vx, vy = np.where(upper, vx, wrapx), np.where(upper, vy, wrapy)
    dx = np.floor(np.clip(vx * hmu + (hmu + f(0.5)), f(0.0), mu))
    dy = np.floor(np.clip(vy * hmu + (hmu + f(0.5)), f(0.0), mu))
    inv_hmu = f(2.0) / mu
    nx, ny = dx * inv_hmu - f(1.0), dy * inv_hmu - f(1.0)
    nz = f(1.0) - np.abs(nx) - np.abs(ny)
    t = np.maximum(-nz, f(0.0))
    nx = nx + np.where(nx > 0, -t, t)
    ny = ny + np.where(ny > 0, -t, t)
    inv_len = f(1.0) / np.sqrt(nx * nx + ny * ny + nz * nz)
    return np.stack([nx * inv_len, ny * inv_len, nz * inv_len], axis=-1).astype(np.float64)


def generated_coordinates(orco: np.ndarray, location: np.ndarray, size: np.ndarray
                          ) -> np.ndarray:
    """Generated coordinates of positions ``orco`` as Cycles computes them per vertex, in
    float32 (blender/util.h mesh_texture_space, then co * size - loc): the texture space
    maps to [0, 1], a flat axis (size 0) to 0.5."""
    f32 = np.float32
    size32 = np.asarray(size, dtype=f32)
    with np.errstate(divide="ignore"):
        scale = np.where(size32 != 0.0, f32(0.5) / size32, f32(0.0)).astype(f32)
    loc = (np.asarray(location, dtype=f32) * scale - f32(0.5)).astype(f32)
    return (np.asarray(orco, dtype=f32) * scale - loc).astype(np.float64)


def exact_channels(name: str, matrix_world: np.ndarray) -> np.ndarray:
    """(k,) True for the channels of corner attribute ``name`` whose corner values are the
    float32 values Cycles holds at the vertices: generated (`generated_coordinates`), UVs
    (Blender's float32), and a channel i of P and object coordinates where the object
    matrix neither moves nor mixes it (row and column i the unit vector: P_i = co_i, and
    the inverse transform gives it back unchanged)."""
    if name == "generated" or name.startswith("uv:"):
        return np.ones(3, dtype=bool)
    if name in ("P", "object"):
        m = np.asarray(matrix_world, dtype=np.float64)[:3]
        unit = np.eye(3, 4)
        return np.array([np.array_equal(m[i], unit[i]) and np.array_equal(m[:, i], unit[:, i])
                         for i in range(3)])
    return np.zeros(0, dtype=bool)


def corner_attributes(data: MeshData) -> dict[str, np.ndarray]:
    """Per triangle corner attributes (T, 3, k), as Cycles sees them (world space where
    Cycles is), plus "Ng" per triangle repeated on its corners."""
    loops = data.tri_loops
    m = data.matrix_world
    m3, t = m[:3, :3], m[:3, 3]
    obj = data.co[data.loop_vert[loops]]
    world = obj @ m3.T + t
    orco = obj if data.orco is None else data.orco[data.loop_vert[loops]]
    generated = generated_coordinates(orco, data.texspace_location, data.texspace_size)
    ng = _normalized(np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0]))
    if np.linalg.det(m3) < 0:
        ng = -ng
    normal_matrix = np.linalg.inv(m3).T
    n_cycles = data.corner_normal[loops]  # object space, as Cycles reads them
    if data.packed_normals:
        n_cycles = packed_normals(_normalized(n_cycles))
    n = _normalized(n_cycles @ normal_matrix.T)
    n = np.where(data.smooth[:, None, None], n, ng[:, None, :])
    attrs = {"P": world, "object": obj, "generated": generated, "N": n,
             "Ng": np.repeat(ng[:, None, :], 3, axis=1)}
    for name, uv in data.uvs.items():
        uvw = np.concatenate([uv[loops], np.zeros(loops.shape + (1,))], axis=-1)
        attrs[f"uv:{name}"] = uvw
    for name, rgba in data.colors.items():
        attrs[f"color:{name}"] = rgba[loops]
    # Object-space normal the tangent frames use: the corner normals on smooth triangles
    # (unnormalised interpolation), the true normal taken to object space on flat ones.
    # "N_object" is Blender's (the bake's tangent conversion: M^T Ng), "N_object_cycles"
    # Cycles' copy (the Normal Map: object_inverse_normal_transform normalises M^T Ng).
    flat = {"N_object": ng @ m3, "N_object_cycles": _normalized(ng @ m3)}
    for key, n_obj in (("N_object", data.corner_normal[loops]), ("N_object_cycles", n_cycles)):
        attrs[key] = np.where(data.smooth[:, None, None], n_obj, flat[key][:, None, :])
    for name, tan in data.tangents.items():
        attrs[f"tangent:{name}"] = tan[loops][..., :3]
        attrs[f"tangent_sign:{name}"] = tan[loops][..., 3:4]
    if data.bake_tangents is not None:
        attrs["tangent_bake"] = data.bake_tangents[loops][..., :3]
        attrs["tangent_sign_bake"] = data.bake_tangents[loops][..., 3:4]
    return attrs


@dataclass
class _Linear:
    """attr = c0 + cu * u + cv * v per triangle and channel, with a rounding radius."""

    c0: np.ndarray
    cu: np.ndarray
    cv: np.ndarray
    radius: np.ndarray
    constant: np.ndarray  # (T, k) the channel holds c0 +- radius (no rounding of its terms)


class MeshDomain:
    """Triangles of the baked material in bake-UV space, with affine attribute maps."""

    def __init__(self, data: MeshData, grid: int | None = None):
        self.data = data
        uv = data.uvs[data.bake_uv][data.tri_loops]  # (T, 3, 2)
        p0, e1, e2 = uv[:, 0], uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        self.valid = np.abs(det) > 1e-14
        keep = np.flatnonzero(self.valid)
        self.tri = keep  # domain triangle -> mesh triangle
        self.uv = uv[keep]
        self._bary = _barycentric_maps(p0[keep], e1[keep], e2[keep], det[keep])
        corners = corner_attributes(data)
        self.attributes = {name: self._linearize(vals[keep],
                                                 exact_channels(name, data.matrix_world))
                           for name, vals in corners.items()}
        self._widen_object_coordinates(corners["P"][keep])
        self.smooth = data.smooth[keep]
        self.lo = self.uv.min(axis=1)
        self.hi = self.uv.max(axis=1)
        self._build_grid(grid)

    @property
    def triangles(self) -> int:
        return len(self.tri)

    # ------------------------------------------------------------- affine maps
    def _widen_object_coordinates(self, world: np.ndarray) -> None:
        """Cycles computes object coordinates from float32 world positions `world` (T, 3, 3)
        (inverse object matrix times P): the rounding mixes the channels, so a channel
        that is 0 at every corner (a flat mesh's z) still moves, by up to
        INTERP_REL (sum_j |M^-1_ij| |P_j| + |(M^-1 t)_i|) in channel i, t the translation
        (0 for a channel that no other one mixes into and that is 0 at every corner: z of
        a flat mesh at the origin, which a Checker's nudge off cell edges must see as 0)."""
        obj = self.attributes["object"]
        m = self.data.matrix_world
        minv = np.linalg.inv(m[:3, :3])
        shift = np.abs(minv @ m[:3, 3])
        mixed = INTERP_REL * (np.abs(world).max(axis=1) @ np.abs(minv).T + shift)  # (T, 3)
        exact = exact_channels("object", m)
        obj.radius = np.where(exact, obj.radius, np.maximum(obj.radius, mixed))

    def _linearize(self, corners: np.ndarray, exact: np.ndarray) -> _Linear:
        """The affine map of per-corner values (T, 3, k), with the rounding radius of
        Cycles' float32 interpolation: INTERP_REL, or CONSTANT_REL where a channel that is
        ``exact`` (k,) holds one value at the three corners."""
        (a0, au, av), (b0, bu, bv) = self._bary
        d1 = corners[:, 1] - corners[:, 0]
        d2 = corners[:, 2] - corners[:, 0]
        c0 = corners[:, 0] + a0[:, None] * d1 + b0[:, None] * d2
        cu = au[:, None] * d1 + bu[:, None] * d2
        cv = av[:, None] * d1 + bv[:, None] * d2
        radius = INTERP_REL * np.abs(corners).max(axis=1)
        constant = np.zeros(radius.shape, dtype=bool)
        if exact.any():
            same = (corners[:, 1] == corners[:, 0]) & (corners[:, 2] == corners[:, 0])
            constant = same & exact[None, : corners.shape[2]]
            radius = np.where(constant, CONSTANT_REL * np.abs(corners[:, 0]), radius)
        return _Linear(c0, cu, cv, radius, constant)

    def barycentric(self, tri: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(N, 3) barycentric weights of (u, v) in domain triangles `tri`."""
        (a0, au, av), (b0, bu, bv) = self._bary
        l1 = a0[tri] + au[tri] * u + av[tri] * v
        l2 = b0[tri] + bu[tri] * u + bv[tri] * v
        return np.stack([1.0 - l1 - l2, l1, l2], axis=1)

    # ------------------------------------------------------------- grid
    def _build_grid(self, grid: int | None) -> None:
        t = self.triangles
        self.g = int(grid or min(max(int(np.sqrt(max(t, 1))), 1), 512))
        if t == 0:
            self.origin, self.cell = np.zeros(2), np.ones(2)
            self.cell_start = np.zeros(self.g * self.g + 1, dtype=np.int64)
            self.cell_tris = np.zeros(0, dtype=np.int64)
            return
        self.origin = self.lo.min(axis=0)
        extent = np.maximum(self.hi.max(axis=0) - self.origin, 1e-12)
        self.cell = extent / self.g
        i0, i1 = self._cell_range(self.lo, self.hi)
        tris, cells = _expand_ranges(i0, i1, self.g)
        order = np.argsort(cells, kind="stable")
        self.cell_tris = tris[order]
        counts = np.bincount(cells, minlength=self.g * self.g)
        self.cell_start = np.concatenate([[0], np.cumsum(counts)])

    def _cell_range(self, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        i0 = np.floor((lo - self.origin) / self.cell).astype(np.int64)
        i1 = np.floor((hi - self.origin) / self.cell).astype(np.int64)
        return np.clip(i0, 0, self.g - 1), np.clip(i1, 0, self.g - 1)

    def _candidates(self, i0: np.ndarray, i1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(query index, triangle) for every triangle bucketed in the queries' cell ranges."""
        query, cells = _expand_ranges(i0, i1, self.g)
        start, stop = self.cell_start[cells], self.cell_start[cells + 1]
        counts = stop - start
        q = np.repeat(query, counts)
        offs = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        return q, self.cell_tris[np.repeat(start, counts) + offs]

    # ------------------------------------------------------------- queries
    def locate(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(tri, bary) for each point: the last domain triangle containing it (Blender's
        bake rasteriser lets later faces overwrite earlier ones), -1 where none."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        n = len(uv)
        found = np.full(n, -1, dtype=np.int64)
        inside_grid = np.all((uv >= self.lo.min(axis=0) - INSIDE_EPS)
                             & (uv <= self.hi.max(axis=0) + INSIDE_EPS), axis=1) \
            if self.triangles else np.zeros(n, dtype=bool)
        idx = np.flatnonzero(inside_grid)
        if len(idx):
            i0, _ = self._cell_range(uv[idx], uv[idx])
            q, tri = self._candidates(i0, i0)
            pts = uv[idx[q]]
            bary = self.barycentric(tri, pts[:, 0], pts[:, 1])
            inside = np.all(bary >= -INSIDE_EPS, axis=1)
            np.maximum.at(found, idx[q[inside]], tri[inside])
        bary = np.full((n, 3), np.nan)
        hit = found >= 0
        bary[hit] = self.barycentric(found[hit], uv[hit, 0], uv[hit, 1])
        return found, bary

    def pairs(self, lo: np.ndarray, hi: np.ndarray):
        """(region, tri, clip_lo, clip_hi) for every region box and triangle whose UV
        bounding boxes overlap; clip = the box clipped to the triangle's bounding box."""
        lo = np.asarray(lo, dtype=np.float64).reshape(-1, 2)
        hi = np.asarray(hi, dtype=np.float64).reshape(-1, 2)
        empty = (np.zeros(0, dtype=np.int64),) * 2 + (np.zeros((0, 2)),) * 2
        if self.triangles == 0 or len(lo) == 0:
            return empty
        glo, ghi = self.lo.min(axis=0), self.hi.max(axis=0)
        idx = np.flatnonzero(np.all((hi >= glo) & (lo <= ghi), axis=1))
        if len(idx) == 0:
            return empty
        i0, i1 = self._cell_range(lo[idx], hi[idx])
        q, tri = self._candidates(i0, i1)
        key = np.unique(idx[q] * self.triangles + tri)
        region, tri = key // self.triangles, key % self.triangles
        clo = np.maximum(lo[region], self.lo[tri])
        chi = np.minimum(hi[region], self.hi[tri])
        ok = np.all(clo <= chi, axis=1) & ~self._separated(tri, clo, chi)
        return region[ok], tri[ok], clo[ok], chi[ok]

    def box_inside(self, tri: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(P,) True where the whole box [lo, hi] lies inside domain triangle ``tri`` (all
        four corners on the inner side of every edge or on it: a box along an island's
        border is inside; rounding can let a corner poke out by ~1e-16 of the edge)."""
        lo = np.asarray(lo, dtype=np.float64).reshape(-1, 2)
        hi = np.asarray(hi, dtype=np.float64).reshape(-1, 2)
        if not len(tri):
            return np.zeros(0, dtype=bool)
        inner, _ = self._corner_sides(tri, lo, hi)
        return np.all(inner >= 0.0, axis=(1, 2))

    def _corner_sides(self, tri: np.ndarray, lo: np.ndarray, hi: np.ndarray):
        """(inner (P, 3, 4), scale (P, 3)): for each triangle edge, the four box corners'
        signed cross products with it, positive on the triangle's side, and the
        magnitude of the opposite vertex's (twice the triangle's area)."""
        uv = self.uv[tri]  # (P, 3, 2)
        corners = np.stack([lo, np.stack([hi[:, 0], lo[:, 1]], 1), hi,
                            np.stack([lo[:, 0], hi[:, 1]], 1)], axis=1)  # (P, 4, 2)
        a, b, c = uv, np.roll(uv, -1, axis=1), np.roll(uv, -2, axis=1)
        edge = b - a  # (P, 3, 2): edge i runs from vertex i to vertex i + 1
        side_c = edge[..., 0] * (c[..., 1] - a[..., 1]) - edge[..., 1] * (c[..., 0] - a[..., 0])
        rel = corners[:, None, :, :] - a[:, :, None, :]  # (P, 3, 4, 2)
        side = edge[..., None, 0] * rel[..., 1] - edge[..., None, 1] * rel[..., 0]
        return side * np.sign(side_c)[..., None], np.abs(side_c)

    def clip_moments(self, tri: np.ndarray, lo: np.ndarray, hi: np.ndarray):
        """Area and centroid of each polygon B ∩ T (box [lo, hi], domain triangle
        ``tri``), with rigorous bounds on their floating-point error: (area, area_err,
        centroid (P, 2), centroid_err (P, 2)); the errors are inf where not bounded.

        Sutherland–Hodgman in the box-centred frame (mid = fl(lo/2 + hi/2), W the box
        half-width), vectorised over all pairs with at most ``_CLIP_MAX`` vertices.
        Error argument (eps = 2^-53): shifting the corners into the frame moves each by
        <= eps W (box) and <= eps S (triangle, S its largest |coordinate|), so the sets
        shifted differ from the exact ones within those bands of their boundaries. Each
        clip evaluates an edge function with error <= 5 eps |n|_1 (X + S) (X <= 2W bounds
        the polygon), so a vertex is classified as by a line within 8 eps (X + S) of
        the true one, and an intersection point x = a + s (b - a) (s from the computed
        values; the edge function is affine, so it is within that distance of the line,
        plus the rounding of s and of x) within h = 32 eps (X + S): the computed
        polygon differs from the exact clip only inside the h-band of that edge's line,
        of area <= 2h (D + 4h) within the box (D <= 3W its diagonal). The shoelace area
        and moment sums over <= 8 vertices round by <= 256 eps X^2 and 512 eps X^3; a
        moment also changes by <= X per unit of area moved. The centroid's error follows
        from |M/A - M'/A'| <= (|M - M'| + |M'/A'| |A - A'|) / (A' - |A - A'|)."""
        eps = 2.0**-53
        lo = np.asarray(lo, dtype=np.float64).reshape(-1, 2)
        hi = np.asarray(hi, dtype=np.float64).reshape(-1, 2)
        n = len(tri)
        mid = 0.5 * lo + 0.5 * hi
        blo, bhi = lo - mid, hi - mid
        w = np.maximum(np.abs(blo), np.abs(bhi)).max(axis=1)
        p = self.uv[tri] - mid[:, None, :]
        s = np.abs(p).max(axis=(1, 2))
        e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
        cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
        p[cw] = p[cw][:, [0, 2, 1]]  # counter-clockwise, so inside is on the left
        poly = np.zeros((n, _CLIP_MAX, 2))
        poly[:, :4] = np.stack([blo, np.stack([bhi[:, 0], blo[:, 1]], 1), bhi,
                                np.stack([blo[:, 0], bhi[:, 1]], 1)], axis=1)
        count, over = np.full(n, 4), np.zeros(n, dtype=bool)
        for i in range(3):
            a, b = p[:, i], p[:, (i + 1) % 3]
            poly, count = _clip_half_plane(poly, count, a, np.stack(
                [a[:, 1] - b[:, 1], b[:, 0] - a[:, 0]], axis=1))
            over |= count > _CLIP_MAX
            count = np.minimum(count, _CLIP_MAX)
        x = 2.0 * w
        h = 32.0 * eps * (x + s)
        ok = ~over & (h <= 0.25 * w)
        dt, db, d = eps * s, eps * w, 3.0 * w
        moved = (3.0 * 2.0 * h * (d + 4.0 * h) + 3.0 * (2.0 * dt * (d + 2.0 * dt)
                 + 4.0 * dt * dt) + 16.0 * db * w + 16.0 * db * db)
        area, mu, mv = _shoelace(poly, count)
        area_err = np.where(ok, moved + 256.0 * eps * x * x, np.inf) * (1.0 + 1e-6)
        m_err = (moved * x + 512.0 * eps * x**3) * (1.0 + 1e-6)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            den = area - area_err
            cent_rel = np.stack([mu, mv], axis=1) / area[:, None]
            cent = mid + cent_rel
            cent_err = ((m_err[:, None] + np.abs(cent_rel) * area_err[:, None])
                        / den[:, None] + 4.0 * eps * (np.abs(mid) + np.abs(cent_rel)))
        good = (ok & (den > 0))[:, None] & np.isfinite(cent_err)
        cent = np.where(np.isfinite(cent), cent, mid)  # an empty polygon: any point
        cent_err = np.where(good, cent_err, np.inf)
        return np.maximum(area, 0.0), area_err, cent, cent_err

    def island_labels(self) -> np.ndarray:
        """(T,) island label per domain triangle: connected components of triangles
        sharing an edge with coincident UVs at both ends (label propagation with pointer
        jumping: a loop over iterations, not over faces)."""
        t = self.triangles
        if t == 0:
            return np.zeros(0, dtype=np.int64)
        a = self.uv  # (T, 3, 2)
        b = np.roll(a, -1, axis=1)
        ends = np.stack([a, b], axis=2).reshape(t * 3, 2, 2)  # edge k of tri k // 3
        swap = (ends[:, 0, 0] > ends[:, 1, 0]) | ((ends[:, 0, 0] == ends[:, 1, 0])
                                                  & (ends[:, 0, 1] > ends[:, 1, 1]))
        ends[swap] = ends[swap][:, ::-1]
        key = np.ascontiguousarray(ends.reshape(t * 3, 4)) + 0.0  # -0.0 == 0.0
        _, edge_id = np.unique(key, axis=0, return_inverse=True)
        edge_id = np.asarray(edge_id).reshape(-1)
        owner = np.repeat(np.arange(t), 3)
        label = np.arange(t)
        while True:
            m = np.full(edge_id.max() + 1, t)
            np.minimum.at(m, edge_id, label[owner])
            new = label.copy()
            np.minimum.at(new, owner, m[edge_id])
            new = new[new]  # pointer jumping
            if np.array_equal(new, label):
                return label
            label = new

    def island_bboxes(self) -> np.ndarray:
        """(I, 4) (umin, vmin, umax, vmax) per UV island, islands ordered by label."""
        if self.triangles == 0:
            return np.zeros((0, 4))
        _, inv = np.unique(self.island_labels(), return_inverse=True)
        inv = np.asarray(inv).reshape(-1)
        k = inv.max() + 1
        lo = np.full((k, 2), np.inf)
        hi = np.full((k, 2), -np.inf)
        np.minimum.at(lo, inv, self.lo)
        np.maximum.at(hi, inv, self.hi)
        return np.concatenate([lo, hi], axis=1)

    def _separated(self, tri: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """True where a triangle edge's line separates the box from the triangle (the
        boxes' bounding-box overlap is already known): such pairs would only add the
        triangle's affine maps extrapolated outside it."""
        inner, scale = self._corner_sides(tri, lo, hi)
        tol = 1e-12 * (scale + 1.0)
        return np.any(np.all(inner < -tol[..., None], axis=2), axis=1)

    # ------------------------------------------------------------- contexts
    def context(self, ar: Any, tri: np.ndarray, u: Any, v: Any,
                object_info: dict[str, Any] | None = None) -> Context:
        """Geometry for a batch: triangles `tri` and forms u, v of the bake UV."""
        n = len(tri)
        providers: dict[str, Any] = {}
        for name, lin in self.attributes.items():
            providers[name] = _attribute_provider(ar, lin, tri, u, v)
        raw_n = providers.pop("N")
        providers["N_interp"] = raw_n
        providers["N"] = lambda: _normalize(ar, raw_n())
        ng = self.attributes["Ng"].c0[tri]
        providers["Ng"] = lambda: tuple(ar.const(ng[:, k], n) for k in range(3))
        providers["I"] = providers["N"]  # bake view: from above the surface, along N
        providers["uv"] = providers[f"uv:{self.data.render_uv}"]
        if f"color:{self.data.default_color}" in providers:
            providers["color"] = providers[f"color:{self.data.default_color}"]
        for kind in ("tangent", "tangent_sign"):  # render map (Normal Map), bake map
            for alias, uv_name in (("", self.data.render_uv), ("_bake", self.data.bake_uv)):
                if f"{kind}:{uv_name}" in providers and kind + alias not in providers:
                    providers[kind + alias] = providers[f"{kind}:{uv_name}"]
        info = dict(self.data.object_info)
        info.update(object_info or {})
        m = self.data.matrix_world
        info.setdefault("matrix_world", m)
        info.setdefault("matrix_world_inv", np.linalg.inv(m))
        bary = lambda: self._bary_forms(ar, tri, u, v)  # noqa: E731
        providers["barycentric"] = bary
        providers["bump_offsets"] = lambda: (
            lambda fw: self._bump_offsets(ar, tri, u, v, fw, object_info))
        return Context(n, providers, info)

    # Texel size (1/W, 1/H) of the bake whose ray differentials a Bump node uses.
    bump_texel: tuple[float, float] = (1.0 / 1024, 1.0 / 1024)

    def _bump_offsets(self, ar: Any, tri: np.ndarray, u: Any, v: Any, fw: float,
                      object_info: dict[str, Any] | None) -> tuple:
        """(ctx_dx, ctx_dy, dPdx, dPdy) as Cycles' bake sets up a Bump node's offsets.

        Blender's bake gives barycentric differentials of `data.bake_differential` texels
        (bake.cc bake_differentials: du_dx = 0.5 du/dx before 5.2, du/dx from 5.2);
        Cycles keeps only the compact dP =
        (|dPdx| + |dPdy|) / 2 (init_from_bake.h) and rebuilds dPdx, dPdy from it along
        make_orthonormals(Ng), and the barycentric differentials from those
        (differential_dudv_compact). So every offset point is the surface point
        P + fw dPdx (dPdy): positions, object coordinates and every interpolated attribute
        (UV, generated, normals) are read there."""
        share = self.data.bake_differential
        tw, th = self.bump_texel
        pos = self.attributes["P"]
        dpdx = share * tw * pos.cu[tri]
        dpdy = share * th * pos.cv[tri]
        compact = 0.5 * (np.linalg.norm(dpdx, axis=1) + np.linalg.norm(dpdy, axis=1))
        a, b = _orthonormals(self.attributes["Ng"].c0[tri])
        dx, dy = a * compact[:, None], b * compact[:, None]
        minv = np.linalg.inv(self.data.matrix_world)[:3, :3]
        centre = self.context(ar, tri, u, v, object_info)
        out = []
        for d in (dx, dy):
            du, dv = _solve_in_plane(pos.cu[tri], pos.cv[tri], fw * d)
            ctx = self.context(ar, tri, u + du, v + dv, object_info)
            dp, dobj = fw * d, fw * d @ minv.T
            ctx.providers["P"] = _shifted(centre, "P", dp)
            ctx.providers["object"] = _shifted(centre, "object", dobj)
            out.append(ctx)
        return out[0], out[1], dx, dy

    def _bary_forms(self, ar: Any, tri: np.ndarray, u: Any, v: Any) -> tuple:
        (a0, au, av), (b0, bu, bv) = self._bary
        l1 = ar.linear(a0[tri], [(au[tri], u), (av[tri], v)])
        l2 = ar.linear(b0[tri], [(bu[tri], u), (bv[tri], v)])
        return (1.0 - l1 - l2, l1, l2)


_CLIP_MAX = 8  # a box clipped by a triangle's 3 edges has at most 7 vertices


def _clip_half_plane(poly: np.ndarray, count: np.ndarray, a: np.ndarray,
                     nrm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One Sutherland–Hodgman step for every row: keep nrm . (x - a) >= 0 of the polygon
    poly[:count] (P, K, 2); returns the clipped polygons and their vertex counts (a
    count above K means the row overflowed; its vertices are then incomplete)."""
    rows, k = poly.shape[:2]
    j = np.arange(k)[None, :]
    valid = j < count[:, None]
    nxt = np.where(j + 1 < count[:, None], j + 1, 0)
    q = np.take_along_axis(poly, np.repeat(nxt[..., None], 2, axis=2), axis=1)
    rel = poly - a[:, None, :]
    d = nrm[:, None, 0] * rel[..., 0] + nrm[:, None, 1] * rel[..., 1]
    dq = np.take_along_axis(d, nxt, axis=1)
    keep, keep_q = d >= 0.0, dq >= 0.0
    cross = valid & (keep != keep_q)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(np.where(cross, d / (d - dq), 0.0), 0.0, 1.0)
    meet = poly + t[..., None] * (q - poly)
    pts = np.stack([poly, meet], axis=2).reshape(rows, 2 * k, 2)
    emit = np.stack([valid & keep, cross], axis=2).reshape(rows, 2 * k)
    pos = np.cumsum(emit, axis=1) - 1
    r, c = np.nonzero(emit & (pos < k))
    out = np.zeros_like(poly)
    out[r, pos[r, c]] = pts[r, c]
    return out, emit.sum(axis=1)


def _shoelace(poly: np.ndarray, count: np.ndarray):
    """(area, first moments about the origin in u and v) of each polygon poly[:count]."""
    k = poly.shape[1]
    j = np.arange(k)[None, :]
    valid = j < count[:, None]
    nxt = np.where(j + 1 < count[:, None], j + 1, 0)
    q = np.take_along_axis(poly, np.repeat(nxt[..., None], 2, axis=2), axis=1)
    x, y, qx, qy = poly[..., 0], poly[..., 1], q[..., 0], q[..., 1]
    cr = np.where(valid, x * qy - qx * y, 0.0)
    return (0.5 * cr.sum(axis=1), ((x + qx) * cr).sum(axis=1) / 6.0,
            ((y + qy) * cr).sum(axis=1) / 6.0)


def _attribute_provider(ar: Any, lin: _Linear, tri: np.ndarray, u: Any, v: Any):
    def channel(k: int) -> Any:
        c0, r = lin.c0[tri, k], lin.radius[tri, k]
        x = ar.linear(c0, [(lin.cu[tri, k], u), (lin.cv[tri, k], v)], r)
        constant = lin.constant[tri, k]
        if not constant.any():
            return x
        # a constant channel is c0 +- r exactly: its zero terms are not rounded in Cycles
        inf = np.inf
        return ar.intersect(x, np.where(constant, c0 - r, -inf), np.where(constant, c0 + r, inf))

    return lambda: tuple(channel(k) for k in range(lin.c0.shape[1]))


def _solve_in_plane(pu: np.ndarray, pv: np.ndarray, d: np.ndarray):
    """(du, dv) per row with pu du + pv dv = d, for d in the plane of pu, pv."""
    a, b, c = (pu * pu).sum(1), (pu * pv).sum(1), (pv * pv).sum(1)
    r1, r2 = (pu * d).sum(1), (pv * d).sum(1)
    det = a * c - b * b
    det = np.where(det == 0.0, 1.0, det)
    return (c * r1 - b * r2) / det, (a * r2 - b * r1) / det


def _shifted(ctx: Context, name: str, delta: np.ndarray):
    return lambda: tuple(x + delta[:, k] for k, x in enumerate(ctx.attr(name)))


def _orthonormals(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cycles make_orthonormals per row: a = normalize((1,1,1) x n) (or (-1,1,1) x n when
    all components are equal), b = n x a."""
    x, y, z = n[:, 0], n[:, 1], n[:, 2]
    same = (x == y) & (x == z)
    a = np.stack([z - y, np.where(same, x + z, x - z), np.where(same, -y - x, y - x)], 1)
    a = a / np.linalg.norm(a, axis=1, keepdims=True)
    return a, np.cross(n, a)


def _normalize(ar: Any, interp: tuple) -> tuple:
    """The shading normal: the normalised interpolated corner normal (on flat triangles the
    corners all hold the true normal, so this is the true normal)."""
    return tuple(ar.normalize(interp))


def _barycentric_maps(p0, e1, e2, det):
    """Affine maps (u, v) -> (l1, l2), the weights of corners 1 and 2, per triangle."""
    au, av = e2[:, 1] / det, -e2[:, 0] / det
    a0 = -(au * p0[:, 0] + av * p0[:, 1])
    bu, bv = -e1[:, 1] / det, e1[:, 0] / det
    b0 = -(bu * p0[:, 0] + bv * p0[:, 1])
    return (a0, au, av), (b0, bu, bv)


def _expand_ranges(i0: np.ndarray, i1: np.ndarray, g: int) -> tuple[np.ndarray, np.ndarray]:
    """For each item's inclusive cell rectangle [i0, i1] (x, y): (item, flat cell) rows."""
    w = i1[:, 0] - i0[:, 0] + 1
    h = i1[:, 1] - i0[:, 1] + 1
    counts = w * h
    item = np.repeat(np.arange(len(i0)), counts)
    k = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    ww = w[item]
    cx = i0[item, 0] + k % ww
    cy = i0[item, 1] + k // ww
    return item, cy * g + cx


def pixel_centres(width: int, height: int | None = None, offset=(0.5, 0.5)) -> np.ndarray:
    """UV coordinates of texel centres, row-major from v = 0 upward: (H*W, 2)."""
    height = height or width
    u = (np.arange(width) + offset[0]) / width
    v = (np.arange(height) + offset[1]) / height
    uu, vv = np.meshgrid(u, v)
    return np.stack([uu.ravel(), vv.ravel()], axis=1)
