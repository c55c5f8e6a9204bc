"""The bake command as a user runs it: `python -m affine_bake bake FILE --object Plane
--resolution N --tolerance T` with every other flag at its default (all cores), per
benchmark material, beside Cycles' own bake of the same material in the same run (1 spp
at N², and at 4N² for the 4 × 4 block mean). Writes OUT/cli.json (default docs/data);
docs/benchmarks.md renders it.

    python bench/bench_cli.py [--only wood:128 ...]

A command over TIMEOUT_S is stopped and recorded as such; the JSON is written after
every material.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import bpy

sys.path.insert(0, str(Path(__file__).resolve().parent))
import materials  # noqa: E402
from common import cycles_bake  # noqa: E402
from record import machine, material_args, write  # noqa: E402

DEFAULT = tuple(f"{name}:128" for name in materials.MATERIALS)
TOLERANCE = 1.0 / 256.0
TIMEOUT_S = 600


def command_bake(blend: Path, res: int, out: Path) -> dict:
    """One whole command (Python start, bpy import, the bake, its files): wall s, stats."""
    command = [sys.executable, "-m", "affine_bake", "bake", str(blend), "--object", "Plane",
               "--resolution", str(res), "--tolerance", repr(TOLERANCE), "--out", str(out),
               "--quiet"]
    start = time.perf_counter()
    try:
        subprocess.run(command, check=True, capture_output=True, cwd=out.parent,
                       timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return {"timed_out_s": TIMEOUT_S}
    wall = time.perf_counter() - start
    stats = json.loads(next(out.glob("*.stats.json")).read_text())
    return {"wall_s": wall, "area_samples": stats["area_samples"],
            "per_texel": stats["area_samples_per_texel"],
            "over": stats["pixels_over_tolerance"],
            "certified_max": stats["certified_max_error"],
            "capped": stats["detail"]["budget_leaves"] > 0,
            "pooled_rows": stats["workers"]["pooled_rows"]}


def main(argv: list[str] | None = None) -> int:
    specs, out_dir = material_args(__doc__, DEFAULT, argv)
    result = {"machine": machine(), "tolerance": TOLERANCE, "runs": []}
    with tempfile.TemporaryDirectory() as tmp:
        for name, res in specs:
            plane, mat = materials.build_scene(name, sphere=False)
            blend = Path(tmp) / f"{name}.blend"
            bpy.ops.wm.save_as_mainfile(filepath=str(blend), check_existing=False)
            ours = command_bake(blend, res, Path(tmp) / f"{name}_{res}")
            _, one = cycles_bake(plane, mat, res)
            _, four = cycles_bake(plane, mat, 4 * res)
            run = {"material": name, "resolution": res, **ours, "cycles_1x_s": one,
                   "cycles_4x_s": four}
            print(json.dumps(run), flush=True)
            result["runs"].append(run)
            write(out_dir / "cli.json", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
