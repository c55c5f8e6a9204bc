"""The headless command line: `python -m affine_bake …` and `blender -b FILE -c affine_bake …`.

Exit codes: 0 success, 2 bad arguments or input (the message says what and where), 1 failure.
"""

from __future__ import annotations

from .errors import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK, BadInput
from .parser import build_parser, main

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILURE", "EXIT_OK", "BadInput", "build_parser", "main",
           "register", "unregister"]

_cli_handle = None


def _blender_cli(argv: list[str]) -> int:
    return main(argv, blend_already_open=True)


def register() -> None:
    """`blender -b FILE.blend -c affine_bake …`."""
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
