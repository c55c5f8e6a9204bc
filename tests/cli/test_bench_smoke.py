"""Smoke test of the speed-against-accuracy benchmark: ``bench/run.py --quick`` runs to the
end (well within a minute) and writes its results, tables and charts."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.bpy, pytest.mark.cycles, pytest.mark.slow]

ROOT = Path(__file__).resolve().parents[2]


def test_bench_quick_runs_and_writes_results(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "run.py"), "--quick",
                           "--out", str(tmp_path)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["mode"] == "quick"
    assert not res["skipped"], res["skipped"]
    for name in ("screen", "wood"):
        t1 = res["table1"][name]
        assert t1["point"] and all(v > 0 for v in t1["point"].values())
        assert set(t1["ratio"]) == {"ia", "raa", "aa"}
        assert t1["ops"]["ufunc_ops"] >= t1["ops"]["ar_calls"] > 0 and t1["ops"]["same_values"]
        series = res["charts"][name]["series"]
        assert {"cycles", "mc", "ia", "raa", "aa"} <= set(series)
        for m in ("ia", "raa", "aa"):
            for p in series[m]:
                assert p["certified_max"] is not None and p["bound_holds"], (name, m, p)
        assert (tmp_path / "img" / f"chart_{name}.png").stat().st_size > 0
    fig = res["figure23"]
    assert 0.0 <= fig["aa"]["frac_over_1_256"] <= 1.0
    assert fig["aa"]["q50"] <= fig["ia"]["q50"] * 1.0001
    for png in ("summary.png", "fig2_wood_bounds.png", "fig3_wood_histograms.png"):
        assert (tmp_path / "img" / png).stat().st_size > 0
    assert res["table1"]["wood"]["ops"]["ufunc_ops"] > 10 * res["table1"]["screen"]["ops"][
        "ufunc_ops"]  # the fBm's octaves, not just the node count
    sc = res["scaling"]
    for key in ("resolution", "detail", "chain", "tolerance", "lightfield"):
        assert key in sc and "error" not in sc[key], (key, sc.get(key))
        assert (tmp_path / "img" / f"scaling_{key}.png").stat().st_size > 0
    chain = sc["chain"]["rows"]
    assert chain[-1]["ir_nodes"] > chain[0]["ir_nodes"]
    assert chain[-1]["point_us"] > 0 and chain[-1]["aa_us"] > 0
    lf = sc["lightfield"]["rows"]
    assert [r["views"] for r in lf] == [4, 9] and all(r["area_samples"] > 0 for r in lf)
    assert res["vs_cycles"]["status"] == "ok", res["vs_cycles"]  # bake_vs_cycles exited 0
    md = (tmp_path / "tables.md").read_text()
    assert "| material |" in md and "exponent" in md


def test_materials_save_blends(tmp_path):
    proc = subprocess.run([sys.executable, str(ROOT / "bench" / "materials.py"), "--save",
                           str(tmp_path), "--only", "screen", "marble"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert (tmp_path / "screen.blend").exists() and (tmp_path / "marble.blend").exists()
