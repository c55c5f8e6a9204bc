"""The headless command line: `python -m affine_bake …` and `blender -b FILE -c affine_bake …`.

Exit codes: 0 success, 2 bad arguments or input (the message says what and where), 1 failure.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


class BadInput(Exception):
    """Input the user must fix; printed as one line and exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # argparse would sys.exit(2) with usage; keep that code
        raise BadInput(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="affine_bake",
        description="Bake procedural Blender materials into textures with certified error bounds.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    demo = sub.add_parser("demo", help="build the demo scene, bake it and print the figures")
    demo.add_argument("--out", default="demo_out", help="output folder (default demo_out)")
    demo.add_argument("--quick", action="store_true", help="smaller, faster demo")
    ext = sub.add_parser("build-extension", help="validate and build the extension zip")
    ext.add_argument("--out", default="dist", help="folder for the zip (default dist)")
    sub.add_parser("validate-extension", help="validate blender_manifest.toml with Blender's tool")
    _add_bake_parser(sub)
    _add_lightfield_parser(sub)
    return parser


def _add_bake_parser(sub) -> None:
    bake = sub.add_parser("bake", help="bake a material of an object into textures")
    bake.add_argument("blend", nargs="?", help=".blend file (omit inside `blender -b FILE -c`)")
    bake.add_argument("--object", required=True, help="name of the mesh object")
    bake.add_argument("--material", help="material to bake (default: the active one)")
    bake.add_argument("--target", default="emit", help='emit, pbr, or "Node Name:Input Name"')
    bake.add_argument("--resolution", default="auto", help="texture size N (N×N) or auto")
    bake.add_argument("--tolerance", type=float, default=1.0 / 256.0)
    bake.add_argument("--method", choices=["aa", "raa", "ia", "mc"], default="aa")
    bake.add_argument("--samples", type=int, default=16, help="samples per texel for mc")
    bake.add_argument("--max-depth", type=int, default=14)
    bake.add_argument("--margin", type=int, default=16)
    bake.add_argument("--uv-map", help="UV map to bake into (default: the active render one)")
    bake.add_argument("--out", required=True, help="output folder")
    bake.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    bake.add_argument("--preview", action="store_true",
                      help="also render EEVEE (baked) beside Cycles (procedural) with PSNR")
    bake.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_lightfield_parser(sub) -> None:
    lf = sub.add_parser("lightfield", help="bake a light field (a grid of camera views) of an "
                        "object: per-view textures, EEVEE views, HCI parameters.cfg")
    lf.add_argument("blend", nargs="?", help=".blend file (omit inside `blender -b FILE -c`)")
    lf.add_argument("--object", required=True, help="name of the mesh object")
    lf.add_argument("--grid", default="9x9", help="cameras, columns x rows (default 9x9)")
    lf.add_argument("--baseline", type=float, default=0.05,
                    help="distance between neighbouring cameras in metres (default 0.05)")
    lf.add_argument("--focus", type=float,
                    help="zero-disparity distance in metres (default: the object's distance)")
    lf.add_argument("--camera", help="centre camera of the grid (default: the scene camera)")
    lf.add_argument("--resolution", default="auto", help="texture size N (N×N) per view, or auto")
    lf.add_argument("--tolerance", type=float, default=1e-3)
    lf.add_argument("--method", choices=["aa", "raa", "ia", "mc"], default="aa",
                    help="aa, raa, ia: certified bounds; mc: point samples at texel centres")
    lf.add_argument("--material", help="material to bake (default: the active one)")
    lf.add_argument("--uv-map", help="UV map of the textures (default: the active one)")
    lf.add_argument("--name", default="lightfield", help="file-name stem (default lightfield)")
    lf.add_argument("--half", action="store_true",
                    help="store views and bounds as float16 (memory and files)")
    lf.add_argument("--out", required=True, help="output folder")
    only = lf.add_mutually_exclusive_group()
    only.add_argument("--views-only", action="store_true",
                      help="only the EEVEE views input_Cam*.png (+ parameters.cfg, stats)")
    only.add_argument("--texture-only", action="store_true",
                      help="only the per-view textures (no EEVEE renders)")
    lf.add_argument("--overwrite", action="store_true", help="replace existing outputs")
    lf.add_argument("--quiet", action="store_true", help="no progress bar")


def main(argv: Sequence[str] | None = None, blend_already_open: bool = False) -> int:
    """Run one command; returns the process exit code and never raises to the user."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
        return _dispatch(args, blend_already_open)
    except BadInput as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("cancelled: nothing was written", file=sys.stderr)
        return EXIT_FAILURE
    except SystemExit as exc:  # --help
        return int(exc.code or 0)


def _dispatch(args: argparse.Namespace, blend_already_open: bool) -> int:
    from . import commands

    handler = getattr(commands, "run_" + args.command.replace("-", "_"))
    return handler(args, blend_already_open=blend_already_open)


# Blender glue: `blender -b FILE.blend -c affine_bake bake …` ------------------------------
_cli_handle = None


def _blender_cli(argv: list[str]) -> int:
    return main(argv, blend_already_open=True)


def register() -> None:
    global _cli_handle
    import bpy

    if _cli_handle is None:
        _cli_handle = bpy.utils.register_cli_command("affine_bake", _blender_cli)


def unregister() -> None:
    global _cli_handle
    import bpy

    if _cli_handle is not None:
        bpy.utils.unregister_cli_command(_cli_handle)
        _cli_handle = None
