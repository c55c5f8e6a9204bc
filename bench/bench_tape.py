"""Tape simplification: the same AA bake with and without per-region program pruning.

    python bench/bench_tape.py [--res N] [--repeats R] [--max-regions M] [--out JSON]

Emission = Mix(RGBA) of A = Voronoi F1 Distance (scale 2) and B = Magic (scale 0.7), both
over UV, with three factors: a step (u > 0.37, decided away from the step), a Checker
(scale 4) and none (Magic alone: nothing to decide). Each case bakes at ``--res`` with
tolerance 1/256 and margin 0, simplify off and on interleaved ``--repeats`` times; CPU time
(``time.process_time``) and the sampler's node-evaluation counters (Simplifier.counters)
are recorded. Writes docs/data/tape.json (rendered by bench/doc_tables.py).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import record  # noqa: E402
from common import log, machine  # noqa: E402

from affine_bake.bake import bake_texture  # noqa: E402
from affine_bake.tests.support import oracle, scenes  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
FACTORS = ("step", "checker", "none")


def one_bake(factor: str, simplify: bool, res: int, max_regions: int) -> dict:
    oracle.reset_scene()
    s = scenes.tape_material(factor)
    t = time.process_time()
    r = bake_texture(s, resolution=res, method="aa", tolerance=1 / 256, margin=0,
                     simplify=simplify, max_regions=max_regions)
    cpu = time.process_time() - t
    c = s.simplifier.counters
    return {"cpu_s": cpu, "area_samples": r.stats["area_samples"],
            "node_evaluations": c["node_rows"], "full_node_evaluations": c["full_node_rows"],
            "rows": c["rows"], "pruned_rows": c["pruned_rows"],
            "certified_max": r.stats["certified_max_error"],
            "texels_over_tol": r.stats["pixels_over_tolerance"],
            "capped": r.stats["area_samples"] >= max_regions,
            "mean_width": float(np.nanmean(r.hi - r.lo))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--max-regions", type=int, default=400_000)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "data" / "tape.json")
    a = ap.parse_args(argv)
    result = {"machine": machine(), "command": " ".join(["python bench/bench_tape.py",
                                                          *(argv or sys.argv[1:])]),
              "res": a.res, "tolerance": 1 / 256, "max_regions": a.max_regions, "cases": {}}
    for factor in FACTORS:
        runs: dict = {"off": [], "on": []}
        for _ in range(a.repeats):
            for key, simplify in (("off", False), ("on", True)):
                runs[key].append(one_bake(factor, simplify, a.res, a.max_regions))
                log(f"{factor} simplify {key}: {runs[key][-1]}")
        result["cases"][factor] = runs
    record.write(a.out, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
