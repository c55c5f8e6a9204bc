"""The Affine Bake AA bake at tolerance 1/256 beside Cycles' own
EMIT bake with the samples per texel doubled until it reaches the same measured max error.

    python bench/bake_vs_cycles.py            # full: 512² and 2048², all materials (~15 min)
    python bench/bake_vs_cycles.py --quick    # smoke: one material at 64², well under 60 s

Writes ``OUT/bake_vs_cycles.json`` and ``OUT/bake_vs_cycles.md``. Error is the largest over
the colour channels; *certified* is the AA bound half-width, *measured* is |value - ref|
over the fully covered texels. The reference is the texel box mean: Cycles at 1 spp (one
sample at each sub-texel centre, no jitter) at k x the resolution averaged over k x k
blocks; its own error is |ref(k/2) - ref(k)|.

Before Blender 5.2, Cycles' multi-spp bake does not converge to that mean: Blender's
bake_differentials (render/intern/bake.cc) hands Cycles half the per-texel UV derivative,
and integrator_init_from_bake jitters sample > 0 uniformly by (rand - 0.5) * derivative,
so the jitter covers only the central 1/2 x 1/2 of the texel (from 5.2 the derivative is
whole and the jitter covers the texel); sample 0 sits at the centre;
on a triangle seam the jitter is re-drawn until it lands in the texel-centre's triangle.
The pixel filter (type, width) is not used by the bake kernel; ``filter_check`` measures
both facts. The Cycles series runs with the box filter of width 1.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bpy  # noqa: E402
import doc_tables  # noqa: E402
import materials as M  # noqa: E402
from common import block_mean, cycles_bake, log, machine  # noqa: E402

from affine_bake import api  # noqa: E402
from affine_bake.bake import bake_texture  # noqa: E402
from affine_bake.bake.texels import stratified_offsets  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TOL = 1.0 / 256.0
CHUNK = 16384

FULL = dict(
    res=(512, 2048), ref_k={512: 4, 2048: 2}, aa_budget={512: 30.0, 2048: 60.0},
    aa_repeat_under=3.0, repeats=3, cycles_repeat_under=1.5, spp_max=1024,
    cycles_step_budget={512: 8.0, 2048: 16.0}, total_budget=840.0,
    filter_check=("wood", 32, 256, 256),
)
QUICK = dict(
    res=(64,), ref_k={64: 16}, aa_budget={64: 4.0},
    aa_repeat_under=0.5, repeats=3, cycles_repeat_under=0.3, spp_max=64,
    cycles_step_budget={64: 2.0}, total_budget=50.0,
    filter_check=("screen", 16, 64, 64),
)
QUICK_MATERIALS = ("screen",)


# --------------------------------------------------------------------------- helpers
# --------------------------------------------------------------------------- Cycles
def set_filter(kind: str = "BOX", width: float = 1.0) -> None:
    cy = bpy.context.scene.cycles
    cy.pixel_filter_type = kind
    cy.filter_width = width


def cycles_timed(obj, mat, res: int, spp: int, cfg: dict) -> tuple[np.ndarray, float, int]:
    """Median wall time over repeats when one bake is cheap: (image, s, repeats)."""
    img, t = cycles_bake(obj, mat, res, spp)
    ts = [t]
    if t < cfg["cycles_repeat_under"]:
        ts += [cycles_bake(obj, mat, res, spp)[1] for _ in range(cfg["repeats"] - 1)]
    return img, float(np.median(ts)), len(ts)


def reference(obj, mat, res: int, k: int) -> dict:
    """Texel box means from Cycles 1 spp at k x res, and the k/2 estimate of their error."""
    set_filter()
    img, t = cycles_bake(obj, mat, res * k, 1)
    ref = block_mean(img, k)
    del img
    half_img, t_half = cycles_bake(obj, mat, res * k // 2, 1)
    half = block_mean(half_img, k // 2)
    return {"ref": ref, "half": half, "k": k, "s": t, "half_s": t_half}


# --------------------------------------------------------------------------- masks, errors
def seam_mask(obj, res: int) -> np.ndarray:
    """(res, res) bool: texels whose box an interior triangle edge (in UV) crosses."""
    me = obj.data
    me.calc_loop_triangles()
    uv = me.uv_layers.active.data
    edges: dict = {}
    for tri in me.loop_triangles:
        vs, ls = list(tri.vertices), list(tri.loops)
        for a in range(3):
            key = tuple(sorted((vs[a], vs[(a + 1) % 3])))
            edges.setdefault(key, []).append((tuple(uv[ls[a]].uv), tuple(uv[ls[(a + 1) % 3]].uv)))
    c = np.arange(res + 1) / res
    cu, cv = np.meshgrid(c, c)  # texel corners, row = v
    mask = np.zeros((res, res), bool)
    for segs in edges.values():
        if len(segs) < 2:
            continue
        (p, q) = np.array(segs[0][0]), np.array(segs[0][1])
        side = (q[0] - p[0]) * (cv - p[1]) - (q[1] - p[1]) * (cu - p[0])
        corners = np.stack([side[:-1, :-1], side[:-1, 1:], side[1:, :-1], side[1:, 1:]])
        cross = (corners.min(0) < 0) & (corners.max(0) > 0)
        lo, hi = np.minimum(p, q), np.maximum(p, q)
        inside = ((cu[:-1, :-1] < hi[0]) & (cu[1:, 1:] > lo[0])
                  & (cv[:-1, :-1] < hi[1]) & (cv[1:, 1:] > lo[1]))
        mask |= cross & inside
    return mask


def outside(value: np.ndarray, lo: np.ndarray, hi: np.ndarray, mask: np.ndarray) -> dict:
    """Distance from ``value`` to the certified AA interval [lo, hi]: the true texel mean
    lies in it, so this is a reference-free lower bound on value's error."""
    v = np.asarray(value, np.float64)
    d = np.maximum(np.maximum(lo - v, v - hi), 0.0).max(axis=-1)[mask]
    return {"lower_bound_max": float(d.max()), "lower_bound_mean": float(d.mean())}


