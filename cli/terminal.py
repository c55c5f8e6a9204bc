"""`affine_bake bake …` without a user interface: open the .blend safely, bake, report.

Progress goes to stderr (a bar with rate and ETA unless --quiet); SIGINT and SIGTERM
cancel the bake and leave the output folder as it was.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from .cli import EXIT_FAILURE, EXIT_OK, BadInput

BLEND_MAGIC = (b"BLENDER", b"\x28\xb5\x2f\xfd", b"\x1f\x8b")  # plain, zstd, gzip


def open_blend_safely(path: str) -> None:
    """Open a .blend with Python auto-run disabled; bad paths are BadInput."""
    import bpy

    file = Path(path)
    if not file.is_file():
        raise BadInput(f"{file}: no such .blend file")
    try:
        with file.open("rb") as fh:
            head = fh.read(7)
    except OSError as exc:
        raise BadInput(f"{file}: cannot be read ({exc.strerror})") from None
    if not head.startswith(BLEND_MAGIC):
        raise BadInput(f"{file}: not a .blend file")
    bpy.context.preferences.filepaths.use_scripts_auto_execute = False
    try:
        bpy.ops.wm.open_mainfile(filepath=str(file.resolve()), load_ui=False, use_scripts=False)
    except RuntimeError as exc:
        raise BadInput(f"{file}: Blender could not open it ({str(exc).strip()})") from None


def parse_resolution(text: str) -> int | str:
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        raise BadInput(f"--resolution must be a size like 1024 or 'auto', not {text!r}") from None
    if not 8 <= n <= 16384:
        raise BadInput(f"--resolution {n} is outside 8..16384")
    return n


def request_from_args(args: argparse.Namespace):
    from .jobs import BakeRequest

    if not args.tolerance > 0:
        raise BadInput(f"--tolerance must be > 0, not {args.tolerance}")
    if args.method == "mc" and args.resolution == "auto":
        raise BadInput("--method mc needs an explicit --resolution (it has no bound to size by)")
    return BakeRequest(
        object_name=args.object, material=args.material, target=args.target,
        resolution=parse_resolution(args.resolution), tolerance=args.tolerance,
        method=args.method, samples=args.samples, max_depth=args.max_depth,
        margin=args.margin, out_dir=str(Path(args.out).resolve()), overwrite=args.overwrite,
        uv_map=args.uv_map,
    )


class ProgressBar:
    """A one-line progress bar on stderr with rate and ETA."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.start = time.perf_counter()
        self.last = 0.0

    def __call__(self, fraction: float, message: str) -> None:
        now = time.perf_counter()
        if self.quiet or (now - self.last < 0.2 and fraction < 1.0):
            return
        self.last = now
        elapsed = now - self.start
        eta = elapsed * (1 - fraction) / fraction if fraction > 0.01 else float("nan")
        bar = "#" * int(30 * fraction)
        sys.stderr.write(f"\r[{bar:<30}] {fraction:5.1%} {elapsed:6.1f}s eta {eta:6.1f}s "
                         f"{message[:60]:<60}")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()


def bake(args: argparse.Namespace, blend_already_open: bool = False) -> int:
    """The `bake` command: exit 0 on success, 2 on bad input, 1 on failure."""
    from .jobs import BakeInputError, TextureBakeJob

    if not blend_already_open:
        if not args.blend:
            raise BadInput("bake: give the .blend file to open")
        open_blend_safely(args.blend)
    request = request_from_args(args)
    try:
        job = TextureBakeJob(request)
    except BakeInputError as exc:
        raise BadInput(str(exc)) from None
    outcome = run_in_terminal(job, args.quiet)
    if outcome is None:
        return EXIT_FAILURE
    if outcome.error:
        raise BadInput(outcome.error)
    if args.preview:
        _preview(job, outcome, Path(request.out_dir))
    print(outcome.summary)
    for key, path in sorted(outcome.stats.get("files", {}).items()):
        print(f"  {key}: {path}")
    return EXIT_OK


def run_in_terminal(job, quiet: bool):
    """Run a job_base.SlicedJob from the command line: a progress bar on stderr, SIGINT and
    SIGTERM cancel. Returns its outcome, or None when cancelled (nothing was written)."""
    from .bake import BakeCancelled

    cancel = CancelOnSignal()
    try:
        return job.run(progress=ProgressBar(quiet), cancel=cancel)
    except BakeCancelled:
        print("\ncancelled: nothing was written", file=sys.stderr)
        return None
    finally:
        cancel.restore()


def _preview(job, outcome, out_dir: Path) -> None:
    import bpy

    from . import render

    images, _ = outcome.preview_inputs()
    path = out_dir / "preview_eevee_vs_cycles.png"
    value = render.side_by_side(bpy.context.scene, job.obj, images, path, job.request.uv_map)
    outcome.stats.setdefault("files", {})["comparison"] = str(path)
    outcome.stats["preview_psnr_db"] = value
    print(f"EEVEE (baked) vs Cycles (procedural): PSNR {value:.1f} dB -> {path}")


class CancelOnSignal:
    """cancel() is True once SIGINT or SIGTERM arrived; restore() puts the handlers back."""

    def __init__(self) -> None:
        self.hit = False
        self.saved = {}
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self.saved[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread
                pass

    def _handle(self, signum, frame) -> None:
        self.hit = True

    def __call__(self) -> bool:
        return self.hit

    def restore(self) -> None:
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
