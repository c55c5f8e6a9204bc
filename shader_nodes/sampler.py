"""A material's bake target on a mesh, compiled once and sampled many times: at points, or
with guaranteed bounds over UV boxes (pointwise, and on each box's mean). No bpy: built
from a plain `ir.Graph` and `mesh.MeshData` (`api.Sampler` builds them from a Blender object).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import ir, mesh
from .program import Program, compile_graph
from .tape import Simplifier, Tape, join_by_region, region_runs

METHODS = ("aa", "raa", "ia")


def _arithmetic(name: str) -> Any:
    from ..aa_core import arithmetic

    return arithmetic(name)


def _range_checked(program: Program) -> bool:
    """Whether a node may refuse depending on a linked input's range (its function's
    ``range_checked_inputs``, e.g. a Noise Detail): such a refusal must come at
    construction, not from the first bounds() of a bake."""
    for step in program.steps:
        checked = getattr(step.fn, "range_checked_inputs", ())
        if any(spec[0] == "link" and ident in checked for ident, spec in step.inputs):
            return True
    return False


class Sampler:
    """A bake target over a mesh domain; every unsupported node or setting raises here,
    before any sampling.

    target: "emit" or "Node Name:Input Name" (default: the one recorded in the graph's
    target node, else "emit"); name: the default file stem of a bake.
    ``simplify`` (default True): ``bounds(..., tape=...)`` evaluates each box with the
    program simplified by what was decided over its parent box (see tape.Simplifier).
    """

    simplify: bool = True

    def __init__(self, graph: ir.Graph, data: mesh.MeshData, target: str | None = None,
                 name: str | None = None):
        self.graph = graph
        self.program = compile_graph(graph)
        self.domain = mesh.MeshDomain(data)
        sink = graph.nodes.get(graph.target.node) if graph.target else None
        recorded = sink.props.get("target") if sink is not None else None
        self.target = target or recorded or "emit"
        parts = [p for p in (data.name, graph.material) if p]
        self.name = name or ("_".join(parts) if parts else "bake")
        self._setup()

    @classmethod
    def from_parts(cls, graph: ir.Graph, data: mesh.MeshData,
                   target: str | None = None) -> Sampler:
        """A sampler over a plain graph and mesh, e.g. a JSON-stored graph."""
        return Sampler(graph, data, target)

    def _setup(self) -> None:
        self.simplifier = Simplifier(self.program)
        self._probe()

    @property
    def channels(self) -> int:
        return self.program.channels

    @property
    def is_colour(self) -> bool:
        """True when the target is colour data (saved as sRGB): the emission, or a colour
        (RGBA) or shader socket; vectors (normals, positions) and floats are Non-Color."""
        if self.target == "emit":
            return True
        sink = self.graph.nodes.get(self.graph.target.node)
        in_type = sink.input_types.get("Value") if sink is not None else None
        return self.channels == 3 and in_type in ("RGBA", "SHADER")

    def _probe(self) -> None:
        """Evaluate once at one point so that option errors surface at construction."""
        if self.domain.triangles == 0:
            return
        centre = self.domain.uv[:1].mean(axis=1)
        ar = _arithmetic("point")
        u, v = ar.inputs(centre, centre)
        self.program.run(ar, self.domain.context(ar, np.zeros(1, dtype=np.int64), u, v))
        if _range_checked(self.program):  # a refusal that depends on a linked input's
            uv = self.domain.uv.reshape(-1, 2)  # range: one IA box over the whole domain
            self.bounds(uv.min(axis=0)[None], uv.max(axis=0)[None], "ia")

    def points(self, uv: np.ndarray) -> np.ndarray:
        """The target at each UV point: (N, 2) -> (N, channels) float64, NaN off the mesh."""
        uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
        tri, _ = self.domain.locate(uv)
        out = np.full((len(uv), self.channels), np.nan)
        hit = np.flatnonzero(tri >= 0)
        if len(hit):
            ar = _arithmetic("point")
            u, v = ar.inputs(uv[hit], uv[hit])
            values = self.program.run_channels(ar, self.domain.context(ar, tri[hit], u, v))
            out[hit] = cycles_finite(np.stack(
                [np.broadcast_to(np.asarray(c, dtype=np.float64), (len(hit),)) for c in values],
                axis=1))
        return out

    def uv_island_bboxes(self) -> np.ndarray:
        """(I, 4) (umin, vmin, umax, vmax) of each UV island of the material's faces."""
        return self.domain.island_bboxes()

    def bounds(self, uv_lo: np.ndarray, uv_hi: np.ndarray, method: str = "aa",
               chunk: int = 4096, return_axis_weights: bool = False,
               tape: Tape | None = None, return_tape: bool = False,
               return_mean: bool = False):
        """Bounds of the target over each UV box [uv_lo, uv_hi] (each (N, 2)): (lo, hi),
        each (N, channels), containing the target's value at every point of the box that
        lies on a face of the material; NaN where the box meets no face.

        Each box is evaluated once per triangle it overlaps (on the box clipped to the
        triangle's UV bounding box) and the results are joined.

        ``return_axis_weights``: also return ``w`` (N, 2) >= 0, the absolute coefficients
        of the u and v input symbols summed over channels (max over the box's triangles):
        the part of the summed half-widths that halving the box along that axis halves.
        None for "ia" (no symbols). ``tape`` (a Tape of boxes containing these, row per
        box) evaluates each box with the program simplified by its parent's decisions;
        ``return_tape`` also returns the boxes' own tape (pass rows of it to their
        sub-boxes). ``return_mean``: also the bounds on each box's mean (``mean_bounds``)
        from the same evaluation. Returns (lo, hi[, w][, mean_lo, mean_hi][, tape])."""
        r = self._evaluate(uv_lo, uv_hi, method, chunk, weights=return_axis_weights,
                           mean=return_mean, tape=tape, want_tape=return_tape)
        out = [r["lo"], r["hi"]]
        if return_axis_weights:
            out.append(r["w"])
        if return_mean:
            out += [r["mlo"], r["mhi"]]
        if return_tape:
            out.append(r["tape"])
        return tuple(out)

    def mean_bounds(self, uv_lo: np.ndarray, uv_hi: np.ndarray, method: str = "aa",
                    chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on the MEAN of the target over each box (uniform in UV), each
        (N, channels).

        For a box that lies entirely inside one triangle (and meets no other), the
        affine form f = c + a_u e_u + a_v e_v + sum_k a_k e_k +- err holds at every point
        with e_u, e_v the exact box coordinates, which average to 0 over the box, and
        |e_k| <= 1: the mean is in c +- (sum_k |a_k| + err) (plus the rounding of the
        box centre), intersected with the pointwise bounds. A box met by several
        triangles that together cover it gets the area-weighted mean of the triangles'
        means, each over its polygon of the box (``_pair_mean``, ``_combine_means``).
        A box partly off the faces (or whose cover is not certified) and "ia" fall
        back to ``bounds()``."""
        r = self._evaluate(uv_lo, uv_hi, method, chunk, weights=False, mean=True,
                           tape=None, want_tape=False)
        return r["mlo"], r["mhi"]

    def _multi_geometry(self, region: np.ndarray, tri: np.ndarray, uv_lo: np.ndarray,
                        uv_hi: np.ndarray) -> dict | None:
        """Polygon areas and centroids (with error bounds) of the pairs of boxes met by
        several triangles, and room for their per-pair mean bounds; None if none."""
        many = np.bincount(region, minlength=len(uv_lo))[region] > 1
        if not many.any():
            return None
        p, c = len(region), self.channels
        geo = {"area": np.zeros(p), "area_err": np.full(p, np.inf),
               "cent": np.zeros((p, 2)), "cent_err": np.full((p, 2), np.inf),
               "lo": np.full((p, c), np.nan), "hi": np.full((p, c), np.nan)}
        a, ae, ce, cee = self.domain.clip_moments(tri[many], uv_lo[region[many]],
                                                  uv_hi[region[many]])
        geo["area"][many], geo["area_err"][many] = a, ae
        geo["cent"][many], geo["cent_err"][many] = ce, cee
        return geo

    def _evaluate(self, uv_lo, uv_hi, method: str, chunk: int, weights: bool, mean: bool,
                  tape: Tape | None, want_tape: bool) -> dict:
        if method not in METHODS:
            raise ValueError(f"method {method!r} is not one of {METHODS}")
        uv_lo = np.asarray(uv_lo, dtype=np.float64).reshape(-1, 2)
        uv_hi = np.asarray(uv_hi, dtype=np.float64).reshape(-1, 2)
        n, c = len(uv_lo), self.channels
        lo = np.full((n, c), np.inf)
        hi = np.full((n, c), -np.inf)
        symbolic = method != "ia"
        w = np.zeros((n, 2)) if weights and symbolic else None
        region, tri, clo, chi = self.domain.pairs(uv_lo, uv_hi)
        simp = self.simplifier
        use_tape = self.simplify and (tape is not None or want_tape)
        if tape is None or not self.simplify:
            tape = Tape.none(n)
        psig = tape.sig[region]
        if mean:
            npairs = np.bincount(region, minlength=n)
            single = (npairs[region] == 1) & self.domain.box_inside(tri, uv_lo[region],
                                                                    uv_hi[region])
            mlo, mhi = np.full((n, c), np.inf), np.full((n, c), -np.inf)
            multi = self._multi_geometry(region, tri, uv_lo, uv_hi) if symbolic else None
        order = np.argsort(psig, kind="stable")  # group pairs by inherited signature
        bounds_sig = np.flatnonzero(np.diff(psig[order])) + 1
        acc = None
        ar = _arithmetic(method)
        for group in np.split(order, bounds_sig):
            if not len(group):
                continue
            sig = int(psig[group[0]]) if use_tape else -1
            plan = simp.plan(sig)
            for s in range(0, len(group), chunk):
                rows = group[s:s + chunk]
                reg = region[rows]
                m = len(rows)
                u, v = ar.inputs(clo[rows], chi[rows])
                ctx = self.domain.context(ar, tri[rows], u, v)
                vals = tape.vals[reg] if plan is not None else None
                target, trace = simp.run(ar, ctx, plan, vals, inputs=(u, v),
                                         trace=use_tape)
                forms = list(target) if self.channels == 3 else [target]
                runs = region_runs(reg)  # pairs are sorted by region within a group
                for k, form in enumerate(forms):
                    blo, bhi = ar.bounds(form)
                    blo, bhi = np.broadcast_to(blo, (m,)), np.broadcast_to(bhi, (m,))
                    join_by_region(np.minimum, lo[:, k], reg, blo, runs)
                    join_by_region(np.maximum, hi[:, k], reg, bhi, runs)
                    if mean:
                        flo, fhi = _mean_of_form(ar, form, u, v, blo, bhi, single[rows])
                        join_by_region(np.minimum, mlo[:, k], reg, flo, runs)
                        join_by_region(np.maximum, mhi[:, k], reg, fhi, runs)
                        if multi is not None:
                            multi["lo"][rows, k], multi["hi"][rows, k] = _pair_mean(
                                form, u, v, blo, bhi, multi["cent"][rows],
                                multi["cent_err"][rows])
                if w is not None:
                    wk = _input_weights(form_list=forms, u=u, v=v, m=m)
                    for axis in (0, 1):
                        join_by_region(np.maximum, w[:, axis], reg, wk[:, axis], runs)
                if use_tape:
                    acc = simp.record(ar, trace, reg, n, acc, (u, v))
        empty = lo > hi
        lo, hi, zeroed = cycles_finite_bounds(lo, hi, ~empty.any(axis=1))
        lo[empty] = np.nan
        hi[empty] = np.nan
        out = {"lo": lo, "hi": hi, "w": w}
        if w is not None:
            w[empty.any(axis=1)] = 0.0
        if mean:
            if multi is not None:
                mlo, mhi = _apply_multi(mlo, mhi, region, multi, uv_lo, uv_hi)
            mlo, mhi = np.maximum(mlo, lo), np.minimum(mhi, hi)
            mlo[zeroed], mhi[zeroed] = lo[zeroed], hi[zeroed]
            mlo[empty], mhi[empty] = np.nan, np.nan
            out.update(mlo=mlo, mhi=mhi)
        if want_tape:
            out["tape"] = simp.decide(acc, tape, n) if use_tape else Tape.none(n)
        return out


# ------------------------------------------------------------------ non-finite values
FLT_MAX = float(np.finfo(np.float32).max)
# a float32 sum of |channels| can overflow only if the float64 sum of the magnitudes
# reaches this (each cast and each float32 addition rounds up by at most 2^-24)
_SUM_OVERFLOW = FLT_MAX * (1.0 - 2.0**-20)


def _grey(a: np.ndarray) -> np.ndarray:
    """A 1-channel target as the (x, x, x) colour it is baked as (an Emission colour)."""
    return np.repeat(a, 3, axis=1) if a.shape[1] == 1 else a


def cycles_finite(values: np.ndarray) -> np.ndarray:
    """Point values (N, C) as Cycles' film keeps a sample (film_clamp_light: the shader
    runs in float32, ensure_finite zeroes each NaN or inf channel, then the clamp scales
    the sample by FLT_MAX / (|r| + |g| + |b|), 0 where that float32 sum overflows)."""
    with np.errstate(over="ignore", invalid="ignore"):
        v32 = values.astype(np.float32)
        v = np.where(np.isfinite(v32), values, 0.0)
        a = np.abs(_grey(np.where(np.isfinite(v32), v32, np.float32(0.0))))
        total = a[:, 0] if a.shape[1] else np.zeros(len(a), np.float32)
        for c in range(1, a.shape[1]):  # a loop over channels, in Cycles' order
            total = total + a[:, c]
    return np.where(np.isfinite(total)[:, None], v, 0.0)


def cycles_finite_bounds(lo: np.ndarray, hi: np.ndarray, rows: np.ndarray):
    """Bounds (N, C) of ``cycles_finite`` of the values in [lo, hi], for the selected
    rows: where a value may be non-finite (a NaN or infinite bound) or the sum of
    magnitudes may overflow float32, every channel may be 0, so the bound takes in 0
    (a NaN bound becomes infinite). Returns (lo, hi, the rows so widened)."""
    with np.errstate(over="ignore", invalid="ignore"):
        mag = _grey(np.maximum(np.abs(lo), np.abs(hi))).sum(axis=1)
    zeroed = rows & ~(mag < _SUM_OVERFLOW)  # NaN counts as may-overflow
    if zeroed.any():
        lo, hi = lo.copy(), hi.copy()
        lo[zeroed] = np.minimum(np.where(np.isnan(lo[zeroed]), -np.inf, lo[zeroed]), 0.0)
        hi[zeroed] = np.maximum(np.where(np.isnan(hi[zeroed]), np.inf, hi[zeroed]), 0.0)
    return lo, hi, zeroed


# ------------------------------------------------------------------ affine forms
_HALF_ULP = 2.0**-51  # >= the rounding of the box centre c = fl(lo/2 + hi/2), relative


def _affine_parts(form: Any):
    """(c, ids, coef (K, m), err) of an affine form, or None for a plain value."""
    from ..aa_core.affine import Affine

    if isinstance(form, Affine):
        return form.c, form.ids, form.coef, form.err
    return None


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


def _input_weights(form_list: list, u: Any, v: Any, m: int) -> np.ndarray:
    """(m, 2) input-symbol weights summed over channels; inf where unbounded."""
    w = sum(_input_coefs(f, u, v, m) for f in form_list)
    return np.where(np.isfinite(w), w, np.inf)


def _mean_of_form(ar: Any, form: Any, u: Any, v: Any, blo: np.ndarray, bhi: np.ndarray,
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


def _apply_multi(mlo: np.ndarray, mhi: np.ndarray, region: np.ndarray, multi: dict,
                 uv_lo: np.ndarray, uv_hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pointwise-joined mean bounds tightened by the multi-triangle mean where it
    is certified (``_combine_means``)."""
    box = np.prod(uv_hi - uv_lo, axis=1)
    clo, chi = _combine_means(region, multi["area"], multi["area_err"], multi["lo"],
                              multi["hi"], box, len(mlo))
    ok = ~np.isnan(clo) & ~np.isnan(chi)
    return np.where(ok, np.maximum(mlo, clo), mlo), np.where(ok, np.minimum(mhi, chi), mhi)


