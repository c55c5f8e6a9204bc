"""Self-shadow tests without Blender: region verdicts contain the point verdicts, points
agree with a plain ray-triangle test, and a convex mesh has no occluders at all."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.lightfield.shading import Light
from affine_bake.lightfield.shadows import Shadows
from affine_bake.shader_nodes import mesh

W, H = 0.3, 0.5
VERTS = np.array([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0),
                  (-W, -W, 0), (W, -W, 0), (W, W, 0), (-W, W, 0),
                  (-W, -W, H), (W, -W, H), (W, W, H), (-W, W, H)], dtype=float)
QUADS = [(0, 1, 2, 3), (8, 9, 10, 11), (4, 5, 9, 8), (5, 6, 10, 9), (6, 7, 11, 10), (7, 4, 8, 11)]
SUN_DIR = np.array([0.35, -0.45, 0.82])
SUN = Light("SUN", direction=tuple(SUN_DIR / np.linalg.norm(SUN_DIR)))
POINT = Light("POINT", position=(1.2, -0.9, 1.4))


def box_on_floor(quads=QUADS) -> mesh.MeshData:
    """The floor with an open box on it (as tests/support/scenes.add_box_on_floor)."""
    tri_v = np.array([t for q in quads for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))])
    loop_vert = tri_v.ravel()
    uv = np.zeros((loop_vert.size, 2))
    for k in range(len(tri_v)):  # a UV cell per triangle (the tests below need no UVs)
        uv[3 * k:3 * k + 3] = [(k % 4, k // 4), (k % 4 + 0.9, k // 4), (k % 4, k // 4 + 0.9)]
    return mesh.MeshData(
        tri_loops=np.arange(loop_vert.size).reshape(-1, 3), smooth=np.zeros(len(tri_v), bool),
        loop_vert=loop_vert, co=VERTS, corner_normal=np.tile([0.0, 0.0, 1.0], (loop_vert.size, 1)),
        uvs={"UVMap": uv / 4.0}, colors={}, bake_uv="UVMap", render_uv="UVMap",
        matrix_world=np.eye(4), texspace_location=np.zeros(3), texspace_size=np.ones(3),
        name="box")


def ray_blocked(sh: Shadows, light: Light, x: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Möller–Trumbore against every other triangle: is the segment to the light hit?"""
    out = np.zeros(len(x), bool)
    for j, (a, b, c) in enumerate(sh.world):
        if light.kind == "SUN":
            d, tmax = np.broadcast_to(light.direction, x.shape), np.inf
        else:
            d, tmax = np.asarray(light.position) - x, 1.0
        e1, e2 = b - a, c - a
        p = np.cross(d, e2)
        det = p @ e1
        ok = np.abs(det) > 1e-12
        inv = 1.0 / np.where(ok, det, 1.0)
        s = x - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("ij,ij->i", q, d) * inv
        t = (q @ e2) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < tmax) & (tri != j)
        out |= hit
    return out


def on_triangles(sh: Shadows, rng, n: int):
    tri = rng.integers(0, len(sh.world), n)
    r = rng.random((n, 2))
    r = np.where(r.sum(axis=1, keepdims=True) > 1, 1 - r, r)
    w = sh.world[tri]
    return w[:, 0] + r[:, :1] * (w[:, 1] - w[:, 0]) + r[:, 1:] * (w[:, 2] - w[:, 0]), tri


@pytest.mark.parametrize("light", [SUN, POINT], ids=["sun", "point"])
def test_points_agree_with_ray_tests(light):
    sh = Shadows(box_on_floor(), [light])
    x, tri = on_triangles(sh, np.random.default_rng(1), 4000)
    lo, hi = sh.visibility(0, x, x, tri)
    ours = hi == 0.0
    truth = ray_blocked(sh, light, x, tri)
    assert 300 < truth.sum() < 3700  # the box shades part of the floor and itself
    assert np.count_nonzero(ours != truth) <= 2  # ties within the margin only


@pytest.mark.parametrize("light", [SUN, POINT], ids=["sun", "point"])
@pytest.mark.parametrize("size", [0.02, 0.1, 0.5])
def test_box_verdicts_contain_every_point(light, size):
    sh = Shadows(box_on_floor(), [light])
    rng = np.random.default_rng(2)
    x, tri = on_triangles(sh, rng, 3000)
    lo_box, hi_box = x - size * rng.random((len(x), 3)), x + size * rng.random((len(x), 3))
    lo, hi = sh.visibility(0, lo_box, hi_box, tri)
    for _ in range(8):  # points of each box on its triangle's plane: x itself and jitter
        p = x if _ == 0 else np.clip(x + size * (rng.random(x.shape) - 0.5), lo_box, hi_box)
        _, pv = sh.visibility(0, p, p, tri)
        assert np.all((pv >= lo) & (pv <= hi))
    assert np.count_nonzero(lo == hi) > 0.3 * len(x)  # most boxes are decided


def test_convex_mesh_has_no_occluders():
    sh = Shadows(box_on_floor(QUADS[:1]), [SUN, POINT])
    assert all(len(ls.indices) == 0 for ls in sh.lights)
    x, tri = on_triangles(sh, np.random.default_rng(3), 100)
    lo, hi = sh.visibility(0, x - 1, x + 1, tri)
    assert np.all(lo == 1.0) and np.all(hi == 1.0)
