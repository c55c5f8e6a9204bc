"""The measured tables and figures of README.md and docs/*.md, rendered from docs/data/*.json.

    python bench/doc_tables.py           # rewrite every marked block from its JSON
    python bench/doc_tables.py --check   # exit 1 if a block differs from its JSON

A block is the text between ``<!-- table:NAME -->`` and ``<!-- /table -->``; NAME is a key
of BLOCKS, whose function renders it from the JSON the benchmark scripts wrote. The
formatting lives here (bpy-free) so that tests/cli/test_docs_figures.py can check the docs
without Blender, and the scripts print the same tables.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "docs" / "data"
IMG = ROOT / "docs" / "img"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"<!-- table:(?P<name>[\w-]+) -->\n(?P<body>.*?)<!-- /table -->", re.S)
METHODS = ("ia", "raa", "aa")
CHART_MATERIALS = ("screen", "wood", "marble", "bumpmap", "eroded", "voronoi", "wave",
                   "brick", "magic", "noise4d")

# Heidrich's Table 1 (100 MHz R4000, 4096 samples): time per sample in us, point and AA.
PAPER_TABLE1 = {
    "screen": (24, 214, 4.57, 33.8), "wood": (803, 6738, 8.34, 86.33),
    "marble": (438, 2881, 9.46, 88.2), "bumpmap": (59, 487, 3.76, 20.43),
    "eroded": (296, 2634, 18.06, 193.38),
}


def load(name: str) -> dict:
    return json.loads((DATA / f"{name}.json").read_text())


def _g(x, f="{:.3g}") -> str:
    return "–" if x is None else f.format(x)


def fmt_us(x) -> str:
    return "–" if x is None else (f"{x:.3g}" if x < 1000 else f"{x:,.0f}")


def _table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _load_note(m: dict) -> str:
    start, end = m.get("loadavg_start"), m.get("loadavg_end")
    load = f"load {start[0]:.1f} → {end[0]:.1f}" if start and end else "load not recorded"
    return f"{m['date'][:10]}, {m['cores']} cores shared with other engineers' runs ({load})"


# --------------------------------------------------------------------------- bench/run.py
def table1_md(res: dict) -> str:
    """Table 1: point and area cost per sample, the ratios, op counts, mean half-widths."""
    small, big = (str(n) for n in res["config"]["t1_points"])
    head = ["material", "IR nodes", "elementary ops / sample (numpy element ops; ar calls)",
            f"point µs ({small} / {big})", f"IA µs ({small} / {big})", "RAA µs (same)",
            "AA µs (same)", "IA:pt", "RAA:pt", f"AA:pt ({small} / {big})", "paper AA:pt",
            "mean half-width IA / AA"]
    rows = []
    for name, r in res["table1"].items():
        if "error" in r:
            rows.append([name, f"skipped: {r['error']}"] + [""] * 10)
            continue
        paper = PAPER_TABLE1.get(name)

        def us(m, key, r=r):
            run = r["area"][m]["runs"].get(key, {})
            if "us" not in run:
                return "skipped" if "skipped" in run else "–"
            return fmt_us(run["us"]) + (f" (n={run['n']})" if run["n"] != int(key) else "")

        def ratio(m, r=r):
            big_r = (r.get("ratio_big") or {}).get(m)
            return f"1:{r['ratio'][m]:.0f}" + (f" / 1:{big_r:.0f}" if big_r else "")

        w = {m: r["area"][m]["runs"].get(small, {}).get("mean_half_width") for m in METHODS}
        ops = r.get("ops", {})
        rows.append([name, str(r["ir_nodes"]),
                     f"{ops['ufunc_ops']:,.0f}; {ops['ar_calls']}" if ops else "–",
                     f"{fmt_us(r['point'][small])} / {fmt_us(r['point'].get(big))}",
                     *(f"{us(m, small)} / {us(m, big)}" for m in METHODS),
                     *(ratio(m) for m in METHODS),
                     f"1:{paper[3] / paper[2]:.1f}" if paper else "–",
                     f"{w['ia']:.4f} / {w['aa']:.4f}" if None not in (w["ia"], w["aa"])
                     else "–"])
    return _table(head, rows)


def fig23_md(f: dict) -> str:
    head = [f"wood {f['resolution']}²", "texels evaluated", "time per texel", "> 1/256",
            "> 0.05", "median", "90 %", "99 %", "max"]
    rows = [[m.upper(), str(f["texels"]), f"{g['us_per_texel'] / 1000:.1f} ms",
             f"{g['frac_over_1_256']:.1%}", f"{g['frac_over_0_05']:.1%}", f"{g['q50']:.4f}",
             f"{g['q90']:.4f}", f"{g['q99']:.4f}", f"{g['max']:.4f}"]
            for m, g in ((m, f[m]) for m in ("ia", "aa"))]
    return _table(head, rows)


def charts_md(charts: dict) -> str:
    """The time-against-error charts, one row per material: the last point of each series."""
    head = ["material", "ref k (own error max / mean)", "Cycles 1 spp: s, max, mean",
            "Cycles max spp: s, max, mean", "MC max spp run: spp, s, max, mean",
            "AA tightest: tol, s, measured max, certified max", "RAA tightest", "IA"]
    rows = []
    for name, ch in charts.items():
        if "error" in ch:
            rows.append([name, f"skipped: {ch['error']}"] + [""] * 6)
            continue
        c, mc, r = ch["series"]["cycles"], ch["series"]["mc"], ch["ref_vs_half_k"]

        def b(pts):
            if not pts:
                return "–"
            p = pts[-1]
            return (f"1/{1 / p['tolerance']:.0f}{' capped' if p['capped'] else ''}, "
                    f"{p['s']:.1f}, {p['max_err']:.3g}, {p['certified_max']:.3g}")

        rows.append([name, f"{ch['ref_k']} ({r['max_err']:.1e} / {r['mean_err']:.1e})",
                     f"{c[0]['s']:.2f}, {c[0]['max_err']:.3g}, {c[0]['mean_err']:.2g}",
                     f"{c[-1]['spp']}: {c[-1]['s']:.2f}, {c[-1]['max_err']:.3g}, "
                     f"{c[-1]['mean_err']:.2g}",
                     f"{mc[-1]['spp']}, {mc[-1]['s']:.2f}, {mc[-1]['max_err']:.3g}, "
                     f"{mc[-1]['mean_err']:.2g}" if mc else "–",
                     *(b(ch["series"][m]) for m in ("aa", "raa", "ia"))])
    return _table(head, rows)


def committed_charts() -> dict:
    return {n: json.loads((IMG / f"chart_{n}.json").read_text()) for n in CHART_MATERIALS}


def table1_summary(res: dict) -> str:
    """README's line: AA : point per material over the small batch."""
    n = res["config"]["t1_points"][0]
    parts = ", ".join(f"{k} 1:{r['ratio']['aa']:.0f}" for k, r in res["table1"].items()
                      if "error" not in r)
    return (f"Table 1 of the paper, redone (time of one AA area sample over a 1/256 box : one "
            f"point sample, {n} samples, `{res['command']}`, {_load_note(res['machine'])}): "
            f"{parts} — the paper reported 1:5.4 to 1:10.7.\n")


