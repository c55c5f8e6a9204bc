"""Bounds on the mean of a target over UV boxes, from the affine forms of one evaluation.

A box inside one triangle: the input symbols average to 0 over the box, so the mean is the
form's centre plus its other symbols and error (`mean_of_form`). A box met by several
triangles that cover it: the area-weighted mean of each triangle's mean over its polygon of
the box (`multi_geometry`, `pair_mean`, `combine_means`, `apply_multi_means`).
`input_weights` reads the u and v symbols' weights from the same forms.
"""

from __future__ import annotations

from typing import Any

import numpy as np

_HALF_ULP = 2.0**-51  # >= the rounding of the box centre c = fl(lo/2 + hi/2), relative


def _affine_parts(form: Any):
    """(c, ids, coef (K, m), err) of an affine form, or None for a plain value."""
    from ..aa_core.affine import Affine

    if isinstance(form, Affine):
        return form.c, form.ids, form.coef, form.err
    return None


def _input_terms(ids: np.ndarray, coef: np.ndarray, u: Any, v: Any):
    """([(axis, coefficient row, input form)] of the u and v symbols present in a form,
    the summed |coefficients| of its other symbols)."""
    is_input = np.zeros(len(ids), dtype=bool)
    terms = []
    for axis, x in enumerate((u, v)):
        hit = np.flatnonzero(ids == x.ids[axis])
        if len(hit):
            is_input[hit[0]] = True
            terms.append((axis, coef[hit[0]], x))
    others = np.abs(coef[~is_input]).sum(axis=0) if (~is_input).any() else 0.0
    return terms, others


