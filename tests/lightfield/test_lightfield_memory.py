"""Memory of the light-field bake (it must stay within reach for 17 × 17 views of
1024²): the whole job (refinement, regular array, multi-part EXR, bounds EXR, PNGs) is
measured in subprocesses (peak RSS after resetting the mark, bench/bench_lightfield.py
`child`, the refinement and the storage phase apart) at small sizes; the memory model
fitted from them (`fit`: bytes per view-texel of the storage phase, per evaluation of the
refinement, per texel of one view) must keep the views in planar storage of the file's type
(float32: values 12 B + bounds 24 B per view-texel; --half: 6 + 12), with no full-grid
float64 temporaries or file-writing copies (either would add ≥ 12 B), and grow no faster
than the views: extrapolated to 17 × 17 × 1024², the job needs no more bytes per view-texel
than the largest size measured (a limit from the test's own measurement, not the host's)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from affine_bake.lightfield import refine4d

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import bench_lightfield as B  # noqa: E402

pytestmark = [pytest.mark.bpy, pytest.mark.slow]

STORAGE = {False: 12 + 24,  # float32 RGB values + float32 lo/hi RGB per view-texel
           True: 6 + 12}    # --half: float16 values and float16 (outward) bounds


@pytest.mark.parametrize("half", [False, True])
def test_memory_model_extrapolates_within_reach(half):
    rows = [B.measure(g, r, half) for g, r in ((3, 128), (3, 256), (7, 256))]
    f = B.fit(rows)
    b, peak = f["bytes_per_view_texel"], f["extrapolated_17x17_1024_peak_rss"]
    big = max(rows, key=lambda r: r["view_texels"])
    full_view_texels = B.FULL_VIEWS * B.FULL_RES ** 2
    per_view_texel = big["job_bytes"] / big["view_texels"]  # measured, largest size
    print(f"half={half}: {b:.1f} B/view-texel, {f['transient_bytes_per_texel']:.0f} B/texel "
          f"of a view, {f['refine_bytes_per_evaluation']:.0f} B/evaluation; 17x17x1024² "
          f"peak RSS {peak / 2**30:.2f} GiB (job {f['extrapolated_17x17_1024_bytes'] / 2**30:.2f}"
          f" GiB; {per_view_texel:.1f} B/view-texel measured at {big['grid']}² × {big['res']}²)")
    for r in rows:  # every size wrote its files (the EXR is real) and used memory
        assert r["exr_bytes"] > 0 and r["store_bytes"] > 0
    # the views are stored once, as planes of the file's type: no float64 or copies
    assert 0.6 * STORAGE[half] < b < STORAGE[half] + 6
    # and the job grows no faster than the views: the full size needs no more bytes per
    # view-texel than the largest measured one
    assert f["extrapolated_17x17_1024_bytes"] <= per_view_texel * full_view_texels


def test_half_bounds_round_outward():
    """float16 bound storage stays a bound: lo rounds down, hi up (also past 65504)."""
    x = np.random.default_rng(1).normal(0.0, 3.0, 10000) ** 3
    x = np.concatenate([x, [0.1, 1e-8, -1e-8, 7e4, -7e4]])
    lo, hi = refine4d._down(x, np.float16), refine4d._up(x, np.float16)
    assert lo.dtype == hi.dtype == np.float16
    assert np.all(lo.astype(np.float64) <= x) and np.all(hi.astype(np.float64) >= x)
    fin = np.abs(x) < 65504  # beyond half's range a bound is ±inf (still a bound)
    width = hi.astype(np.float64) - lo.astype(np.float64)
    assert np.all(width[fin] <= 2e-3 * np.abs(x[fin]) + 1e-7)
