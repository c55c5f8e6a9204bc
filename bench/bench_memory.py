"""Peak memory and wall time of large texture bakes through the headless CLI: a 8192² bake
must complete on a 2-core, 24 GB machine without swapping, or be refused up front with the
estimate.

    python bench/bench_memory.py                       # 2048², 4096², 8192² (RGB and grey)
    python bench/bench_memory.py --sizes 1024 2048     # a quicker trend

Each bake is `python -m affine_bake bake FILE.blend ...` in its own process, so the peak
resident set size (ru_maxrss from wait4) is the bake's alone; a 16² bake gives the fixed
cost of Python + bpy + the file, and the per-texel cost is (peak - that) / texels. Beside
each measurement: memory_estimate (what the refusal compares with the free memory) and
their ratio, which must stay >= 1 for the estimate to be honest. The shader is a smooth
UV gradient (RGB: emission colour = UV; grey: emission strength = U, target
"Emission:Strength"), so the bake's cost is the texel arrays and not the refinement.
Writes OUT/memory.json (default docs/data; rows of earlier runs are kept unless re-measured).
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import record  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MATERIALS = {"rgb": ("emit", 3), "grey": ("Emission:Strength", 1)}


def make_blend(path: Path) -> None:
    """Two planes: RGB (emission colour = UV) and grey (emission strength = U)."""
    import bpy

    from affine_bake.tests.support import oracle

    oracle.reset_scene()
    for kind in MATERIALS:
        obj = oracle.add_plane(name=f"Plane_{kind}")
        mat, colour = oracle.emission_material(f"Mat_{kind}")
        nt = mat.node_tree
        coords = nt.nodes.new("ShaderNodeTexCoord")
        if kind == "rgb":
            nt.links.new(coords.outputs["UV"], colour)
        else:
            sep = nt.nodes.new("ShaderNodeSeparateXYZ")
            nt.links.new(coords.outputs["UV"], sep.inputs["Vector"])
            emission = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeEmission")
            emission.name = "Emission"
            nt.links.new(sep.outputs["X"], emission.inputs["Strength"])
        obj.data.materials.append(mat)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))


# Linux keeps the parent's resident size as a child's starting peak (fork copies the page
# counts, exec records the old high-water mark), so each bake runs as the child of a small
# launcher that reports the grandchild's ru_maxrss (KiB) on stdout
LAUNCHER = """import os, sys
pid = os.fork()
if pid == 0:
    os.execv(sys.executable, [sys.executable, "-m", "affine_bake", *sys.argv[1:]])
_, status, usage = os.wait4(pid, 0)
print(usage.ru_maxrss)
sys.exit(os.waitstatus_to_exitcode(status))
"""


def run_bake(blend: Path, kind: str, size: int, out: Path) -> dict:
    """One CLI bake in a child process: exit code, wall time, peak RSS, stats."""
    target, _ = MATERIALS[kind]
    cmd = [sys.executable, "-c", LAUNCHER, "bake", str(blend), "--object",
           f"Plane_{kind}", "--target", target, "--resolution", str(size), "--out", str(out),
           "--quiet", "--overwrite"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=out.parent, capture_output=True, text=True)
    tail = proc.stderr[-600:]
    wall = time.perf_counter() - start
    maxrss_kib = int(proc.stdout.split()[-1]) if proc.stdout.strip() else 0
    stats_files = sorted(out.glob("*.stats.json"))
    stats = json.loads(stats_files[0].read_text()) if stats_files else {}
    return {"kind": kind, "size": size, "exit": proc.returncode, "wall_s": round(wall, 2),
            "peak_rss_gib": maxrss_kib * 1024 / 2**30, "bake_wall_s": stats.get("wall_s"),
            "leaves": stats.get("leaves"), "certified_max_error":
            stats.get("certified_max_error"), "stderr_tail": tail if proc.returncode else ""}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", type=int, nargs="+", default=[2048, 4096, 8192])
    p.add_argument("--kinds", nargs="+", default=list(MATERIALS), choices=list(MATERIALS))
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "data")
    args = p.parse_args(argv)

    sys.path.insert(0, str(ROOT.parent))
    from affine_bake.jobs.scene import available_memory

    work = Path(tempfile.mkdtemp(prefix="bench_memory_"))
    blend = work / "gradient.blend"
    make_blend(blend)
    rows = []
    try:
        for kind in args.kinds:
            base = run_bake(blend, kind, 16, work / f"out_{kind}_16")
            for size in args.sizes:
                folder = work / f"out_{kind}_{size}"
                row = run_bake(blend, kind, size, folder)
                shutil.rmtree(folder, ignore_errors=True)
                row["base_rss_gib"] = base["peak_rss_gib"]
                above = (row["peak_rss_gib"] - base["peak_rss_gib"]) * 2**30
                row["bytes_per_texel"] = round(above / size**2, 1)
                row = with_estimate(row)
                rows.append(row)
                print(_line(row), flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    result = {"machine": {**record.machine(), "platform": platform.platform(),
                          "available_gib": available_memory() / 2**30},
              "rows": rows}
    result["rows"] = _merged(args.out / "memory.json", rows)
    record.write(args.out / "memory.json", result)
    return 0 if all(r["exit"] == 0 for r in rows) else 1


def with_estimate(row: dict) -> dict:
    """The row with memory_estimate (the current formula) beside its measurement."""
    from affine_bake.jobs.scene import memory_estimate

    est = memory_estimate(row["size"], MATERIALS[row["kind"]][1])
    above = (row["peak_rss_gib"] - row["base_rss_gib"]) * 2**30
    return {**row, "estimate_gib": est / 2**30,
            "estimate_over_measured": round(est / above, 2) if row["exit"] == 0 else None}


def _merged(path: Path, rows: list[dict]) -> list[dict]:
    """Earlier rows of memory.json with this run's rows replacing the same (kind, size)."""
    old = json.loads(path.read_text()).get("rows", []) if path.is_file() else []
    key = {(r["kind"], r["size"]): with_estimate(r) for r in old}
    key.update({(r["kind"], r["size"]): r for r in rows})
    return sorted(key.values(), key=lambda r: (r["kind"], r["size"]))


def _line(r: dict) -> str:
    return (f"{r['kind']:>4} {r['size']:>5}²  exit {r['exit']}  wall {r['wall_s']:7.1f} s  "
            f"peak {r['peak_rss_gib']:6.2f} GiB ({r['bytes_per_texel']:6.1f} B/texel above "
            f"{r['base_rss_gib']:.2f})  estimate {r['estimate_gib']:6.2f} GiB "
            f"(x{r['estimate_over_measured'] or '-'})" + (f"\n  {r['stderr_tail']}"
                                                    if r["exit"] else ""))


if __name__ == "__main__":
    sys.exit(main())