# --------------------------------------------------------------------------- bake_vs_cycles
def vs_cycles_md(res: dict) -> str:
    head = ["material", "res", "AA wall s", "area samples/texel", "AA certified max",
            "AA measured max (mean)", "Cycles spp needed", "Cycles wall s",
            "ratio (Cycles s / AA s)", "Cycles at last spp: max (mean)",
            "off-seam: AA max, Cycles spp needed", "Cycles k×k supersampled: max at k (s)",
            "ref k (own max err)", "Cycles error ≥ (certified, at last spp)"]
    rows = []
    for name, rs in res["rows"].items():
        for r in rs:
            if "aa" not in r:
                rows.append([name, f"{r.get('resolution', '')}²",
                             f"skipped: {r.get('skipped') or r.get('error')}"] + [""] * 11)
            else:
                rows.append(_vs_cycles_row(name, r))
    return _table(head, rows)


def _vs_cycles_row(name: str, r: dict) -> list[str]:
    aa, cyc = r["aa"], r["cycles"]
    last, got, off = cyc["series"][-1], cyc["reached"], cyc["reached_off_seam"]
    if got:
        spp, cs, ratio = str(got["spp"]), f"{got['s']:.2f}", f"{got['s'] / aa['s']:.2g}"
    else:
        spp = f"not reached by {last['spp']} ({cyc['stop']})"
        cs, ratio = f"> {last['s']:.2f}", f"> {last['s'] / aa['s']:.2g}"
    ss = ", ".join(f"{_g(x['max_err'])} at {x['k']} ({x['s']:.2g} s)"
                   for x in r["cycles_supersampled"]) or "–"
    return [name, f"{r['resolution']}²",
            f"{aa['s']:.2f}" + (" (capped)" if aa["capped"] else ""),
            f"{aa['area_samples_per_texel']:.2f}", _g(aa["certified_max"]),
            f"{_g(aa['max_err'])} ({_g(aa['mean_err'], '{:.2g}')})", spp, cs, ratio,
            f"{_g(last['max_err'])} ({_g(last['mean_err'], '{:.2g}')}) at {last['spp']}",
            f"{_g(aa['max_err_off_seam'])}, " + (str(off["spp"]) if off
                                                else f"not by {last['spp']}"),
            ss, f"{r['reference']['k']} ({_g(r['reference']['own_error']['max_err'], '{:.1e}')})",
            _g(last.get("lower_bound_max"))]


