"""The tests' web tools, installed by `make test` (tests/web/package.json, Debian's
chromium): the Khronos glTF Validator under Node.js and a three.js render of a .glb in
headless Chromium driven by playwright-core."""

from __future__ import annotations

import contextlib
import functools
import http.server
import json
import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np

WEB = Path(__file__).resolve().parents[1] / "web"


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise RuntimeError(f"{name} is not installed: run `make test` (its set-up installs "
                           "Node.js packages in tests/web and Debian's chromium)")
    return path


def validate_gltf(path: Path) -> dict:
    """The glTF Validator's report of `path` (gltf-validator's validateBytes)."""
    if not (WEB / "node_modules" / "gltf-validator").is_dir():
        raise RuntimeError("tests/web/node_modules is missing: run `make test`")
    out = subprocess.run([_tool("node"), str(WEB / "validate.mjs"), str(path)], check=True,
                         capture_output=True, text=True, timeout=120)
    return json.loads(out.stdout)


@contextlib.contextmanager
def _serving(model: Path):
    """tests/web on a free localhost port, with `model` at /model.glb."""
    class Handler(http.server.SimpleHTTPRequestHandler):
        def translate_path(self, path):
            if path.split("?", 1)[0] == "/model.glb":
                return str(model)
            return super().translate_path(path)

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(
        ("127.0.0.1", 0), functools.partial(Handler, directory=str(WEB)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield server.server_address[1]
    finally:
        server.shutdown()
        server.server_close()


def render_glb(model: Path, width: int, height: int, out: Path) -> np.ndarray:
    """three.js's render of `model` from its first camera (tests/web/view.html) in headless
    Chromium (tests/web/render.mjs reads the canvas once the page has rendered): (H, W, 3)
    display values in [0, 1], row 0 at the top."""
    from PIL import Image

    with _serving(model) as port:
        url = f"http://127.0.0.1:{port}/view.html?model=/model.glb&w={width}&h={height}"
        subprocess.run([_tool("node"), str(WEB / "render.mjs"), url, str(out),
                        _tool("chromium")], check=True, capture_output=True, timeout=240)
    return np.asarray(Image.open(out).convert("RGB"), np.float64) / 255.0


def exported_sphere_renders(folder: Path, width: int, height: int) -> dict:
    """The noise sphere (scenes.noise_sphere) baked at 256², exported with its camera, and
    rendered by three.js and by EEVEE (16 samples) with the applied baked material: {glb,
    three, eevee (row 0 at the top), stats, left_as_it_was (the export restored the
    object's material)}."""
    import bpy

    from affine_bake.blender import render
    from affine_bake.blender.apply import apply_bake
    from affine_bake.blender.gltf import export_gltf
    from affine_bake.jobs import texture as jobs
    from affine_bake.tests.support import oracle, scenes

    oracle.reset_scene()
    scene = bpy.context.scene
    obj, mat = scenes.noise_sphere()
    cam = scenes.gltf_camera(scene, width, height)
    outcome = jobs.TextureBakeJob(scenes.texture_request(
        obj, folder / "bake", resolution=256, tolerance=1 / 64)).run()
    if outcome.error:
        raise RuntimeError(outcome.error)
    glb = export_gltf(obj, outcome.stats, folder / "sphere.glb", camera=cam)
    left_as_it_was = obj.material_slots[0].material == mat
    three = render_glb(glb, width, height, folder / "three.png")
    apply_bake(obj, outcome.stats, outcome.images)
    eevee = render.render_to_array(scene, "BLENDER_EEVEE", 16)[::-1]
    return {"glb": glb, "three": three, "eevee": eevee, "stats": outcome.stats,
            "left_as_it_was": left_as_it_was}
