"""How cost grows: against resolution, noise Detail, graph length,
tolerance and the light-field grid; each sweep returns rows, is plotted to one PNG and
summarised by a fitted log-log exponent (cost ~ x^p: p ~ 1 linear, < 1 sublinear)."""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from pathlib import Path

import materials as M
import numpy as np

from affine_bake import api
from affine_bake.bake import bake_texture
from affine_bake.jobs.lightfield import light_field_sampler
from affine_bake.tests.support import oracle

Log = Callable[..., None]


def exponent(xs, ys) -> float | None:
    """The least-squares slope of log y against log x (None with < 2 finite points)."""
    pts = [(x, y) for x, y in zip(xs, ys, strict=True)
           if isinstance(y, int | float) and y > 0 and x > 0]
    if len(pts) < 2:
        return None
    lx, ly = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(lx, ly, 1)[0])


def verdict(p: float | None) -> str:
    if p is None:
        return "–"
    kind = ("flat" if abs(p) < 0.15 else "sublinear" if p < 0.85 else "linear" if p <= 1.15
            else "superlinear")
    return f"{p:.2f} ({kind})"


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def _aa_bake(s, res: int, tol: float, cap: int, method: str = "aa") -> dict:
    r, dt = _timed(lambda: bake_texture(s, resolution=res, tolerance=tol, method=method,
                                        margin=0, max_regions=cap))
    st = r.stats
    return {"s": dt, "regions": st["area_samples"], "certified_max": st["certified_max_error"],
            "over_tolerance": st["pixels_over_tolerance"],
            "capped": budget_capped(r, cap)}


def budget_capped(r, cap: int) -> bool:
    """True when the region budget stopped the refinement: a leaf carries the refiner's
    BUDGET flag (it stops before a level that would exceed ``max_regions``)."""
    from affine_bake.bake.refine import BUDGET

    if r.leaves is not None:
        return bool(((r.leaves.flags & BUDGET) != 0).any())
    return r.stats["area_samples"] >= cap


# --------------------------------------------------------------------------- resolution
def resolution(cfg: dict, costs: dict, cycles_bake, mc_means, log: Log) -> dict:
    """Cycles 1 spp, our points 1 spp and adaptive AA per resolution, per material."""
    out = {}
    for name in cfg["res_materials"]:
        plane, mat = M.build_scene(name, sphere=False)
        s = api.Sampler(plane)
        pt_us, aa_us = costs[name]
        rows = []
        extra = tuple(cfg["res_extra"].get(name, ()))
        for res in cfg["res"] + extra:
            budget = cfg["res_extra_budget"] if res in extra else cfg["res_budget"]
            row: dict = {"res": res}
            _, row["cycles_1spp_s"] = cycles_bake(plane, mat, res, 1)
            est = res * res * pt_us * 1e-6
            if est <= budget:
                _, row["points_1spp_s"] = _timed(lambda res=res, s=s: mc_means(s, res, 1))
            else:
                row["points_1spp_s"] = f"skipped: ~{est:.0f} s > {budget:g} s"
            cap = int(budget / (aa_us * 1e-6))
            if cap >= res * res // 4:  # at least one region per 2 x 2 texels
                b = _aa_bake(s, res, cfg["res_tol"], cap)
                row.update({f"aa_{k}": v for k, v in b.items()})
            else:
                row["aa_s"] = f"skipped: {res}²/4 regions at {aa_us:.0f} µs > {budget:g} s"
            log(f"  {name} {res}²: {row}")
            rows.append(row)
        xs = [r["res"] ** 2 for r in rows]
        out[name] = {"rows": rows, "exponent": {
            k: exponent(xs, [r.get(k) for r in rows])
            for k in ("cycles_1spp_s", "points_1spp_s", "aa_s", "aa_regions")}}
    return out


# --------------------------------------------------------------------------- area costs
def area_costs(s, boxes: np.ndarray, h: float, budget: float, methods=("ia", "aa")) -> dict:
    """Point and area cost (µs) over at most ``len(boxes)`` boxes of side ``h``."""
    rng = np.random.default_rng(5)
    uv = rng.uniform(0, 1, (4096, 2))
    s.points(uv[:4])
    times = []
    for _ in range(3):
        _, dt = _timed(lambda: s.points(uv))
        times.append(dt)
    row: dict = {"point_us": float(np.median(times)) / len(uv) * 1e6}
    for m in methods:
        s.bounds(boxes[:2], boxes[:2] + h, m)
        p = min(64, len(boxes))
        _, dt = _timed(lambda m=m, p=p: s.bounds(boxes[:p], boxes[:p] + h, m))
        use = int(np.clip(budget / (dt / p), p, len(boxes)))
        (blo, bhi), dt = _timed(lambda m=m, use=use: s.bounds(boxes[:use], boxes[:use] + h, m))
        row[f"{m}_us"] = dt / use * 1e6
        row[f"{m}_n"] = use
        row[f"{m}_half_width"] = float(np.nanmean(np.nanmax((bhi - blo) / 2, axis=-1)))
    row["aa_ratio"] = row["aa_us"] / row["point_us"]
    return row


