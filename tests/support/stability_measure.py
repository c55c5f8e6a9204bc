"""Measure the numbers of docs/stability.md and draw its figures.

    .venv/bin/python tests/support/stability_measure.py [section ...] [--big] [--img]

Sections: disc, singular, wrap, growth, detail, freq, mesh (default: all but mesh).
`--big` adds the 1M-triangle mesh (≈ 2 GB RSS, a minute); `--img` redraws
docs/img/stability_*.png. Numbers vary with machine load; ratios are stable. Every table
printed is also written, section by section, to docs/data/stability.json (merged into the
sections already there), which bench/doc_tables.py renders into docs/stability.md.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from affine_bake.tests.support import stability_cases as sc  # noqa: E402
from affine_bake.tests.support import stability_util as su  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
IMG = ROOT / "docs" / "img"
DATA = ROOT / "docs" / "data" / "stability.json"


def _sampler(build):
    obj = su.fresh_plane()
    su.emit_material(obj, build)
    return obj, su.sampler(obj)


def table(cases: dict, n: int, k: int = 9, cycles: bool = True) -> None:
    print("| case | straddling boxes | dense range | AA | RAA | IA | unbounded (aa/raa/ia) "
          "| 2×2 points miss | Cycles outside | s (aa) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, build in cases.items():
        obj, s = _sampler(build)
        m = su.measure(s, *su.grid_boxes(n), k=k)
        cyc = sum(su.cycles_violations(obj, meth, 8, 4)[0] for meth in su.METHODS) \
            if cycles else "-"
        st = m.methods

        def w(x, st=st):
            return f"{st[x].width:.3g} ({st[x].ratio:.2f}×)"

        unb = "/".join(str(st[x].unbounded) for x in su.METHODS)
        print(f"| {name} | {m.straddle:.0%} | {m.true:.3g} | {w('aa')} | {w('raa')} | "
              f"{w('ia')} | {unb} | {m.point_miss:.0%} | {cyc} | {st['aa'].seconds:.3f} |")


def bake_stats(cases: dict, n: int = 16) -> None:
    from affine_bake.bake import bake_texture

    print("| case | method | s | regions | leaves | max level | texels over tol | "
          "certified max error | NaN texels |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, build in cases.items():
        _, s = _sampler(build)
        for m in ("aa",):
            t = time.perf_counter()
            try:
                r = bake_texture(s, resolution=n, method=m, margin=0)
            except Exception as exc:  # noqa: BLE001 - reported in the table
                print(f"| {name} | {m} | error: {exc!r} |")
                continue
            st = r.stats
            cov = r.coverage > 0
            nan = int(np.isnan(r.value[cov]).any(axis=-1).sum())
            print(f"| {name} | {m} | {time.perf_counter() - t:.2f} | {st['area_samples']} | "
                  f"{st['leaves']} | {st['max_depth_reached']} | "
                  f"{st['pixels_over_tolerance']} | {st['certified_max_error']:.3g} | {nan} |")


def wrap_floor(img: bool) -> None:
    offsets = [0.0, 1e3, 1e4, 1e5 - 10.5, 1e6 + 10.5]
    widths = [1e-1, 1e-2, 1e-3, 1e-4, 1e-6, 1e-9]
    c = np.array([[0.3, 0.3], [0.6, 0.4], [0.45, 0.7], [0.8, 0.8]])
    res = {}
    print("| offset | " + " | ".join(f"box {w:g}" for w in widths) + " |")
    print("|---|" + "---|" * len(widths))
    for off in offsets:
        _, s = _sampler(sc.noise_at(off))
        row = []
        for w in widths:
            m = su.measure(s, c, c + w, k=3)
            row.append((m.true, m.methods["aa"].width, m.methods["ia"].width))
        res[off] = row
        print(f"| {off:g} | " + " | ".join(f"{a:.2g} / {i:.2g} (pts {t:.2g})"
                                             for t, a, i in row) + " |")
    if img:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=90)
        for off, row in res.items():
            ax.loglog(widths, [max(a, 1e-12) for _, a, _ in row], "o-",
                      label=f"AA, offset {off:g}")
        ax.loglog(widths, [max(t, 1e-12) for t, _, _ in res[0.0]], "k--",
                  label="sampled range (offset 0)")
        ax.set_xlabel("box width (UV = noise units)")
        ax.set_ylabel("bound width, Noise Fac")
        ax.set_title("Bound width floor grows with the coordinate offset")
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
        fig.tight_layout()
        fig.savefig(IMG / "stability_offset_floor.png")
        print("wrote", IMG / "stability_offset_floor.png")


def growth() -> None:
    from affine_bake.aa_core import arithmetic

    print("| Math nodes | steps | dense range | AA | RAA | IA | s aa/raa/ia | peak MiB aa/raa/ia "
          "(4096 boxes) |")
    print("|---|---|---|---|---|---|---|---|")
    for n in (10, 50, 100):
        _, s = _sampler(sc.math_chain(n))
        m = su.measure(s, *su.grid_boxes(8), k=9)
        peaks, secs = [], []
        for meth in su.METHODS:
            _, dt, peak = su.peak_memory(s.bounds, *su.grid_boxes(64), meth)
            peaks.append(f"{peak:.0f}")
            secs.append(f"{dt:.2f}")
        st = m.methods
        print(f"| {n} | {len(s.program.steps)} | {m.true:.3g} | "
              + " | ".join(f"{st[x].width:.3g} ({st[x].ratio:.2f}×)" for x in su.METHODS)
              + f" | {'/'.join(secs)} | {'/'.join(peaks)} |")
    print()
    print("| reuse steps | cap | symbols | mean width | s | peak MiB (4096 boxes) |")
    print("|---|---|---|---|---|---|")
    for n in (20, 40, 80):
        _, s = _sampler(sc.reuse_dag(n))
        for cap in (8, 48, 10**6):
            (lo, hi, k), dt, peak = su.peak_memory(su.bounds_with, s, *su.grid_boxes(64),
                                                    arithmetic("aa", symbol_cap=cap))
            print(f"| {n} | {cap if cap < 10**6 else 'none'} | {k} | {np.mean(hi - lo):.4g} | "
                  f"{dt:.2f} | {peak:.0f} |")
    print()
    _, nested = _sampler(sc.nested_groups(8))
    print("nested groups: steps", len(nested.program.steps))


def detail() -> None:
    print("| Detail | output | ms per box aa | ms per box ia | AA width | dense range |")
    print("|---|---|---|---|---|---|")
    blo, bhi = su.grid_boxes(8)
    for d in (0.0, 2.0, 5.0, 10.0, 15.0):
        for out in ("Fac", "Color"):
            _, s = _sampler(sc.noise_detail(d, out))
            m = su.measure(s, blo, bhi, k=5, methods=("aa", "ia"))
            print(f"| {d:g} | {out} | {1e3 * m.methods['aa'].seconds / len(blo):.2f} | "
                  f"{1e3 * m.methods['ia'].seconds / len(blo):.2f} | "
                  f"{m.methods['aa'].width:.3g} | {m.true:.3g} |")


def mesh(big: bool) -> None:
    import bpy

    from affine_bake.tests.support import oracle
    from affine_bake.tests.support.stability_util import math, uv_components

    def cheap(nt):
        u, v = uv_components(nt)
        return math(nt, "SINE", math(nt, "MULTIPLY_ADD", u, 7.0, v))

    print("| triangles | Sampler s / MiB | 65536 points s / MiB | 64 boxes: pairs, aa s / MiB |")
    print("|---|---|---|---|")
    for sub in ((30, 225, 708) if big else (30, 225)):
        oracle.reset_scene()
        bpy.ops.mesh.primitive_grid_add(x_subdivisions=sub, y_subdivisions=sub, size=2)
        obj = bpy.context.active_object
        su.emit_material(obj, cheap)
        s, t1, m1 = su.peak_memory(su.sampler, obj)
        uv = np.random.default_rng(0).random((65536, 2))
        _, t2, m2 = su.peak_memory(s.points, uv)
        blo, bhi = su.grid_boxes(8)
        _, t3, m3 = su.peak_memory(s.bounds, blo, bhi, "aa")
        pairs = len(s.domain.pairs(blo, bhi)[0])
        print(f"| {s.domain.triangles} | {t1:.2f} / {m1:.0f} | {t2:.2f} / {m2:.0f} | "
              f"{pairs}, {t3:.2f} / {m3:.0f} |")
    print()
    print("Noise (Detail 2, Color) bounds of 256 boxes, IA, by mesh density:")
    for sub in (1, 30, 100):
        oracle.reset_scene()
        bpy.ops.mesh.primitive_grid_add(x_subdivisions=sub, y_subdivisions=sub, size=2)
        obj = bpy.context.active_object
        su.emit_material(obj, sc.noise_detail(2.0, "Color"))
        s = su.sampler(obj)
        blo, bhi = su.grid_boxes(16)
        t = time.perf_counter()
        s.bounds(blo, bhi, "ia")
        print(f"  {s.domain.triangles} triangles: {len(s.domain.pairs(blo, bhi)[0])} pairs, "
              f"{time.perf_counter() - t:.2f} s")


def discontinuity_image() -> None:
    """Value, dense range and AA / IA bound widths per box for three cases."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = {"Checker (scale 5)": sc.checker, "Voronoi F1 Color": sc.voronoi_f1_color,
             "tan(3.2 u) (pole at u = 0.49)": None}
    fig, axes = plt.subplots(3, 4, figsize=(8, 6.2), dpi=80)
    n = 16
    blo, bhi = su.grid_boxes(n)
    for row, (title, build) in enumerate(cases.items()):
        if build is None:
            build = sc.tan_pole
        _, s = _sampler(build)
        img = s.points(su.grid_boxes(128)[0] + 0.5 / 128)[:, 0].reshape(128, 128)
        m = su.measure(s, blo, bhi, k=9, methods=("aa", "ia"))
        true_w = (np.nanmax(m.values, 1) - np.nanmin(m.values, 1))[:, 0].reshape(n, n)
        panels = [(img, "value"), (true_w, "sampled range / box")]
        for meth in ("aa", "ia"):
            lo, hi = s.bounds(blo, bhi, meth)
            w = (hi - lo)[:, 0].reshape(n, n)
            panels.append((np.where(np.isfinite(w), w, np.nan),
                           f"{meth.upper()} width (inf: white)"))
        vmax = np.nanmax([p[0] for p in panels[1:]])
        for col, (data, label) in enumerate(panels):
            ax = axes[row, col]
            kw = {} if col == 0 else {"vmin": 0, "vmax": vmax}
            ax.imshow(data, origin="lower", cmap="magma" if col else "viridis", **kw)
            ax.set_xticks([])
            ax.set_yticks([])
            if row == 0 or col == 0:
                ax.set_title(label if row == 0 else "", fontsize=8)
            if col == 0:
                ax.set_ylabel(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(IMG / "stability_discontinuities.png")
    print("wrote", IMG / "stability_discontinuities.png")


def main(argv: list[str]) -> None:
    img = "--img" in argv
    big = "--big" in argv
    sections = [a for a in argv if not a.startswith("--")] or [
        "disc", "singular", "wrap", "growth", "detail", "freq"]
    sys.path.insert(0, str(ROOT / "bench"))
    import record

    result = json.loads(DATA.read_text()) if DATA.is_file() else {"sections": {}}
    for sec in sections:
        print(f"\n## {sec}\n", flush=True)
        t, started, load = time.perf_counter(), record.machine()["date"], list(os.getloadavg())
        with contextlib.redirect_stdout(_Tee()) as tee:
            _section(sec, img, big)
        machine = record.machine()
        machine.update(date=started, loadavg_start=load, loadavg_end=machine["loadavg_start"])
        result["sections"][sec] = {"machine": machine, "seconds": time.perf_counter() - t,
                                   "tables": tables_of(tee.getvalue())}
        record.write(DATA, result)


def tables_of(text: str) -> list[dict]:
    """The markdown tables of ``text`` (a header is the line above a ``|---`` line; other
    lines, such as Blender's bake messages between rows, are skipped): columns and rows."""
    tables: list[dict] = []
    lines = text.splitlines() + [""]
    for line, after in zip(lines, lines[1:], strict=False):
        if line.startswith("|") and after.startswith("|---"):
            tables.append({"columns": _cells(line), "rows": []})
        elif line.startswith("|") and not line.startswith("|---") and tables:
            tables[-1]["rows"].append(_cells(line))
    return tables


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split(" | ")]


