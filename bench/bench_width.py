"""Where bounds lose width: every node output's AA and IA width, and the AA form's rest
beside its linear part, against what dense point samples show, over texel-sized boxes.

    python bench/bench_width.py                          # the ten materials, boxes of 1/128
    python bench/bench_width.py --materials wood --size 0.0078125 --boxes 400 --nodes

Per material: random boxes of edge ``--size`` inside one triangle of the benchmark plane;
for each node output (each channel): the hull width in IA and AA, the sampled width (point
arithmetic on a ``--grid``² lattice of the box, corners included), the AA rest (the form's
radius less its input symbols' part, i.e. what no split into texels can remove) and the
sampled rest (max |value - the form's own linear part| over the lattice). Ratios are
medians over boxes with a sampled width above 1e-9. The table per node family (node type)
takes, over that family's outputs, the median of the per-output medians; ``--nodes`` also
prints every output. Then one Perlin octave alone over boxes of 0.04-1.25 cells. Writes
OUT/width.json (default docs/data).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import materials  # noqa: E402
from record import DATA, machine, write  # noqa: E402

from affine_bake import api  # noqa: E402
from affine_bake.aa_core import arithmetic  # noqa: E402
from affine_bake.shader_nodes.program import fetch  # noqa: E402
from affine_bake.shader_nodes.values import Closure, Unsupported, resolve  # noqa: E402


def node_outputs(program, ar, ctx) -> dict:
    """Every node output of ``program`` over ``ctx``: {(node, output): [form per channel]}."""
    values: dict = {}
    for step in program.steps:
        inp = {ident: fetch(ar, spec, values, ctx.n) for ident, spec in step.inputs}
        for key, value in step.fn(ar, step.node, inp, ctx).items():
            values[(step.node.name, key)] = value
    out = {}
    for key, value in values.items():
        value = resolve(value)
        if isinstance(value, (Closure, Unsupported)) or value is None:
            continue
        comps = list(value) if isinstance(value, tuple) else [value]
        out[key] = comps
    return out


def _boxes(sampler, n: int, size: float, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo = rng.uniform(0.0, 1.0 - size, size=(4 * n, 2))
    hi = lo + size
    region, tri, clo, chi = sampler.domain.pairs(lo, hi)
    one = (np.bincount(region, minlength=len(lo))[region] == 1)
    one &= sampler.domain.box_inside(tri, lo[region], hi[region])
    keep = np.flatnonzero(one)[:n]
    return tri[keep], clo[keep], chi[keep]


def _lattice(lo: np.ndarray, hi: np.ndarray, g: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, g)
    tu, tv = np.meshgrid(t, t, indexing="ij")
    t2 = np.stack([tu.ravel(), tv.ravel()], axis=1)  # (G², 2)
    return lo[:, None, :] + (hi - lo)[:, None, :] * t2[None]  # (B, G², 2)


def _rest(form, input_ids) -> np.ndarray:
    keep = ~np.isin(form.ids, input_ids)
    return np.abs(form.coef[keep]).sum(axis=0) + form.err


def measure(sampler, boxes: int, size: float, grid: int, seed: int) -> dict:
    """Per node output: per-box arrays of the widths and rests (see the module docstring)."""
    rng = np.random.default_rng(seed)
    tri, clo, chi = _boxes(sampler, boxes, size, rng)
    program, dom = sampler.program, sampler.domain
    forms = {}
    for method in ("ia", "aa"):
        ar = arithmetic(method)
        u, v = ar.inputs(clo, chi)
        forms[method] = node_outputs(program, ar, dom.context(ar, tri, u, v))
        if method == "aa":
            ids = np.concatenate([u.ids, v.ids])
    pts = _lattice(clo, chi, grid)  # (B, G², 2)
    b, g2 = pts.shape[:2]
    par = arithmetic("point")
    flat = pts.reshape(-1, 2)
    pu, pv = par.inputs(flat, flat)
    point = node_outputs(program, par, dom.context(par, np.repeat(tri, g2), pu, pv))
    # each sample's input symbols: u = c + r eps over the box
    mid, rad = 0.5 * (clo + chi), 0.5 * (chi - clo)
    eps = (pts - mid[:, None, :]) / rad[:, None, :]
    types = {s.node.name: s.node.type for s in program.steps}
    rows = {}
    for key, comps in forms["aa"].items():
        for k, form in enumerate(comps):
            if not hasattr(form, "coef"):
                continue
            ilo, ihi = arithmetic("ia").bounds(forms["ia"][key][k])
            alo, ahi = arithmetic("aa").bounds(form)
            vals = np.broadcast_to(np.asarray(point[key][k], dtype=np.float64),
                                   (b * g2,)).reshape(b, g2)
            lin = np.broadcast_to(form.c, (b,))[:, None].copy()
            for axis in (0, 1):
                sel = form.ids == ids[axis]
                if sel.any():
                    lin = lin + form.coef[sel][0][:, None] * eps[:, :, axis]
            rows[f"{key[0]}:{key[1]}[{k}]"] = {
                "type": types[key[0]],
                "ia": np.broadcast_to(ihi - ilo, (b,)), "aa": np.broadcast_to(ahi - alo, (b,)),
                "sampled": vals.max(axis=1) - vals.min(axis=1),
                "aa_rest": np.broadcast_to(_rest(form, ids), (b,)),
                "sampled_rest": np.abs(vals - lin).max(axis=1)}
    return rows


def perlin_rest(widths: list[float], boxes: int, grid: int, seed: int) -> list[dict]:
    """One octave alone: 3D snoise (third coordinate constant) over boxes of edge w cells,
    its AA hull and rest against the sampled range and rest, medians over the boxes."""
    from affine_bake.shader_nodes.nodes import perlin

    rng = np.random.default_rng(seed)
    aa, par = arithmetic("aa"), arithmetic("point")
    out = []
    for w in widths:
        lo = rng.uniform(0.0, 50.0, size=(boxes, 2))
        hi = lo + w
        u, v = aa.inputs(lo, hi)
        form = perlin.snoise(aa, [u, v, aa.const(0.37, boxes)])
        flo, fhi = aa.bounds(form)
        pts = _lattice(lo, hi, grid)
        flat = pts.reshape(-1, 2)
        vals = perlin.snoise(par, [flat[:, 0], flat[:, 1], np.full(len(flat), 0.37)])
        vals = np.asarray(vals, dtype=np.float64).reshape(boxes, -1)
        eps = (pts - 0.5 * (lo + hi)[:, None, :]) / (0.5 * w)
        lin = form.c[:, None] + sum(form.coef[form.ids == x.ids[i]][0][:, None] * eps[:, :, i]
                                    for i, x in enumerate((u, v)))
        srest = np.abs(vals - lin).max(axis=1)
        rest = _rest(form, np.concatenate([u.ids, v.ids]))
        out.append({"cells": w, "aa_over_sampled": float(np.median(
            (fhi - flo) / (vals.max(axis=1) - vals.min(axis=1)))),
            "aa_rest": float(np.median(rest)), "sampled_rest": float(np.median(srest)),
            "rest_over_sampled": float(np.median(rest / srest))})
    return out


def _median_ratio(a: np.ndarray, b: np.ndarray, ok: np.ndarray) -> float | None:
    ok = ok & np.isfinite(a) & np.isfinite(b) & (b > 0)
    return float(np.median(a[ok] / b[ok])) if ok.any() else None


def summarise(rows: dict) -> dict:
    """Per output the medians of AA/IA, AA/sampled, IA/sampled, rest AA/sampled, and the
    median AA rest; per family the median of its outputs' medians."""
    per = {}
    for name, r in rows.items():
        varies = r["sampled"] > 1e-9
        per[name] = {"type": r["type"], "boxes": int(varies.sum()),
                     "aa_over_ia": _median_ratio(r["aa"], r["ia"], varies),
                     "aa_over_sampled": _median_ratio(r["aa"], r["sampled"], varies),
                     "ia_over_sampled": _median_ratio(r["ia"], r["sampled"], varies),
                     "rest_over_sampled": _median_ratio(r["aa_rest"], r["sampled_rest"],
                                                        r["sampled_rest"] > 1e-9),
                     "aa_rest": float(np.median(r["aa_rest"])),
                     "sampled_rest": float(np.median(r["sampled_rest"]))}
    fam = defaultdict(list)
    for p in per.values():
        if p["boxes"]:
            fam[p["type"]].append(p)
    families = {}
    for t, ps in sorted(fam.items()):
        def med(field, ps=ps):
            xs = [p[field] for p in ps if p[field] is not None]
            return statistics.median(xs) if xs else None
        families[t] = {"outputs": len(ps), **{f: med(f) for f in (
            "aa_over_ia", "aa_over_sampled", "ia_over_sampled", "rest_over_sampled")}}
    return {"outputs": per, "families": families}


