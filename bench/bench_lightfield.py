"""Light-field benchmarks: memory of the bake and cost against Cycles.

    python bench/bench_lightfield.py memory [--sizes 3x128,5x256,9x256] [--full]
    python bench/bench_lightfield.py cycles [--grids 9,17] [--res 256] [--repeats 3]
                                            (two grids or more: docs/img/lightfield_grid.png)
    python bench/bench_lightfield.py all          # both; docs/data/lightfield.json

The scene (both): a 2 m plane, mostly Diffuse with a Glossy (GGX, roughness 0.3) patch where
u, v > 0.75, a Sun of angle 0, a black world, the camera grid at baseline 0.05 around the
scene camera: a mostly diffuse material with one glossy region.

**memory**: each size runs in its own subprocess (`child`): the whole light-field job
(refinement, the regular array, the multi-part EXR, the bounds EXR and the PNGs; no EEVEE
views) after the peak-RSS mark is reset (/proc/self/clear_refs), so `peak - before` is what
the bake itself needs. A least-squares fit peak = a + b · (views · res²) over the sizes
gives bytes per view-texel and the 17 × 17 × 1024² extrapolation; `--full` also measures
17 × 17 × 1024² itself.

**cycles**: our adaptive bake (LightFieldJob on every core, texture only: evaluations and
wall time, median of `--repeats`) against Cycles baking the same views: one COMBINED bake per grid
camera (`view_from='ACTIVE_CAMERA'`, direct light only, 1 spp — deterministic at texel
centres, so 1 spp already reaches our accuracy; the max |ours − Cycles| over all views is
reported), each bake timed (sum = the light field, median per view). Evaluations: Cycles
shades every texel of every view once (views · res² at 1 spp).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import doc_tables  # noqa: E402
import record  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "data"
FULL_VIEWS, FULL_RES = 17 * 17, 1024


# --------------------------------------------------------------------------- scene
def build_scene(grid_n: int, baseline: float = 0.05):
    """The benchmark scene in the current bpy session; returns (scene, obj, mat)."""

    from affine_bake.tests.support import oracle, scenes

    sc, obj, mat, _ = scenes.light_field_scene(oracle.glossy_patch_shader, grid_n, baseline)
    obj.name = "LFPlane"
    return sc, obj, mat


def run_job(obj_name: str, grid_n: int, res: int, out_dir: Path, half: bool = False,
            tolerance: float = 1e-3) -> tuple[dict, float]:
    """Our light-field bake, texture only (no EEVEE views): (stats, wall seconds)."""
    import warnings

    from affine_bake.jobs.lightfield import LightFieldJob, LightFieldRequest

    req = LightFieldRequest(object_name=obj_name, out_dir=str(out_dir), grid=(grid_n, grid_n),
                            baseline=0.05, resolution=res, tolerance=tolerance, views=False,
                            overwrite=True, half=half)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        job = LightFieldJob(req)
        job.run()
    wall = time.perf_counter() - t0
    return job.result().stats, wall


# --------------------------------------------------------------------------- memory
def _status_kb(key: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1])
    raise KeyError(key)


def child(grid_n: int, res: int, half: bool) -> dict:
    """One measured bake in this process (called in a subprocess): the job driven in
    slices, the peak-RSS mark reset at the start and when refinement ends, so the
    refinement (its peak, the leaves it keeps) and the views' storage + file writing are
    measured apart."""
    import warnings

    from affine_bake.jobs.lightfield import LightFieldJob, LightFieldRequest

    sc, obj, _ = build_scene(grid_n)
    with tempfile.TemporaryDirectory() as tmp:
        req = LightFieldRequest(object_name=obj.name, out_dir=str(Path(tmp) / "lf"),
                                grid=(grid_n, grid_n), baseline=0.05, resolution=res,
                                tolerance=1e-3, views=False, overwrite=True, half=half)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            job = LightFieldJob(req)  # validation, the sampler: fixed, not the bake's
            Path("/proc/self/clear_refs").write_text("5")  # reset the peak-RSS mark
            before = _status_kb("VmRSS") * 1024
            switch = None
            while not job.step(0.1):
                if switch is None and not job.message.startswith("refining"):
                    switch = (_status_kb("VmRSS") * 1024, _status_kb("VmHWM") * 1024)
                    Path("/proc/self/clear_refs").write_text("5")
        wall = time.perf_counter() - t0
        peak_store = _status_kb("VmHWM") * 1024
        stats = job.result().stats
        exr = (Path(tmp) / "lf" / "lightfield.exr").stat().st_size
    rss_switch, peak_refine = switch if switch else (before, before)
    views = grid_n * grid_n
    return {"grid": grid_n, "res": res, "half": half, "views": views,
            "view_texels": views * res * res, "rss_before": before,
            "peak_rss": max(peak_refine, peak_store),
            "job_bytes": max(peak_refine, peak_store) - before,
            "refine_peak_bytes": peak_refine - before, "leaves_bytes": rss_switch - before,
            "store_bytes": peak_store - rss_switch,
            "wall_s": wall, "exr_bytes": exr,
            "adaptive_evaluations": stats.get("adaptive_evaluations"),
            "regular_samples": stats.get("regular_samples")}


def measure(grid_n: int, res: int, half: bool = False, timeout: float = 3600) -> dict:
    """`child` in a fresh subprocess (its own peak RSS)."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "child", "--grid", str(grid_n),
           "--res", str(res)] + (["--half"] if half else [])
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          cwd=str(ROOT.parent))
    if proc.returncode != 0:
        raise RuntimeError(f"memory child {grid_n}x{grid_n} {res}² failed:\n{proc.stderr[-3000:]}")
    line = [x for x in proc.stdout.splitlines() if x.startswith("{")][-1]
    return json.loads(line)