def errors(value: np.ndarray, ref: np.ndarray, mask: np.ndarray, seam: np.ndarray) -> dict:
    d = np.abs(np.asarray(value, np.float64) - ref).max(axis=-1)
    off = d[mask & ~seam]
    return {"max_err": float(d[mask].max()), "mean_err": float(d[mask].mean()),
            "max_err_off_seam": float(off.max()) if off.size else None}


# --------------------------------------------------------------------------- AA
def region_cost(s: api.Sampler) -> float:
    """Seconds per AA area sample (for the region cap): the time difference of two small
    capped 64² bakes over their region difference, so fixed costs cancel."""
    pts = []
    for cap in (500, 2500):
        t = time.perf_counter()
        r = bake_texture(s, resolution=64, tolerance=TOL, method="aa", margin=0,
                         max_regions=cap)
        pts.append((time.perf_counter() - t, r.stats["area_samples"]))
    (t1, n1), (t2, n2) = pts
    per = (t2 - t1) / (n2 - n1) if n2 > n1 else t2 / max(n2, 1)
    return max(per, 0.2 * t2 / max(n2, 1))


def aa_bake(s: api.Sampler, res: int, cap: int, cfg: dict):
    """The AA bake on every core, as Cycles bakes (median wall time of repeats when cheap):
    (BakeResult, s, repeats)."""
    def run():
        t = time.perf_counter()
        r = bake_texture(s, resolution=res, tolerance=TOL, method="aa", margin=0,
                         max_regions=cap, jobs=0)
        return r, time.perf_counter() - t
    r, t = run()
    ts = [t]
    if t < cfg["aa_repeat_under"]:
        ts += [run()[1] for _ in range(cfg["repeats"] - 1)]
    return r, float(np.median(ts)), len(ts)