class _Tee(io.StringIO):
    """Collects what a section prints and still shows it."""

    def write(self, text: str) -> int:
        sys.__stdout__.write(text)
        sys.__stdout__.flush()
        return super().write(text)


def _section(sec: str, img: bool, big: bool) -> None:
    """Print the tables of one section (and draw its figures with ``img``)."""
    if sec == "disc":
        table(sc.DISCONTINUITIES, 16)
        print()
        bake_stats({k: sc.DISCONTINUITIES[k] for k in ("checker", "wave_saw", "step")})
        if img:
            discontinuity_image()
    elif sec == "singular":
        table(sc.SINGULAR, 15)
        print()
        bake_stats({k: sc.SINGULAR[k] for k in ("tan_pole", "log", "sqrt")})
    elif sec == "wrap":
        table(sc.NEAR_WRAP, 8, k=5)
        print()
        table(sc.LARGE_SCALE, 8, k=7)
        print()
        wrap_floor(img)
    elif sec == "growth":
        growth()
    elif sec == "detail":
        detail()
    elif sec == "freq":
        from affine_bake.tests.bake.test_stability_frequency import HIGH

        table(HIGH, 8)
        print()
        bake_stats(HIGH)
    elif sec == "mesh":
        mesh(big)


if __name__ == "__main__":
    main(sys.argv[1:])
