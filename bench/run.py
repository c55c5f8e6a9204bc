"""Speed against accuracy: Heidrich's Table 1 and Figures 2/3 redone on Blender
materials (with elementary operations per sample, bench/opcount.py), time-against-error
charts at 128² for the certified bakes (AA, RAA, IA), point-sampled Monte Carlo and
Cycles' own bake, and cost against resolution, noise Detail, graph length, tolerance and
the light-field grid (bench/scaling.py).

    python bench/run.py            # the full run (make bench)
    python bench/run.py --quick    # the smoke run CI uses (tests/test_bench_smoke.py)

Writes ``OUT/results.json`` (everything measured), ``OUT/tables.md`` (the tables of
docs/benchmarks.md), one chart PNG + JSON per material and ``summary.png`` under
``--img`` (docs/img in the full run, OUT/img in --quick). Every bake that would exceed its
time budget is skipped (or capped) with a printed reason; every budget is a flag.

Error is always the largest over the three colour channels; a *certified* error is a
bound's half-width (the distance from the texel value to the farther bound end), a
*measured* error is |texel value - reference|. The reference is the texel mean made as
the notes prescribe: Cycles at 1 spp at k x the resolution, averaged over k x k blocks
(its own error is estimated by comparing k with k/2). Cycles' pixel filter does not
affect its bake (BOX 1.0, Blackman-Harris and Gaussian 1.5 give identical bakes), so the
default is kept. Partial runs (--only, --skip, --sweeps) merge with bench/merge.py.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import traceback
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import doc_tables  # noqa: E402
import materials as M  # noqa: E402
import opcount  # noqa: E402
import scaling  # noqa: E402
from common import block_mean, cycles_bake, log, machine  # noqa: E402

from affine_bake import api  # noqa: E402
from affine_bake.bake import bake_texture  # noqa: E402
from affine_bake.bake.texels import stratified_offsets  # noqa: E402

METHODS = ("ia", "raa", "aa")
ROOT = Path(__file__).resolve().parent.parent
CHUNK = 16384  # points per evaluation chunk (memory stays flat in N)

FULL = dict(
    t1_points=(4096, 100_000), t1_repeats=3, t1_box=1 / 256, t1_budget=12.0,
    t1_big_budget=300.0, opcount_n=256, pilot_n=256,
    fig_res=512, fig_stride=16,
    chart_res=128, ref_k=16, spp=(1, 4, 16, 64, 256, 1024),
    tolerances={"aa": (1 / 8, 1 / 32, 1 / 128), "raa": (1 / 8, 1 / 32),
                "ia": (1 / 8, 1 / 32)},
    bake_budget=5.0, mc_budget=5.0, cycles_budget=15.0,
    res=(256, 512, 1024, 2048), res_extra={"screen": (4096,)},
    res_materials=("screen", "wood"), res_budget=30.0, res_extra_budget=150.0,
    res_tol=1 / 32,
    details=(1, 2, 4, 6, 8, 11, 15), detail_boxes=512, sweep_budget=3.0,
    chains=(1, 2, 4, 8, 16, 32, 64),
    tol_materials=(("screen", 64), ("wood", 64)),
    tols=(1 / 8, 1 / 32, 1 / 128, 1 / 512, 1 / 2048),
    lf_grids=(3, 5, 9, 17), lf_res=16, lf_tol=1e-3, lf_max_area=400_000,
)
QUICK = dict(
    t1_points=(1024, 4096), t1_repeats=3, t1_box=1 / 256, t1_budget=0.3,
    t1_big_budget=0.6, opcount_n=64, pilot_n=32,
    fig_res=512, fig_stride=64,
    chart_res=16, ref_k=8, spp=(1, 16),
    tolerances={"aa": (1 / 8,), "raa": (1 / 8,), "ia": (1 / 8,)},
    bake_budget=0.6, mc_budget=0.5, cycles_budget=1.0,
    res=(64, 128), res_extra={}, res_materials=("screen",), res_budget=1.0,
    res_extra_budget=1.0, res_tol=1 / 32,
    details=(1, 4), detail_boxes=16, sweep_budget=0.2,
    chains=(1, 4), tol_materials=(("screen", 16),), tols=(1 / 16, 1 / 64),
    lf_grids=(2, 3), lf_res=4, lf_tol=1e-2, lf_max_area=2000,
)
QUICK_MATERIALS = ("screen", "wood")


def median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def points_chunked(s: api.Sampler, uv: np.ndarray) -> np.ndarray:
    return np.concatenate([s.points(uv[i:i + CHUNK]) for i in range(0, len(uv), CHUNK)])


def half_width(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return np.nanmax((hi - lo) / 2, axis=-1)


# --------------------------------------------------------------------------- (a) Table 1
def table1(s: api.Sampler, cfg: dict, lite: bool = False) -> dict:
    """Point and area (IA, RAA, AA) cost per sample over each batch of ``t1_points``: the
    small batch as the median of ``t1_repeats`` (shrunk to fit ``t1_budget``), the large
    one (10^5) once, in chunks, when it fits ``t1_big_budget``; plus the elementary
    operations per point sample (bench/opcount.py). ``lite``: the first batch and the
    area pilots only (the costs the chart's budgets need)."""
    rng = np.random.default_rng(1)
    h = cfg["t1_box"]
    sizes = cfg["t1_points"][:1] if lite else cfg["t1_points"]
    out: dict = {"ir_nodes": len(s.graph.nodes), "box": h, "point": {}, "area": {}}
    if not lite:
        out["ops"] = opcount.count_point_ops(s, cfg["opcount_n"])
    for i, n in enumerate(sizes):
        uv = rng.uniform(0, 1, (n, 2))
        t = median_time(lambda uv=uv: points_chunked(s, uv), cfg["t1_repeats"] if i == 0 else 1)
        out["point"][str(n)] = t / n * 1e6
    for m in METHODS:
        lo = rng.uniform(0, 1 - h, (max(sizes), 2))
        s.bounds(lo[:2], lo[:2] + h, m)  # warm-up: lazy imports, caches
        p = min(cfg["pilot_n"], len(lo))  # a call has a fixed cost (~0.1 s with noise)
        t = time.perf_counter()
        s.bounds(lo[:p], lo[:p] + h, m)
        cost = (time.perf_counter() - t) / p
        res: dict = {"pilot_us": cost * 1e6, "runs": {}}
        for i, n in enumerate(sizes):
            reps = cfg["t1_repeats"] if i == 0 else 1
            budget = cfg["t1_budget"] if i == 0 else cfg["t1_big_budget"]
            use = n if n * cost * reps <= budget else int(budget / (cost * reps))
            if use < 16 or (i > 0 and use < n):
                res["runs"][str(n)] = {"skipped": f"~{n * cost * reps:.0f} s > budget "
                                                  f"{budget:g} s"}
                log(f"  {m} {n} area samples skipped: ~{n * cost * reps:.0f} s > "
                    f"{budget:g} s")
                continue
            b = lo[:use]
            widths: list = []

            def run(b=b, widths=widths, m=m):
                blo, bhi = s.bounds(b, b + h, m)
                widths.append(float(np.nanmean(half_width(blo, bhi))))

            t = median_time(run, reps)
            res["runs"][str(n)] = {"n": use, "us": t / use * 1e6, "repeats": reps,
                                   "mean_half_width": widths[0]}
        out["area"][m] = res
    pt = out["point"][str(sizes[0])]
    out["ratio"] = {m: _area_us(out, m, 0) / pt for m in METHODS}
    if not lite:
        big = str(sizes[-1])
        out["ratio_big"] = {m: (out["area"][m]["runs"][big]["us"] / out["point"][big]
                                if "us" in out["area"][m]["runs"][big] else None)
                            for m in METHODS}
    return out


def _area_us(t1: dict, m: str, which: int | None = None) -> float:
    """The area cost (µs) over batch ``which`` (default: the largest measured one), else
    the pilot's."""
    runs = list(t1["area"][m]["runs"].values())
    if which is not None:
        runs = runs[which:which + 1]
    runs = [r for r in runs if "us" in r]
    if runs:
        return max(runs, key=lambda r: r["n"])["us"]
    return t1["area"][m]["pilot_us"]


# --------------------------------------------------------------------------- (b) Fig 2/3
def figure23(s: api.Sampler, cfg: dict, img_dir: Path) -> dict:
    """Per-texel bounds at fig_res^2, every fig_stride-th texel per axis (an unbiased
    subsample of the full grid: the histograms estimate the full ones)."""
    n, st = cfg["fig_res"], cfg["fig_stride"]
    idx = np.arange(st // 2, n, st)
    ii, jj = np.meshgrid(idx, idx)
    lo = np.stack([ii.ravel(), jj.ravel()], axis=1) / n
    hi = lo + 1.0 / n
    side = len(idx)
    out: dict = {"resolution": n, "stride": st, "texels": int(side * side)}
    errs, mids = {}, {}
    for m in ("ia", "aa"):
        t = time.perf_counter()
        blo, bhi = s.bounds(lo, hi, m)
        dt = time.perf_counter() - t
        e = half_width(blo, bhi).reshape(side, side)
        errs[m] = e
        mids[m] = ((blo + bhi) / 2).reshape(side, side, -1)
        q = np.quantile(e, [0.5, 0.9, 0.99])
        out[m] = {"s": dt, "us_per_texel": dt / e.size * 1e6,
                  "frac_over_1_256": float((e > 1 / 256).mean()),
                  "frac_over_0_05": float((e > 0.05).mean()),
                  "q50": float(q[0]), "q90": float(q[1]), "q99": float(q[2]),
                  "max": float(e.max()), "mean": float(e.mean())}
        log(f"  fig2/3 {m}: {dt:.1f} s, >1/256: {out[m]['frac_over_1_256']:.1%}, "
            f"median {q[0]:.4f}, max {e.max():.4f}")
    _plot_fig23(errs, mids, out, img_dir)
    return out


def _plot_fig23(errs, mids, info, img_dir: Path) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    vmax = max(float(e.max()) for e in errs.values())
    fig, ax = plt.subplots(1, 4, figsize=(13, 3.6))
    for a, m in zip(ax[:2], ("ia", "aa"), strict=True):
        im = a.imshow(np.clip(errs[m], 1e-4, None), origin="lower",
                      norm=LogNorm(1e-4, vmax), cmap="magma")
        a.set_title(f"{m.upper()}: per-texel error bound", fontsize=9)
    fig.colorbar(im, ax=list(ax[:2]), fraction=0.025, pad=0.02)
    for a, m in zip(ax[2:], ("ia", "aa"), strict=True):
        a.imshow(np.clip(mids[m], 0, 1) ** (1 / 2.2), origin="lower")
        a.set_title(f"texture: {m.upper()} mid-values", fontsize=9)
    for a in ax:
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(f"wood at {info['resolution']}² (every {info['stride']}th texel per axis)",
                 fontsize=9)
    fig.savefig(img_dir / "fig2_wood_bounds.png", dpi=80)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    bins = np.logspace(-4, 0, 41)
    for a, m in zip(ax, ("ia", "aa"), strict=True):
        a.hist(np.clip(errs[m].ravel(), 1e-4, None), bins=bins, color="C0" if m == "ia"
               else "C1", weights=np.full(errs[m].size, 100.0 / errs[m].size))
        a.axvline(1 / 256, color="k", ls="--", lw=0.8)
        a.set_xscale("log")
        a.set_xlabel("per-texel certified error (bound half-width)")
        a.set_title(f"{m.upper()}: {info[m]['frac_over_1_256']:.0%} of texels > 1/256")
    ax[0].set_ylabel("% of texels")
    fig.tight_layout()
    fig.savefig(img_dir / "fig3_wood_histograms.png", dpi=80)
    plt.close(fig)


# --------------------------------------------------------------------------- (c) chart
def mc_texel_means(s: api.Sampler, res: int, spp: int, seed: int = 0) -> np.ndarray:
    """Stratified jittered point samples per texel, averaged in chunks of texels."""
    offs = stratified_offsets(spp, seed)
    per = len(offs)
    n = res * res
    out = np.empty((n, s.channels))
    step = max(1, CHUNK // per)
    for a in range(0, n, step):
        t = np.arange(a, min(a + step, n))
        base = np.stack([t % res, t // res], axis=1).astype(np.float64)
        uv = ((base[:, None, :] + offs[None]) / res).reshape(-1, 2)
        out[t] = np.nanmean(s.points(uv).reshape(len(t), per, -1), axis=1)
    return out.reshape(res, res, -1)


def _errors(value: np.ndarray, ref: np.ndarray) -> dict:
    d = np.abs(value - ref).max(axis=-1)
    return {"max_err": float(d.max()), "mean_err": float(d.mean())}


def chart(name: str, plane, mat, s: api.Sampler, t1: dict, cfg: dict) -> dict:
    R, k = cfg["chart_res"], cfg["ref_k"]
    ref_img, t_ref = cycles_bake(plane, mat, R * k, 1)
    ref = block_mean(ref_img, k)
    del ref_img
    half = block_mean(cycles_bake(plane, mat, R * k // 2, 1)[0], k // 2)
    ref_err = _errors(half, ref)
    log(f"  reference {k}x{k} per texel ({R * k}², {t_ref:.1f} s): |ref(k/2) - ref(k)| "
        f"max {ref_err['max_err']:.2e} mean {ref_err['mean_err']:.2e}")
    out: dict = {"resolution": R, "ref_k": k, "ref_s": t_ref,
                 "ref_vs_half_k": ref_err, "series": {}, "skipped": []}
    cyc, per_spp = [], None
    for spp in cfg["spp"]:
        est = spp * per_spp if per_spp else 0.0
        if est > cfg["cycles_budget"]:
            out["skipped"].append(f"cycles {spp} spp: ~{est:.0f} s > {cfg['cycles_budget']:g} s")
            continue
        img, dt = cycles_bake(plane, mat, R, spp)
        per_spp = dt / spp
        cyc.append({"spp": spp, "s": dt, **_errors(img, ref)})
    out["series"]["cycles"] = cyc
    mc = []
    pt_us = t1["point"][str(cfg["t1_points"][0])]
    for spp in cfg["spp"]:
        est = R * R * spp * pt_us * 1e-6
        if spp > k * k // 4:
            out["skipped"].append(f"mc {spp} spp: not far below the reference's {k * k}")
            continue
        if est > cfg["mc_budget"]:
            out["skipped"].append(f"mc {spp} spp: ~{est:.0f} s > {cfg['mc_budget']:g} s")
            continue
        t = time.perf_counter()
        v = mc_texel_means(s, R, spp)
        mc.append({"spp": spp, "s": time.perf_counter() - t, **_errors(v, ref)})
    out["series"]["mc"] = mc
    for why in out["skipped"]:
        log(f"  skipped {why}")
    for m in METHODS:
        cost = (_area_us(t1, m) or 1.0) * 1e-6
        cap = max(64, int(cfg["bake_budget"] / cost))
        pts = []
        for tol in cfg["tolerances"][m]:
            t = time.perf_counter()
            r = bake_texture(s, resolution=R, tolerance=tol, method=m, margin=0,
                             max_regions=cap)
            dt = time.perf_counter() - t
            st = r.stats
            e = r.error[np.isfinite(r.error)]
            capped = scaling.budget_capped(r, cap)
            pts.append({"tolerance": tol, "s": dt, **_errors(r.value, ref),
                        **_containment(r, ref, half),
                        "certified_max": st["certified_max_error"],
                        "certified_mean": float(e.mean()) if e.size else None,
                        "over_tolerance": st["pixels_over_tolerance"],
                        "area_samples": st["area_samples"], "budget_cap": cap,
                        "capped": bool(capped)})
            log(f"  {m} tol 1/{1 / tol:.0f}: {dt:.1f} s, {st['area_samples']} regions"
                f"{' (CAPPED)' if capped else ''}, certified max {st['certified_max_error']:.3g}"
                f", measured max {pts[-1]['max_err']:.3g}")
            if capped:
                if len(pts) == 1:  # capped at once: add a quarter-budget point for the trend
                    t = time.perf_counter()
                    r = bake_texture(s, resolution=R, tolerance=tol, method=m, margin=0,
                                     max_regions=max(16, cap // 4))
                    dt = time.perf_counter() - t
                    e = r.error[np.isfinite(r.error)]
                    pts.insert(0, {"tolerance": tol, "s": dt, **_errors(r.value, ref),
                                   **_containment(r, ref, half),
                                   "certified_max": r.stats["certified_max_error"],
                                   "certified_mean": float(e.mean()) if e.size else None,
                                   "over_tolerance": r.stats["pixels_over_tolerance"],
                                   "area_samples": r.stats["area_samples"],
                                   "budget_cap": max(16, cap // 4), "capped": True})
                break
        out["series"][m] = pts
    _sanity(out)
    return out


def _containment(r, ref: np.ndarray, half: np.ndarray) -> dict:
    """Texel by texel, the certified error covers the measured one up to that texel's
    reference error (twice |ref(k/2) - ref(k)|, + 1e-3): a global slack would be the
    reference's worst texel (0.18 on screen, above its certified 0.0855) everywhere."""
    measured = np.abs(r.value - ref).max(axis=-1)
    slack = 2.0 * np.abs(half - ref).max(axis=-1) + 1e-3
    on = np.isfinite(r.error) & np.isfinite(measured)
    excess = measured[on] - r.error[on] - slack[on]
    return {"bound_holds": bool((excess <= 0).all()),
            "worst_excess": float(excess.max(initial=-np.inf)),
            "texel_slack_median": float(np.median(slack[on])) if on.any() else None}


def _sanity(out: dict) -> None:
    """Log every point whose certified bound does not cover its measured error."""
    for m in METHODS:
        for p in out["series"][m]:
            if not p["bound_holds"]:
                log(f"  WARNING {m} tol {p['tolerance']}: measured error exceeds the "
                    f"certified one by {p['worst_excess']:.3g} beyond the reference's own")


STYLE = {"cycles": ("Cycles bake (spp)", "C7", "s"), "mc": ("MC points (spp)", "C2", "^"),
         "ia": ("IA adaptive", "C0", "o"), "raa": ("RAA adaptive", "C4", "D"),
         "aa": ("AA adaptive", "C1", "o")}


def _plot_series(ax, ch: dict, key: str, certified: bool) -> None:
    for sname, pts in ch["series"].items():
        if not pts:
            continue
        label, colour, marker = STYLE[sname]
        xs = [p["s"] for p in pts]
        ax.plot(xs, [max(p[key], 1e-7) for p in pts], marker=marker, color=colour,
                label=label, ms=4, lw=1)
        if certified and sname in METHODS:
            ax.plot(xs, [p["certified_max" if key == "max_err" else "certified_mean"]
                         for p in pts], marker=marker, color=colour, ls="--", lw=0.8,
                    mfc="none", ms=4, label=f"{label}: certified")
    ax.axhline(1 / 256, color="k", lw=0.6, ls=":")
    ax.axhline(max(ch["ref_vs_half_k"][key], 1e-7), color="r", lw=0.6, ls=":")
    ax.set_xscale("log")
    ax.set_yscale("log")


def plot_chart(name: str, ch: dict, img_dir: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for a, key, what in ((ax[0], "max_err", "max"), (ax[1], "mean_err", "mean")):
        _plot_series(a, ch, key, True)
        a.set_xlabel("wall time (s)")
        a.set_ylabel(f"{what} texel error vs reference")
    ax[1].legend(fontsize=6, loc="best")
    fig.suptitle(f"{name} at {ch['resolution']}²: solid = measured error, dashed = certified "
                 f"bound; dotted black 1/256, red reference's own error", fontsize=8)
    fig.tight_layout()
    fig.savefig(img_dir / f"chart_{name}.png", dpi=72)
    plt.close(fig)


def plot_summary(charts: dict, img_dir: Path) -> None:
    import matplotlib.pyplot as plt

    names = list(charts)
    cols = min(5, len(names))
    rows = -(-len(names) // cols)
    fig, axs = plt.subplots(rows, cols, figsize=(3 * cols, 2.6 * rows), squeeze=False)
    for a, name in zip(axs.ravel(), names, strict=False):
        _plot_series(a, charts[name], "max_err", True)
        a.set_title(name, fontsize=9)
        a.tick_params(labelsize=6)
    for a in axs.ravel()[len(names):]:
        a.axis("off")
    h, lab = axs.ravel()[0].get_legend_handles_labels()
    fig.legend(h, lab, fontsize=7, loc="lower center", ncol=4)
    fig.suptitle("max texel error (log) vs wall time (log s): solid measured, dashed certified",
                 fontsize=9)
    fig.tight_layout(rect=(0, 0.1, 1, 0.97))
    fig.savefig(img_dir / "summary.png", dpi=72)
    plt.close(fig)


# --------------------------------------------------------------------------- (d) scaling
SWEEPS = ("resolution", "detail", "chain", "tolerance", "lightfield")


def run_scaling(cfg: dict, t1s: dict, img: Path, only=SWEEPS) -> dict:
    """Every sweep of bench/scaling.py; a failing sweep is recorded, the others run."""
    costs = {}
    for name in {*cfg["res_materials"], *(n for n, _ in cfg["tol_materials"])}:
        t1 = t1s.get(name)
        if t1 is None or "error" in t1:
            plane, _ = M.build_scene(name, sphere=False)
            t1 = table1(api.Sampler(plane), cfg, lite=True)
        costs[name] = (t1["point"][str(cfg["t1_points"][0])], _area_us(t1, "aa", 0))
    sweeps = {"resolution": lambda: scaling.resolution(cfg, costs, cycles_bake,
                                                       mc_texel_means, log),
              "detail": lambda: scaling.detail(cfg, cycles_bake, log),
              "chain": lambda: scaling.chain(cfg, log),
              "tolerance": lambda: scaling.tolerance(cfg, costs, log),
              "lightfield": lambda: scaling.lightfield(cfg, log)}
    out: dict = {"res_tol": cfg["res_tol"]}
    for key, fn in sweeps.items():
        if key not in only:
            continue
        log(f"[scaling: {key}]")
        t = time.perf_counter()
        try:
            out[key] = fn()
        except Exception as e:  # noqa: BLE001 - one sweep's failure must not lose the rest
            traceback.print_exc()
            out[key] = {"error": f"{type(e).__name__}: {e}"}
        log(f"  ({time.perf_counter() - t:.0f} s)")
    out["images"] = scaling.plot_all(out, img)
    return out


# --------------------------------------------------------------------------- vs Cycles
def run_vs_cycles(quick: bool, out: Path) -> dict:
    """The bake against Cycles, bench/bake_vs_cycles.py: AA at 512²/2048² and tolerance
    1/256 beside Cycles' bake with spp doubled until it reaches the same measured max
    error (its JSON and table land in OUT). Skipped with ``--skip vs_cycles``."""
    import bake_vs_cycles  # bench/ is on sys.path

    rc = bake_vs_cycles.main([*(["--quick"] if quick else []), "--out", str(out)])
    return {"status": "ok" if rc == 0 else f"exit {rc}",
            "json": str(out / "bake_vs_cycles.json")}


# --------------------------------------------------------------------------- tables
def tables_md(res: dict) -> str:
    """The tables of one run (bench/doc_tables.py renders them, and the docs, from JSON)."""
    parts = [doc_tables.table1_md(res)] if res["table1"] else []
    if "figure23" in res:
        parts.append(doc_tables.fig23_md(res["figure23"]))
    if res["charts"]:
        parts.append(doc_tables.charts_md(res["charts"]))
    if "scaling" in res:
        parts.append(scaling.tables(res["scaling"]))
    return "\n".join(parts)


# --------------------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="smoke mode (CI), well under 60 s")
    ap.add_argument("--only", nargs="*", help="material names (default: all; --quick: "
                    + ", ".join(QUICK_MATERIALS) + ")")
    ap.add_argument("--out", default=str(ROOT / "bench" / "out"))
    ap.add_argument("--img", help="PNG directory (default docs/img, --quick: OUT/img)")
    ap.add_argument("--budget-scale", type=float, default=1.0,
                    help="multiply every time budget (more repeats/larger batches)")
    ap.add_argument("--skip", nargs="*", default=[], choices=("table1", "fig", "chart",
                                                               "scaling", "vs_cycles"))
    ap.add_argument("--sweeps", nargs="*", default=list(SWEEPS), choices=SWEEPS,
                    help="the cost-growth sweeps to run (default: all)")
    a = ap.parse_args(argv)
    cfg = dict(QUICK if a.quick else FULL)
    for key in ("t1_budget", "t1_big_budget", "bake_budget", "mc_budget", "cycles_budget",
                "res_budget", "res_extra_budget", "sweep_budget"):
        cfg[key] *= a.budget_scale
    names = a.only or (list(QUICK_MATERIALS) if a.quick else list(M.MATERIALS))
    out = Path(a.out)
    img = Path(a.img) if a.img else (out / "img" if a.quick else ROOT / "docs" / "img")
    out.mkdir(parents=True, exist_ok=True)
    img.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    res: dict = {"machine": machine(), "mode": "quick" if a.quick else "full",
                 "command": " ".join(["python bench/run.py", *(argv if argv is not None
                                                               else sys.argv[1:])]),
                 "config": {k: v for k, v in cfg.items()}, "table1": {}, "charts": {},
                 "skipped": {}}
    log(f"affine_bake bench ({res['mode']}): {res['machine']}")
    for name in names:
        log(f"[{name}] {M.MATERIALS[name].__doc__.splitlines()[0]}")
        try:
            plane, mat = M.build_scene(name, sphere=False)
            s = api.Sampler(plane)
        except Exception as e:  # noqa: BLE001 - an upstream gap skips the material
            reason = f"{type(e).__name__}: {e}"
            log(f"  SKIPPED: {reason}")
            res["skipped"][name] = reason
            res["table1"][name] = res["charts"][name] = {"error": reason}
            continue
        try:
            if "table1" not in a.skip:
                t = time.perf_counter()
                t1 = res["table1"][name] = table1(s, cfg)
                log(f"  table1 ({time.perf_counter() - t:.0f} s): point "
                    f"{t1['point']} us; area "
                    + ", ".join(f"{m} {_area_us(t1, m):.0f} us (1:{t1['ratio'][m]:.0f})"
                                for m in METHODS))
            if name == "wood" and "fig" not in a.skip:
                res["figure23"] = figure23(s, cfg, img)
            if "chart" not in a.skip:
                t = time.perf_counter()
                t1 = res["table1"].get(name) or table1(s, cfg, lite=True)
                ch = res["charts"][name] = chart(name, plane, mat, s, t1, cfg)
                plot_chart(name, ch, img)
                (img / f"chart_{name}.json").write_text(json.dumps(ch, indent=1))
                log(f"  chart ({time.perf_counter() - t:.0f} s)")
        except Exception as e:  # noqa: BLE001
            reason = f"{type(e).__name__}: {e}"
            traceback.print_exc()
            log(f"  FAILED: {reason}")
            res["skipped"][name] = reason
            res["charts"].setdefault(name, {"error": reason})
    charts = {k: v for k, v in res["charts"].items() if "error" not in v}
    if charts:
        plot_summary(charts, img)
    if "scaling" not in a.skip:
        res["scaling"] = run_scaling(cfg, res["table1"], img, a.sweeps)
    if "vs_cycles" not in a.skip:
        log("[vs_cycles]")
        res["vs_cycles"] = run_vs_cycles(a.quick, out)
        log(f"  {res['vs_cycles']}")
    res["total_s"] = time.perf_counter() - t_start
    res["machine"]["loadavg_end"] = os.getloadavg()
    (out / "results.json").write_text(json.dumps(res, indent=1, default=str))
    (out / "tables.md").write_text(tables_md(res))
    log(tables_md(res))
    log(f"total {res['total_s']:.0f} s; results in {out}, images in {img}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
