"""Cycles' Perlin noise (kernel/svm/noise.h), 1D-4D, for every arithmetic.

Point evaluation mirrors the kernel in float32. Range evaluation bounds the noise on each
lattice cell a region's box covers, where it is a polynomial of the fractional coordinates:
`_region_range` by Taylor forms with fade linearised per axis (`cell_taylor_lin`),
`_region_range_ref` by subdivided interval and centred bounds (`cell_range`), an independent
reference for the tests and the noise benchmark. Boxes over more than `MAX_CELLS` cells per
axis get the global bound `NOISE_BOUND`.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from ._constants import F32
from .hash import hash_uint, hash_uint2, hash_uint3, hash_uint4

# OSL's experimental scale factors that map raw Perlin noise to about [-1, 1].
NOISE_SCALE = {1: 0.2500, 2: 0.6616, 3: 0.9820, 4: 0.8344}

# Proven bounds of |scaled signed noise| over all coordinates and gradient choices:
# Phi(f) = sum_c W_c(f) * max_g |g . (f - c)| (each corner picks its worst gradient)
# is <= these everywhere in the cell, by interval branch and bound
# (tests/shader_nodes/test_perlin_bounds.py::prove_global_bound). Maxima found: 1.0000, 0.99979,
# 1.01770, 1.28212; 4D is proven at 1.30, not tighter, within the search budget.
NOISE_BOUND = {1: 1.0005, 2: 1.0005, 3: 1.02, 4: 1.30}

# Boxes covering at most this many cells per axis are bounded cell by cell.
MAX_CELLS = {1: 4, 2: 3, 3: 2, 4: 2}
# Interval subdivisions per axis of each clipped cell box (rigorous range of the cell polynomial).
SUBDIV = {1: 8, 2: 6, 3: 4, 4: 3}
# Absolute slack over the float64 polynomial range for Cycles' float32 evaluation.
F32_SLACK = 2e-5

# One float32 ulp relative: how far Cycles' float32 coordinate may sit from ours.
F32_ULP = 2.0 ** -23

WRAP = 100000.0
WRAP_CORRECTION_AT = 1000000.0


# --------------------------------------------------------------------------- lattice
def _corner_hash(cells: list[np.ndarray]) -> np.ndarray:
    """lookup3 hash of integer lattice points (int64 arrays), as Cycles' hash_uintN."""
    fn = {1: hash_uint, 2: hash_uint2, 3: hash_uint3, 4: hash_uint4}[len(cells)]
    return fn(*[(c.astype(np.int64) & 0xFFFFFFFF).astype(np.uint32) for c in cells])


def gradient_coefficients(h: np.ndarray, dims: int) -> np.ndarray:
    """Gradient of a corner as per-axis coefficients (dims, N): grad(h, d) = sum G[i] * d[i].

    Cycles' grad1..grad4 select coordinates and signs from the low bits of the hash.
    """
    h = h.astype(np.int64)
    n = h.shape
    g = np.zeros((dims,) + n, dtype=np.float32)
    if dims == 1:
        hh = h & 15
        mag = 1.0 + (hh & 7)
        g[0] = np.where(hh & 8, -mag, mag)
        return g
    if dims == 2:
        hh = h & 7
        su = np.where(hh & 1, -1.0, 1.0)
        sv = np.where(hh & 2, -2.0, 2.0)
        small = hh < 4
        g[0] = np.where(small, su, sv)
        g[1] = np.where(small, sv, su)
        return g
    if dims == 3:
        hh = h & 15
        su = np.where(hh & 1, -1.0, 1.0)
        sv = np.where(hh & 2, -1.0, 1.0)
        u_axis = np.where(hh < 8, 0, 1)
        vt_axis = np.where((hh == 12) | (hh == 14), 0, 2)
        v_axis = np.where(hh < 4, 1, vt_axis)
        for axis in range(3):
            g[axis] = np.where(u_axis == axis, su, 0.0) + np.where(v_axis == axis, sv, 0.0)
        return g
    hh = h & 31
    su = np.where(hh & 1, -1.0, 1.0)
    sv = np.where(hh & 2, -1.0, 1.0)
    ss = np.where(hh & 4, -1.0, 1.0)
    u_axis = np.where(hh < 24, 0, 1)
    v_axis = np.where(hh < 16, 1, 2)
    s_axis = np.where(hh < 8, 2, 3)
    for axis in range(4):
        g[axis] = (np.where(u_axis == axis, su, 0.0) + np.where(v_axis == axis, sv, 0.0)
                   + np.where(s_axis == axis, ss, 0.0))
    return g


def _corners(dims: int) -> list[tuple[int, ...]]:
    """Corner offsets, bit i of the index = offset on axis i (x varies fastest)."""
    return [tuple((c >> i) & 1 for i in range(dims)) for c in range(1 << dims)]


def _offset(cell: list[np.ndarray], off: tuple[int, ...]) -> list[np.ndarray]:
    return [c + o for c, o in zip(cell, off, strict=True)]


# gradient_coefficients of every hash value its low bits can select: (values, d) float32
_GRAD_BITS = {1: 15, 2: 7, 3: 15, 4: 31}
GRADIENT_TABLE = {d: np.ascontiguousarray(gradient_coefficients(np.arange(bits + 1), d).T)
                  for d, bits in _GRAD_BITS.items()}


def cell_gradients(cell: list[np.ndarray]) -> np.ndarray:
    """Gradient coefficients of the 2^d corners of each region's cell: (2^d, d, N); one
    hash over all corners and a lookup in GRADIENT_TABLE."""
    dims = len(cell)
    n = cell[0].shape[0]
    corners = np.array(_corners(dims), dtype=np.int64)  # (C, d)
    points = [(c[None, :] + corners[:, i, None]).ravel() for i, c in enumerate(cell)]
    h = _corner_hash(points) & _GRAD_BITS[dims]
    return GRADIENT_TABLE[dims][h.astype(np.intp)].reshape(len(corners), n, dims).transpose(0, 2, 1)


# --------------------------------------------------------------------------- point (float32)
def _fade32(t: np.ndarray) -> np.ndarray:
    return t * t * t * (t * (t * F32(6.0) - F32(15.0)) + F32(10.0))


