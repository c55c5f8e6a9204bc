"""`make demo`'s job, in its quick form: every output written, EEVEE preview ≥ 35 dB."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.bpy, pytest.mark.cycles, pytest.mark.eevee, pytest.mark.slow]


def test_quick_demo_writes_every_output_and_preview_matches_cycles(tmp_path):
    out = tmp_path / "demo_out"
    proc = subprocess.run([sys.executable, "-m", "affine_bake", "demo", "--quick", "--out",
                           str(out)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=1800)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads((out / "demo.json").read_text())
    stats = json.loads(summary["stats"])
    for key in ("texture", "png", "bounds", "error_plot", "stats", "preview"):
        assert (out / stats["files"][key]).is_file(), key
    assert (out / "demo_scene.blend").is_file()
    assert (out / "preview_eevee_vs_cycles.png").is_file()
    assert summary["psnr_db"] >= 35.0
    assert stats["certified_max_error"] is not None
    assert "PSNR" in proc.stdout