def filter_md(fc: dict) -> str:
    fits = ", ".join(f"w={w}: mean {v['mean_err']:.2g} / max {v['max_err_off_seam']:.2g}"
                     for w, v in fc["box_width_fit"].items())
    return (f"Filter check ({fc['material']} {fc['resolution']}², {fc['spp']} spp): "
            f"Blackman-Harris 1.5 vs box 1.0 max |diff| {fc['bh15_vs_box1_max_abs']:.2g}, "
            f"Gaussian 3.0 vs box 1.0 {fc['gauss3_vs_box1_max_abs']:.2g}. Cycles' bake vs "
            f"the mean over a centred w×w-texel box (off seam): {fits}; best fit "
            f"w = {fc['best_box_width']:g}.\n")


def vs_cycles_summary(res: dict) -> str:
    """README's paragraph: each certified AA bake against the Cycles bake of equal error;
    the bakes stopped at their region cap in one sentence."""
    out, capped = [], []
    for name, rs in res["rows"].items():
        for r in rs:
            if "aa" not in r:
                continue
            aa, cyc = r["aa"], r["cycles"]
            last, got = cyc["series"][-1], cyc["reached"]
            if aa["capped"]:
                capped.append(f"{name} {r['resolution']}² ({aa['s']:.0f} s, certified max "
                              f"{aa['certified_max']:.2g})")
                continue
            state = f"every texel certified within {aa['certified_max']:.3g}" + (
                " (above the tolerance only where a jump crosses a texel)"
                if aa["certified_max"] > res["tolerance"] else "")
            head = f"*{name}* {r['resolution']}²: the AA bake took {aa['s']:.1f} s, {state}"
            if got:
                tail = (f"; Cycles at {got['spp']} spp ({got['s']:.2f} s) is within "
                        f"{got['max_err']:.2g} of the texel-mean reference")
            else:
                tail = (f"; Cycles did not reach its measured max error by {last['spp']} spp "
                        f"({last['s']:.1f} s) and is provably ≥ "
                        f"{_g(last.get('lower_bound_max'))} off there")
            out.append(head + tail)
    text = ("Against Cycles' own bake at equal max error (tolerance 1/256, "
            f"`{res['command']}`, {_load_note(res['machine'])}): " + "; ".join(out) + ".")
    if capped:
        text += (" Stopped at their time budget's region cap, so not certified within the "
                 "tolerance: " + ", ".join(capped) + ".")
    for rerun in res.get("reruns", ()):
        sizes = ", ".join(f"{n}²" for n in rerun["resolutions"])
        text += (f" The {sizes} rows of {', '.join(rerun['materials'])} are from "
                 f"`{rerun['command']}`.")
    return text + "\n"


