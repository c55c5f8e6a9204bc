"""`affine_bake lightfield …`: a light-field bake of one object from the command line."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from ..aa_core import BAKE_METHODS
from ..jobs.lightfield import LIGHTING_NOTE, LightFieldJob, LightFieldRequest, parse_grid
from ..shader_nodes.errors import BakeInputError
from .bake import add_jobs_argument, checked, parse_resolution
from .errors import EXIT_FAILURE, EXIT_OK, BadInput
from .terminal import open_blend_safely, run_in_terminal


def add_parser(sub) -> None:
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
    lf.add_argument("--method", choices=BAKE_METHODS, default="aa",
                    help="aa, raa, ia: certified bounds; mc: point samples at texel centres")
    add_jobs_argument(lf, "evaluating the refinement's boxes and the views")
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
    lf.set_defaults(run=run)


def request_from_args(args: argparse.Namespace) -> LightFieldRequest:
    """The `lightfield` subcommand's arguments as a request (BadInput naming the flag)."""
    try:
        grid = parse_grid(args.grid)
    except BakeInputError as exc:
        raise BadInput(f"--{exc}") from None
    checks = [(args.baseline > 0 and math.isfinite(args.baseline),
               f"--baseline must be > 0 (metres), not {args.baseline}"),
              (args.focus is None or (args.focus > 0 and math.isfinite(args.focus)),
               f"--focus must be > 0 (metres), not {args.focus}")]
    for ok, message in checks:
        if not ok:
            raise BadInput(message)
    return checked(LightFieldRequest(
        object_name=args.object, out_dir=str(Path(args.out).resolve()), grid=grid,
        baseline=args.baseline, focus=args.focus, camera=args.camera,
        resolution=parse_resolution(args.resolution), tolerance=args.tolerance,
        method=args.method, views=not args.texture_only, texture=not args.views_only,
        overwrite=args.overwrite, name=args.name, material=args.material,
        uv_map=args.uv_map, half=args.half, jobs=args.jobs))


def run(args: argparse.Namespace, blend_already_open: bool = False) -> int:
    """The `lightfield` command: exit 0 on success, 2 on bad input, 1 on failure."""
    request = request_from_args(args)
    if not blend_already_open:
        if not args.blend:
            raise BadInput("lightfield: give the .blend file to open")
        open_blend_safely(args.blend)
    try:
        job = LightFieldJob(request)
    except BakeInputError as exc:
        raise BadInput(str(exc)) from None
    for text in job.warnings:
        print(f"warning: {text}", file=sys.stderr)
    outcome = run_in_terminal(job, args.quiet)
    if outcome is None:
        return EXIT_FAILURE
    if outcome.error:
        if outcome.bad_input:
            raise BadInput(outcome.error)
        print(f"error: {outcome.error}", file=sys.stderr)
        return EXIT_FAILURE
    print(outcome.summary)
    print(f"  note: {LIGHTING_NOTE}")
    for key, path in sorted(outcome.files.items()):
        if not key.startswith("view:"):
            print(f"  {key}: {path}")
    if request.views:
        print(f"  views: {len([k for k in outcome.files if k.startswith('view:')])} EEVEE "
              f"renders input_Cam*.png in {job.out_dir}")
    return EXIT_OK
