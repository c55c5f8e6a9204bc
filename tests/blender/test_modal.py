"""The modal path of the bake operators (operators.modal), which background mode cannot reach
through an event loop: `advance`, `cancel_job` and `conclude` are what modal() applies on
each timer tick and Esc, so driving them tick by tick with the real jobs on a real scene is
the operator's behaviour in the UI; and the operators' poll reasons."""

from __future__ import annotations

import hashlib

import bpy
import numpy as np
import OpenEXR
import pytest

import affine_bake
from affine_bake.bake import BakeCancelled, read_exr
from affine_bake.jobs import lightfield as lightfield_job
from affine_bake.jobs import texture as jobs
from affine_bake.operators import modal
from affine_bake.operators.bake_light_field import (
    AFFINE_BAKE_OT_bake_light_field,
    AFFINE_BAKE_OT_preview_light_field,
)
from affine_bake.operators.bake_texture import AFFINE_BAKE_OT_bake_texture
from affine_bake.operators.preview import AFFINE_BAKE_OT_preview
from affine_bake.tests.support import oracle, scenes

pytestmark = pytest.mark.bpy

LF_TOL = 1e-3

SEEDS = (0, 5, 7, 9, 11)  # cancels early, mid-refinement, mid-render and while writing
OPERATORS = (AFFINE_BAKE_OT_bake_texture, AFFINE_BAKE_OT_bake_light_field)
PREVIEWS = (AFFINE_BAKE_OT_preview, AFFINE_BAKE_OT_preview_light_field)


@pytest.fixture
def registered():
    affine_bake.register()
    yield
    affine_bake.unregister()


# helpers ---------------------------------------------------------------------------------
def _tick_to_end(job, budget_s: float = 0.0) -> list[modal.ModalState]:
    """Every state the operator would show, one timer tick of `budget_s` at a time (0: one
    chunk of work a tick, so the tick count is the same on every run)."""
    states = [modal.advance(job, budget_s)]
    while not states[-1].done:
        states.append(modal.advance(job, budget_s))
        assert len(states) < 100_000
    return states


def _assert_ticks_well_formed(states: list[modal.ModalState]) -> None:
    """Progress is monotone in [0, 1] and ends at 1; every tick says what it is doing; the end
    reports the summary."""
    progress = [s.progress for s in states]
    assert len(states) >= 3, "the job should take several ticks"
    assert all(0.0 <= p <= 1.0 for p in progress), progress
    assert all(b >= a for a, b in zip(progress, progress[1:], strict=False)), progress
    assert progress[-1] == 1.0
    assert all(isinstance(s.status, str) and s.status for s in states)
    assert not any(s.done for s in states[:-1]) and not any(s.messages for s in states[:-1])
    end = states[-1]
    assert end.succeeded and end.status == end.outcome.summary
    assert end.messages == [("INFO", end.outcome.summary)]


def _comparable(stats: dict) -> dict:
    """Stats without the clocks (wall_s, compute_s, …) and with file paths as names (two
    runs, two folders)."""
    out = {}
    for key, value in stats.items():
        if key.endswith("_s"):
            continue
        if key == "files":
            value = {k: str(v).rsplit("/", 1)[-1] for k, v in value.items()}
        elif isinstance(value, dict):
            value = _comparable(value)
        out[key] = value
    return out


def _folder(path) -> dict:
    """Every file and folder below `path` with a digest of its bytes (hidden ones too)."""
    return {str(p.relative_to(path)): hashlib.sha256(p.read_bytes()).hexdigest()
            if p.is_file() else "dir" for p in sorted(path.rglob("*"))}