def _outward(c: np.ndarray, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[c - rest, c + rest] rounded outward (half an ulp of each end, and past 0)."""
    lo, hi = c - rest, c + rest
    return lo - (np.abs(lo) * _HALF_ULP + 1e-300), hi + (np.abs(hi) * _HALF_ULP + 1e-300)


def _input_coefs(form: Any, u: Any, v: Any, m: int) -> np.ndarray:
    """(m, 2) |coefficient| of the u and v input symbols in ``form`` (0 when absent)."""
    out = np.zeros((m, 2))
    parts = _affine_parts(form)
    if parts is None:
        return out
    _, ids, coef, _ = parts
    for axis, x in enumerate((u, v)):
        sym = x.ids[axis]
        hit = np.flatnonzero(ids == sym)
        if len(hit):
            out[:, axis] = np.abs(coef[hit[0]])
    return out


def input_weights(form_list: list, u: Any, v: Any, m: int) -> np.ndarray:
    """(m, 2) input-symbol weights summed over channels; inf where unbounded."""
    w = sum(_input_coefs(f, u, v, m) for f in form_list)
    return np.where(np.isfinite(w), w, np.inf)


def mean_of_form(ar: Any, form: Any, u: Any, v: Any, blo: np.ndarray, bhi: np.ndarray,
                  single: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row: bounds on the mean of ``form`` over its input box where ``single`` (the
    pair is the box's only one and the box lies inside the triangle), else the pointwise
    bounds."""
    m = len(blo)
    parts = _affine_parts(form)
    if parts is None or not single.any():
        return blo, bhi
    c, ids, coef, err = parts
    c = np.broadcast_to(c, (m,))
    rest = np.broadcast_to(np.abs(err), (m,)).copy()
    is_input = np.zeros(len(ids), dtype=bool)
    for axis, x in enumerate((u, v)):
        sym = x.ids[axis]
        hit = np.flatnonzero(ids == sym)
        if not len(hit):
            continue
        is_input[hit[0]] = True
        # the input symbol's mean over the box: (exact centre - stored centre) / radius
        r = np.abs(x.coef[axis])  # the input form x = c + r e_axis
        dc = _HALF_ULP * (np.abs(x.lo) + np.abs(x.hi)) + 1e-300
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(r > 0, np.minimum(dc / r, 1.0), 1.0)
        rest += np.abs(coef[hit[0]]) * share
    if (~is_input).any():
        rest += np.abs(coef[~is_input]).sum(axis=0)
    rest *= 1.0 + 2.0**-50
    with np.errstate(invalid="ignore", over="ignore"):
        flo = c - rest
        fhi = c + rest
        flo = flo - (np.abs(flo) * _HALF_ULP + 1e-300)
        fhi = fhi + (np.abs(fhi) * _HALF_ULP + 1e-300)
    ok = single & np.isfinite(flo) & np.isfinite(fhi)
    flo = np.where(ok, np.maximum(flo, blo), blo)
    fhi = np.where(ok, np.minimum(fhi, bhi), bhi)
    bad = flo > fhi  # rounding at a zero-width bound: keep the pointwise one
    return np.where(bad, blo, flo), np.where(bad, bhi, fhi)


_EPS = 2.0**-53


def linear_of_form(form: Any, u: Any, v: Any, m: int):
    """(lo, hi (m,), gradient (m, 2)) of a form over boxes inside one triangle: the form is
    f = c + a_u e_u + a_v e_v + sum_k a_k e_k +- err with e = (x - x.c) / r exactly (x.c
    and r the input forms' stored centre and radius, x.c = 0.5 lo + 0.5 hi), so its mean
    over a sub-box S is c + (a_u / r_u, a_v / r_v) . (centre(S) - x.c) + [-rest, rest],
    rest = sum_k |a_k| + err + the rounding of a / r (|a| 2^-52, as |centre(S) - x.c| <= r).
    A plain value has gradient 0 and lo = hi = the value."""
    parts = _affine_parts(form)
    grad = np.zeros((m, 2))
    if parts is None:
        value = np.broadcast_to(np.asarray(form, dtype=np.float64), (m,))
        return value.copy(), value.copy(), grad
    c, ids, coef, err = parts
    c = np.broadcast_to(c, (m,)).astype(np.float64, copy=True)
    terms, others = _input_terms(ids, coef, u, v)
    rest = np.broadcast_to(np.abs(err), (m,)) + others
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for axis, a, x in terms:
            r = np.abs(np.broadcast_to(x.coef[axis], (m,)))
            grad[:, axis] = np.where(r > 0, a / r, 0.0)
            rest = rest + np.where(r > 0, np.abs(a) * 2.0**-52, np.abs(a))
        lo, hi = _outward(c, rest * (1.0 + 2.0**-48) + 1e-300)
    bad = ~(np.isfinite(lo) & np.isfinite(hi) & np.isfinite(grad).all(axis=1))
    lo[bad], hi[bad], grad[bad] = -np.inf, np.inf, 0.0
    return lo, hi, grad


def apply_multi_means(mlo: np.ndarray, mhi: np.ndarray, region: np.ndarray, multi: dict,
                 uv_lo: np.ndarray, uv_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pointwise-joined mean bounds tightened by the multi-triangle mean where it
    is certified (``combine_means``)."""
    box = np.prod(uv_hi - uv_lo, axis=1)
    clo, chi = combine_means(region, multi["area"], multi["area_err"], multi["lo"],
                              multi["hi"], box, len(mlo))
    ok = ~np.isnan(clo) & ~np.isnan(chi)
    return np.where(ok, np.maximum(mlo, clo), mlo), np.where(ok, np.minimum(mhi, chi), mhi)


def pair_mean(form: Any, u: Any, v: Any, blo: np.ndarray, bhi: np.ndarray,
               cent: np.ndarray, cent_err: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per row (a box's pair: the form over its clipped box, valid on the polygon P of
    the box in the triangle): bounds on the form's mean over P, from P's centroid
    ``cent`` +- ``cent_err`` (MeshDomain.clip_moments). The input symbol e = (x - c) / r
    is an exact affine map of the coordinate x, so its mean over P is
    mu = (centroid_x - c) / r, in [-1, 1] since P lies in the clipped box; with every
    other |e_k| <= 1 the mean is in c + a_u mu_u + a_v mu_v +- (sum_k |a_k| + err),
    widened by the centroid's error and the rounding (<= 8 eps per magnitude summed)."""
    m = len(blo)
    parts = _affine_parts(form)
    if parts is None:
        return blo, bhi
    c, ids, coef, err = parts
    g = np.broadcast_to(c, (m,)).astype(np.float64, copy=True)
    terms, others = _input_terms(ids, coef, u, v)
    rest = np.broadcast_to(np.abs(err), (m,)) + others
    mag = np.abs(g)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for axis, a, x in terms:
            r, xc = np.abs(x.coef[axis]), np.broadcast_to(x.c, (m,))
            mu = (cent[:, axis] - xc) / r
            xi = ((cent_err[:, axis] + 2 * _EPS * (np.abs(cent[:, axis]) + np.abs(xc))) / r
                  + 2 * _EPS * np.abs(mu))
            good = (r > 0) & np.isfinite(mu) & np.isfinite(xi)
            mlo = np.where(good, np.maximum(mu - xi, -1.0), -1.0)
            mhi = np.where(good, np.minimum(mu + xi, 1.0), 1.0)
            mid, half = 0.5 * (mlo + mhi), 0.5 * (mhi - mlo) * (1 + 4 * _EPS) + 1e-300
            g += a * mid
            rest = rest + np.abs(a) * half
            mag += np.abs(a * mid)
        flo, fhi = _outward(g, rest * (1.0 + 2.0**-48) + 8 * _EPS * mag + 1e-300)
    ok = np.isfinite(flo) & np.isfinite(fhi)
    flo = np.where(ok, np.maximum(flo, blo), blo)
    fhi = np.where(ok, np.minimum(fhi, bhi), bhi)
    bad = flo > fhi
    return np.where(bad, blo, flo), np.where(bad, bhi, fhi)


def combine_means(region: np.ndarray, area: np.ndarray, area_err: np.ndarray,
                   plo: np.ndarray, phi: np.ndarray, box_area: np.ndarray, n: int):
    """Bounds (n, C) on each box's mean over its covered part from its pairs' mean
    bounds [plo, phi] (P, C) and polygon areas ``area`` +- ``area_err``; NaN where not
    certified. With exact areas A_t, the mean is sum_t w_t m_t, w_t = A_t / sum A_t
    (the weights sum to 1 exactly), so it is >= ref + sum_t w_t (plo_t - ref) for
    ref = min_t plo_t; the computed weights w'_t differ from w_t by <= eta_t =
    (err_t + w'_t sum err) / (sum A' - sum err) plus their rounding, and every term is
    >= 0, so subtracting sum eta_t (plo_t - ref) and the rounding of the sums keeps a
    lower bound (symmetrically the upper one). Used only where all pairs are finite and
    sum A'_t equals the box area to within its error bound: the box is covered (the
    triangles of a mesh's UV map are assumed not to overlap there), as the texel
    rasteriser's cover 1 assumes; elsewhere NaN (the caller keeps the pointwise
    bound)."""
    c = plo.shape[1]
    out_lo, out_hi = np.full((n, c), np.nan), np.full((n, c), np.nan)
    npairs = np.bincount(region, minlength=n)
    usable = np.isfinite(plo).all(axis=1) & np.isfinite(phi).all(axis=1) & np.isfinite(
        area_err)
    cnt = np.bincount(region[usable], minlength=n)
    asum = np.bincount(region[usable], area[usable], minlength=n)
    esum = np.bincount(region[usable], area_err[usable], minlength=n)
    slack = (cnt + 4) * 2 * _EPS * (asum + box_area)
    full = ((cnt == npairs) & (cnt > 1) & (np.abs(asum - box_area) <= esum + slack)
            & (asum - esum > 0))
    rows = np.flatnonzero(usable & full[region])
    if not len(rows):
        return out_lo, out_hi
    reg = region[rows]
    wt = area[rows] / asum[reg]
    eta = ((area_err[rows] + wt * esum[reg]) / (asum[reg] - esum[reg])
           + (cnt[reg] + 4) * 2 * _EPS * wt) * (1.0 + 1e-6)
    k = (cnt + 4)[:, None] * 4 * _EPS
    for sign, vals, out in ((1.0, plo, out_lo), (-1.0, phi, out_hi)):
        x = sign * vals[rows]  # bound the mean of sign * value from below
        ref = np.full((n, c), np.inf)
        np.minimum.at(ref, reg, x)
        d = x - ref[reg]
        s = np.stack([np.bincount(reg, wt * d[:, j], minlength=n) for j in range(c)], 1)
        pen = np.stack([np.bincount(reg, eta * d[:, j], minlength=n) for j in range(c)], 1)
        with np.errstate(invalid="ignore"):
            low = ref + s - pen - k * (np.abs(ref) + s + pen) - 1e-300
        out[full] = sign * low[full]
    return out_lo, out_hi


def multi_geometry(domain: Any, channels: int, region: np.ndarray, tri: np.ndarray,
                   uv_lo: np.ndarray, uv_hi: np.ndarray) -> dict | None:
    """Polygon areas and centroids (with error bounds) of the pairs of boxes met by
    several triangles, and room for their per-pair mean bounds; None if none."""
    many = np.bincount(region, minlength=len(uv_lo))[region] > 1
    if not many.any():
        return None
    p, c = len(region), channels
    geo = {"area": np.zeros(p), "area_err": np.full(p, np.inf),
           "cent": np.zeros((p, 2)), "cent_err": np.full((p, 2), np.inf),
           "lo": np.full((p, c), np.nan), "hi": np.full((p, c), np.nan)}
    a, ae, ce, cee = domain.clip_moments(tri[many], uv_lo[region[many]], uv_hi[region[many]])
    geo["area"][many], geo["area_err"][many] = a, ae
    geo["cent"][many], geo["cent_err"][many] = ce, cee
    return geo