# --------------------------------------------------------------------------- other scripts
def aa_core_md(res: dict) -> str:
    t, w, mem = res["cpu_s"], res["mean_width"], res["peak_mib"]
    sizes = list(mem["aa"])
    head = ["arithmetic", "CPU time : point", "mean width",
            f"peak traced MiB per chunk (N = {' / '.join(sizes)})"]
    rows = [["point", "1", "–", " / ".join(f"{x:.1f}" for x in mem["point"].values())]]
    for m in METHODS:
        rows.append([m.upper(), f"{t[m] / t['point']:.1f}×", f"{w[m]:.4g}",
                     " / ".join(f"{x:.1f}" for x in mem[m].values()) if m in mem else "–"])
    return (f"`python bench/bench_aa.py{' --quick' if res['quick'] else ''}`: N = {res['n']} "
            f"regions of 1/256, chunks of {res['chunk']}, median CPU time of {res['repeats']}; "
            f"{_load_note(res['machine'])}.\n\n" + _table(head, rows))


def noise_md(res: dict) -> str:
    head = ["dims", "detail", "boxes", "reference µs/region", "now µs/region", "speed-up",
            "width now/reference (median)", "violations"]
    rows = [[f"{r['dims']}D", f"{r['detail']:g}", r["boxes"], f"{r['ref_us']:.0f}",
             f"{r['new_us']:.1f}", f"{r['ref_us'] / r['new_us']:.1f}×",
             f"{r['width_ratio']:.3f}", str(r["violations"])] for r in res["rows"]]
    return (f"`python bench/bench_noise.py --n {res['n']} --n-ref {res['n_ref']} --repeats "
            f"{res['repeats']} --samples {res['samples']}`, {_load_note(res['machine'])}:\n\n"
            + _table(head, rows))


def tape_md(res: dict) -> str:
    head = ["factor", "simplify", "CPU s (runs)", "area samples", "node evaluations",
            "rows on a pruned program", "certified max / texels > tol"]
    rows = []
    for factor, runs in res["cases"].items():
        for key in ("off", "on"):
            rs = runs[key]
            r = rs[0]
            cpu = sorted(x["cpu_s"] for x in rs)
            rows.append([factor if key == "off" else "", key,
                         ", ".join(f"{x:.2f}" for x in cpu),
                         f"{r['area_samples']:,}" + (" (cap)" if r["capped"] else ""),
                         f"{r['node_evaluations'] / 1e6:.2f} M",
                         f"{r['pruned_rows']:,} of {r['rows']:,} "
                         f"({r['pruned_rows'] / max(r['rows'], 1):.0%})",
                         f"{r['certified_max']:.3g} / {r['texels_over_tol']}"])
    return (f"`{res['command']}` ({res['res']}², tolerance 1/256, region cap "
            f"{res['max_regions']:,}), {_load_note(res['machine'])}:\n\n" + _table(head, rows))


def demo_summary(res: dict) -> str:
    s = res["stats"]
    w, h = s["resolution"]
    size = f"{w}²" if w == h else f"{w}×{h}"
    how = "`--quick` fixed" if res["quick"] else ("auto resolution chose" if s.get("auto")
                                                   else "fixed")
    return (f"Measured by `python bench/demo_figures.py{' --quick' if res['quick'] else ''}` "
            f"({_load_note(res['machine'])}): {how} {size}, certified max error "
            f"{s['certified_max_error']:.4g} ({s['pixels_over_tolerance']} texels over 1/256; "
            f"{s['area_samples'] / 1e6:.2f} M region evaluations), bake {s['wall_s']:.0f} s, "
            f"whole demo {res['total_s']:.0f} s, PSNR {res['psnr_db']:.1f} dB.\n")