def fit(rows: list[dict]) -> dict:
    """The memory model from measured rows (needs two sizes with the same resolution and
    different grids, and two with the same grid and different resolutions), extrapolated
    from the largest row to 17 × 17 × 1024²: job = measured + b · Δview-texels (views'
    storage and file writing: the marginal bytes per view-texel of the storage phase) +
    e · Δevaluations (the refinement: marginal bytes per evaluation of its peak) +
    c · Δtexels per view (one view's transients). Evaluations are extrapolated in
    proportion to view-texels — pessimistic: the diffuse part costs the same at any size
    (measured: 98 k at 9 × 9 × 256², 420 k at 17 × 17 × 256²)."""
    big = max(rows, key=lambda r: r["view_texels"])
    same_res = [r for r in rows if r["res"] == big["res"] and r["grid"] != big["grid"]]
    small = min(same_res, key=lambda r: r["view_texels"])
    dvt = big["view_texels"] - small["view_texels"]
    b = (big["store_bytes"] - small["store_bytes"]) / dvt
    e = max((big["refine_peak_bytes"] - small["refine_peak_bytes"])
            / max(big["adaptive_evaluations"] - small["adaptive_evaluations"], 1), 0.0)
    same_grid = [r for r in rows if r["grid"] == small["grid"] and r["res"] != small["res"]]
    c = 0.0
    if same_grid:
        o = same_grid[0]
        c = max(((small["job_bytes"] - b * small["view_texels"])
                 - (o["job_bytes"] - b * o["view_texels"]))
                / (small["res"] ** 2 - o["res"] ** 2), 0.0)
    full_vt = FULL_VIEWS * FULL_RES ** 2
    evals = big["adaptive_evaluations"] / big["view_texels"] * full_vt
    job = (big["job_bytes"] + b * (full_vt - big["view_texels"])
           + e * (evals - big["adaptive_evaluations"]) + c * (FULL_RES ** 2 - big["res"] ** 2))
    return {"bytes_per_view_texel": b, "transient_bytes_per_texel": c,
            "refine_bytes_per_evaluation": e, "extrapolated_evaluations": evals,
            "extrapolated_store_bytes": b * full_vt,
            "extrapolated_17x17_1024_bytes": job,
            "extrapolated_17x17_1024_peak_rss": job + max(r["rss_before"] for r in rows)}


def mem_available() -> int:
    for line in Path("/proc/meminfo").read_text().splitlines():
        if line.startswith("MemAvailable:"):
            return int(line.split()[1]) * 1024
    return 0


def bench_memory(sizes: list[tuple[int, int]], full: bool, half: bool) -> dict:
    rows = [measure(g, r, half) for g, r in sizes]
    out = {"half": half, "rows": rows, "fit": fit(rows), "mem_available": mem_available()}
    if full:
        out["full"] = measure(17, 1024, half, timeout=7200)
    return out