# --------------------------------------------------------------------------- one row
def cycles_series(obj, mat, res: int, ref: np.ndarray, mask, seam, target: dict,
                  bounds: tuple, cfg: dict) -> dict:
    """spp = 1, 2, 4, ... until the measured max error <= target['max_err'] or a cap."""
    set_filter("BOX", 1.0)
    rows, spp, stop = [], 1, None
    while True:
        img, t, n = cycles_timed(obj, mat, res, spp, cfg)
        rows.append({"spp": spp, "s": t, "repeats": n, **errors(img, ref, mask, seam),
                     **outside(img, *bounds, mask)})
        log(f"    cycles {spp:5d} spp: {t:6.2f} s  max {rows[-1]['max_err']:.4f}  "
            f"mean {rows[-1]['mean_err']:.5f}  off-seam max {rows[-1]['max_err_off_seam']:.4f}"
            f"  error >= {rows[-1]['lower_bound_max']:.4f}")
        if rows[-1]["max_err"] <= target["max_err"]:
            stop = "reached"
            break
        if spp * 2 > cfg["spp_max"]:
            stop = f"spp cap {cfg['spp_max']}"
            break
        if t * 2 > cfg["cycles_step_budget"][res]:
            stop = f"time cap ({t * 2:.1f} s > {cfg['cycles_step_budget'][res]:g} s per bake)"
            break
        spp *= 2
    return {"series": rows, "stop": stop,
            "reached": _first(rows, "max_err", target["max_err"]),
            "reached_off_seam": _first(rows, "max_err_off_seam", target["max_err_off_seam"])}


def _first(rows: list, key: str, target) -> dict | None:
    if target is None:
        return None
    return next((r for r in rows if r[key] is not None and r[key] <= target), None)


def supersampled(obj, mat, res: int, refd: dict, mask, seam) -> list:
    """Cycles at 1 spp at k x res, k x k block mean (k = 2 .. ref_k / 2): how Cycles CAN
    reach the texel mean; k = ref_k / 2 is the reference's own error estimate."""
    set_filter("BOX", 1.0)
    out, k = [], 2
    while k < refd["k"]:
        if k == refd["k"] // 2:
            out.append({"k": k, "s": refd["half_s"], **errors(refd["half"], refd["ref"],
                                                               mask, seam)})
        else:
            img, t = cycles_bake(obj, mat, res * k, 1)
            out.append({"k": k, "s": t, **errors(block_mean(img, k), refd["ref"], mask, seam)})
            del img
        k *= 2
    return out


