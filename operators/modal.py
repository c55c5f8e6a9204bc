"""The modal bake operator, written once for every job (bake.sliced.SlicedJob): a window-manager
timer drives the job in slices, progress goes to the panel, the status bar and the
window-manager progress, Esc cancels, and background mode (no event loop) runs it to the end
in execute().

The logic is plain functions over a `ModalState` (`advance`, `conclude`, `cancel_job`,
`start_job`) that tests call directly with a real job; the operator only applies the state
to Blender (`ModalBakeOperator._show` / `_conclude`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import bpy

from .checks import PollReason

TIMER_STEP_S = 0.05
SLICE_BUDGET_S = 0.15
CANCELLED_STATUS = "Cancelled: nothing was changed"
BUSY_STATUS = "A bake is already running"


@dataclass
class ModalState:
    """What one tick of a bake shows: progress (None: leave as it is), the status line, whether
    the bake ended, its outcome (None when cancelled or never started) and the reports
    (level, text) for Operator.report."""

    progress: float | None = None
    status: str = ""
    done: bool = False
    outcome: object | None = None
    messages: list[tuple[str, str]] = field(default_factory=list)

    @property
    def succeeded(self) -> bool:
        return self.outcome is not None and not self.outcome.error


def start_job(make: Callable[[], object]):
    """(job, None) from `make()`, or (None, the ended state naming the bad input)."""
    from ..shader_nodes.errors import BakeInputError

    try:
        return make(), None
    except BakeInputError as exc:
        return None, ModalState(status=str(exc), done=True, messages=[("ERROR", str(exc))])


def advance(job, budget_s: float = SLICE_BUDGET_S) -> ModalState:
    """One timer tick: work on `job` for about `budget_s` seconds; the state to show."""
    if not job.step(budget_s):
        return ModalState(progress=job.progress, status=job.message)
    return conclude(job.result(), progress=job.progress)


def conclude(outcome, progress: float | None = None) -> ModalState:
    """The ended state of a finished job: its error, or its summary at full progress."""
    if outcome.error:
        return ModalState(progress, outcome.error, True, outcome, [("ERROR", outcome.error)])
    return ModalState(1.0, outcome.summary, True, outcome, [("INFO", outcome.summary)])


def cancel_job(job) -> ModalState:
    """Esc: cancel `job` (it leaves nothing behind); the ended state saying so."""
    job.cancel()
    return ModalState(job.progress, CANCELLED_STATUS, True, None,
                      [("WARNING", CANCELLED_STATUS)])


class ModalBakeOperator(PollReason):
    """Mixin for a bake operator (before bpy.types.Operator in the bases). A subclass sets
    `status_label`, `prop_prefix` (its scene.affine_bake properties are PREFIX + running,
    status, progress, last_stats) and defines `make_job(context)`. Either bake running
    blocks both: the light field's view renders swap the object's material for a while."""

    status_label = "Affine Bake"
    prop_prefix = ""
    busy_props: tuple[str, ...] = ("running", "lf_running")

    _job = None
    _timer = None

    # what a subclass says ------------------------------------------------------------
    @classmethod
    def make_job(cls, context):
        """The job for the context's scene and active object (BakeInputError when bad)."""
        raise NotImplementedError

    def _store_outcome(self, settings, outcome) -> None:
        """Keep a successful bake's figures on the scene."""
        setattr(settings, self.prop_prefix + "last_stats", outcome.stats_json)

    # poll ----------------------------------------------------------------------------
    @classmethod
    def poll_reason(cls, context) -> str | None:
        """None when the operator can run, else why not (the poll message)."""
        reason = super().poll_reason(context)
        if reason:
            return reason
        settings = context.scene.affine_bake
        if any(getattr(settings, name) for name in cls.busy_props):
            return BUSY_STATUS
        return None

    # running -------------------------------------------------------------------------
    def execute(self, context):
        job, failed = start_job(lambda: self.make_job(context))
        if job is None:
            return self._conclude(context, failed)
        return self._conclude(context, conclude(job.run()))

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        self._job, failed = start_job(lambda: self.make_job(context))
        if self._job is None:
            return self._conclude(context, failed)
        wm = context.window_manager
        self._timer = wm.event_timer_add(TIMER_STEP_S, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0.0, 1.0)
        self._set(context, "running", True)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            return self._end(context, cancel_job(self._job))
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        state = advance(self._job, SLICE_BUDGET_S)
        self._show(context, state)
        if not state.done:
            return {"RUNNING_MODAL"}
        return self._end(context, state)

    def cancel(self, context) -> None:  # Blender ends the modal (file load, window closed)
        if self._job is not None:
            self._job.cancel()
            self._stop(context)

    # applying a state to Blender -----------------------------------------------------
    def _set(self, context, name: str, value) -> None:
        setattr(context.scene.affine_bake, self.prop_prefix + name, value)

    def _show(self, context, state: ModalState) -> None:
        """A tick's progress on the panel, the window manager and the status bar."""
        self._set(context, "progress", state.progress)
        self._set(context, "status", state.status)
        context.window_manager.progress_update(state.progress)
        if context.workspace:
            context.workspace.status_text_set(
                f"{self.status_label}: {state.status}  (Esc to cancel)")
        for area in context.screen.areas if context.screen else ():
            area.tag_redraw()

    def _end(self, context, state: ModalState):
        self._stop(context)
        return self._conclude(context, state)

    def _stop(self, context) -> None:
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.workspace:
            context.workspace.status_text_set(None)
        self._set(context, "running", False)

    def _conclude(self, context, state: ModalState):
        """An ended bake's status, figures and reports; the operator's return value."""
        if state.progress is not None:
            self._set(context, "progress", state.progress)
        self._set(context, "status", state.status)
        if state.succeeded:
            self._store_outcome(context.scene.affine_bake, state.outcome)
        for level, text in state.messages:
            self.report({level}, text)
        return {"FINISHED"} if state.succeeded else {"CANCELLED"}
