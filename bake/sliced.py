"""The one driver of every bake job, from the map baker (bake.job.BakeJob) to the Blender-side
jobs: `step(budget_s) -> done` in time slices for a modal operator, `run(progress, cancel)`
to the end for background mode and the command line, `cancel()`, `result()`, and
`progress` / `message` for the UI.

A job is a generator of chunks (`_work`): each `next` does one chunk of work and may yield
its (progress, message); the generator's return value is the outcome. `cancel()` closes the
generator (its `finally` clauses undo the work in hand) after `_on_cancel()`, and
`_failure(exc)` turns an exception into an outcome (None lets it through). Plain Python.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator


class BakeCancelled(Exception):
    """The bake was cancelled; no file was written."""


class SlicedJob:
    """A job driven in time slices (`step`) or run to the end (`run`); see the module doc.
    A subclass defines `_work` and calls `_begin()` once its validation passed."""

    RUN_SLICE_S = 0.5                 # the slice `run` asks for between progress calls
    CANCELLED_TEXT = "bake cancelled"  # the BakeCancelled message

    def _begin(self) -> None:
        self.progress, self.message = 0.0, "starting"
        self._started: float | None = None  # the first slice's start: the clock of wall_s
        self._busy_s = 0.0                  # seconds spent in slices
        self._cancelled = False
        self._outcome = None
        self._chunks = self._work()

    # what a job says --------------------------------------------------------------------
    def _work(self) -> Iterator[tuple[float, str] | None]:
        """The work as a generator of chunks; returns the outcome."""
        raise NotImplementedError

    def _failure(self, exc: Exception):
        """The outcome for an exception out of the work, or None to let it propagate."""
        return None

    def _on_cancel(self) -> None:
        """Stop what the generator does not own (an inner job, files already written)."""

    # the driving ------------------------------------------------------------------------
    def step(self, budget_s: float = 0.0) -> bool:
        """Work for about `budget_s` seconds (at least one chunk; 0: one chunk); True once
        finished. BakeCancelled once the job was cancelled."""
        if self._cancelled:
            raise BakeCancelled(self.CANCELLED_TEXT)
        if self._outcome is not None:
            return True
        start = time.perf_counter()
        self._started = self._started or start
        try:
            while True:
                try:
                    shown = next(self._chunks)
                except StopIteration as done:
                    self._outcome = done.value
                    self.progress, self.message = 1.0, "done"
                    return True
                if shown is not None:
                    self.progress, self.message = shown
                if time.perf_counter() >= start + budget_s:
                    return False
        except BakeCancelled:
            raise
        except Exception as exc:
            outcome = self._failure(exc)
            if outcome is None:
                raise
            self._outcome = outcome
            return True
        finally:
            self._busy_s += time.perf_counter() - start

    def run(self, progress: Callable[[float, str], None] | None = None,
            cancel: Callable[[], bool] | None = None):
        """Run to the end; progress(fraction, message) and cancel() -> bool are called
        between slices; the outcome."""
        while True:
            if cancel and cancel():
                self.cancel()
                raise BakeCancelled(f"{self.CANCELLED_TEXT}: nothing was written")
            if self.step(self.RUN_SLICE_S):
                break
            if progress:
                progress(self.progress, self.message)
        if progress:
            progress(1.0, "done")
        return self._outcome

    def result(self):
        """The outcome once `step` returned True, else None."""
        return self._outcome

    def cancel(self) -> None:
        """Stop; nothing stays behind (`_on_cancel`, then the work's own clean-up)."""
        self._cancelled = True
        self._on_cancel()
        self._chunks.close()
