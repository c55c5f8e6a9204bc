"""Light fields on worker processes (bake.pool): the same files as one process, the chunks
of boxes evaluated as in one process, and no worker left after the job or a cancel (in the
refinement and in the regular array's views)."""

from __future__ import annotations

import pickle
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from affine_bake.jobs.lightfield import LightFieldJob, LightFieldRequest, light_field_sampler
from affine_bake.lightfield.sampler4d import LightFieldSampler, shared_pairs
from affine_bake.tests.support import oracle, scenes
from affine_bake.tests.support.processes import gone

pytestmark = [pytest.mark.bpy]

GRID = 5


@pytest.fixture()
def patch_plane():
    """The light-field benchmark's plane: Diffuse, and GGX Glossy where u, v > 0.75."""
    _, obj, _, _ = scenes.light_field_scene(oracle.glossy_patch_shader, GRID, 0.05)
    return obj


def _job(obj, out, jobs: int) -> LightFieldJob:
    return LightFieldJob(LightFieldRequest(
        object_name=obj.name, out_dir=str(out), grid=(GRID, GRID), baseline=0.05,
        resolution=64, tolerance=1e-3, views=False, jobs=jobs))


def test_three_processes_write_what_one_writes(patch_plane, tmp_path):
    results = {}
    for jobs in (1, 3):
        job = _job(patch_plane, tmp_path / f"jobs{jobs}", jobs)
        outcome = job.run()
        assert outcome.error is None
        assert len(job.worker_pids) == jobs - 1  # this process and the workers refined
        assert gone(job.worker_pids)
        results[jobs] = outcome
    for kind in ("texture", "bounds"):  # the views' values, and their bounds
        one, three = (Path(results[j].stats["files"][kind]).read_bytes() for j in (1, 3))
        assert one == three, kind
    for key in ("area_samples", "leaves", "point_samples", "certified_max_error"):
        assert results[1].stats[key] == results[3].stats[key], key


def test_many_views_of_few_boxes_are_built_on_the_workers_too(tmp_path):
    """A diffuse plane refines in a few boxes; its 4 × 4 views of 512² are worth sharing."""
    def diffuse(nt):
        node = nt.nodes.new("ShaderNodeBsdfDiffuse")
        node.inputs["Color"].default_value = (0.8, 0.6, 0.4, 1.0)
        return node

    _, obj, _, _ = scenes.light_field_scene(diffuse, 4, 0.05)
    texture = {}
    for jobs in (1, 2):
        job = LightFieldJob(LightFieldRequest(
            object_name=obj.name, out_dir=str(tmp_path / f"jobs{jobs}"), grid=(4, 4),
            baseline=0.05, resolution=512, tolerance=1e-3, views=False, jobs=jobs))
        outcome = job.run()
        assert outcome.error is None and outcome.stats["area_samples"] < 2000
        assert len(job.worker_pids) == jobs - 1 and gone(job.worker_pids)
        texture[jobs] = Path(outcome.stats["files"]["texture"]).read_bytes()
    assert texture[1] == texture[2]


def test_shared_chunks_are_the_chunks_of_one_process(patch_plane):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sampler = light_field_sampler(patch_plane, num_x=GRID, num_y=GRID, baseline=0.05)
    copy = LightFieldSampler.from_worker_parts(pickle.loads(pickle.dumps(
        sampler.worker_parts())))  # what a worker rebuilds
    rng = np.random.default_rng(7)
    n = 2500
    lo = np.concatenate([rng.random((n, 2)) * 0.9, rng.random((n, 2)) * (GRID - 1)], axis=1)
    hi = np.minimum(lo + np.concatenate([rng.random((n, 2)) * 0.2, rng.random((n, 2)) * 2],
                                        axis=1), [1.0, 1.0, GRID - 1, GRID - 1])
    alone = sampler.evaluate_pairs(lo, hi)
    before = sampler.area_samples
    calls = []

    def call(chunks):
        calls.append(len(chunks))
        return [copy.evaluate_chunk(*c) for c in chunks]

    shared = shared_pairs(sampler, call, lo, hi)
    assert calls and calls[0] >= 2
    assert sampler.area_samples - before == len(alone.region) > n
    for field in ("region", "tri", "box_lo", "box_hi", "c", "coef", "lo", "hi", "rem"):
        assert np.array_equal(getattr(alone, field), getattr(shared, field),
                              equal_nan=True), field


@pytest.mark.parametrize("stage", ["refining", "building views"])
def test_a_cancel_ends_the_workers_within_a_second(patch_plane, tmp_path, stage):
    job = _job(patch_plane, tmp_path / "out", jobs=2)
    deadline = time.monotonic() + 60
    while job._pool is None or not job.message.startswith(stage):  # the workers help
        assert not job.step(0.0) and time.monotonic() < deadline
    pids = list(job.worker_pids)
    assert len(pids) == 1 and not gone(pids)
    start = time.monotonic()
    job.cancel()
    assert time.monotonic() - start < 1.0
    assert gone(pids)
    assert not (tmp_path / "out").exists() and list(tmp_path.iterdir()) == []
