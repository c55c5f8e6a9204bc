"""Benchmark of Perlin-noise range bounds: fBm (Noise Texture) bounds per region.

Run: ``python bench/bench_noise.py [--quick] [--n N] [--n-ref N] [--repeats R] [--out JSON]``;
writes docs/data/noise.json.

For 2D/3D/4D fBm (roughness 0.5, lacunarity 2, normalized) with detail 2 and 8, over
boxes in two workloads:

* ``cell``: boxes of width 1/64..1/8 of a noise cell (log-uniform) at random places,
  fed straight to the fractal (the refinement case: octave 0 inside one cell);
* ``map``: boxes of width 1/256..1/32 of the unit square, scaled by a Mapping scale of
  5 and of 50 (in AA, `p * scale`) before the fractal.

It times (CPU time, median of `repeats`) `perlin._region_range` (Taylor forms, "after")
and the reference `perlin._region_range_ref` ("before": cell by cell, subdivided interval
and centred bounds), on the same boxes (the reference on the first
`n_ref` of them, as it is slow), in AA arithmetic, and reports per-region microseconds,
the speed-up, the median ratio of the fBm bound widths (new / before) over the common
boxes, and violations: float32 point evaluations of the fractal at random points of each
box (and its corners) outside the new bounds.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import record  # noqa: E402

from affine_bake.aa_core import arithmetic  # noqa: E402
from affine_bake.shader_nodes.nodes import noise as nz  # noqa: E402
from affine_bake.shader_nodes.nodes import perlin  # noqa: E402

NEW = perlin._region_range
REF = perlin._region_range_ref


def boxes(dims: int, n: int, kind: str, seed: int = 0):
    rng = np.random.default_rng(seed + 17 * dims)
    if kind == "cell":
        lo = rng.uniform(-20.0, 20.0, (n, dims))
        w = np.exp(rng.uniform(np.log(1 / 64), np.log(1 / 8), (n, 1)))
    else:
        lo = rng.uniform(0.0, 1.0, (n, dims))
        w = np.exp(rng.uniform(np.log(1 / 256), np.log(1 / 32), (n, 1)))
    return lo, lo + w


def fbm_bounds(lo, hi, detail, scale, method="aa"):
    ar = arithmetic(method)
    p = list(ar.inputs(lo, hi))
    if scale is not None:
        p = [c * scale for c in p]
    return ar.bounds(nz.fractal_fbm(ar, p, detail, 0.5, 2.0, True))


def fbm_points(pts, detail, scale):
    """Float32 point fBm at points (M, d), with the scale applied as the kernel does."""
    ar = arithmetic("point")
    p = [pts[:, i].astype(np.float64) for i in range(pts.shape[1])]
    if scale is not None:
        p = [np.asarray(np.float32(c * np.float32(scale)), dtype=np.float64) for c in
             (np.float32(x) for x in p)]
    return nz.fractal_fbm(ar, p, detail, 0.5, 2.0, True)


def timed(fn, impl, repeats):
    times, out = [], None
    for _ in range(repeats):
        perlin._region_range = impl
        try:
            t = time.process_time()
            out = fn()
            times.append(time.process_time() - t)
        finally:
            perlin._region_range = NEW
    return float(np.median(times)), out


def violations(lo, hi, blo, bhi, detail, scale, samples, seed=1):
    rng = np.random.default_rng(seed)
    n, dims = lo.shape
    t = rng.uniform(0.0, 1.0, (samples, n, dims))
    corners = np.array(list(itertools.product((0.0, 1.0), repeat=dims)))
    k = min(len(corners), samples)
    t[:k] = corners[:k, None, :]
    pts = (lo + t * (hi - lo)).astype(np.float32).astype(np.float64).reshape(-1, dims)
    vals = fbm_points(pts, detail, scale).reshape(samples, n)
    return int(((vals < blo) | (vals > bhi)).sum())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--n-ref", type=int, default=1_000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--dims", type=str, default="2,3,4")
    ap.add_argument("--out", type=Path, default=record.DATA / "noise.json")
    args = ap.parse_args()
    if args.quick:
        args.n, args.n_ref, args.repeats, args.samples = 2000, 200, 3, 16
    result = {"machine": record.machine(), "n": args.n, "n_ref": args.n_ref,
              "repeats": args.repeats, "samples": args.samples, "rows": []}
    print(f"# n={args.n} n_ref={args.n_ref} repeats={args.repeats} (CPU time, median)")
    print("| dims | detail | boxes | before µs/region | after µs/region | speed-up |"
          " width after/before (median) | violations |")
    print("|---|---|---|---|---|---|---|---|")
    for dims in [int(x) for x in args.dims.split(",")]:
        for detail in (2.0, 8.0):
            for kind, scale in (("cell", None), ("map", 5.0), ("map", 50.0)):
                lo, hi = boxes(dims, args.n, kind)
                t_new, (blo, bhi) = timed(
                    lambda lo=lo, hi=hi, d=detail, s=scale: fbm_bounds(lo, hi, d, s),
                    NEW, args.repeats)
                r = slice(0, args.n_ref)
                t_ref, (rlo, rhi) = timed(
                    lambda lo=lo, hi=hi, r=r, d=detail, s=scale: fbm_bounds(lo[r], hi[r], d, s),
                    REF, args.repeats)
                us_new = t_new / args.n * 1e6
                us_ref = t_ref / args.n_ref * 1e6
                ratio = np.median((bhi[r] - blo[r]) / (rhi - rlo))
                bad = violations(lo, hi, blo, bhi, detail, scale, args.samples)
                label = "cell 1/64..1/8" if kind == "cell" else f"uv 1/256..1/32 × {scale:g}"
                result["rows"].append({"dims": dims, "detail": detail, "boxes": label,
                                       "ref_us": us_ref, "new_us": us_new,
                                       "width_ratio": float(ratio), "violations": bad})
                print(f"| {dims}D | {detail:g} | {label} | {us_ref:.0f} | {us_new:.1f} |"
                      f" {us_ref / us_new:.1f}× | {ratio:.3f} | {bad} |", flush=True)
    record.write(args.out, result)


if __name__ == "__main__":
    main()