def row(name: str, res: int, cfg: dict, prev: dict | None) -> dict:
    plane, mat = M.build_scene(name, sphere=False)
    s = api.Sampler(plane)
    cost = region_cost(s)
    budget = cfg["aa_budget"][res]
    if prev is not None and "aa" in prev:
        est = prev["aa"]["s"] * (res / prev["resolution"]) ** 2
        if prev["aa"]["capped"] or est > budget:
            why = "capped" if prev["aa"]["capped"] else f"{prev['aa']['s']:.1f} s"
            return {"skipped": f"AA est. ~{est:.0f} s > budget {budget:g} s "
                               f"(from {prev['resolution']}²: {why})"}
    cap = max(2000, int(budget / cost))
    k = cfg["ref_k"][res]
    log(f"  [{name} {res}²] AA region cost {cost * 1e6:.0f} us -> cap {cap} regions; "
        f"reference k={k} ({res * k}²)")
    refd = reference(plane, mat, res, k)
    r, t_aa, n_aa = aa_bake(s, res, cap, cfg)
    if r.stats["area_samples"] >= 0.8 * cap and t_aa < 0.5 * budget:
        # the pilot's cost was pessimistic (load varies): one retry with the cap rescaled
        cap = int(cap * min(0.9 * budget / t_aa, 8.0))
        log(f"    AA capped after {t_aa:.1f} s of {budget:g} s: retry with cap {cap}")
        r, t_aa, n_aa = aa_bake(s, res, cap, cfg)
    mask = r.coverage >= 1.0 - 1e-9
    seam = seam_mask(plane, res)
    ref_err = errors(refd["half"], refd["ref"], mask, seam)
    st = r.stats
    aa = {"s": t_aa, "repeats": n_aa, "area_samples": st["area_samples"],
          "area_samples_per_texel": st["area_samples_per_texel"],
          "certified_max": st["certified_max_error"],
          "pixels_over_tolerance": st["pixels_over_tolerance"],
          "region_cap": cap, "capped": bool(st["area_samples"] >= 0.8 * cap),
          **errors(r.value, refd["ref"], mask, seam)}
    log(f"    AA: {t_aa:.2f} s ({n_aa}x), {aa['area_samples_per_texel']:.2f} area samples/texel"
        f"{' CAPPED' if aa['capped'] else ''}, certified max {aa['certified_max']:.4f}, "
        f"measured max {aa['max_err']:.4f} mean {aa['mean_err']:.5f}; "
        f"ref own error max {ref_err['max_err']:.2e}")
    cyc = cycles_series(plane, mat, res, refd["ref"], mask, seam, aa, (r.lo, r.hi), cfg)
    ss = supersampled(plane, mat, res, refd, mask, seam)
    return {"resolution": res, "covered_texels": int(mask.sum()),
            "seam_texels": int((mask & seam).sum()),
            "reference": {"k": k, "s": refd["s"], "own_error": ref_err},
            "aa": aa, "cycles": cyc, "cycles_supersampled": ss}


# --------------------------------------------------------------------------- filter check
def filter_check(cfg: dict) -> dict:
    """Does the pixel filter change Cycles' bake, and which centred box does its
    multi-spp bake average over? Means over centred boxes of width w from the point
    sampler (stratified, n per texel), off the triangle seam."""
    name, res, spp, n = cfg["filter_check"]
    plane, mat = M.build_scene(name, sphere=False)
    s = api.Sampler(plane)
    set_filter("BLACKMAN_HARRIS", 1.5)
    a, _ = cycles_bake(plane, mat, res, spp)
    set_filter("BOX", 1.0)
    b, _ = cycles_bake(plane, mat, res, spp)
    set_filter("GAUSSIAN", 3.0)
    g, _ = cycles_bake(plane, mat, res, spp)
    seam = seam_mask(plane, res)
    mask = np.ones_like(seam)
    fits = {}
    for w in (0.25, 0.5, 0.75, 1.0):
        fits[str(w)] = errors(b, box_means(s, res, w, n), mask, seam)
    best = min(fits, key=lambda w: fits[w]["mean_err"])
    return {"material": name, "resolution": res, "spp": spp, "samples_per_box": n,
            "bh15_vs_box1_max_abs": float(np.abs(a - b).max()),
            "gauss3_vs_box1_max_abs": float(np.abs(g - b).max()),
            "box_width_fit": fits, "best_box_width": float(best)}


def box_means(s: api.Sampler, res: int, w: float, n: int) -> np.ndarray:
    """Means of the point samples over the centred w x w-texel box of every texel."""
    offs = 0.5 + (stratified_offsets(n, 7) - 0.5) * w
    j, i = np.meshgrid(np.arange(res), np.arange(res), indexing="ij")
    base = np.stack([i.ravel(), j.ravel()], 1).astype(np.float64)
    uv = ((base[:, None, :] + offs[None]) / res).reshape(-1, 2)
    v = np.concatenate([s.points(uv[a:a + CHUNK]) for a in range(0, len(uv), CHUNK)])
    return v.reshape(res * res, len(offs), -1).mean(axis=1).reshape(res, res, -1)