def _fmt(x) -> str:
    return "–" if x is None else f"{x:.3g}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--materials", nargs="+", default=sorted(materials.MATERIALS),
                    choices=sorted(materials.MATERIALS))
    ap.add_argument("--size", type=float, default=1 / 128, help="box edge in UV")
    ap.add_argument("--boxes", type=int, default=300)
    ap.add_argument("--grid", type=int, default=9)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--nodes", action="store_true", help="print every node output")
    ap.add_argument("--out", default=str(DATA))
    args = ap.parse_args(argv)
    result = {"machine": machine(), "size": args.size, "boxes": args.boxes, "grid": args.grid,
              "materials": {}}
    for name in args.materials:
        materials.reset()
        obj = materials.add_plane(materials.MATERIALS[name](name))
        sampler = api.Sampler(obj, "emit")
        summary = summarise(measure(sampler, args.boxes, args.size, args.grid, args.seed))
        result["materials"][name] = summary
        print(f"\n{name}: family  AA/IA  AA/sampled  IA/sampled  rest AA/sampled")
        for t, f in summary["families"].items():
            print(f"  {t:28s} {_fmt(f['aa_over_ia']):>6} {_fmt(f['aa_over_sampled']):>8} "
                  f"{_fmt(f['ia_over_sampled']):>8} {_fmt(f['rest_over_sampled']):>8}")
        if args.nodes:
            for out, p in summary["outputs"].items():
                print(f"    {out:40s} {_fmt(p['aa_over_ia']):>6} {_fmt(p['aa_over_sampled']):>8}"
                      f" {_fmt(p['ia_over_sampled']):>8} {_fmt(p['rest_over_sampled']):>8}"
                      f"  rest {_fmt(p['aa_rest'])} vs {_fmt(p['sampled_rest'])}")
    result["perlin"] = perlin_rest([0.04, 0.08, 0.16, 0.31, 0.63, 1.25], args.boxes,
                                   args.grid, args.seed)
    print("\none octave: cells per box edge, AA/sampled, rest AA/sampled")
    for r in result["perlin"]:
        print(f"  {r['cells']:5.2f} {r['aa_over_sampled']:6.2f} {r['rest_over_sampled']:6.2f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    write(out / "width.json", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
