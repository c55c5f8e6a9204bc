"""Smoke test of the bake-against-Cycles benchmark (bench/bake_vs_cycles.py --quick): it
runs to the end, writes its JSON and table, and what it reports is self-consistent (the AA
bake's measured error within its certified bound plus the reference's own error, Cycles'
spp doubling from 1, its stop reason matching its series)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest

from affine_bake.shader_nodes import translate

pytestmark = [pytest.mark.bpy, pytest.mark.cycles, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))


def _run_quick(out: Path) -> dict:
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "bake_vs_cycles.py"),
                           "--quick", "--out", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads((out / "bake_vs_cycles.json").read_text())


def _check_row(r: dict) -> None:
    assert r["resolution"] == 64 and r["covered_texels"] == 64 * 64
    aa, ref = r["aa"], r["reference"]
    assert aa["s"] > 0 and aa["area_samples"] > 0
    assert aa["area_samples_per_texel"] == aa["area_samples"] / 64 ** 2
    assert aa["certified_max"] is not None and 0 <= aa["mean_err"] <= aa["max_err"]
    ref_err = ref["own_error"]["max_err"]
    assert ref["k"] >= 8 and 0 <= ref_err < 0.5
    assert aa["max_err"] <= aa["certified_max"] + ref_err + 1e-6, (aa, ref)
    cyc = r["cycles"]
    spp = [p["spp"] for p in cyc["series"]]
    assert spp == [2 ** i for i in range(len(spp))], spp
    assert all(p["s"] > 0 and 0 <= p["mean_err"] <= p["max_err"] for p in cyc["series"])
    # distance to the certified interval bounds Cycles' true error from below
    assert all(0 <= p["lower_bound_max"] <= p["max_err"] + ref_err + 1e-6
               for p in cyc["series"])
    last = cyc["series"][-1]
    if cyc["stop"] == "reached":
        assert cyc["reached"] == last and last["max_err"] <= aa["max_err"]
    else:
        assert cyc["reached"] is None
        assert all(p["max_err"] > aa["max_err"] for p in cyc["series"])
        assert last["spp"] == 64 or cyc["stop"].startswith("time cap"), cyc["stop"]
    ks = [x["k"] for x in r["cycles_supersampled"]]
    assert ks == [2, 4, 8]  # up to ref_k / 2 (the reference's own-error estimate)
    assert r["cycles_supersampled"][-1]["max_err"] == ref_err


def test_quick_writes_consistent_results(tmp_path):
    res = _run_quick(tmp_path)
    assert res["mode"] == "quick" and res["tolerance"] == 1 / 256
    (row,) = res["rows"]["screen"]
    _check_row(row)
    fc = res["filter_check"]
    # Cycles' bake kernel ignores the pixel filter and jitters over the bake's differentials:
    # the centre half-texel before Blender 5.2, the whole texel from 5.2.
    assert fc["bh15_vs_box1_max_abs"] == 0 and fc["gauss3_vs_box1_max_abs"] == 0
    assert fc["best_box_width"] == translate.bake_differential(bpy.app.version)
    md = (tmp_path / "bake_vs_cycles.md").read_text()
    for col in ("material", "AA wall s", "area samples/texel", "AA certified max",
                "AA measured max", "Cycles spp needed", "Cycles wall s", "ratio"):
        assert col in md.splitlines()[0], col
    assert "| screen | 64² |" in md


def test_seam_mask_is_the_plane_diagonal():
    import bake_vs_cycles as B
    import materials as M

    plane, _ = M.build_scene("screen", sphere=False)
    mask = B.seam_mask(plane, 8)
    uv = np.array([[tuple(plane.data.uv_layers.active.data[i].uv) for i in t.loops]
                   for t in plane.data.loop_triangles])
    shared = {tuple(p) for p in uv[0]} & {tuple(p) for p in uv[1]}
    assert len(shared) == 2  # the quad's two triangles meet along one diagonal
    expect = np.eye(8, dtype=bool) if (0.0, 0.0) in shared else np.eye(8, dtype=bool)[::-1]
    assert (mask == expect).all(), mask.astype(int)
