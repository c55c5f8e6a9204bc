"""Benchmark of the aa_core engine: point vs IA / RAA / AA on a shader-like expression.

Run: ``python bench/bench_aa.py [--quick] [--out JSON]``. Reports point samples per second,
the cost of one area sample (one region bound) relative to one point sample
for each range arithmetic, and peak traced memory for N regions evaluated in
fixed-size chunks (memory must stay flat as N grows). Writes docs/data/aa_core.json.
"""

from __future__ import annotations

import argparse
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import record  # noqa: E402

from affine_bake.aa_core import arithmetic  # noqa: E402

CHUNK = 10_000


def shader(ar, u, v):
    """~50 operations: trig, pow, products, a select, fract and smoothstep."""
    a = ar.sin(u * 7.0 + v * 3.0)                      # 4
    b = ar.cos(v * 5.0 - u * 2.0)                      # 4
    c = a * b + 0.5 * u * v                            # 4
    d = ar.pow(ar.abs(u - v) + 0.1, 1.5)               # 4
    e = ar.exp(-(u * u + v * v) * 0.5)                 # 5
    f = ar.select(ar.gt(c, 0.0), c * d, d - c)         # 5
    g = ar.sqrt(f * f + e + 0.01)                      # 4
    h = ar.tanh(g * 2.0 - 1.0) * ar.atan(u - 0.5)      # 5
    k = ar.fract(u * 4.0 + 0.25) * 0.1                 # 4
    m = ar.smoothstep(0.0, 1.0, h + k)                 # 2 (+ internals)
    n = ar.mix(m, e, 0.3) + ar.sin(g * 3.0) * 0.2      # 6
    return n * n - ar.log(e + 1.0) * 0.1               # 5


def run(kind: str, lo: np.ndarray, hi: np.ndarray):
    ar = arithmetic(kind)
    out_lo = np.empty(lo.shape[0])
    out_hi = np.empty(lo.shape[0])
    for s in range(0, lo.shape[0], CHUNK):
        sl = slice(s, s + CHUNK)
        if kind == "point":
            w = shader(ar, *ar.inputs(lo[sl], None))
            out_lo[sl] = out_hi[sl] = w
        else:
            w = shader(ar, *ar.inputs(lo[sl], hi[sl]))
            out_lo[sl], out_hi[sl] = ar.bounds(w)
    return out_lo, out_hi


def boxes(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    lo = rng.uniform(0.0, 1.0, (n, 2))
    return lo, lo + 1.0 / 256.0


def timed_all(kinds, lo, hi, repeats):
    """Median CPU time per kind; repeats interleaved across kinds.

    CPU time (``time.process_time``; numpy runs single-threaded here) instead of
    wall time, and interleaving, keep the ratios stable on a shared, loaded VM.
    """
    ts = {k: [] for k in kinds}
    for _ in range(repeats):
        for k in kinds:
            t0 = time.process_time()
            run(k, lo, hi)
            ts[k].append(time.process_time() - t0)
    return {k: float(np.median(v)) for k, v in ts.items()}


def peak_memory(kind, n):
    lo, hi = boxes(n)
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    run(kind, lo, hi)
    peak = tracemalloc.get_traced_memory()[1] - base
    tracemalloc.stop()
    return peak - 2 * n * 8  # exclude the two (N,) output arrays


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=record.DATA / "aa_core.json")
    args = ap.parse_args()
    result = {"machine": record.machine(), "quick": args.quick}
    n = 20_000 if args.quick else 100_000
    repeats = 5 if args.quick else 7
    lo, hi = boxes(n)
    run("aa", lo[:100], hi[:100])  # warm-up
    t = timed_all(("point", "ia", "raa", "aa"), lo, hi, repeats)
    result.update(n=n, chunk=CHUNK, repeats=repeats, cpu_s=t,
                  ratio={k: t[k] / t["point"] for k in ("ia", "raa", "aa")})
    print(f"# aa_core benchmark N={n} chunk={CHUNK} repeats={repeats} (median CPU time)")
    print(f"point: {n / t['point']:.3e} samples/s")
    for k in ("ia", "raa", "aa"):
        print(f"{k:>5}: {n / t[k]:.3e} regions/s  cost ratio {k}:point = {t[k] / t['point']:.2f}")
    ws = {}
    for k in ("ia", "raa", "aa"):
        rl, rh = run(k, lo[:20000], hi[:20000])
        ws[k] = float(np.mean(rh - rl))
    result["mean_width"] = ws
    print(f"mean width: ia {ws['ia']:.4g} raa {ws['raa']:.4g} aa {ws['aa']:.4g}  "
          f"RAA/AA {ws['raa'] / ws['aa']:.3f}")
    sizes = (10_000, 100_000) if args.quick else (10_000, 100_000, 1_000_000)
    result["peak_mib"] = {}
    for k in ("point", "raa", "aa"):
        mems = [peak_memory(k, s) / 2**20 for s in sizes]
        result["peak_mib"][k] = dict(zip([str(s) for s in sizes], mems, strict=True))
        print(f"peak traced memory {k:>5}: " + ", ".join(
            f"N={s:.0e}: {m:.1f} MiB" for s, m in zip(sizes, mems, strict=True)))
    record.write(args.out, result)


if __name__ == "__main__":
    main()
