"""The README's glTF picture: three.js's render of an exported bake beside EEVEE's.

    python bench/gltf_figure.py [--out docs/img/gltf_three_vs_eevee.png]

The noise sphere of tests/blender/test_gltf_export.py, baked at 256² (tolerance 1/64),
exported with Blender's glTF exporter, rendered by three.js in headless Chromium and by
EEVEE (16 samples) with the applied baked material from the same camera; writes
three.js | EEVEE | 4 × |difference| side by side and prints PSNR and the worst pixels.
Needs `make test`'s web tools (tests/web/node_modules, chromium).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from affine_bake.blender import render  # noqa: E402
from affine_bake.blender.apply import apply_bake  # noqa: E402
from affine_bake.blender.gltf import export_gltf  # noqa: E402
from affine_bake.jobs import texture as jobs  # noqa: E402
from affine_bake.tests.support import oracle, scenes, web  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
W, H = 320, 240


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs/img/gltf_three_vs_eevee.png")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        oracle.reset_scene()
        scene = bpy.context.scene
        obj, _ = scenes.noise_sphere()
        cam = scenes.gltf_camera(scene, W, H)
        outcome = jobs.TextureBakeJob(scenes.texture_request(
            obj, tmp / "bake", resolution=256, tolerance=1 / 64)).run()
        glb = export_gltf(obj, outcome.stats, tmp / "sphere.glb", camera=cam)
        three = web.render_glb(glb, W, H, tmp / "three.png")
        apply_bake(obj, outcome.stats, outcome.images)
        eevee = render.render_to_array(scene, "BLENDER_EEVEE", 16)[::-1]  # row 0 at the top
    diff = np.abs(three - eevee).max(axis=-1)
    print(f"three.js vs EEVEE at {W}x{H}: PSNR {render.psnr(three, eevee):.1f} dB, "
          f"max {diff.max():.3f}, 99.9th percentile {np.percentile(diff, 99.9):.3f}")
    panels = [three, eevee, np.clip(4 * diff, 0, 1)[..., None].repeat(3, axis=-1)]
    gap = np.ones((H, 4, 3))
    picture = np.concatenate([panels[0], gap, panels[1], gap, panels[2]], axis=1)
    render.write_png_rgb(args.out, picture[::-1].astype(np.float32))  # Blender: row 0 bottom
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
