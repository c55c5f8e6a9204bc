"""LINEAR leaves on and off: the same certified bake with and without boxes that certify
the texels they cover from their linear part.

    python bench/bench_linear.py                       # bumpmap, magic, wave at 512²
    python bench/bench_linear.py --materials bumpmap --resolution 256 --pairs 5

For each material the two settings alternate (on, off, on, off, ...) so that load from
other processes falls on both alike; the figure is the median of the paired ratios
time(off) / time(on). Both bakes certify every texel they can (same tolerance, one
process); their region evaluations per texel, certified max error and texels over the
tolerance are recorded beside the times. Writes OUT/linear.json (default docs/data).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import materials  # noqa: E402
from record import DATA, machine, write  # noqa: E402

from affine_bake import api  # noqa: E402
from affine_bake.bake import bake_texture  # noqa: E402


def _bake(sampler, args, linear: bool) -> dict:
    start = time.perf_counter()
    r = bake_texture(sampler, args.resolution, tolerance=args.tolerance, margin=0,
                     linear=linear)
    seconds = time.perf_counter() - start
    texels = args.resolution ** 2
    return {"seconds": seconds, "regions_per_texel": r.stats["area_samples"] / texels,
            "certified_max": float(np.nanmax(r.error)),
            "over_tolerance": int((r.error > args.tolerance).sum())}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--materials", nargs="+", default=["bumpmap", "magic", "wave"],
                    choices=sorted(materials.MATERIALS))
    ap.add_argument("--resolution", type=int, default=512)
    ap.add_argument("--tolerance", type=float, default=1 / 256)
    ap.add_argument("--pairs", type=int, default=3, help="alternating rounds")
    ap.add_argument("--out", default=str(DATA))
    args = ap.parse_args(argv)
    rows = {}
    for name in args.materials:
        materials.reset()
        obj = materials.add_plane(materials.MATERIALS[name](name))
        sampler = api.Sampler(obj, "emit")
        runs = {"on": [], "off": []}
        for round_ in range(args.pairs):
            for mode in ("on", "off"):
                runs[mode].append(_bake(sampler, args, mode == "on"))
                print(f"{name} round {round_ + 1} linear {mode}: "
                      f"{runs[mode][-1]['seconds']:.2f} s", flush=True)
        ratios = [b["seconds"] / a["seconds"] for a, b in zip(runs["on"], runs["off"],
                                                               strict=True)]
        rows[name] = {"runs": runs, "paired_speedup": ratios,
                      "median_speedup": statistics.median(ratios)}
        print(f"{name}: median paired speed-up {rows[name]['median_speedup']:.2f}x")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write(out / "linear.json", {"machine": machine(), "resolution": args.resolution,
                                "tolerance": args.tolerance, "pairs": args.pairs,
                                "materials": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
