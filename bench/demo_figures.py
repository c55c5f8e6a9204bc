"""Run `make demo`'s command and record its figures: docs/data/demo.json.

    python bench/demo_figures.py [--quick] [--out DIR]

Runs ``python -m affine_bake demo --out DIR`` (``--quick``: 256² instead of auto), then
writes the demo's own demo.json (PSNR, whole-demo time, the bake's stats) with the machine
record and the wall time of the command, for README.md (bench/doc_tables.py).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import record


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=Path("/tmp/affine_bake_demo"))
    ap.add_argument("--json", type=Path, default=record.DATA / "demo.json")
    a = ap.parse_args(argv)
    result = {"machine": record.machine(), "quick": a.quick}
    cmd = [sys.executable, "-m", "affine_bake", "demo", "--out", str(a.out)]
    t = time.perf_counter()
    subprocess.run(cmd + (["--quick"] if a.quick else []), check=True)
    result["command_s"] = time.perf_counter() - t
    demo = json.loads((a.out / "demo.json").read_text())
    stats = demo["stats"]
    stats = json.loads(stats) if isinstance(stats, str) else stats
    result.update(psnr_db=demo["psnr_db"], total_s=demo["total_s"],
                  stats={k: stats[k] for k in (
                      "resolution", "auto", "tolerance", "method", "certified_max_error",
                      "pixels_over_tolerance", "area_samples", "leaves", "wall_s")
                      if k in stats})
    record.write(a.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
