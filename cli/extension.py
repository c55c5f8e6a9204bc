"""`build-extension` and `validate-extension`: the extension zip, through Blender's own tool."""

from __future__ import annotations

import argparse
from pathlib import Path

from .errors import EXIT_FAILURE, EXIT_OK, BadInput

PACKAGE_ROOT = Path(__file__).resolve().parent.parent


def add_parser(sub) -> None:
    ext = sub.add_parser("build-extension", help="validate and build the extension zip")
    ext.add_argument("--out", default="dist", help="folder for the zip (default dist)")
    ext.set_defaults(run=run_build_extension)
    check = sub.add_parser("validate-extension",
                           help="validate blender_manifest.toml with Blender's tool")
    check.set_defaults(run=run_validate_extension)


def run_validate_extension(args: argparse.Namespace, **_) -> int:
    return EXIT_OK if validate_extension() else EXIT_FAILURE


def run_build_extension(args: argparse.Namespace, **_) -> int:
    zip_path = build_extension(Path(args.out))
    print(zip_path)
    return EXIT_OK


def validate_extension(source: Path = PACKAGE_ROOT) -> bool:
    """Blender's own extension validator on the manifest and the source tree."""
    bl_pkg = _bl_pkg()
    return bl_pkg.cli_extension(["validate", str(source)]) == 0


def build_extension(out_dir: Path, source: Path = PACKAGE_ROOT) -> Path:
    """Build the installable extension zip with Blender's tool; returns its path."""
    bl_pkg = _bl_pkg()
    missing = [w for w in _manifest_wheels(source) if not (source / w).is_file()]
    if missing:
        raise BadInput(f"bundled wheel missing: {missing[0]}; run `make wheels` first")
    out_dir = out_dir.resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    if bl_pkg.cli_extension(["build", "--source-dir", str(source), "--output-dir",
                             str(out_dir)]) != 0:
        raise RuntimeError("Blender's extension build failed (see messages above)")
    return out_dir / f"affine_bake-{_manifest(source)['version']}.zip"


def _bl_pkg():
    """Blender's extension tool; importable only once bpy has set up its module path."""
    import importlib

    import bpy  # noqa: F401

    return importlib.import_module("bl_pkg")


def _manifest(source: Path) -> dict:
    import tomllib

    return tomllib.loads((source / "blender_manifest.toml").read_text())


def _manifest_wheels(source: Path) -> list[str]:
    return list(_manifest(source).get("wheels", []))