def _pair_mean(form: Any, u: Any, v: Any, blo: np.ndarray, bhi: np.ndarray,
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
    rest = np.broadcast_to(np.abs(err), (m,)).astype(np.float64, copy=True)
    mag = np.abs(g)
    is_input = np.zeros(len(ids), dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for axis, x in enumerate((u, v)):
            hit = np.flatnonzero(ids == x.ids[axis])
            if not len(hit):
                continue
            is_input[hit[0]] = True
            a = coef[hit[0]]
            r, xc = np.abs(x.coef[axis]), np.broadcast_to(x.c, (m,))
            mu = (cent[:, axis] - xc) / r
            xi = ((cent_err[:, axis] + 2 * _EPS * (np.abs(cent[:, axis]) + np.abs(xc))) / r
                  + 2 * _EPS * np.abs(mu))
            good = (r > 0) & np.isfinite(mu) & np.isfinite(xi)
            mlo = np.where(good, np.maximum(mu - xi, -1.0), -1.0)
            mhi = np.where(good, np.minimum(mu + xi, 1.0), 1.0)
            mid, half = 0.5 * (mlo + mhi), 0.5 * (mhi - mlo) * (1 + 4 * _EPS) + 1e-300
            g += a * mid
            rest += np.abs(a) * half
            mag += np.abs(a * mid)
        if (~is_input).any():
            rest += np.abs(coef[~is_input]).sum(axis=0)
        rest = rest * (1.0 + 2.0**-48) + 8 * _EPS * mag + 1e-300
        flo, fhi = g - rest, g + rest
        flo = flo - (np.abs(flo) * _HALF_ULP + 1e-300)
        fhi = fhi + (np.abs(fhi) * _HALF_ULP + 1e-300)
    ok = np.isfinite(flo) & np.isfinite(fhi)
    flo = np.where(ok, np.maximum(flo, blo), blo)
    fhi = np.where(ok, np.minimum(fhi, bhi), bhi)
    bad = flo > fhi
    return np.where(bad, blo, flo), np.where(bad, bhi, fhi)


def _combine_means(region: np.ndarray, area: np.ndarray, area_err: np.ndarray,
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