def wrap_point(p: np.ndarray) -> np.ndarray:
    """Cycles' precision wrap: fmod(p, 100000) plus 0.5 where |p| >= 1e6 (float32)."""
    p = np.asarray(p, dtype=F32)
    correction = np.where(np.abs(p) >= F32(WRAP_CORRECTION_AT), F32(0.5), F32(0.0)).astype(F32)
    return (np.fmod(p, F32(WRAP)) + correction).astype(F32)


def perlin_point(coords: list[np.ndarray]) -> np.ndarray:
    """Raw (unscaled) Perlin noise at float32 points, the kernel's arithmetic order."""
    dims = len(coords)
    q = [np.asarray(c, dtype=F32) for c in coords]
    fl = [np.floor(c) for c in q]
    cell = [f.astype(np.int64) for f in fl]
    frac = [(c - f).astype(F32) for c, f in zip(q, fl, strict=False)]
    values = []
    for off in _corners(dims):
        g = gradient_coefficients(_corner_hash(_offset(cell, off)), dims)
        d = [fr - F32(o) for fr, o in zip(frac, off, strict=False)]
        v = g[0] * d[0]
        for axis in range(1, dims):
            v = v + g[axis] * d[axis]
        values.append(v.astype(F32))
    for axis in range(dims):
        u = _fade32(frac[axis])
        values = [a + u * (b - a) for a, b in zip(values[0::2], values[1::2], strict=False)]
    return values[0].astype(F32)


def snoise_point(coords: list[np.ndarray]) -> np.ndarray:
    """Cycles' snoise_Nd at float32 points: wrapped, scaled signed noise (float32)."""
    dims = len(coords)
    r = perlin_point([wrap_point(c) for c in coords])
    return (F32(NOISE_SCALE[dims]) * r).astype(F32)


