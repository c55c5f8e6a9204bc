"""Merge the results.json of partial bench/run.py runs (``--only``, ``--skip``, ``--sweeps``)
into one results.json + tables.md; for every material / sweep the later file wins.

    python bench/merge.py OUT A/results.json B/results.json ...
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import run  # noqa: E402


def merge(paths: list[Path]) -> dict:
    out: dict = {"parts": [], "table1": {}, "charts": {}, "skipped": {}, "scaling": {}}
    for p in paths:
        r = json.loads(Path(p).read_text())
        out["parts"].append({"file": str(p), "command": r["command"], "machine": r["machine"],
                             "total_s": r.get("total_s")})
        out.setdefault("config", r["config"])
        for key in ("table1", "charts", "skipped"):
            out[key].update(r.get(key, {}))
        out["scaling"].update(r.get("scaling", {}))
        for key in ("figure23", "vs_cycles"):
            if key in r:
                out[key] = r[key]
    if not out["scaling"]:
        del out["scaling"]
    return out


def main(argv: list[str]) -> int:
    dest = Path(argv[0])
    res = merge([Path(a) for a in argv[1:]])
    dest.mkdir(parents=True, exist_ok=True)
    (dest / "results.json").write_text(json.dumps(res, indent=1, default=str))
    (dest / "tables.md").write_text(run.tables_md(res))
    print(run.tables_md(res))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