def inspect_md(res: dict) -> str:
    """bench/bench_inspect.py: the demo material's inspection, in process and as a command."""
    shares = ", ".join(f"{name} {share:.0%}" for name, share in
                       sorted(res["time_shares"].items(), key=lambda kv: -kv[1]) if share)
    return (f"Measured by `python bench/bench_inspect.py` ({_load_note(res['machine'])}): "
            f"{res['material']} on the {res['triangles']:,}-triangle {res['object']}, a "
            f"{res['grid']} × {res['grid']} grid ({res['boxes']:,} box-triangle pairs in AA) "
            f"and {res['samples']:,} point samples, {res['outputs']} outputs. In process, "
            f"median of {res['repeats']}: **{res['median_s']:.2f} s** (translation "
            f"{res['translate_median_s']:.3f} s, evaluation {res['evaluate_median_s']:.2f} s). "
            f"The whole `affine_bake inspect … --json` command (starting Python, importing "
            f"bpy, opening the file), median of {res['command_runs']}: "
            f"**{res['command_median_s']:.2f} s**. Time shares: {shares}.\n")


def _mb(x: float) -> str:
    return f"{x / 2 ** 20:,.0f} MB"


def lightfield_memory_md(res: dict, key: str = "memory") -> str:
    """bench_lightfield.py memory: the job's peak per size, and the fitted model."""
    mem = res[key]
    head = ["grid", "texture", "view-texels", "evaluations", "peak − before", "leaves kept",
            "storage + writing", "peak RSS", "wall", "EXR"]
    rows = [[f"{r['grid']}×{r['grid']}", f"{r['res']}²", f"{r['view_texels']:,}",
             f"{r['adaptive_evaluations']:,}", _mb(r["job_bytes"]), _mb(r["leaves_bytes"]),
             _mb(r["store_bytes"]), _mb(r["peak_rss"]), f"{r['wall_s']:.1f} s",
             f"{r['exr_bytes'] / 2 ** 20:.1f} MB"]
            for r in mem["rows"] + ([mem["full"]] if mem.get("full") else [])]
    f = mem["fit"]
    return (_table(head, rows) + f"\nModel{' (--half)' if mem.get('half') else ''}: views' "
            f"storage and file writing {f['bytes_per_view_texel']:.1f} bytes per view-texel, "
            f"one view's transients {f['transient_bytes_per_texel']:.0f} bytes per texel, "
            f"refinement {f['refine_bytes_per_evaluation']:.0f} bytes per evaluation; "
            f"17 × 17 × 1024² (≤ {f['extrapolated_evaluations']:,.0f} evaluations, "
            f"pessimistic) extrapolates to {_mb(f['extrapolated_17x17_1024_bytes'])} for the "
            f"job ({_mb(f['extrapolated_17x17_1024_peak_rss'])} peak RSS) against "
            f"{_mb(mem['mem_available'])} available. Measured "
            f"{_load_note(res.get('memory_machine', res['machine']))}.\n")


def lightfield_cycles_md(res: dict) -> str:
    """bench_lightfield.py cycles: the adaptive light field against Cycles' bake per view."""
    head = ["grid", "texture", "ours: evaluations (per view-texel)", "ours: wall (processes)",
            "Cycles: shaded texels", "Cycles: wall (median/view)", "evaluations ratio",
            "wall ratio (Cycles/ours)", "max \\|ours − Cycles\\|"]
    rows = [[f"{c['grid']}×{c['grid']}", f"{c['res']}²",
             f"{c['ours_evaluations']:,} ({c['ours_evaluations'] / c['cycles_evaluations']:.3f})",
             f"{c['ours_wall_s']:.1f} s ({c.get('ours_jobs', 1)})", f"{c['cycles_evaluations']:,}",
             f"{c['cycles_total_s']:.1f} s ({c['cycles_median_view_s']:.2f} s)",
             f"{c['eval_ratio_cycles_over_ours']:.1f}×",
             f"{c['wall_ratio_cycles_over_ours']:.2f}×", f"{c['max_abs_error_vs_cycles']:.2g}"]
            for c in res["cycles"]]
    machine = res.get("cycles_machine", res["machine"])
    return _table(head, rows) + f"\nMeasured {_load_note(machine)}.\n"