# --------------------------------------------------------------------------- ranges
def _wrap_shift(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-region constant shift that the precision wrap applies over [lo, hi], and where
    that shift is the same over the whole interval (no wrap discontinuity inside)."""
    def piece(x):
        r = np.fmod(x, WRAP)
        k = np.round((x - r) / WRAP)
        corr = np.where(np.abs(x) >= WRAP_CORRECTION_AT, 0.5, 0.0)
        return k, corr
    with np.errstate(invalid="ignore"):  # fmod(inf): an unbounded coordinate, not same
        klo, clo = piece(lo)
        khi, chi = piece(hi)
        same = (klo == khi) & (clo == chi) & np.isfinite(lo) & np.isfinite(hi)
        # a wrap piece [k*1e5, (k+1)*1e5): its right end maps back to 0, so a box touching
        # the upper end exactly is split; treat touching as crossing
        same &= ~((np.fmod(hi, WRAP) == 0.0) & (hi != lo) & (np.abs(hi) >= WRAP))
    shift = np.where(same, -klo * WRAP + clo, 0.0)
    return shift, same


def _fade(t: np.ndarray) -> np.ndarray:
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0)


def cell_range(grads: np.ndarray, a: np.ndarray, b: np.ndarray,
               subdiv: int | None = None, lin: np.ndarray | None = None,
               ) -> tuple[np.ndarray, np.ndarray]:
    """Rigorous range of the raw cell polynomial (minus lin . f if given) over boxes
    [a, b] inside the unit cell.

    grads: (2^d, d, N) gradient coefficients; a, b, lin: (d, N), 0 <= a <= b <= 1.
    The box is split into subdiv^d pieces; on each, the tighter of an interval bound
    (fade is monotone, corner terms linear) and a centred bound (value at the piece
    centre plus slope range times half-width) is taken, then the pieces are joined.
    Subtracting `lin` (the mean slope) gives the residual of a linearisation.
    """
    dims, n = a.shape
    subdiv = subdiv or SUBDIV[dims]
    idx = np.array(list(itertools.product(range(subdiv), repeat=dims)), dtype=np.float64).T
    steps = ((b - a) / subdiv)[:, None, :]
    pa = a[:, None, :] + steps * idx[:, :, None]  # (d, S^d, N)
    pb = np.minimum(pa + steps, b[:, None, :])
    fa, fb = _fade(pa), _fade(pb)
    lo = np.zeros(pa.shape[1:])
    hi = np.zeros(pa.shape[1:])
    for c, off in enumerate(_corners(dims)):
        wlo = np.ones_like(lo)
        whi = np.ones_like(lo)
        llo = np.zeros_like(lo)
        lhi = np.zeros_like(lo)
        for i, o in enumerate(off):
            if o:
                wlo, whi = wlo * fa[i], whi * fb[i]
            else:
                wlo, whi = wlo * (1.0 - fb[i]), whi * (1.0 - fa[i])
            g = grads[c, i].astype(np.float64)
            t0, t1 = g * (pa[i] - o), g * (pb[i] - o)
            llo += np.minimum(t0, t1)
            lhi += np.maximum(t0, t1)
        wlo = np.maximum(wlo, 0.0)
        lo += np.minimum(wlo * llo, whi * llo)
        hi += np.maximum(wlo * lhi, whi * lhi)
    if lin is not None:
        for i in range(dims):
            t0, t1 = lin[i][None, :] * pa[i], lin[i][None, :] * pb[i]
            lo -= np.maximum(t0, t1)
            hi -= np.minimum(t0, t1)
    # centred (mean-value) bound per piece: second order in the piece size
    k = pa.shape[1]
    flat = (dims, k * n)
    g_rep = np.broadcast_to(grads[:, :, None, :], grads.shape[:2] + (k, n))
    g_rep = g_rep.reshape(grads.shape[:2] + (k * n,))
    ca, cb = pa.reshape(flat), pb.reshape(flat)
    mid = 0.5 * (ca + cb)
    centre = cell_value(g_rep, mid)
    slo, shi = cell_slope_range(g_rep, ca, cb)
    if lin is not None:
        lin_rep = np.broadcast_to(lin[:, None, :], (dims, k, n)).reshape(flat)
        centre = centre - (lin_rep * mid).sum(axis=0)
        slo, shi = slo - lin_rep, shi - lin_rep
    half = 0.5 * (cb - ca)
    reach = (np.maximum(np.abs(slo), np.abs(shi)) * half).sum(axis=0)
    lo = np.maximum(lo, (centre - reach).reshape(k, n))
    hi = np.minimum(hi, (centre + reach).reshape(k, n))
    return lo.min(axis=0), hi.max(axis=0)


def cell_value(grads: np.ndarray, frac: np.ndarray) -> np.ndarray:
    """The raw cell polynomial at fractional coordinates frac (d, N), float64."""
    dims = frac.shape[0]
    values = [sum(grads[c, i].astype(np.float64) * (frac[i] - o) for i, o in enumerate(off))
              for c, off in enumerate(_corners(dims))]
    for axis in range(dims):
        u = _fade(frac[axis])
        values = [x + u * (y - x) for x, y in zip(values[0::2], values[1::2], strict=False)]
    return values[0]


def _fade_slope(t: np.ndarray) -> np.ndarray:
    return 30.0 * t * t * (t - 1.0) * (t - 1.0)


def _imul(alo, ahi, blo, bhi):
    """Interval product."""
    p = np.stack([alo * blo, alo * bhi, ahi * blo, ahi * bhi])
    return p.min(axis=0), p.max(axis=0)


def cell_slope_range(grads: np.ndarray, a: np.ndarray, b: np.ndarray,
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Interval bounds of the raw cell polynomial's partial derivatives over boxes [a, b]:
    (d, N) lo and hi. d/df_i sum_c W_c L_c = sum_c (dW_c/df_i L_c + W_c G_ci)."""
    dims, n = a.shape
    fa, fb = _fade(a), _fade(b)
    slo = np.minimum(_fade_slope(a), _fade_slope(b))
    shi = _fade_slope(np.clip(0.5, a, b))
    glo = np.zeros((dims, n))
    ghi = np.zeros((dims, n))
    for c, off in enumerate(_corners(dims)):
        wl = [fa[i] if o else 1.0 - fb[i] for i, o in enumerate(off)]
        wh = [fb[i] if o else 1.0 - fa[i] for i, o in enumerate(off)]
        g = grads[c].astype(np.float64)
        t0 = [g[i] * (a[i] - o) for i, o in enumerate(off)]
        t1 = [g[i] * (b[i] - o) for i, o in enumerate(off)]
        llo = sum(np.minimum(x, y) for x, y in zip(t0, t1, strict=False))
        lhi = sum(np.maximum(x, y) for x, y in zip(t0, t1, strict=False))
        for i, o in enumerate(off):
            plo, phi = np.ones(n), np.ones(n)
            for j in range(dims):
                if j != i:
                    plo, phi = plo * np.maximum(wl[j], 0.0), phi * wh[j]
            dlo, dhi = (slo[i] * plo, shi[i] * phi) if o else (-shi[i] * phi, -slo[i] * plo)
            t_lo, t_hi = _imul(dlo, dhi, llo, lhi)
            w_lo, w_hi = _imul(plo * np.maximum(wl[i], 0.0), phi * wh[i], g[i], g[i])
            glo[i] += t_lo + w_lo
            ghi[i] += t_hi + w_hi
    return glo, ghi


def raw_noise_f64(coords: list[np.ndarray]) -> np.ndarray:
    """Raw Perlin noise in float64 (the exact polynomial the kernel rounds)."""
    cell = [np.floor(c) for c in coords]
    frac = np.stack([c - f for c, f in zip(coords, cell, strict=False)])
    return cell_value(cell_gradients([c.astype(np.int64) for c in cell]), frac)


def _region_range_ref(qlo: list[np.ndarray], qhi: list[np.ndarray], ok: np.ndarray) -> tuple:
    """Rigorous range of scaled noise over boxes [qlo, qhi] (wrapped coordinates), joined
    over the cells they cover; global bound where the box covers too many cells.

    Also a linearisation for boxes bounded cell by cell (`small`): slope (d, N), the
    mean slope over the box, and the range [res_lo, res_hi] of the residual
    noise(q) - slope . (q - centre) over the box.
    Returns (lo, hi, slope, res_lo, res_hi, small).
    """
    dims = len(qlo)
    n = qlo[0].shape[0]
    scale = NOISE_SCALE[dims]
    bound = NOISE_BOUND[dims]
    c_lo = [np.floor(x) for x in qlo]
    span = np.stack([np.floor(h) - c + 1 for c, h in zip(c_lo, qhi, strict=True)])  # (d, N)
    small = ok & np.all(span <= MAX_CELLS[dims], axis=0)
    lo, hi = np.full(n, -bound), np.full(n, bound)
    slope = np.zeros((dims, n))
    res_lo, res_hi = lo.copy(), hi.copy()
    idx = np.nonzero(small)[0]
    if not idx.size:
        return lo, hi, slope, res_lo, res_hi, small
    pieces = []
    for off in itertools.product(range(MAX_CELLS[dims]), repeat=dims):
        present = np.all(np.stack([off[i] < span[i, idx] for i in range(dims)]), axis=0)
        if present.any():
            j = idx[present]
            cell = np.stack([c_lo[i][j] + off[i] for i in range(dims)])
            a = np.stack([np.clip(qlo[i][j] - cell[i], 0.0, 1.0) for i in range(dims)])
            b = np.stack([np.clip(qhi[i][j] - cell[i], 0.0, 1.0) for i in range(dims)])
            pieces.append((present, cell, a, b, cell_gradients(list(cell.astype(np.int64)))))
    k = idx.size
    rlo, rhi = np.full(k, np.inf), np.full(k, -np.inf)
    slo, shi = np.full((dims, k), np.inf), np.full((dims, k), -np.inf)
    for present, _, a, b, grads in pieces:
        plo, phi = cell_range(grads, a, b)
        rlo[present] = np.minimum(rlo[present], plo)
        rhi[present] = np.maximum(rhi[present], phi)
        dlo, dhi = cell_slope_range(grads, a, b)
        slo[:, present] = np.minimum(slo[:, present], dlo)
        shi[:, present] = np.maximum(shi[:, present], dhi)
    lin = 0.5 * (slo + shi)
    centre = np.stack([0.5 * (qlo[i][idx] + qhi[i][idx]) for i in range(dims)])
    elo, ehi = np.full(k, np.inf), np.full(k, -np.inf)
    for present, cell, a, b, grads in pieces:
        lp = lin[:, present]
        plo, phi = cell_range(grads, a, b, lin=lp)
        shift = (lp * (cell - centre[:, present])).sum(axis=0)
        elo[present] = np.minimum(elo[present], plo - shift)
        ehi[present] = np.maximum(ehi[present], phi - shift)
    lo[idx] = np.maximum(scale * rlo - F32_SLACK, -bound)
    hi[idx] = np.minimum(scale * rhi + F32_SLACK, bound)
    slope[:, idx] = scale * lin
    res_lo[idx] = scale * elo - F32_SLACK
    res_hi[idx] = scale * ehi + F32_SLACK
    return lo, hi, slope, res_lo, res_hi, small


# --------------------------------------------------------------------------- Taylor forms
# Sub-pieces evaluated per Taylor batch (bounds the size of the temporaries).
TAYLOR_CHUNK = 4096


def _fade_d1(t: np.ndarray) -> np.ndarray:
    s = t * (1.0 - t)
    return 30.0 * s * s


def _contract(mid: np.ndarray, p: list, q: list) -> np.ndarray:
    """Contract corner tensors (S, 2, ..., 2, N) (axis 1 = the highest coordinate) one
    coordinate at a time: T -> p T[0] + q T[1] (a lerp at u: p = 1 - u, q = u; a
    derivative: p = -1, q = 1). p, q: per coordinate, (S, N) arrays."""
    dims = mid.ndim - 2
    for i in range(dims - 1, -1, -1):
        m0, m1 = mid[:, 0], mid[:, 1]
        sh = (p[i].shape[0],) + (1,) * (m0.ndim - 2) + (p[i].shape[1],)
        mid = p[i].reshape(sh) * m0 + q[i].reshape(sh) * m1
    return mid


# --------------------------------------------------------------------------- linearised fade
# Pieces up to this width are bounded by one linearised-fade Taylor form (`cell_taylor_lin`);
# wider ones are split on each axis wider than [0]: into 2 (up to [1]) or 3 (1D only).
# 0.25 keeps test_region_range_fast_vs_reference at width 0.3 at <= 1.2 (limit 1.5).
LIN_SPLIT = (0.25, 0.5)
LIN_MAX_SPLIT = {1: 3, 2: 2, 3: 2, 4: 2}


def fade_linearisation(a: np.ndarray, b: np.ndarray) -> tuple:
    """fade(f) = alpha + beta (f - m) + e(f) on [a, b], m = (a + b) / 2, |e| <= delta exactly.

    beta is the secant slope (fade'(m) for a point), e's range comes from its ends and
    its critical points, the roots of fade'(f) = beta: f (1 - f) = sqrt(beta / 30), i.e.
    f = (1 +- sqrt(1 - 4 sqrt(beta / 30))) / 2; alpha recentres e. Returns (alpha, beta,
    delta)."""
    m = 0.5 * (a + b)
    w = b - a
    fa, fb, fm = _fade(a), _fade(b), _fade(m)
    pos = w > 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        beta = np.where(pos, (fb - fa) / np.where(pos, w, 1.0), _fade_d1(m))
    ea = fa - fm + beta * (m - a)  # e(a) = e(b) for the secant slope
    lo, hi = np.minimum(ea, 0.0), np.maximum(ea, 0.0)
    disc = 1.0 - 4.0 * np.sqrt(np.clip(beta, 0.0, None) / 30.0)
    root = np.sqrt(np.clip(disc, 0.0, None))
    for c in (0.5 * (1.0 - root), 0.5 * (1.0 + root)):
        inside = (a < c) & (c < b)
        ec = _fade(c) - fm - beta * (c - m)
        lo = np.where(inside, np.minimum(lo, ec), lo)
        hi = np.where(inside, np.maximum(hi, ec), hi)
    return fm + 0.5 * (lo + hi), beta, 0.5 * (hi - lo)


def _contract_tree(sources: list, requests: list, ulo: np.ndarray, uhi: np.ndarray) -> tuple:
    """Interval contractions of corner tensors, sharing partial results.

    sources: (mid, rad) pairs, each (2^d, N) over the corners (bit i = axis i). Each
    request (s, axes) asks for source s contracted with the derivative T[1] - T[0] on
    the axes in `axes` and the lerp (1 - u) T[0] + u T[1], u in [ulo_i, uhi_i] (any
    reals), on the others. Axes are contracted from the highest down, and a partial
    contraction is computed once for all requests that share it. A lerp of midpoints
    m0, m1 and radii r0, r1 gets centre m0 + u_mid (m1 - m0) and radius
    u_rad |m1 - m0| + max over the ends of u of |1 - u| r0 + |u| r1 (that radius is
    convex in u); a derivative the exact difference. Returns (mid, rad),
    (len(requests), N)."""
    dims = ulo.shape[0]
    # level state: stacked tensors (K, 2^i, N) and the key (s, derivative axes >= i) of each
    mid = np.stack([s[0] for s in sources])
    rad = np.stack([s[1] for s in sources])
    keys = [(s, ()) for s in range(len(sources))]
    reqs = [(s, tuple(sorted(ax))) for s, ax in requests]
    for i in range(dims - 1, -1, -1):
        half = 1 << i
        pos = {k: j for j, k in enumerate(keys)}
        want_l, want_d = [], []
        for s, ax in reqs:
            parent = (s, tuple(a for a in ax if a > i))
            child = (s, tuple(a for a in ax if a >= i))
            (want_d if i in ax else want_l).append((pos[parent], child))
        want_l = list(dict.fromkeys(want_l))
        want_d = list(dict.fromkeys(want_d))
        new_keys, mids, rads = [], [], []
        if want_l:
            sel = np.array([p for p, _ in want_l])
            m0, m1 = mid[sel, :half], mid[sel, half:]
            r0, r1 = rad[sel, :half], rad[sel, half:]
            u0, u1 = ulo[i], uhi[i]
            dm = m1 - m0
            mids.append(m0 + (0.5 * (u0 + u1)) * dm)
            p0 = np.abs(1.0 - u0) * r0 + np.abs(u0) * r1
            p1 = np.abs(1.0 - u1) * r0 + np.abs(u1) * r1
            rads.append(np.maximum(p0, p1) + (0.5 * (u1 - u0)) * np.abs(dm))
            new_keys += [k for _, k in want_l]
        if want_d:
            sel = np.array([p for p, _ in want_d])
            mids.append(mid[sel, half:] - mid[sel, :half])
            rads.append(rad[sel, half:] + rad[sel, :half])
            new_keys += [k for _, k in want_d]
        mid = np.concatenate(mids) if len(mids) > 1 else mids[0]
        rad = np.concatenate(rads) if len(rads) > 1 else rads[0]
        keys = new_keys
    pos = {k: j for j, k in enumerate(keys)}
    sel = np.array([pos[r] for r in reqs])
    return mid[sel, 0], rad[sel, 0]


def cell_taylor_lin(grads: np.ndarray, a: np.ndarray, b: np.ndarray,
                    const: np.ndarray | None = None) -> tuple:
    """Taylor form of the raw cell polynomial over boxes [a, b] with fade linearised.

    grads: (2^d, d, N) gradient coefficients; a, b: (d, N), 0 <= a <= b <= 1; const:
    (2^d, N) added to each corner's linear function (an axis folded away by
    `fold_flat_axes`), or None. Returns
    (m, v, g, qlo, qhi, wlo, whi): the box centre m (d, N), the value v (N,) and gradient
    g (d, N) there of R below (not of the noise itself), [qlo, qhi] containing
    noise(f) - v - g . (f - m) and [wlo, whi] containing noise(f) - v for every f in the
    box. Rounding is left to the caller's slack.

    N(f) = P(u, f) = sum_c W_c(u) L_c(f), W_c multilinear in u = fade(f). Per axis
    u_i = l_i(f_i) + e_i, l_i = alpha_i + beta_i (f_i - m_i), |e_i| <= delta_i exactly
    (`fade_linearisation`). As P is linear in each u_k, changing u_k to l_k one axis at a
    time gives N(f) - R(f) = sum_k e_k D_k(...), R(f) = P(l(f), f), D_k = dP/du_k at
    mixed arguments in the hull U of [fade(a), fade(b)] and l([a, b]); so
    |N - R| <= sum_k delta_k |D_k(U, box)|. R is quadratic per axis with
    R_ii = 2 beta_i E_ii and R_ij = beta_i beta_j F_ij + beta_i E_ij + beta_j E_ji
    (E_ij = sum dW_c/du_i g_cj, F_ij = sum d2W_c/du_i du_j L_c), bounded over U and the
    box by exact-hull contractions; no fade'' and no interval fade'.
    """
    dims, n = a.shape
    ncorner = 1 << dims
    g64 = grads.astype(np.float64)  # (C, d, N)
    m = 0.5 * (a + b)
    h = 0.5 * (b - a)
    alpha, beta, delta = fade_linearisation(a, b)
    lm = corner_values(g64, m)  # L_c(m)
    if const is not None:
        lm += const
    lr = np.abs(g64[:, 0]) * h[0]  # radius of L_c over the box
    for i in range(1, dims):
        lr += np.abs(g64[:, i]) * h[i]
    shp = (2,) * dims + (n,)
    gt = np.ascontiguousarray(g64.transpose(1, 0, 2))  # (d, C, N)
    # --- R at the centre: v = P(alpha, m), D_i(alpha, m), E0_i(alpha) = sum_c W_c g_ci
    ns = 1 + 2 * dims
    tens = np.empty((ns, ncorner, n))
    tens[: 1 + dims] = lm
    tens[1 + dims:] = gt
    p, q = [], []
    for i in range(dims):
        pi = np.empty((ns, n))
        qi = np.empty((ns, n))
        pi[:] = 1.0 - alpha[i]
        qi[:] = alpha[i]
        pi[1 + i] = -1.0
        qi[1 + i] = 1.0
        p.append(pi)
        q.append(qi)
    res = _contract(tens.reshape((ns,) + shp), p, q)
    res = res.reshape(ns, n)
    v = res[0]
    g = beta * res[1:1 + dims] + res[1 + dims:]
    # --- interval D_i, F_ij (on L) and E_ij (on G_j) over U and the box
    ulo = np.minimum(_fade(a), alpha - beta * h)
    uhi = np.maximum(_fade(b), alpha + beta * h)
    pairs = [(i, j) for i in range(dims) for j in range(i + 1, dims)]
    nl = dims + len(pairs)
    sources = [(lm, lr)] + [(gt[j], np.zeros_like(lm)) for j in range(dims)]
    requests = ([(0, (i,)) for i in range(dims)] + [(0, pr) for pr in pairs]
                + [(1 + j, (i,)) for i in range(dims) for j in range(dims)])
    hm, hr = _contract_tree(sources, requests, ulo, uhi)
    # fade linearisation error: sum_k delta_k |D_k|
    lin_err = (delta * (np.abs(hm[:dims]) + hr[:dims])).sum(axis=0)
    qlo = -lin_err
    qhi = lin_err.copy()
    wlo = -lin_err
    whi = lin_err.copy()
    for i in range(dims):
        k = nl + i * dims + i
        hmid, hrad = 2.0 * beta[i] * hm[k], 2.0 * beta[i] * hr[k]
        hh = 0.5 * h[i] * h[i]
        qlo += np.minimum(0.0, (hmid - hrad) * hh)
        qhi += np.maximum(0.0, (hmid + hrad) * hh)
        gh = np.abs(g[i]) * h[i]
        ylo, yhi = np.full(n, np.inf), np.full(n, -np.inf)
        for c in (hmid - hrad, hmid + hrad):
            ylo = np.minimum(ylo, np.minimum(gh, -gh) + c * hh)
            yhi = np.maximum(yhi, gh + c * hh)
            inside = np.abs(g[i]) < np.abs(c) * h[i]
            if inside.any():
                with np.errstate(divide="ignore", invalid="ignore"):
                    vtx = np.where(inside, -0.5 * g[i] * g[i] / np.where(inside, c, 1.0), 0.0)
                ylo = np.where(inside, np.minimum(ylo, vtx), ylo)
                yhi = np.where(inside, np.maximum(yhi, vtx), yhi)
        wlo += ylo
        whi += yhi
    for k, (i, j) in enumerate(pairs):
        bij = beta[i] * beta[j]
        eij, eji = nl + i * dims + j, nl + j * dims + i
        cm = bij * hm[dims + k] + beta[i] * hm[eij] + beta[j] * hm[eji]
        cr = bij * hr[dims + k] + beta[i] * hr[eij] + beta[j] * hr[eji]
        t = (np.abs(cm) + cr) * (h[i] * h[j])
        qlo -= t
        qhi += t
        wlo -= t
        whi += t
    wlo = np.maximum(wlo, qlo - (np.abs(g) * h).sum(axis=0))
    whi = np.minimum(whi, qhi + (np.abs(g) * h).sum(axis=0))
    return m, v, g, qlo, qhi, wlo, whi


def _split_pieces_axes(a: np.ndarray, b: np.ndarray, counts: tuple) -> tuple:
    """Each box [a, b] (d, P) split into counts[i] equal pieces on axis i:
    (d, P * prod(counts)), piece-major within each box."""
    dims, npc = a.shape
    idx = np.array(list(itertools.product(*[range(c) for c in counts])), dtype=np.float64).T
    cnt = np.array(counts, dtype=np.float64)[:, None, None]
    step = (b - a)[:, :, None] / cnt
    pa = a[:, :, None] + step * idx[:, None, :]
    pb = np.where(idx[:, None, :] == cnt - 1, b[:, :, None], pa + step)
    return pa.reshape(dims, -1), pb.reshape(dims, -1)


# Axes narrower than this (in cells) on every piece of a Taylor batch are folded away.
FLAT_WIDTH = 4e-3
# Per dimension: max over corners of sum_i |g_ci| and of |g_ci| (Cycles' gradients)
GRAD_SUM = {1: 8.0, 2: 3.0, 3: 2.0, 4: 3.0}
GRAD_MAX = {1: 8.0, 2: 2.0, 3: 1.0, 4: 1.0}
FADE_D2_MAX = 5.7736  # max |fade''| on [0, 1]: 10 / sqrt(3), rounded up


def corner_values(g: np.ndarray, f: np.ndarray) -> np.ndarray:
    """L_c(f) = sum_i g_ci (f_i - o_ci) for every corner c: g (C, d, N), f (d, N) -> (C, N)."""
    offs = np.array(_corners(f.shape[0]), dtype=np.float64)  # (C, d)
    out = g[:, 0] * (f[0] - offs[:, 0, None])
    for i in range(1, f.shape[0]):
        out += g[:, i] * (f[i] - offs[:, i, None])
    return out


def _centre_slopes(g: np.ndarray, m: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """dN/df_z at the piece centres m (d, N) for z in `axes`: (k, N). N = sum_c W_c(u) L_c,
    so dN/df_z = fade'(m_z) (W differentiated on z) . L + W . g_z, each one contraction."""
    dims, n = m.shape
    lm = corner_values(g, m)
    u = _fade(m)
    out = np.empty((len(axes), n))
    for k, z in enumerate(axes):
        tens = np.stack([lm, g[:, z]]).reshape((2,) + (2,) * dims + (n,))
        p = [np.stack([1.0 - u[i], 1.0 - u[i]]) for i in range(dims)]
        q = [np.stack([u[i], u[i]]) for i in range(dims)]
        p[z] = np.stack([-np.ones(n), 1.0 - u[z]])
        q[z] = np.stack([np.ones(n), u[z]])
        res = _contract(tens, p, q).reshape(2, n)
        out[k] = _fade_d1(m[z]) * res[0] + res[1]
    return out


def fold_flat_axes(grads: np.ndarray, a: np.ndarray, b: np.ndarray, flat: np.ndarray) -> tuple:
    """The cell polynomial with the axes in `flat` (d,) bool fixed at their centre t: a
    noise of fewer dims whose corner functions have constants, the exact slope along each
    fixed axis at the piece centre m, and the error of that first-order step.

    At f_z = t the z-lerp of corners c0 (offset 0 on z) and c1 (offset 1) is the corner
    function (1 - u) L_c0 + u L_c1, u = fade(t): gradient (1 - u) g_c0 + u g_c1 on the
    other axes, constant (1 - u) (k_c0 + g_c0z t) + u (k_c1 + g_c1z (t - 1)). By the mean
    value theorem N(f', z) - N(f', t) = sum_z (z - t) N_z(xi), and
    |N_z(xi) - N_z(m)| <= sum_i h_i max |N_zi|, with |N_zi| <= fade'_z fade'_i 4 GRAD_SUM
    + 2 GRAD_MAX (fade'_z + fade'_i) (i != z) and |N_zz| <= fade''max 2 GRAD_SUM +
    4 fade'_z GRAD_MAX (|L_c| <= GRAD_SUM in a cell, fade' its max over the piece). The
    slope keeps a narrow axis' variation correlated with its coordinate, so a difference
    of two nearby evaluations (a Bump) cancels it as before; a 3D noise over a plane's UVs
    costs a 2D one. Returns (grads', const, slope, err): (2^(d-k), d-k, N), (2^(d-k), N),
    (k, N) and (N,)."""
    dims, n = a.shape
    g = grads.astype(np.float64)
    m, h = 0.5 * (a + b), 0.5 * (b - a)
    axes = np.flatnonzero(flat)
    slope = _centre_slopes(g, m, axes)
    fp = _fade_d1(np.clip(0.5, a, b))  # max fade' over each piece's axis
    gs, gm = GRAD_SUM[dims], GRAD_MAX[dims]
    err = np.zeros(n)
    for z in axes:
        mixed = fp[z] * fp * (4.0 * gs) + (2.0 * gm) * (fp[z] + fp)
        mixed[z] = FADE_D2_MAX * 2.0 * gs + 4.0 * gm * fp[z]
        err += h[z] * (mixed * h).sum(axis=0)
    const = np.zeros((1 << dims, n))
    for z in axes[::-1]:
        left = g.shape[0].bit_length() - 1  # axes still in the corner index
        pos = left - 1 - int(z)  # corner index c = sum bit_i 2^i, C order: highest bit first
        gg = g.reshape((2,) * left + g.shape[1:])
        cc = const.reshape((2,) * left + (n,))
        lo_, hi_ = (slice(None),) * pos + (0,), (slice(None),) * pos + (1,)
        g0, g1, k0, k1 = gg[lo_], gg[hi_], cc[lo_], cc[hi_]
        t = m[z]
        u = _fade(t)
        const = ((1.0 - u) * (k0 + g0[..., z, :] * t) + u * (k1 + g1[..., z, :] * (t - 1.0)))
        g = (1.0 - u) * g0 + u * g1
        const = const.reshape(-1, n)
        g = g.reshape((-1,) + g.shape[-2:])
    return g[:, ~flat], const, slope, err


def _taylor_batch(grads: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple:
    """`cell_taylor_lin` per piece, in chunks of TAYLOR_CHUNK: (m, v, g, rq), rq = (qlo,
    qhi, wlo, whi). A piece's axes narrower than FLAT_WIDTH are folded away first
    (`fold_flat_axes`): their gradient is the exact centre slope, the step's error is added
    to the ranges (and the slope's reach to the range of noise - v). Pieces are grouped by
    the axes they fold, so a piece's form never depends on the others beside it (a bake
    is the same on one process or many)."""
    dims, npiece = a.shape
    m = 0.5 * (a + b)
    v = np.empty(npiece)
    g = np.zeros((dims, npiece))
    rq = np.empty((4, npiece))
    flat = b - a <= FLAT_WIDTH
    every = np.flatnonzero(flat.all(axis=0))
    flat[np.argmax(b - a, axis=0)[every], every] = False  # keep one axis: the widest
    code = ((1 << np.arange(dims))[:, None] * flat).sum(axis=0)
    for c in np.unique(code):  # a loop over the sets of folded axes (at most 2^dims)
        ids = np.flatnonzero(code == c)
        for s0 in range(0, ids.size, TAYLOR_CHUNK):
            _taylor_chunk(grads, a, b, flat[:, ids[0]], ids[s0:s0 + TAYLOR_CHUNK], (m, v, g, rq))
    return m, v, g, rq


def _taylor_chunk(grads, a, b, flat: np.ndarray, sl: np.ndarray, out: tuple) -> None:
    """`_taylor_batch` for pieces `sl`, which fold the axes `flat`, into `out`."""
    m, v, g, rq = out
    ca, cb, cg = a[:, sl], b[:, sl], grads[:, :, sl]
    const = None
    if flat.any():
        cg, const, slope, err = fold_flat_axes(cg, ca, cb, flat)
        reach = err + (0.5 * (cb[flat] - ca[flat]) * np.abs(slope)).sum(axis=0)
        g[np.ix_(flat, sl)] = slope
        ca, cb = ca[~flat], cb[~flat]
    live = ~flat
    cm, v[sl], cgrad, *ranges = cell_taylor_lin(cg, ca, cb, const)
    m[np.ix_(live, sl)], g[np.ix_(live, sl)] = cm, cgrad
    rq[:, sl] = ranges
    if const is not None:
        rq[0, sl] -= err
        rq[1, sl] += err
        rq[2, sl] -= reach
        rq[3, sl] += reach


def _region_range(qlo: list[np.ndarray], qhi: list[np.ndarray], ok: np.ndarray) -> tuple:
    """Rigorous range and linearisation of scaled noise over boxes [qlo, qhi] (wrapped
    coordinates): the same contract as `_region_range_ref`, by Taylor forms.

    The box is clipped to each lattice cell it covers (up to `MAX_CELLS` per axis; the
    global bound beyond); a clipped piece wider than `LIN_SPLIT[0]` on some axis is
    split on each axis wider than that into 2 pieces (3 above `LIN_SPLIT[1]`, up to
    `LIN_MAX_SPLIT`). On every piece p, `cell_taylor_lin` gives
    noise = v_p + g_p . (q - m_p) + [qlo_p, qhi_p] and the range v_p + [wlo_p, whi_p].
    The pieces of a region are joined with reduceat. The region's slope k is g_p for a single
    piece (the mean-value form at the centre) and the volume-weighted mean of g_p
    otherwise; the residual noise - k . (q - centre) is bounded on each piece by
    v_p - k . (m_p - centre) +- sum |g_p - k| h_p + [qlo_p, qhi_p], then joined.
    Returns (lo, hi, slope, res_lo, res_hi, small).
    """
    dims = len(qlo)
    n = qlo[0].shape[0]
    scale = NOISE_SCALE[dims]
    bound = NOISE_BOUND[dims]
    c_lo = [np.floor(x) for x in qlo]
    span = np.stack([np.floor(h) - c + 1 for c, h in zip(c_lo, qhi, strict=True)])  # (d, N)
    small = ok & np.all(span <= MAX_CELLS[dims], axis=0)
    lo, hi = np.full(n, -bound), np.full(n, bound)
    slope = np.zeros((dims, n))
    res_lo, res_hi = lo.copy(), hi.copy()
    idx = np.nonzero(small)[0]
    if not idx.size:
        return lo, hi, slope, res_lo, res_hi, small
    k = idx.size
    sp = span[:, idx]
    blo = np.stack([x[idx] for x in qlo])
    bhi = np.stack([x[idx] for x in qhi])
    base = np.stack([c[idx] for c in c_lo])
    # (region, cell) pieces
    owners, cells = [], []
    for off in itertools.product(range(MAX_CELLS[dims]), repeat=dims):
        present = np.all(sp > np.array(off)[:, None], axis=0)
        if present.all():
            j = np.arange(k)
        elif present.any():
            j = np.nonzero(present)[0]
        else:
            continue
        owners.append(j)
        cells.append(base[:, j] + np.array(off, dtype=np.float64)[:, None])
    owner = np.concatenate(owners)
    cell = np.concatenate(cells, axis=1)
    a = np.clip(blo[:, owner] - cell, 0.0, 1.0)
    b = np.clip(bhi[:, owner] - cell, 0.0, 1.0)
    grads = cell_gradients(list(cell.astype(np.int64)))
    # one form per cell piece; a piece wider than LIN_SPLIT[0] is split per axis: 2
    # pieces on an axis above LIN_SPLIT[0], 3 above LIN_SPLIT[1]
    w = b - a
    flag = w.max(axis=0) > LIN_SPLIT[0]
    keep = ~flag
    m, v, g, rq = _taylor_batch(grads[:, :, keep], a[:, keep], b[:, keep])
    piece, pa, pb = np.nonzero(keep)[0], a[:, keep], b[:, keep]
    if flag.any():
        parts = [(piece, pa, pb, m, v, g, rq)]
        fsel = np.nonzero(flag)[0]
        nsplit = np.where(w[:, fsel] <= LIN_SPLIT[0], 1, np.where(w[:, fsel] <= LIN_SPLIT[1], 2, 3))
        nsplit = np.minimum(nsplit, LIN_MAX_SPLIT[dims]).astype(np.int64)
        code = np.zeros(fsel.size, dtype=np.int64)
        for i in range(dims):
            code = code * 4 + nsplit[i]
        for c in np.unique(code):
            sub = np.nonzero(code == c)[0]
            sel = fsel[sub]
            counts = tuple(int(x) for x in nsplit[:, sub[0]])
            sa, sb = _split_pieces_axes(a[:, sel], b[:, sel], counts)
            sp = np.repeat(sel, int(np.prod(counts)))
            parts.append((sp, sa, sb) + _taylor_batch(grads[:, :, sp], sa, sb))
        piece = np.concatenate([x[0] for x in parts])
        pa = np.concatenate([x[1] for x in parts], axis=1)
        pb = np.concatenate([x[2] for x in parts], axis=1)
        m = np.concatenate([x[3] for x in parts], axis=1)
        v = np.concatenate([x[4] for x in parts])
        g = np.concatenate([x[5] for x in parts], axis=1)
        rq = np.concatenate([x[6] for x in parts], axis=1)
    # pieces of a region contiguous, for the joins by reduceat
    order = np.argsort(owner[piece], kind="stable")
    piece, pa, pb = piece[order], pa[:, order], pb[:, order]
    m, v, g, rq = m[:, order], v[order], g[:, order], rq[:, order]
    npiece = piece.size
    h = 0.5 * (pb - pa)
    reg = owner[piece]  # region (0..k-1) of each piece, sorted
    count = np.bincount(reg, minlength=k)
    starts = np.concatenate(([0], np.cumsum(count)[:-1]))
    rlo = np.minimum.reduceat(v + rq[2], starts)
    rhi = np.maximum.reduceat(v + rq[3], starts)
    mg = m + cell[:, piece]
    centre = 0.5 * (blo + bhi)
    if npiece == k:  # one piece per region: the mean-value form at the centre
        lin = g
        shift = (lin * (mg - centre)).sum(axis=0)
        elo = v + rq[0] - shift
        ehi = v + rq[1] - shift
    else:
        vol = np.prod(2.0 * h, axis=0)
        wsum = np.add.reduceat(vol, starts)
        lin = np.add.reduceat(vol * g, starts, axis=1)
        plain = np.add.reduceat(g, starts, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            lin = np.where(wsum > 0.0, lin / np.where(wsum > 0.0, wsum, 1.0), plain / count)
        kp = lin[:, reg]
        base_p = v - (kp * (mg - centre[:, reg])).sum(axis=0)
        spread = (np.abs(g - kp) * h).sum(axis=0)
        elo = np.minimum.reduceat(base_p - spread + rq[0], starts)
        ehi = np.maximum.reduceat(base_p + spread + rq[1], starts)
        sole = np.nonzero((count == 1)[reg])[0]
        if sole.size:  # a region of one piece: the form above, whatever its batch holds
            r = reg[sole]
            lin[:, r] = g[:, sole]
            shift = (g[:, sole] * (mg[:, sole] - centre[:, r])).sum(axis=0)
            elo[r] = v[sole] + rq[0, sole] - shift
            ehi[r] = v[sole] + rq[1, sole] - shift
    lo[idx] = np.maximum(scale * rlo - F32_SLACK, -bound)
    hi[idx] = np.minimum(scale * rhi + F32_SLACK, bound)
    slope[:, idx] = scale * lin
    res_lo[idx] = scale * elo - F32_SLACK
    res_hi[idx] = scale * ehi + F32_SLACK
    return lo, hi, slope, res_lo, res_hi, small


def snoise(ar: Any, coords: list[Any]) -> Any:
    """Cycles' snoise_Nd (wrapped, scaled signed Perlin noise) in arithmetic `ar`.

    coords: 1-4 forms. Point arithmetic reproduces the kernel in float32; range
    arithmetics return a form containing every value over each region's box.
    """
    if ar.name == "point":
        pts = [np.asarray(c, dtype=np.float64) for c in coords]
        return snoise_point(pts).astype(getattr(ar, "dtype", np.float64))
    # Cycles sees float32(p): widen each hull by one float32 ulp (2^-23 relative)
    bounds = [ar.bounds(c) for c in coords]
    slack = [F32_ULP * np.maximum(np.abs(lo), np.abs(hi)) for lo, hi in bounds]
    bounds = [(lo - u, hi + u) for (lo, hi), u in zip(bounds, slack, strict=False)]
    n = bounds[0][0].shape[0]
    shifts, ok = [], np.ones(n, dtype=bool)
    for lo, hi in bounds:
        s, same = _wrap_shift(lo, hi)
        shifts.append(s)
        ok &= same
    qlo = [lo + s for (lo, _), s in zip(bounds, shifts, strict=False)]
    qhi = [hi + s for (_, hi), s in zip(bounds, shifts, strict=False)]
    rlo, rhi, slope, res_lo, res_hi, small = _region_range(qlo, qhi, ok)
    return _linearised_form(ar, coords, shifts, qlo, qhi, rlo, rhi, slope, res_lo, res_hi,
                            small, slack)


def _linearised_form(ar: Any, coords: list[Any], shifts, qlo, qhi, rlo, rhi, slope,
                     res_lo, res_hi, small: np.ndarray, slack: list[np.ndarray]) -> Any:
    """slope . (q - centre) + [residual range], intersected with the cell-joined range:
    affine in the input forms, so correlation with upstream is kept. Regions without a
    linearisation get their range as a fresh form (also where a coordinate is unbounded
    or too wide: only `small` regions read the coordinate's centre and slack, so
    inf - inf and 0 * inf never reach the form)."""
    c0 = np.where(small, 0.5 * (res_lo + res_hi), 0.5 * (rlo + rhi))
    radius = np.where(small, 0.5 * (res_hi - res_lo), 0.5 * (rhi - rlo))
    terms = []
    for i, coord in enumerate(coords):
        with np.errstate(invalid="ignore", over="ignore"):
            m = np.where(small, 0.5 * qlo[i] + 0.5 * qhi[i], 0.0)
        k = np.where(small, slope[i], 0.0)
        c0 = c0 + k * (shifts[i] - m)
        # the float32 rounding of q moves it by up to slack off the form's value
        radius = radius + np.abs(k) * np.where(small, slack[i], 0.0)
        terms.append((k, coord))
    return ar.intersect(ar.linear(c0, terms, radius), rlo, rhi)


def noise(ar: Any, coords: list[Any]) -> Any:
    """Cycles' unsigned noise_Nd = 0.5 * snoise + 0.5."""
    return snoise(ar, coords) * 0.5 + 0.5
