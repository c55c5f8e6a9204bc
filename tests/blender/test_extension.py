"""The package validates, builds, installs and registers as a real Blender extension."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from affine_bake.cli import extension as commands

pytestmark = pytest.mark.bpy

ROOT = Path(commands.PACKAGE_ROOT)

INSTALL_SCRIPT = textwrap.dedent(
    """
    import json, sys, importlib, addon_utils, bpy
    zip_path = sys.argv[1]
    result = {}
    bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True)
    module = "bl_ext.user_default.affine_bake"
    result["enabled"] = module in bpy.context.preferences.addons
    result["operators"] = [hasattr(bpy.ops.affine_bake, n) for n in ("bake_texture", "preview")]
    result["panels"] = [hasattr(bpy.types, n)
                        for n in ("VIEW3D_PT_affine_bake", "NODE_PT_affine_bake")]
    result["settings"] = hasattr(bpy.context.scene, "affine_bake")
    # The bundled wheel must be unpacked into the extensions' own site-packages and
    # import from there (not from the test venv).
    import glob, importlib.util, os
    site = bpy.utils.user_resource("EXTENSIONS", path=".local")
    found = glob.glob(os.path.join(site, "lib", "python3.*", "site-packages", "OpenEXR*.so"))
    result["openexr"] = found[0] if found else ""
    if found:
        spec = importlib.util.spec_from_file_location("OpenEXR", found[0])
        exr = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(exr)
        result["openexr_file_class"] = hasattr(exr, "File")
        # one EXR written and read back through the bundled module
        import numpy as np
        rgb = np.linspace(0.0, 1.0, 4 * 4 * 3, dtype=np.float32).reshape(4, 4, 3)
        header = {"compression": exr.ZIP_COMPRESSION, "type": exr.scanlineimage}
        exr.File(header, {"RGB": rgb}).write("bundled.exr")
        with exr.File("bundled.exr") as f:
            back = f.channels()["RGB"].pixels
        result["exr_round_trip"] = bool(np.array_equal(back, rgb))
    addon_utils.disable(module)
    result["disabled_clean"] = not hasattr(bpy.types, "VIEW3D_PT_affine_bake")
    print("RESULT" + json.dumps(result))
    """
)


def test_manifest_validates_with_blenders_tool():
    assert commands.validate_extension(ROOT)


@pytest.fixture(scope="module")
def built_zip(tmp_path_factory) -> Path:
    zip_path = commands.build_extension(tmp_path_factory.mktemp("dist"), ROOT)
    assert zip_path.is_file()
    return zip_path


def test_zip_leaves_out_tests_bench_docs_and_venv(built_zip):
    import zipfile

    names = zipfile.ZipFile(built_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "aa_core/__init__.py" in names
    # cp311 (Blender 4.2-5.0) and cp313 (5.1+) on linux-x64, windows-x64, macos-arm64, macos-x64
    wheels = [n for n in names if n.startswith("wheels/openexr-")]
    assert len(wheels) == 8, wheels
    for tag in ("cp311", "cp313"):
        for plat in ("manylinux", "win_amd64", "macosx_11_0_arm64", "macosx_10_15_x86_64"):
            assert any(tag in n and plat in n for n in wheels), (tag, plat)
    for excluded in ("tests/", "bench/", "docs/", ".venv/", ".venv-core/", ".venvs/", "matrix/",
                     ".git/", "Makefile"):
        assert not any(n.startswith(excluded) for n in names), excluded


def test_installs_enables_and_disables_in_isolated_user_folder(built_zip, tmp_path):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    proc = subprocess.run(
        [sys.executable, "-c", "import bpy\n" + INSTALL_SCRIPT, str(built_zip)],
        env=env, cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )
    line = next((ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT")), None)
    assert line, proc.stdout[-2000:] + proc.stderr[-2000:]
    result = json.loads(line[len("RESULT"):])
    assert result["enabled"]
    assert result["operators"] == [True, True]
    assert result["panels"] == [True, True]
    assert result["settings"]
    assert str(tmp_path / "user") in result["openexr"], result["openexr"]
    assert result["openexr_file_class"]
    assert result["exr_round_trip"] and (tmp_path / "bundled.exr").stat().st_size > 0
    assert result["disabled_clean"]
