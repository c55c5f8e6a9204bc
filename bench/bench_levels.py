"""Where a certified bake's region evaluations go, level by level.

    python bench/bench_levels.py                          # wood at 512², voronoi at 256²
    python bench/bench_levels.py --only wood:256

For each material:resolution the bake runs once (every core, tolerance 1/256, margin 0)
and its leaves are counted by size: a region's size is its area in texels (a power of
two, as every split halves one axis). The regions evaluated at a size are its leaves plus
the parents of the next smaller size (a split makes two children), down from the roots,
so the table follows from the leaves alone (the boundary band's extra evaluations are not
in it). Leaves are converged (the bound, the mean bound or the linear part certifies
them), stopped at the depth limit, or stopped by the region budget. Writes
OUT/levels.json (default docs/data).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import materials  # noqa: E402
from record import machine, material_args, write  # noqa: E402

from affine_bake import api  # noqa: E402
from affine_bake.bake import BakeSettings, bake_texture  # noqa: E402
from affine_bake.bake.refine import BUDGET, CONVERGED, LIMIT  # noqa: E402

DEFAULT = ("wood:512", "voronoi:256")
TOLERANCE = 1.0 / 256.0


def level_table(leaves, resolution: int) -> list[dict]:
    """Per region size, largest first: evaluated regions and what their leaves were."""
    depth = leaves.level.astype(np.int64).sum(axis=1)  # per-axis levels summed
    texel_depth = 2 * int(np.log2(resolution))
    flags = leaves.flags
    root_depth = min(int(depth.min()), 2 * BakeSettings().start_level)
    rows, carried = [], 0
    for d in range(int(depth.max()), root_depth - 1, -1):
        at = depth == d
        leaf = int(at.sum())
        evaluated = leaf + carried
        carried = (evaluated + 1) // 2
        ok = at & ((flags & CONVERGED) != 0)
        limit = at & ((flags & LIMIT) != 0) & ~ok
        rows.append({"texels": 2.0 ** (texel_depth - d), "evaluated": evaluated,
                     "converged": int(ok.sum()), "limit": int(limit.sum()),
                     "budget": int((at & ((flags & BUDGET) != 0)).sum())})
    return rows[::-1]


def measure(name: str, resolution: int) -> dict:
    plane, _ = materials.build_scene(name, sphere=False)
    sampler = api.Sampler(plane)
    start = time.perf_counter()
    r = bake_texture(sampler, resolution=resolution, tolerance=TOLERANCE, method="aa",
                     margin=0, jobs=0)
    seconds = time.perf_counter() - start
    rows = level_table(r.leaves, resolution)
    return {"material": name, "resolution": resolution, "seconds": seconds,
            "area_samples": r.stats["area_samples"],
            "regions_per_texel": r.stats["area_samples"] / resolution ** 2,
            "certified_max": r.stats["certified_max_error"],
            "over_tolerance": r.stats["pixels_over_tolerance"], "levels": rows}


def main(argv: list[str] | None = None) -> int:
    specs, out = material_args(__doc__, DEFAULT, argv)
    result = {"machine": machine(), "tolerance": TOLERANCE, "runs": []}
    for name, res in specs:
        run = measure(name, res)
        print(f"{name}:{res}: {run['seconds']:.1f} s, {run['regions_per_texel']:.2f} "
              "regions/texel", flush=True)
        result["runs"].append(run)
    write(out / "levels.json", result)
    return 0

if __name__ == "__main__":
    sys.exit(main())