# --------------------------------------------------------------------------- cycles
def bench_cycles(grid_n: int, res: int, repeats: int) -> dict:
    import numpy as np

    from affine_bake.lightfield import camera_plane, outputs
    from affine_bake.tests.support import oracle

    sc, obj, mat = build_scene(grid_n)
    ours, walls = None, []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            ours, wall = run_job(obj.name, grid_n, res, Path(tmp) / "lf")
            walls.append(wall)
        parts = outputs.read_exr_views(Path(tmp) / "lf" / "lightfield.exr")
    grid = camera_plane.grid_from_scene(sc, target=obj, num_x=grid_n, num_y=grid_n,
                                        baseline=0.05)
    ctimes, images = oracle.bake_views(sc, obj, mat, grid, res)
    err = max(float(np.abs(parts[outputs.part_name(v)][..., :3] - images[v]).max())
              for v in range(grid.views))
    ours_wall = statistics.median(walls)
    cyc_total = float(sum(ctimes))
    cyc_evals = grid.views * res * res
    return {
        "grid": grid_n, "views": grid.views, "res": res, "repeats": repeats,
        "ours_wall_s": ours_wall, "ours_walls": walls, "ours_jobs": ours["jobs"],
        "ours_evaluations": ours["adaptive_evaluations"],
        "ours_area_samples": ours["area_samples"], "ours_point_samples": ours["point_samples"],
        "regular_samples": ours["regular_samples"],
        "certified_max_error": ours.get("certified_max_error"),
        "cycles_total_s": cyc_total, "cycles_median_view_s": statistics.median(ctimes),
        "cycles_evaluations": cyc_evals, "max_abs_error_vs_cycles": err,
        "wall_ratio_cycles_over_ours": cyc_total / ours_wall,
        "eval_ratio_cycles_over_ours": cyc_evals / ours["adaptive_evaluations"],
    }


def plot_grid_chart(rows: list[dict], path: Path) -> None:
    """Evaluations and wall time against the number of views, ours beside Cycles."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(rows, key=lambda r: r["views"])
    views = [r["views"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.4))
    ax1.loglog(views, [r["ours_evaluations"] for r in rows], "o-", label="ours (adaptive)")
    ax1.loglog(views, [r["cycles_evaluations"] for r in rows], "s--", label="Cycles (every texel)")
    ax1.set(xlabel="views", ylabel="shader evaluations", title=f"{rows[0]['res']}² per view")
    ax2.loglog(views, [r["ours_wall_s"] for r in rows], "o-", label="ours")
    ax2.loglog(views, [r["cycles_total_s"] for r in rows], "s--", label="Cycles")
    ax2.set(xlabel="views", ylabel="wall s", title="wall time")
    for ax in (ax1, ax2):
        ax.set_xticks(views, [str(v) for v in views])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.legend()
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=72)
    plt.close(fig)


# --------------------------------------------------------------------------- report
def write(result: dict, name: str = "lightfield") -> dict:
    """Merge `result` into OUT/name.json (a memory run keeps the Cycles section and the
    other way round; the --half memory model is kept as "memory_half"); return the merge."""
    path = OUT / f"{name}.json"
    merged = json.loads(path.read_text()) if path.exists() else {}
    merged.update(result)
    record.write(path, merged)
    return merged


def _sizes(text: str) -> list[tuple[int, int]]:
    return [tuple(int(p) for p in item.split("x")) for item in text.split(",")]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("child")
    c.add_argument("--grid", type=int, required=True)
    c.add_argument("--res", type=int, required=True)
    c.add_argument("--half", action="store_true")
    for name in ("memory", "cycles", "all"):
        p = sub.add_parser(name)
        p.add_argument("--sizes", default="3x128,3x256,9x256")
        p.add_argument("--full", action="store_true", help="also 17x17 at 1024²")
        p.add_argument("--half", action="store_true")
        p.add_argument("--grids", default="9")
        p.add_argument("--res", type=int, default=256)
        p.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    if a.cmd == "child":
        print(json.dumps(child(a.grid, a.res, a.half)))
        return 0
    result = {"machine": record.machine()}  # each section keeps the machine it ran on
    if a.cmd in ("memory", "all"):
        key = "memory_half" if a.half else "memory"
        result[key] = bench_memory(_sizes(a.sizes), a.full, a.half)
        result["memory_machine"] = result["machine"]
    if a.cmd in ("cycles", "all"):
        result["cycles"] = [bench_cycles(int(g), a.res, a.repeats) for g in a.grids.split(",")]
        result["cycles_machine"] = result["machine"]
        if len(result["cycles"]) > 1:
            plot_grid_chart(result["cycles"], ROOT / "docs" / "img" / "lightfield_grid.png")
    print(doc_tables.lightfield_md(write(result)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
