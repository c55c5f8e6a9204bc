"""The machine record every benchmark's JSON starts with, and writing that JSON (bpy-free)."""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent.parent / "docs" / "data"


def machine() -> dict:
    """Date, CPU model, cores, load, Python, numpy and (when loaded) Blender versions."""
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    bpy = sys.modules.get("bpy")
    return {"date": _dt.datetime.now().isoformat(timespec="seconds"), "cpu": cpu,
            "cores": os.cpu_count(), "loadavg_start": load, "python": platform.python_version(),
            "numpy": np.__version__,
            "blender": bpy.app.version_string if bpy is not None else None}


def write(path: Path, result: dict) -> None:
    """Write ``result`` as JSON, adding the load average at the end of the run."""
    try:
        result.setdefault("machine", {})["loadavg_end"] = list(os.getloadavg())
    except OSError:
        pass
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=1, default=str) + "\n")
    print(f"wrote {path}", flush=True)


def material_args(doc: str, default: tuple[str, ...], argv: list[str] | None = None
                  ) -> tuple[list[tuple[str, int]], Path]:
    """([(material, resolution)], output folder) from ``--only MATERIAL:RESOLUTION ...``
    (default ``default``) and ``--out`` (default docs/data)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--only", nargs="*", default=list(default), help="MATERIAL:RESOLUTION")
    ap.add_argument("--out", type=Path, default=DATA)
    args = ap.parse_args(argv)
    return [(spec.split(":")[0], int(spec.split(":")[1])) for spec in args.only], args.out

