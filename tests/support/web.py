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
