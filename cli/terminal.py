"""Running a job in a terminal: open the .blend safely, a progress bar on stderr (rate and
ETA unless --quiet), and SIGINT/SIGTERM as cancel, which leaves the output folder as it was.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

from .errors import BadInput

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


def run_in_terminal(job, quiet: bool):
    """Run a bake.sliced.SlicedJob from the command line: a progress bar on stderr, SIGINT and
    SIGTERM cancel. Returns its outcome, or None when cancelled (nothing was written)."""
    from ..bake import BakeCancelled

    cancel = CancelOnSignal()
    try:
        return job.run(progress=ProgressBar(quiet), cancel=cancel)
    except BakeCancelled:
        print("\ncancelled: nothing was written", file=sys.stderr)
        return None
    finally:
        cancel.restore()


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
