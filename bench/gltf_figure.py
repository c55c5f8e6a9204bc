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

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from affine_bake.blender import render  # noqa: E402
from affine_bake.tests.support import web  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
W, H = 320, 240


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs/img/gltf_three_vs_eevee.png")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        done = web.exported_sphere_renders(Path(tmp), W, H)
    three, eevee = done["three"], done["eevee"]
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
