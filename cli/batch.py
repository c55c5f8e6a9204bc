"""`affine_bake batch JOB.toml`: the bakes a job file lists, in one job (jobs.batch)."""

from __future__ import annotations

import argparse

from ..shader_nodes.errors import BakeInputError
from .bake import run_batch
from .errors import BadInput
from .terminal import open_blend_safely


def add_parser(sub) -> None:
    batch = sub.add_parser("batch", help="bake the objects a TOML job file lists")
    batch.add_argument("job", help="job file (TOML: blend, out, [defaults], [[bake]] entries)")
    batch.add_argument("blend", nargs="?",
                       help=".blend file (default: the job file's; omit inside blender -c)")
    batch.add_argument("--quiet", action="store_true", help="no progress bar")
    batch.set_defaults(run=run)


def run(args: argparse.Namespace, blend_already_open: bool = False) -> int:
    """Exit 0 when every entry succeeded, 1 when any failed, 2 on a bad job file."""
    from ..jobs.batch import BatchJob, read_job_file

    try:
        blend, entries = read_job_file(args.job)
    except BakeInputError as exc:
        raise BadInput(str(exc)) from None
    if not blend_already_open:
        blend = args.blend or blend
        if not blend:
            raise BadInput("batch: give the .blend file (or blend = FILE in the job file)")
        open_blend_safely(blend)
    try:
        job = BatchJob(entries)
    except BakeInputError as exc:
        raise BadInput(str(exc)) from None
    return run_batch(job, args.quiet)
