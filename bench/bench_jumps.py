"""What bounding boxes across a jump and the depth following the tolerance buy, per
material: the same bake three ways, in one process each.

    python bench/bench_jumps.py      # screen, wood, brick, bumpmap, checker_magic at 128²
    python bench/bench_jumps.py --only wood:256

* plain: no split at jumps (`split_jumps` False) and the depth limit fixed at 1/8 texel
  (`max_depth` log2 n + 3);
* split: the probe's split (pointwise at the limit, means across a jump inside a texel),
  the depth still fixed;
* default: the split, and the depth following the tolerance.

Tolerance 1/256, margin 0, one process (`jobs` 1), on the benchmark plane. Writes
OUT/jumps.json (default docs/data).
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
from affine_bake.bake import bake_texture  # noqa: E402

DEFAULT = ("screen:128", "wood:128", "brick:128", "bumpmap:128", "checker_magic:128")
TOLERANCE = 1.0 / 256.0
KINDS = {0: "none", 1: "at the limit", 3: "at the limit and by mean"}


def bake(name: str, resolution: int, way: str) -> dict:
    plane, _ = materials.build_scene(name, sphere=False)
    sampler = api.Sampler(plane)
    if way == "plain":
        sampler.split_jumps = False
    fixed = int(np.log2(resolution)) + 3 if way != "default" else None
    start = time.perf_counter()
    r = bake_texture(sampler, resolution=resolution, tolerance=TOLERANCE, method="aa",
                     margin=0, jobs=1, max_depth=fixed)
    seconds = time.perf_counter() - start
    verdict = sampler.split_kinds()
    return {"way": way, "seconds": seconds, "area_samples": r.stats["area_samples"],
            "certified_max": r.stats["certified_max_error"],
            "over_tolerance": r.stats["pixels_over_tolerance"],
            "split": KINDS.get(verdict, str(verdict)),
            "deepened": r.stats["deepened"]}


def main(argv: list[str] | None = None) -> int:
    specs, out = material_args(__doc__, DEFAULT, argv)
    result = {"machine": machine(), "tolerance": TOLERANCE, "runs": []}
    for name, res in specs:
        for way in ("plain", "split", "default"):
            run = {"material": name, "resolution": res, **bake(name, res, way)}
            print(f"{name}:{res} {way}: {run['seconds']:.1f} s, {run['area_samples']} "
                  f"evaluations, {run['over_tolerance']} over", flush=True)
            result["runs"].append(run)
    write(out / "jumps.json", result)
    return 0

if __name__ == "__main__":
    sys.exit(main())
