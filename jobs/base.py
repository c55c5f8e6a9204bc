"""The driving shared by every Blender-side bake job (jobs.texture.TextureBakeJob,
jobs.lightfield.LightFieldJob): `step(budget_s) -> done` in time slices for the modal
operator, `run(progress, cancel)` to the end for background mode and the command line,
`cancel()`, `result()`, and `progress` / `message` for the UI.

A job says only what differs: `_advance()` does one chunk of work and says whether the
job is done, `_finish()` turns the finished work into the outcome, `_failure(exc)` turns
an exception into an outcome (None lets it through), `_on_cancel()` stops the work in
hand. Plain Python: no bpy here, so the driving is testable on its own. Also what every
job checks and names before any work (`check_out_folder`, `safe_name`).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..bake.job import BakeCancelled
from ..bake.outputs import json_safe
from ..shader_nodes.errors import BakeInputError


@dataclass
class JobOutcome:
    """How a job ended: an error message, or its summary line and figures."""

    error: str | None = None
    summary: str = ""
    stats: dict = field(default_factory=dict)

    @property
    def stats_json(self) -> str:
        return json.dumps(json_safe(self.stats))


class SlicedJob:
    """A job driven in time slices (`step`) or run to the end (`run`); see the module doc."""

    RUN_SLICE_S = 0.5                 # the slice `run` asks for between progress calls
    CANCELLED_TEXT = "bake cancelled"  # the BakeCancelled message

    def _begin(self) -> None:
        """Start the clock and the progress; the subclass calls it once validation passed."""
        self.progress, self.message = 0.0, "starting"
        self._started = time.perf_counter()
        self._cancelled = False
        self._outcome = None

    # what a job says --------------------------------------------------------------------
    def _advance(self) -> bool:
        """One chunk of work; True when the work is done."""
        raise NotImplementedError

    def _finish(self):
        """The outcome of the finished work."""
        raise NotImplementedError

    def _failure(self, exc: Exception):
        """The outcome for an exception out of the work, or None to let it propagate."""
        return None

    def _on_cancel(self) -> None:
        """Stop the work in hand (close generators, cancel an inner job)."""

    # the driving ------------------------------------------------------------------------
    def step(self, budget_s: float = 0.1) -> bool:
        """Work for about `budget_s` seconds (at least one chunk); True once finished.
        BakeCancelled once the job was cancelled."""
        if self._outcome is not None:
            return True
        deadline = time.perf_counter() + budget_s
        try:
            while True:
                if self._cancelled:
                    raise BakeCancelled(self.CANCELLED_TEXT)
                if self._advance():
                    self._outcome = self._finish()
                    return True
                if time.perf_counter() >= deadline:
                    return False
        except BakeCancelled:
            raise
        except Exception as exc:
            outcome = self._failure(exc)
            if outcome is None:
                raise
            self._outcome = outcome
            return True

    def run(self, progress: Callable[[float, str], None] | None = None,
            cancel: Callable[[], bool] | None = None):
        """Run to the end; progress(fraction, message), cancel() -> bool are polled."""
        while not self.step(self.RUN_SLICE_S):
            if progress:
                progress(self.progress, self.message)
            if cancel and cancel():
                self.cancel()
                raise BakeCancelled(f"{self.CANCELLED_TEXT}: nothing was written")
        if progress:
            progress(1.0, "done")
        return self._outcome

    def result(self):
        """The outcome once `step` returned True, else None."""
        return self._outcome

    def cancel(self) -> None:
        """Stop; nothing stays behind (the subclass's `_on_cancel` undoes the work in hand)."""
        self._cancelled = True
        self._on_cancel()


def check_out_folder(path: Path) -> None:
    """BakeInputError unless `path` is (or can be made as) a writable folder."""
    if path.exists() and not path.is_dir():
        raise BakeInputError(f"Output folder {path} is a file: choose a folder")
    probe = path if path.exists() else next((p for p in path.parents if p.exists()), None)
    if probe is None or not os.access(probe, os.W_OK):
        raise BakeInputError(f"Output folder {path} is not writable: choose another one")


def safe_name(name: str, fallback: str = "material") -> str:
    """A file-name stem from a datablock name: no path separators or dots that climb."""
    keep = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
    return keep.strip("_") or fallback
