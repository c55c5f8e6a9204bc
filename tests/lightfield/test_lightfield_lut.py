"""The Principled specular-layer albedo table (Cycles' ggx_gen_schlick_ior_s, recomputed by
quadrature): stored values reproducible, trilinear reads, and rigorous AA enclosures."""

from __future__ import annotations

import numpy as np

from affine_bake.aa_core import arithmetic
from affine_bake.lightfield import principled_lut as L


def test_table_nodes_are_reproducible():
    tab = L.ior_s_table()
    assert tab.shape == (16, 16, 16) and 0.0 <= tab.min() and tab.max() <= 1.0
    for k, y, x in ((6, 10, 4), (15, 0, 15), (2, 15, 7)):
        eta = L._ior_from_f0(np.clip(k / 15, 1e-4, 0.99) ** 4)
        value = L.node_value(max(x / 15, 1e-4), max(y / 15, 1e-4), eta, n=224)
        assert abs(value - tab[k, y, x]) < 1e-6
        assert abs(L.read_points(x / 15, y / 15, k / 15) - tab[k, y, x]) < 1e-12


def test_affine_lookup_encloses_the_read():
    rng = np.random.default_rng(3)
    ar = arithmetic("aa")
    n = 200
    lo = rng.uniform(-0.2, 1.0, (n, 3))
    hi = lo + rng.uniform(0.0, 0.4, (n, 3)) * (rng.random((n, 3)) < 0.7)
    forms = ar.inputs(lo, hi)
    out = L.lookup(ar, *forms)
    olo, ohi = ar.bounds(out)
    t = rng.random((64, n, 3))
    x = lo + t * (hi - lo)
    vals = L.read_points(x[..., 0], x[..., 1], x[..., 2])
    assert np.all(vals >= olo - 1e-12) and np.all(vals <= ohi + 1e-12)
    # tight: a box inside one cell along cos only is nearly exact (linear there)
    f = ar.inputs(np.array([[0.3, 0.41, 0.45]]), np.array([[0.3, 0.46, 0.45]]))
    blo, bhi = ar.bounds(L.lookup(ar, *f))
    step = abs(L.read_points(0.3, 0.46, 0.45) - L.read_points(0.3, 0.41, 0.45))
    assert bhi - blo < 1.5 * step + 1e-5


def test_ggx_energy_tables_are_reproducible():
    """The stored Multiscatter GGX tables are what `ggx_energy.build_tables` computes the
    way Cycles' cycles_precompute parametrises them, and Ē is the 2μ-weighted mean of E."""
    from affine_bake.lightfield import ggx_energy as G

    E, eavg = G.tables()
    assert E.shape == (32, 32) and eavg.shape == (32,)
    assert 0.0 < E.min() and E.max() <= 1.0 and np.all(np.diff(eavg) <= 1e-6)
    for y, x in ((0, 31), (10, 5), (31, 20), (3, 17)):
        value = G.node_E(max(x / 31, 1e-4), max(y / 31, 1e-4))
        assert abs(value - E[y, x]) < 1e-6
    mu = (np.arange(2000) + 0.5) / 2000
    for x in (8, 20, 31):
        integral = np.mean(2 * mu * L_read(E, x / 31, mu))
        assert abs(integral - eavg[x]) < 2e-3  # table interpolation vs the exact integrand
    assert abs(G.node_E(1e-4, 0.5) - 1.0) < 1e-12  # a mirror below Cycles' α² threshold


def L_read(table, rough, mu):
    from affine_bake.lightfield import lut

    return lut.read(table, [np.full_like(mu, rough), mu])


def test_generic_lookup_encloses_1d_and_2d_reads():
    from affine_bake.lightfield import ggx_energy as G
    from affine_bake.lightfield import lut

    E, eavg = G.tables()
    rng = np.random.default_rng(5)
    for name in ("aa", "raa", "ia"):
        ar = arithmetic(name)
        n = 300
        lo = rng.uniform(-0.1, 1.0, (n, 2))
        hi = lo + rng.uniform(0.0, 0.5, (n, 2)) * (rng.random((n, 2)) < 0.8)
        forms = ar.inputs(lo, hi)
        for table, k in ((E, 2), (eavg, 1)):
            blo, bhi = ar.bounds(lut.enclose(ar, table, list(forms[:k])))
            t = rng.random((64, n, 2))
            x = lo + t * (hi - lo)
            vals = lut.read(table, [x[..., i] for i in range(k)])
            assert np.all(vals >= blo - 1e-12) and np.all(vals <= bhi + 1e-12)
    # the generic read is the 3D principled read
    z = rng.random((3, 50))
    assert np.allclose(lut.read(L.ior_s_table(), list(z)), L.read_points(*z), atol=1e-15)
    # and the Multiscatter compensation itself is a rigorous enclosure
    ar = arithmetic("aa")
    r, mu = ar.inputs(np.array([[0.3, 0.2], [0.55, 0.6]]), np.array([[0.45, 0.9], [0.6, 0.61]]))
    comp, _ = G.compensation(ar, r, mu, (0.8, 0.3, 1.0))
    pts = arithmetic("point")
    t = np.linspace(0, 1, 41)[None, :]
    rr = np.array([[0.3], [0.55]]) + t * np.array([[0.15], [0.05]])
    mm = np.array([[0.2], [0.6]]) + t * np.array([[0.7], [0.01]])
    R, M = np.broadcast_arrays(rr[:, :, None], mm[:, None, :])
    pc, _ = G.compensation(pts, R, M, (0.8, 0.3, 1.0))
    for c, p in zip(comp, pc, strict=True):
        clo, chi = ar.bounds(c)
        assert np.all(p.reshape(2, -1) >= clo[:, None] - 1e-12)
        assert np.all(p.reshape(2, -1) <= chi[:, None] + 1e-12)
