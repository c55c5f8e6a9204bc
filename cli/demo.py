"""`make demo`: build the demo scene, bake it at auto resolution to tolerance 1/256, write
every output, render the EEVEE preview beside the Cycles original, print the figures."""

from __future__ import annotations

import json
import shutil
import sys
import time
from pathlib import Path

from .errors import EXIT_OK


def add_parser(sub) -> None:
    demo = sub.add_parser("demo", help="build the demo scene, bake it and print the figures")
    demo.add_argument("--out", default="demo_out", help="output folder (default demo_out)")
    demo.add_argument("--quick", action="store_true", help="smaller, faster demo")
    demo.set_defaults(run=lambda args, **_: run(Path(args.out), quick=args.quick))


def run(out_dir: Path, quick: bool = False) -> int:
    import bpy

    from ..blender import demo_scene, render
    from ..jobs.texture import BakeRequest, TextureBakeJob
    from .terminal import ProgressBar

    out_dir = out_dir.resolve()
    if out_dir.exists():
        shutil.rmtree(out_dir)  # the demo's own folder: always a fresh run
    out_dir.mkdir(parents=True)
    start = time.perf_counter()
    obj = demo_scene.build_demo_scene()
    blend = out_dir / "demo_scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend), copy=True)
    print(f"demo scene: {blend}")
    request = BakeRequest(object_name=obj.name, target="emit", resolution="auto",
                          tolerance=1.0 / 256.0, method="aa", out_dir=str(out_dir))
    if quick:
        request.resolution = 256
    job = TextureBakeJob(request)
    outcome = job.run(progress=ProgressBar(quiet=False))
    if outcome.error:
        print(f"error: {outcome.error}", file=sys.stderr)
        return 1
    images, _ = outcome.preview_inputs()
    comparison = out_dir / "preview_eevee_vs_cycles.png"
    psnr = render.side_by_side(bpy.context.scene, obj, images, comparison,
                               eevee_samples=4, cycles_samples=8 if quick else 32)
    total_s = time.perf_counter() - start
    _print_figures(outcome.stats, psnr, comparison, total_s)
    summary = {"psnr_db": psnr, "comparison": str(comparison), "blend": str(blend),
               "total_s": total_s, "stats": outcome.stats_json}
    (out_dir / "demo.json").write_text(json.dumps(summary, indent=1))
    return EXIT_OK


def _print_figures(stats: dict, psnr: float, comparison: Path, total_s: float) -> None:
    w, h = stats["resolution"]
    print()
    print(f"Affine Bake demo: {stats['object']} / {stats['material']}")
    print(f"  resolution      {w}x{h} ({'auto' if stats.get('auto') else 'fixed'})")
    print(f"  method          {stats['method']}, tolerance {stats['tolerance']:.5f}")
    print(f"  certified max   {stats['certified_max_error']:.5f}"
          f"  ({stats['pixels_over_tolerance']} texels over tolerance)")
    print(f"  region evals    {stats['area_samples']} ({stats['leaves']} leaves, "
          f"max depth {stats['max_depth_reached']})")
    print(f"  bake time       {stats['wall_s']:.1f} s (whole demo {total_s:.1f} s)")
    print(f"  preview PSNR    {psnr:.1f} dB, EEVEE (baked) | Cycles (procedural)")
    for key, path in sorted(stats.get("files", {}).items()):
        print(f"  {key:<15} {path}")
    print(f"  {'comparison':<15} {comparison}")