def lightfield_md(res: dict) -> str:
    """Everything bench_lightfield.py measured (what the script prints)."""
    parts = [lightfield_memory_md(res, k) for k in ("memory", "memory_half") if res.get(k)]
    return "\n".join(parts + ([lightfield_cycles_md(res)] if res.get("cycles") else []))


def memory_md(res: dict) -> str:
    """bench_memory.py: wall time and peak RSS of CLI bakes beside the estimate."""
    head = ["map", "size", "wall s", "peak RSS GiB", "B/texel above base", "estimate GiB",
            "estimate / measured"]
    names = {"rgb": "RGB (emit)", "grey": "grey (socket)"}
    rows = [[names.get(r["kind"], r["kind"]), f"{r['size']}²", f"{r['wall_s']:.1f}",
             f"{r['peak_rss_gib']:.2f}", f"{r['bytes_per_texel']:.0f}",
             f"{r['estimate_gib']:.2f}", _g(r["estimate_over_measured"], "{:.2f}")]
            for r in sorted(res["rows"], key=lambda r: (r["kind"] != "rgb", r["size"]))]
    return _table(head, rows) + f"\nMeasured {_load_note(res['machine'])}.\n"


def stability_md(section: str, index: int) -> str:
    """Table ``index`` of one section of tests/support/stability_measure.py."""
    sec = load("stability")["sections"][section]
    t = sec["tables"][index]
    return (_table(t["columns"], t["rows"])
            + f"\n`stability_measure.py {section}`, {_load_note(sec['machine'])}.\n")


def jobs_md(res: dict) -> str:
    """bench/bench_jobs.py: seconds per bake and paired speed-up for each job count."""
    rows = []
    for jobs, times in sorted(res["seconds"].items(), key=lambda kv: int(kv[0])):
        ratios = ", ".join(f"{r:.2f}" for r in res["paired_speedup"][jobs])
        rows.append([jobs, " / ".join(f"{t:.1f}" for t in times), ratios,
                     f"{res['median_speedup'][jobs]:.2f}×"])
    head = ["jobs", "seconds per bake (rounds)", "paired speed-ups", "median"]
    load = res["machine"].get("loadavg_start")
    note = (f"\n{res['material']} {res['resolution']}², tolerance "
            f"1/{round(1 / res['tolerance'])}, {res['pairs']} alternating rounds, "
            f"{res['cpu_count']} cores ({res['machine']['date'][:10]}, load "
            f"{load[0]:.1f} at the start, the benchmark's own processes included); "
            "textures bit-identical across job counts.\n")
    return _table(head, rows) + note


def linear_md(res: dict) -> str:
    """bench/bench_linear.py: the same bake with LINEAR leaves on and off."""
    head = ["material", "linear", "seconds per bake (rounds)", "regions / texel",
            "certified max", "texels over tolerance", "paired speed-up (median)"]
    rows = []
    for name, r in res["materials"].items():
        for mode in ("on", "off"):
            runs = r["runs"][mode]
            last = runs[-1]
            speed = (f"{', '.join(f'{x:.2f}' for x in r['paired_speedup'])} "
                     f"({r['median_speedup']:.2f}×)" if mode == "on" else "")
            rows.append([name, mode, " / ".join(f"{x['seconds']:.1f}" for x in runs),
                         f"{last['regions_per_texel']:.3f}", f"{last['certified_max']:.4f}",
                         str(last["over_tolerance"]), speed])
    note = (f"\n{res['resolution']}², tolerance 1/{round(1 / res['tolerance'])}, one process, "
            f"{res['pairs']} alternating rounds, {_load_note(res['machine'])}.\n")
    return _table(head, rows) + note


