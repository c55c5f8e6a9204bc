"""Speed-up of a texture bake on worker processes (`jobs`) against one process.

    python bench/bench_jobs.py                      # wood, 256², tolerance 1/256, jobs 1 and 2
    python bench/bench_jobs.py --jobs 1 2 4 --pairs 5 --resolution 128

Bakes alternate between the job counts (1, 2, 1, 2, ...) so that load from other processes
on a shared machine falls on both alike; the reported figure is the median of the paired
ratios time(jobs 1) / time(jobs N). Each bake's texture is checked bit-identical to the
jobs-1 bake's. The pool's start-up (spawning, importing the core, rebuilding the sampler) is
inside the timed bake. Writes OUT/jobs.json (default docs/data).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import materials  # noqa: E402
from record import machine  # noqa: E402

from affine_bake import api  # noqa: E402
from affine_bake.bake import bake_texture  # noqa: E402


def bake(sampler, args, jobs: int):
    start = time.perf_counter()
    result = bake_texture(sampler, args.resolution, tolerance=args.tolerance, jobs=jobs,
                          margin=2)
    return time.perf_counter() - start, result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--material", default="wood", choices=sorted(materials.MATERIALS))
    ap.add_argument("--resolution", type=int, default=256)
    ap.add_argument("--tolerance", type=float, default=1 / 256)
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--pairs", type=int, default=3, help="alternating rounds")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent.parent / "docs/data"))
    args = ap.parse_args(argv)
    materials.reset()
    obj = materials.add_plane(materials.MATERIALS[args.material](args.material))
    sampler = api.Sampler(obj, "emit")
    times = {j: [] for j in args.jobs}
    reference, stats = None, {}
    for round_ in range(args.pairs):
        for jobs in args.jobs:
            seconds, result = bake(sampler, args, jobs)
            times[jobs].append(seconds)
            if reference is None:
                reference = result
            for name in ("value", "lo", "hi", "error"):
                assert np.array_equal(getattr(result, name), getattr(reference, name),
                                      equal_nan=True), (jobs, name)
            stats[jobs] = {k: result.stats[k] for k in ("area_samples", "leaves")}
            stats[jobs]["worker_peak_rss"] = result.stats["workers"]["worker_peak_rss"]
            print(f"round {round_ + 1} jobs {jobs}: {seconds:.2f} s", flush=True)
    base = args.jobs[0]
    ratios = {j: [a / b for a, b in zip(times[base], times[j], strict=True)]
              for j in args.jobs}
    report = {
        "material": args.material, "resolution": args.resolution,
        "tolerance": args.tolerance, "pairs": args.pairs, "cpu_count": os.cpu_count(),
        "machine": machine(), "seconds": times, "paired_speedup": ratios,
        "median_speedup": {j: statistics.median(r) for j, r in ratios.items()},
        "bit_identical": True, "bakes": stats,
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "jobs.json").write_text(json.dumps(report, indent=1, sort_keys=True) + "\n")
    for j in args.jobs:
        print(f"jobs {j}: median {statistics.median(times[j]):.2f} s, paired speed-up "
              f"{report['median_speedup'][j]:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