# --------------------------------------------------------------------------- report
# --------------------------------------------------------------------------- main
def run_all(names: list[str], cfg: dict, res: dict, t0: float) -> None:
    """Every material at the first resolution, then at the next (so a spent total budget
    drops the large bakes, not whole materials)."""
    prev: dict = {}
    for R in cfg["res"]:
        for name in names:
            elapsed = time.perf_counter() - t0
            if elapsed > cfg["total_budget"]:
                r = {"resolution": R, "skipped": f"total budget {cfg['total_budget']:g} s "
                                                 f"spent ({elapsed:.0f} s)"}
            else:
                try:
                    r = row(name, R, cfg, prev.get(name))
                except Exception as e:  # noqa: BLE001 - one failing material skips its row
                    r = {"error": f"{type(e).__name__}: {e}"}
            r.setdefault("resolution", R)
            if "aa" not in r:
                log(f"  [{name} {R}²] SKIPPED: {r.get('skipped') or r.get('error')}")
            res["rows"].setdefault(name, []).append(r)
            if "aa" in r:
                prev[name] = r


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="one material at 64², under 60 s")
    ap.add_argument("--only", nargs="*", help="material names (default: all; --quick: screen)")
    ap.add_argument("--res", nargs="*", type=int, help="resolutions (default 512 2048)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "out"))
    ap.add_argument("--budget-scale", type=float, default=1.0, help="multiply every budget")
    ap.add_argument("--no-filter-check", action="store_true")
    ap.add_argument("--table-from", metavar="JSON", help="only re-render the table of JSON")
    a = ap.parse_args(argv)
    if a.table_from:
        old = json.loads(Path(a.table_from).read_text())
        print(doc_tables.vs_cycles_md(old) + ("\n" + doc_tables.filter_md(old["filter_check"])
                               if "filter_check" in old else ""))
        return 0
    cfg = {k: (dict(v) if isinstance(v, dict) else v)
           for k, v in (QUICK if a.quick else FULL).items()}
    if a.res:
        cfg["res"] = tuple(a.res)
        for key, dflt in (("ref_k", 8), ("aa_budget", 40.0), ("cycles_step_budget", 12.0)):
            for R in a.res:
                cfg[key].setdefault(R, dflt)
    for key in ("aa_budget", "cycles_step_budget"):
        cfg[key] = {R: v * a.budget_scale for R, v in cfg[key].items()}
    cfg["total_budget"] *= a.budget_scale
    names = a.only or list(QUICK_MATERIALS if a.quick else M.MATERIALS)
    bad = [n for n in names if n not in M.MATERIALS]
    if bad:
        print(f"unknown material(s) {bad}; choose from {list(M.MATERIALS)}", file=sys.stderr)
        return 2
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    res: dict = {"machine": machine(), "mode": "quick" if a.quick else "full",
                 "command": " ".join(["python bench/bake_vs_cycles.py",
                                      *(argv if argv is not None else sys.argv[1:])]),
                 "tolerance": TOL, "config": {k: (list(v) if isinstance(v, tuple) else v)
                                              for k, v in cfg.items()}, "rows": {}}
    log(f"bake vs Cycles ({res['mode']}): {res['machine']}")
    if not a.no_filter_check:
        res["filter_check"] = filter_check(cfg)
        log("  " + doc_tables.filter_md(res["filter_check"]))
    run_all(names, cfg, res, t0)
    res["total_s"] = time.perf_counter() - t0
    res["machine"]["loadavg_end"] = os.getloadavg()
    md = doc_tables.vs_cycles_md(res) + ("\n" + doc_tables.filter_md(res["filter_check"])
                                         if "filter_check" in res else "")
    (out / "bake_vs_cycles.json").write_text(json.dumps(res, indent=1, default=str))
    (out / "bake_vs_cycles.md").write_text(md)
    log(md)
    log(f"total {res['total_s']:.0f} s; results in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