# families that only pass their input's form through (coordinates, conversions)
_WIDTH_SKIP = ("ShaderNodeTexCoord", "ShaderNodeSeparateXYZ", "ShaderNodeMapping",
               "affine_bake.Convert")


def _family(t: str) -> str:
    return "output" if t == "affine_bake.Target" else t.removeprefix("ShaderNode")


def width_md(res: dict) -> str:
    """bench/bench_width.py: AA, IA and sampled widths per node family at texel scale."""
    head = ["material", "node family (outputs)", "AA / IA", "AA / sampled", "IA / sampled",
            "AA rest / sampled rest"]
    rows = []
    for name, m in res["materials"].items():
        for t, f in m["families"].items():
            if t in _WIDTH_SKIP:
                continue
            rows.append([name, f"{_family(t)} ({f['outputs']})", _g(f["aa_over_ia"], "{:.2f}"),
                         _g(f["aa_over_sampled"], "{:.2f}"), _g(f["ia_over_sampled"], "{:.2f}"),
                         _g(f["rest_over_sampled"], "{:.2f}")])
    octave = _table(["cells per box edge", "AA / sampled", "AA rest / sampled rest"],
                    [[f"{r['cells']:.2f}", f"{r['aa_over_sampled']:.2f}",
                      f"{r['rest_over_sampled']:.2f}"] for r in res["perlin"]])
    note = (f"\n{res['boxes']} boxes of 1/{round(1 / res['size'])} per material, "
            f"{res['grid']}² samples each, {_load_note(res['machine'])}. One Perlin octave "
            "alone (3D, third coordinate constant), the same count of boxes measured in "
            "cells:\n\n")
    return _table(head, rows) + note + octave


def _area(texels: float) -> str:
    return f"{texels:g}" if texels >= 1 else f"1/{round(1 / texels)}"


def levels_md(res: dict) -> str:
    """bench/bench_levels.py: evaluations and leaves per region size."""
    out = []
    for run in res["runs"]:
        head = ["region (texels)", "evaluated", "converged", "stopped at the depth limit"]
        rows = [[_area(r["texels"]), str(r["evaluated"]), str(r["converged"]),
                 str(r["limit"])] for r in run["levels"]]
        out.append(f"**{run['material']} at {run['resolution']}²**: {run['seconds']:.1f} s, "
                   f"{run['area_samples']} evaluations ({run['regions_per_texel']:.2f} per "
                   f"texel), certified max {run['certified_max']:.3g}, "
                   f"{run['over_tolerance']} texels over the tolerance.\n\n"
                   + _table(head, rows))
    return "\n".join(out) + (f"\nTolerance 1/{round(1 / res['tolerance'])}, every core, "
                             f"{_load_note(res['machine'])}.\n")


def jumps_md(res: dict) -> str:
    """bench/bench_jumps.py: each material baked plain, split at jumps, and by default."""
    head = ["material", "res", "bake", "split at jumps", "evaluations", "certified max",
            "texels over", "deeper levels (texels over before each)", "s"]
    rows = []
    for r in res["runs"]:
        deeper = ", ".join(f"{d['level']}{' trial' if d['trial'] else ''} "
                           f"({d['texels_over']})" for d in r["deepened"]) or "–"
        rows.append([r["material"], f"{r['resolution']}²", r["way"], r["split"],
                     f"{r['area_samples']:,}", _g(r["certified_max"]),
                     f"{r['over_tolerance']:,}", deeper, f"{r['seconds']:.1f}"])
    return _table(head, rows) + (f"\nTolerance 1/{round(1 / res['tolerance'])}, one process "
                                 f"each, {_load_note(res['machine'])}.\n")