def _cancel_at_random_tick(make_job, ticks: int, seed: int, state_of, root) -> int:
    """Drive a fresh job a random number of ticks short of its end, press Esc: the scene
    (`state_of()`) and every file below `root` are as they were before the job. The number
    of ticks it ran."""
    k = int(np.random.default_rng(seed).integers(0, ticks))
    before, files_before = state_of(), _folder(root)
    job = make_job()
    for _ in range(k):
        assert not modal.advance(job, 0.0).done
    state = modal.cancel_job(job)
    assert state.done and not state.succeeded and state.outcome is None
    assert state.status == modal.CANCELLED_STATUS
    assert state.messages == [("WARNING", modal.CANCELLED_STATUS)]
    assert 0.0 <= state.progress < 1.0
    with pytest.raises(BakeCancelled):
        job.step(0.0)
    assert state_of() == before, f"seed {seed}, cancelled after {k} of {ticks} ticks"
    assert _folder(root) == files_before, f"seed {seed}, cancelled after {k} of {ticks} ticks"
    return k


# the texture bake ---------------------------------------------------------------------------
def _texture_job(obj, out, **kw) -> jobs.TextureBakeJob:
    return jobs.TextureBakeJob(scenes.texture_request(obj, out, **kw))


def test_texture_ticks_give_the_outcome_of_run(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    states = _tick_to_end(_texture_job(obj, tmp_path / "ticks"))
    _assert_ticks_well_formed(states)
    ticked = states[-1].outcome
    ran = _texture_job(obj, tmp_path / "run").run()
    assert ran.error is None
    assert _comparable(ticked.stats) == _comparable(ran.stats)
    assert set(ticked.images) == set(ran.images)
    a, b = read_exr(ticked.stats["files"]["texture"]), read_exr(ran.stats["files"]["texture"])
    assert set(a) == set(b) and all(np.array_equal(a[c], b[c]) for c in a)


def test_texture_cancel_at_a_random_tick_changes_nothing(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    out = tmp_path / "out"
    # in one process (jobs=1) a tick is one chunk, so every run has the same ticks; with
    # workers a tick is a poll and their count varies with load (test_bake_jobs cancels those)
    ticks = len(_tick_to_end(_texture_job(obj, out, jobs=1)))  # a bake already in the folder
    (out / "notes.txt").write_text("the user's")
    for seed in SEEDS:  # re-bake over it, with overwrite, and cancel part way
        _cancel_at_random_tick(lambda: _texture_job(obj, out, overwrite=True, jobs=1), ticks,
                               seed, scenes.scene_state, tmp_path)


def test_texture_failure_ends_with_one_error_and_no_images(scene, tmp_path):
    obj, _ = scenes.gradient_plane()
    job, failed = modal.start_job(lambda: _texture_job(obj, tmp_path, target="Nope:Color"))
    assert job is None and failed.done and not failed.succeeded and failed.progress is None
    assert len(failed.messages) == 1 and failed.messages[0][0] == "ERROR"
    assert "Nope" in failed.status and failed.messages[0][1] == failed.status
    assert not list(tmp_path.iterdir())


# the light-field bake -------------------------------------------------------------------------
def _lf_job(out, **kw) -> lightfield_job.LightFieldJob:
    base = dict(object_name="Plane", out_dir=str(out), grid=(2, 2), baseline=0.1,
                resolution=8, tolerance=LF_TOL)
    return lightfield_job.LightFieldJob(lightfield_job.LightFieldRequest(**(base | kw)))


def _lf_textures(outcome) -> dict:
    """Every channel of every part of the light field's texture EXR."""
    with OpenEXR.File(outcome.files["texture"]) as f:
        return {(i, name): np.array(ch.pixels) for i, part in enumerate(f.parts)
                for name, ch in part.channels.items()}


def test_light_field_ticks_give_the_outcome_of_run(tmp_path):
    scenes.glossy_plane_scene()
    states = _tick_to_end(_lf_job(tmp_path / "ticks", views=False))
    _assert_ticks_well_formed(states)
    ticked = states[-1].outcome
    ran = _lf_job(tmp_path / "run", views=False).run()
    assert ran.error is None
    assert _comparable(ticked.stats) == _comparable(ran.stats)
    assert set(ticked.files) == set(ran.files)
    a, b = _lf_textures(ticked), _lf_textures(ran)
    assert set(a) == set(b) and all(np.array_equal(a[k], b[k]) for k in a)


def test_light_field_cancel_at_a_random_tick_changes_nothing(tmp_path):
    """With the EEVEE views: a cancel may land while the scene is set up for rendering."""
    sc, _ = scenes.glossy_plane_scene()
    out = tmp_path / "lf"
    states = _tick_to_end(_lf_job(out, grid=(2, 1)))
    assert any(s.status.startswith("rendering view") for s in states)
    (out / "notes.txt").write_text("the user's")

    def scene_state():
        return scenes.scene_state(), sc.camera.name

    ran = [_cancel_at_random_tick(lambda: _lf_job(out, grid=(2, 1), overwrite=True),
                                  len(states), seed, scene_state, tmp_path) for seed in SEEDS]
    at = {states[k - 1].status.split(" ")[0] for k in ran if k}
    assert {"rendering", "writing"} <= at, at  # the EEVEE set-up and the staged files


def test_light_field_bad_input_ends_with_one_error(tmp_path):
    sc, _ = scenes.glossy_plane_scene()
    sc.camera = None
    job, failed = modal.start_job(lambda: _lf_job(tmp_path))
    assert job is None and failed.messages == [("ERROR", failed.status)]
    assert "no camera" in failed.status and not list(tmp_path.iterdir())


# poll ---------------------------------------------------------------------------------------
def _select(obj) -> None:
    bpy.context.view_layer.objects.active = obj


def _poll_cases():
    """(what, expected reason fragment or None) after arranging the context for it."""
    _select(None)
    yield "nothing selected", "Select a mesh object"
    bpy.ops.object.empty_add()
    yield "an empty", "not a mesh"
    plane = oracle.add_plane(name="Bare")
    plane.data.uv_layers.remove(plane.data.uv_layers[0])
    yield "no UVs", 'Mesh "Bare" has no UV map'
    plane.data.uv_layers.new(name="UVMap")
    yield "no material", 'Object "Bare" has no material'
    plane.data.materials.append(bpy.data.materials.new("M"))
    yield "bakeable", None


def test_poll_reasons_say_why_not(scene, registered):
    for what, expected in _poll_cases():
        for op in OPERATORS + PREVIEWS:
            reason = op.poll_reason(bpy.context)
            if expected is None and op in PREVIEWS:  # bakeable, but nothing baked yet
                assert reason == op.nothing_text, (op.bl_idname, reason)
            elif expected is None:
                assert reason is None, (what, op.bl_idname, reason)
            else:
                assert reason and expected in reason, (what, op.bl_idname, reason)
        assert bpy.ops.affine_bake.bake_texture.poll() is (expected is None), what
        assert bpy.ops.affine_bake.bake_light_field.poll() is (expected is None), what


@pytest.mark.parametrize("busy", ["running", "lf_running"])
def test_poll_refuses_while_any_bake_runs(scene, registered, busy):
    """Either bake blocks both: the light field's view renders swap the object's material,
    which a texture bake started meanwhile would read."""
    scenes.gradient_plane()
    settings = bpy.context.scene.affine_bake
    assert all(op.poll_reason(bpy.context) is None for op in OPERATORS)
    setattr(settings, busy, True)
    for op in OPERATORS:
        assert op.poll_reason(bpy.context) == modal.BUSY_STATUS, op.bl_idname
    assert not bpy.ops.affine_bake.bake_texture.poll()
    assert not bpy.ops.affine_bake.bake_light_field.poll()
    setattr(settings, busy, False)
    assert bpy.ops.affine_bake.bake_texture.poll()


def test_preview_poll_needs_a_bake(scene, registered):
    scenes.gradient_plane()
    settings = bpy.context.scene.affine_bake
    assert not bpy.ops.affine_bake.preview.poll()
    assert not bpy.ops.affine_bake.preview_light_field.poll()
    settings.last_stats = "{}"
    assert AFFINE_BAKE_OT_preview.poll_reason(bpy.context) is None
    assert bpy.ops.affine_bake.preview.poll()
    assert not bpy.ops.affine_bake.preview_light_field.poll()  # a texture is not a light field
    settings.lf_last_stats = "{}"
    assert bpy.ops.affine_bake.preview_light_field.poll()