def _boxes(cfg: dict) -> np.ndarray:
    return np.random.default_rng(2).uniform(0, 1 - cfg["t1_box"], (cfg["detail_boxes"], 2))


def detail(cfg: dict, cycles_bake, log: Log) -> dict:
    rows = []
    for d in cfg["details"]:
        plane, mat = M.build_scene("wood", detail=float(d), sphere=False)
        s = api.Sampler(plane)
        row = {"detail": d, **area_costs(s, _boxes(cfg), cfg["t1_box"], cfg["sweep_budget"])}
        _, row["cycles_256_1spp_s"] = cycles_bake(plane, mat, 256, 1)
        log(f"  wood detail {d}: point {row['point_us']:.1f} µs, ia {row['ia_us']:.0f} µs, "
            f"aa {row['aa_us']:.0f} µs (1:{row['aa_ratio']:.0f}), "
            f"aa width {row['aa_half_width']:.3f}")
        rows.append(row)
    xs = [r["detail"] for r in rows]
    return {"box": cfg["t1_box"], "boxes": cfg["detail_boxes"], "rows": rows,
            "exponent": {k: exponent(xs, [r[k] for r in rows])
                         for k in ("point_us", "ia_us", "aa_us")}}


def chain(cfg: dict, log: Log) -> dict:
    rows = []
    for n in cfg["chains"]:
        plane, _ = M.build_chain(n)
        s = api.Sampler(plane)
        row = {"length": n, "ir_nodes": len(s.graph.nodes),
               **area_costs(s, _boxes(cfg), cfg["t1_box"], cfg["sweep_budget"],
                            ("ia", "raa", "aa"))}
        log(f"  chain {n}: point {row['point_us']:.2f} µs, ia {row['ia_us']:.1f}, "
            f"raa {row['raa_us']:.1f}, aa {row['aa_us']:.1f} µs, widths ia "
            f"{row['ia_half_width']:.3g} aa {row['aa_half_width']:.3g}")
        rows.append(row)
    xs = [r["length"] for r in rows]
    return {"rows": rows, "exponent": {k: exponent(xs, [r[k] for r in rows])
                                       for k in ("point_us", "ia_us", "raa_us", "aa_us")}}


def tolerance(cfg: dict, costs: dict, log: Log) -> dict:
    out = {}
    for name, res in cfg["tol_materials"]:
        plane, _ = M.build_scene(name, sphere=False)
        s = api.Sampler(plane)
        rows = []
        for m in ("aa", "ia"):
            cap = int(cfg["sweep_budget"] / (costs[name][1] * 1e-6))
            for tol in cfg["tols"]:
                row = {"method": m, "tolerance": tol, **_aa_bake(s, res, tol, cap, m)}
                log(f"  {name} {res}² {m} tol 1/{1 / tol:.0f}: {row}")
                rows.append(row)
        exps = {m: exponent([1 / r["tolerance"] for r in rows if r["method"] == m],
                            [r["s"] for r in rows if r["method"] == m]) for m in ("aa", "ia")}
        out[name] = {"resolution": res, "rows": rows, "exponent": exps}
    return out


# --------------------------------------------------------------------------- light field
def _lf_scene(grid_n: int):
    """Plane with oracle.glossy_patch_shader (mostly Diffuse, a GGX 0.3 patch where
    u, v > 0.75; the scene of bench_lightfield.py); a Sun; the camera of the light-field
    tests; black world."""
    from affine_bake.tests.support import scenes

    sc, obj, _, grid = scenes.light_field_scene(oracle.glossy_patch_shader, grid_n,
                                                cfg_baseline(grid_n))
    return sc, obj, grid


def cfg_baseline(grid_n: int) -> float:
    """A fixed total aperture (0.4 m) for every grid, so a finer grid samples the same
    camera plane more densely (the grid, not the scene, changes)."""
    return 0.4 / max(grid_n - 1, 1)


