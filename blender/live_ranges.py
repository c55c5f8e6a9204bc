"""The Shader Editor's live ranges: when the active object's material changes, it is
inspected again in a background worker once DEBOUNCE_S have passed without another change,
and the panel draws the last report. The UI never waits: translating the material (bpy,
milliseconds) happens here, the evaluation in the worker."""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from typing import Any

import bpy

from ..bake.pool import BackgroundCall, WorkerError, call_message
from ..shader_nodes.errors import BakeInputError
from ..shader_nodes.inspection import Inspection
from .node_ranges import inspection_parts

DEBOUNCE_S = 0.5   # quiet time after the last change before inspecting again
TICK_S = 0.2       # how often the timer looks for changes and results
FUNCTION = "shader_nodes.inspection:inspect_graph"


@dataclass
class LiveState:
    """The last report and what it is of; what is being inspected; when things changed."""

    report: Inspection | None = None
    key: tuple[str, str] | None = None      # (object, material) of `report`
    fingerprint: str = ""                    # a hash of the parts `report` was made from
    status: str = ""
    changed_at: float | None = None          # a change not yet inspected, since when
    running: tuple[tuple[str, str], str] | None = None
    worker: BackgroundCall | None = None


STATE = LiveState()


def active_pair(context: Any = None) -> tuple[Any, Any] | None:
    """(object, material) the Shader Editor shows: the active mesh and its active material."""
    context = context or bpy.context
    layer = getattr(context, "view_layer", None)  # a timer's context has no active_object
    obj = getattr(context, "active_object", None) or (layer.objects.active if layer else None)
    if obj is None or obj.type != "MESH" or obj.active_material is None:
        return None
    return obj, obj.active_material


def width_target(scene: Any) -> str:
    """What the widths are shared out for: the bake panel's socket, else the emission (a
    PBR set's maps each have their own)."""
    settings = scene.affine_bake
    return settings.socket if settings.target == "socket" else "emit"


def report_for(obj: Any, material: Any) -> Inspection | None:
    """The last report, if it is of this object's material."""
    return STATE.report if STATE.key == (obj.name, material.name) else None


def mark_changed() -> None:
    STATE.changed_at = time.monotonic()


def refresh_now() -> None:
    """Inspect again at the next tick, even if nothing changed."""
    STATE.fingerprint = ""
    STATE.changed_at = time.monotonic() - DEBOUNCE_S


def store(obj: Any, material: Any, report: Inspection, fingerprint: str = "") -> None:
    STATE.report, STATE.key, STATE.fingerprint = report, (obj.name, material.name), fingerprint
    STATE.status = f"{len(report.rows)} outputs, {report.boxes} boxes"


def _on_depsgraph(scene: Any, depsgraph: Any) -> None:
    pair = active_pair()
    if pair is None:
        return
    for update in depsgraph.updates:
        if isinstance(update.id, (bpy.types.Material, bpy.types.ShaderNodeTree)) \
                or update.id.original == pair[0]:
            mark_changed()
            return


def tick() -> float:
    """The timer: collect a finished inspection, start one after a quiet change."""
    try:
        _collect()
        if STATE.running is None and STATE.changed_at is not None \
                and time.monotonic() - STATE.changed_at >= DEBOUNCE_S:
            _start()
    except (BakeInputError, WorkerError) as exc:
        STATE.status, STATE.running = str(exc), None
        _redraw()
    except Exception as exc:  # noqa: BLE001 - an error must not end the timer for good
        STATE.status, STATE.running = f"Inspection failed: {type(exc).__name__}: {exc}", None
        _redraw()
    return TICK_S


def _start() -> None:
    STATE.changed_at = None
    pair = active_pair()
    if pair is None or not bpy.context.scene.affine_bake.live_ranges:
        return
    obj, material = pair
    parts = inspection_parts(obj, material, width_target(bpy.context.scene))
    # everything the worker is sent (graph, image pixels, mesh arrays, UVs): a mesh or UV
    # edit counts as a change too; pickling is binary, no per-pixel text
    message = call_message(FUNCTION, *parts)
    fingerprint = hashlib.blake2b(message).hexdigest()
    if (obj.name, material.name) == STATE.key and fingerprint == STATE.fingerprint:
        return
    if STATE.worker is None or not STATE.worker.alive:
        STATE.worker = BackgroundCall()
    STATE.worker.submit(message)
    STATE.running = ((obj.name, material.name), fingerprint)
    STATE.status = "Inspecting…"
    _redraw()


def _collect() -> None:
    if STATE.running is None or STATE.worker is None:
        return
    done, report = STATE.worker.poll()
    if not done:
        return
    (obj_name, mat_name), fingerprint = STATE.running
    STATE.running = None
    obj, material = bpy.data.objects.get(obj_name), bpy.data.materials.get(mat_name)
    if obj is not None and material is not None:
        store(obj, material, report, fingerprint)
    _redraw()


def _redraw() -> None:
    for window in getattr(bpy.context.window_manager, "windows", ()):
        for area in window.screen.areas:
            if area.type == "NODE_EDITOR":
                area.tag_redraw()


def register() -> None:
    if _on_depsgraph not in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph)
    if not bpy.app.background and not bpy.app.timers.is_registered(tick):
        bpy.app.timers.register(tick, first_interval=TICK_S, persistent=True)


def unregister() -> None:
    if _on_depsgraph in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_on_depsgraph)
    if bpy.app.timers.is_registered(tick):
        bpy.app.timers.unregister(tick)
    if STATE.worker is not None:
        STATE.worker.close()
    STATE.worker, STATE.running = None, None