def cli_md(res: dict) -> str:
    """bench/bench_cli.py: the bake command at its defaults, beside Cycles' bake."""
    head = ["material", "res", "command wall s", "regions / texel", "certified max",
            "texels over", "budget spent", "rows on workers after it", "Cycles 1 spp s",
            "Cycles 4×4 s", "command / Cycles 4×4"]
    rows = [_cli_row(r) for r in res["runs"]]
    return _table(head, rows) + (f"\nTolerance 1/{round(1 / res['tolerance'])}, every core, "
                                 f"{_load_note(res['machine'])}.\n")


def _cli_row(r: dict) -> list[str]:
    """One material's row; a command stopped at the timeout has its bound as its time."""
    stopped = "timed_out_s" in r
    wall = r["timed_out_s"] if stopped else r["wall_s"]
    bake = (["–"] * 5 if stopped else
            [f"{r['per_texel']:.2f}", _g(r["certified_max"]), f"{r['over']:,}",
             "yes" if r["capped"] else "no", f"{r['pooled_rows']:,}"])
    return [r["material"], f"{r['resolution']}²",
            f"> {wall} (stopped)" if stopped else f"{wall:.1f}", *bake,
            f"{r['cycles_1x_s']:.2f}", f"{r['cycles_4x_s']:.2f}",
            f"{'> ' if stopped else ''}{wall / r['cycles_4x_s']:.0f}×"]


BLOCKS: dict[str, Callable[[], str]] = {
    "aa_core": lambda: aa_core_md(load("aa_core")),
    "table1": lambda: table1_md(load("table1")),
    "table1_summary": lambda: table1_summary(load("table1")),
    "fig23": lambda: fig23_md(load("table1")["figure23"]),
    "charts": lambda: charts_md(committed_charts()),
    "vs_cycles": lambda: vs_cycles_md(load("bake_vs_cycles")),
    "vs_cycles_summary": lambda: vs_cycles_summary(load("bake_vs_cycles")),
    "noise": lambda: noise_md(load("noise")),
    "tape": lambda: tape_md(load("tape")),
    "demo": lambda: demo_summary(load("demo")),
    "lightfield_memory": lambda: lightfield_memory_md(load("lightfield")),
    "lightfield_cycles": lambda: lightfield_cycles_md(load("lightfield")),
    "memory": lambda: memory_md(load("memory")),
    "jobs": lambda: jobs_md(load("jobs")),
    "linear": lambda: linear_md(load("linear")),
    "width": lambda: width_md(load("width")),
    "levels": lambda: levels_md(load("levels")),
    "jumps": lambda: jumps_md(load("jumps")),
    "inspect": lambda: inspect_md(load("inspect")),
    "cli": lambda: cli_md(load("cli")),
}
# the tables of stability_measure.py's sections that docs/stability.md shows
STABILITY = (("disc", 0), ("disc", 1), ("singular", 0), ("singular", 1), ("wrap", 0),
             ("wrap", 2), ("growth", 0), ("growth", 1), ("detail", 0), ("freq", 0), ("freq", 1),
             ("mesh", 0))
BLOCKS.update({f"stability-{sec}-{i}": (lambda sec=sec, i=i: stability_md(sec, i))
               for sec, i in STABILITY})
DATA_FILES = ("aa_core", "table1", "bake_vs_cycles", "noise", "tape", "demo", "lightfield",
              "memory", "stability", "jobs", "linear", "width", "levels", "jumps", "inspect",
              "cli")


def blocks(text: str) -> list[tuple[str, str]]:
    """(name, body) of every marked block of ``text``."""
    return [(m["name"], m["body"]) for m in BLOCK.finditer(text)]


def rewrite(text: str) -> str:
    return BLOCK.sub(lambda m: f"<!-- table:{m['name']} -->\n{BLOCKS[m['name']]()}"
                               "<!-- /table -->", text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    stale = []
    for path in DOCS:
        text = path.read_text()
        new = rewrite(text)
        if new != text:
            stale.append(path.name)
            if not a.check:
                path.write_text(new)
    print(("stale: " if a.check else "rewrote: ") + (", ".join(stale) or "nothing"))
    return 1 if a.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