def lightfield(cfg: dict, log: Log) -> dict:
    from affine_bake.lightfield import refine4d

    rows = []
    res = cfg["lf_res"]
    for n in cfg["lf_grids"]:
        sc, obj, grid = _lf_scene(n)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            s = light_field_sampler(obj, sc, grid=grid)
        leaves, dt = _timed(lambda s=s: refine4d.refine(
            s, res, tolerance=cfg["lf_tol"], max_area_samples=cfg["lf_max_area"]))
        lf, dt_reg = _timed(lambda s=s, leaves=leaves: refine4d.regular(leaves, s, res))
        st = leaves.stats
        regular = grid.views * res * res
        uv = np.random.default_rng(0).uniform(0, 1, (min(regular, 4096), 4))
        uv[:, 2:] *= [max(grid.s_range[1], 0), max(grid.t_range[1], 0)]
        _, t_pts = _timed(lambda s=s, uv=uv: s.points(uv))
        row = {"grid": f"{n}x{n}", "views": grid.views, "regular_points": regular,
               "refine_s": dt, "regular_s": dt_reg, "area_samples": st["area_samples"],
               "point_samples": int(getattr(lf, "point_samples", 0) or 0),
               "leaves": st["leaves"], "certified_max": st["certified_max_error"],
               "view_dependent_fraction": st["view_dependent_fraction"],
               "budget_leaves": st["budget_leaves"],
               "regular_points_est_s": t_pts / len(uv) * regular}
        log(f"  light field {n}x{n} at {res}²: {row}")
        rows.append(row)
    xs = [r["views"] for r in rows]
    return {"resolution": res, "tolerance": cfg["lf_tol"], "rows": rows,
            "exponent": {k: exponent(xs, [r[k] for r in rows])
                         for k in ("refine_s", "area_samples", "regular_points_est_s")}}


# --------------------------------------------------------------------------- plots
def _ax_loglog(ax, title: str, xlabel: str, ylabel: str) -> None:
    from matplotlib.ticker import LogLocator, NullFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_major_locator(LogLocator(base=2))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_title(title, fontsize=8)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.set_ylabel(ylabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.legend(fontsize=6)


def _line(ax, xs, ys, label, **kw) -> None:
    pts = [(x, y) for x, y in zip(xs, ys, strict=True) if isinstance(y, int | float) and y > 0]
    if pts:
        ax.plot(*zip(*pts, strict=True), marker="o", ms=3, lw=1, label=label, **kw)


def plot_all(sc: dict, img: Path) -> list[str]:
    """One PNG per sweep present in ``sc``; returns the file names."""
    import matplotlib.pyplot as plt

    names = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(img / name, dpi=72)
        plt.close(fig)
        names.append(name)

    if "resolution" in sc and "error" not in sc["resolution"]:
        fig, ax = plt.subplots(figsize=(5, 3.4))
        for i, (name, d) in enumerate(sc["resolution"].items()):
            xs = [r["res"] for r in d["rows"]]
            for key, ls, lab in (("cycles_1spp_s", ":", "Cycles 1 spp"),
                                 ("points_1spp_s", "--", "points 1 spp"),
                                 ("aa_s", "-", f"AA tol 1/{1 / sc['res_tol']:.0f}")):
                _line(ax, xs, [r.get(key) for r in d["rows"]], f"{name}: {lab}", ls=ls,
                      color=f"C{i}")
        _ax_loglog(ax, "cost against resolution", "texture side (texels)", "wall time (s)")
        save(fig, "scaling_resolution.png")
    for key, xname, fname, ms in (("detail", "detail", "noise Detail (wood)",
                                   ("point_us", "ia_us", "aa_us")),
                                  ("chain", "length", "non-affine Math nodes in a chain",
                                   ("point_us", "ia_us", "raa_us", "aa_us"))):
        if key in sc and "error" not in sc[key]:
            fig, ax = plt.subplots(figsize=(5, 3.4))
            xs = [r[xname] for r in sc[key]["rows"]]
            for m in ms:
                _line(ax, xs, [r[m] for r in sc[key]["rows"]], m.replace("_us", ""))
            _ax_loglog(ax, f"cost per sample against {fname}", fname, "µs per sample")
            save(fig, f"scaling_{key}.png")
    if "tolerance" in sc and "error" not in sc["tolerance"]:
        fig, ax = plt.subplots(figsize=(5, 3.4))
        for i, (name, d) in enumerate(sc["tolerance"].items()):
            for m, ls in (("aa", "-"), ("ia", "--")):
                rows = [r for r in d["rows"] if r["method"] == m]
                _line(ax, [1 / r["tolerance"] for r in rows], [r["s"] for r in rows],
                      f"{name} {d['resolution']}² {m}", ls=ls, color=f"C{i}")
        _ax_loglog(ax, "bake time against 1 / tolerance", "1 / tolerance", "wall time (s)")
        save(fig, "scaling_tolerance.png")
    if "lightfield" in sc and "error" not in sc["lightfield"]:
        fig, ax = plt.subplots(figsize=(5, 3.4))
        rows = sc["lightfield"]["rows"]
        xs = [r["views"] for r in rows]
        _line(ax, xs, [r["refine_s"] for r in rows], "adaptive 4D refinement (s)")
        _line(ax, xs, [r["regular_points_est_s"] for r in rows],
              "regular: every texel of every view, points (s, est.)")
        _line(ax, xs, [r["area_samples"] / 1e4 for r in rows], "area samples / 1e4")
        _ax_loglog(ax, f"light field at {sc['lightfield']['resolution']}² against views",
                   "views (grid n × n)", "s (or count)")
        save(fig, "scaling_lightfield.png")
    return names


# --------------------------------------------------------------------------- tables
def _s(x) -> str:
    if isinstance(x, str):
        return x
    return "–" if x is None else f"{x:.3g}"


def tables(sc: dict) -> str:
    L: list[str] = []
    if "resolution" in sc and "error" not in sc["resolution"]:
        L += ["| material | res | Cycles 1 spp s | points 1 spp s | AA s (regions, certified "
              "max) |", "|---|---|---|---|---|"]
        for name, d in sc["resolution"].items():
            for r in d["rows"]:
                aa = (f"{_s(r['aa_s'])} ({r['aa_regions']:,}{' capped' if r['aa_capped'] else ''}"
                      f", {r['aa_certified_max']:.3g})" if "aa_regions" in r else r["aa_s"])
                L.append(f"| {name} | {r['res']}² | {_s(r['cycles_1spp_s'])} | "
                         f"{_s(r['points_1spp_s'])} | {aa} |")
            e = d["exponent"]
            L.append(f"| {name} | exponent in texels | {verdict(e['cycles_1spp_s'])} | "
                     f"{verdict(e['points_1spp_s'])} | {verdict(e['aa_s'])} (regions "
                     f"{verdict(e['aa_regions'])}) |")
        L.append("")
    for key, xname, ms in (("detail", "detail", ("point_us", "ia_us", "aa_us")),
                           ("chain", "length", ("point_us", "ia_us", "raa_us", "aa_us"))):
        if key in sc and "error" not in sc[key]:
            extra = " IR nodes |" if key == "chain" else ""
            L += [f"| {xname} |{extra} " + " | ".join(m.replace("_us", " µs") for m in ms)
                  + " | AA:point | AA mean half-width | boxes (AA) |",
                  "|---|" + "---|" * (len(ms) + 3 + (key == "chain"))]
            for r in sc[key]["rows"]:
                ir = f" {r['ir_nodes']} |" if key == "chain" else ""
                L.append(f"| {r[xname]} |{ir} " + " | ".join(_s(r[m]) for m in ms)
                         + f" | 1:{r['aa_ratio']:.0f} | {r['aa_half_width']:.3g} | {r['aa_n']} |")
            e = sc[key]["exponent"]
            L.append(f"| exponent |{' |' if key == 'chain' else ''} "
                     + " | ".join(verdict(e[m]) for m in ms) + " | | | |")
            L.append("")
    if "tolerance" in sc and "error" not in sc["tolerance"]:
        L += ["| material | method | tolerance | s | regions | certified max | texels over "
              "tolerance |", "|---|---|---|---|---|---|---|"]
        for name, d in sc["tolerance"].items():
            for r in d["rows"]:
                L.append(f"| {name} {d['resolution']}² | {r['method']} | 1/{1 / r['tolerance']:.0f}"
                         f" | {r['s']:.2f} | {r['regions']:,}{' capped' if r['capped'] else ''} "
                         f"| {r['certified_max']:.3g} | {r['over_tolerance']} |")
            L.append(f"| {name} | exponent of s in 1/tol | aa {verdict(d['exponent']['aa'])}, "
                     f"ia {verdict(d['exponent']['ia'])} | | | | |")
        L.append("")
    if "lightfield" in sc and "error" not in sc["lightfield"]:
        lf = sc["lightfield"]
        L += [f"| grid ({lf['resolution']}², tol {lf['tolerance']:g}) | views | adaptive s | "
              "area samples | leaves | view-dependent fraction | certified max | regular "
              "points | regular points s (est.) |", "|---|---|---|---|---|---|---|---|---|"]
        for r in lf["rows"]:
            L.append(f"| {r['grid']} | {r['views']} | {r['refine_s']:.2f} | "
                     f"{r['area_samples']:,} | {r['leaves']:,} | "
                     f"{r['view_dependent_fraction']:.3f} | {r['certified_max']:.3g} | "
                     f"{r['regular_points']:,} | {r['regular_points_est_s']:.2f} |")
        e = lf["exponent"]
        L.append(f"| exponent in views | | {verdict(e['refine_s'])} | "
                 f"{verdict(e['area_samples'])} | | | | | {verdict(e['regular_points_est_s'])} |")
        L.append("")
    return "\n".join(L)
