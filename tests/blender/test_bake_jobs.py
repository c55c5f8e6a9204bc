"""Texture bakes on worker processes (bake.pool): the same bytes as one process, no bpy in
the workers, and no worker left after a cancel or a worker's error."""

from __future__ import annotations

import time

import numpy as np
import pytest

from affine_bake import api
from affine_bake.bake import BakeJob, bake_texture, outputs, tiles
from affine_bake.bake.pool import WorkerPool
from affine_bake.bake.refine import grid_roots
from affine_bake.jobs.texture import TextureBakeJob
from affine_bake.tests.support import oracle, scenes
from affine_bake.tests.support.failing import FAILURE_TEXT, FailingSampler
from affine_bake.tests.support.processes import gone
from affine_bake.tests.support.scenes import texture_request

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]


def noise_plane(scale: float = 4.0, detail: float = 2.0):
    """A plane whose emission is Noise Texture colour over UV (costly to certify)."""
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material("Noisy")
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = scale
    noise.inputs["Detail"].default_value = detail
    nt.links.new(coords.outputs["UV"], noise.inputs["Vector"])
    nt.links.new(noise.outputs["Color"], colour)
    obj.data.materials.append(mat)
    return obj


@pytest.mark.parametrize("resolution", [32, "auto"])
def test_two_workers_bake_the_same_bytes_as_one_process(scene, tmp_path, resolution):
    obj = noise_plane()
    files, outcomes = {}, {}
    for jobs in (1, 2):
        out = tmp_path / f"jobs{jobs}"
        job = TextureBakeJob(texture_request(obj, out, jobs=jobs, resolution=resolution,
                                             tolerance=1 / 32, margin=2))
        outcomes[jobs] = job.run()
        assert outcomes[jobs].error is None
        files[jobs] = outcomes[jobs].stats["files"]
    assert outcomes[2].stats["workers"]["tiled"] and not outcomes[1].stats["workers"]["tiled"]
    for key in ("area_samples", "leaves", "resolution", "certified_max_error"):
        assert outcomes[1].stats[key] == outcomes[2].stats[key]
    for key in ("texture", "bounds", "png", "error_plot"):
        one, two = (open(files[j][key], "rb").read() for j in (1, 2))
        assert one == two, key
    for key in ("texture", "bounds"):
        a, b = outputs.read_exr(files[1][key]), outputs.read_exr(files[2][key])
        assert a.keys() == b.keys()
        for plane in a:
            assert np.array_equal(a[plane], b[plane], equal_nan=True)


def test_a_bake_that_spends_its_budget_on_workers_has_the_bytes_of_one_process(
        scene, tmp_path):
    """The budget is shared level by level by all roots, so once the tiles' evaluations
    pass it the bake refines in one Refiner, its chunks evaluated on the workers."""
    obj = noise_plane()
    files, outcomes = {}, {}
    for jobs in (1, 2):
        job = TextureBakeJob(texture_request(obj, tmp_path / f"jobs{jobs}", jobs=jobs,
                                             resolution=64, tolerance=1 / 256, margin=2,
                                             max_regions=20_000))
        outcomes[jobs] = job.run()
        assert outcomes[jobs].error is None
        files[jobs] = outcomes[jobs].stats["files"]
    one, two = (outcomes[j].stats for j in (1, 2))
    assert one["area_samples"] == two["area_samples"] == 20_000  # the budget binds
    assert one["pixels_over_tolerance"] == two["pixels_over_tolerance"] > 0
    assert one["workers"]["pooled_rows"] == 0
    assert two["workers"]["pooled_rows"] > 10_000  # most rows were evaluated on workers
    for key in ("texture", "bounds", "png", "error_plot"):
        assert open(files[1][key], "rb").read() == open(files[2][key], "rb").read(), key


def test_workers_never_load_bpy_and_end_when_closed(scene):
    obj = noise_plane()
    sampler = api.Sampler(obj, "emit")
    sampler.set_texel_size((1 / 16, 1 / 16))
    kw = dict(tolerance=1 / 32, method="aa", max_level=5, start_level=3,
              texel_scale=(16.0, 16.0), max_regions=10**6)
    work = tiles.split(grid_roots(sampler, 3, 5), 4, kw)
    pool = WorkerPool(sampler.worker_parts(), 2)
    try:
        run = pool.run(work)
        while True:
            try:
                next(run)
            except StopIteration as done:
                results = done.value
                break
    finally:
        pool.close()
    assert gone(pool.pids)
    assert len(results) == 4 and not any(r.bpy_loaded for r in results)
    assert not pool.bpy_loaded and pool.peak_rss > 0
    leaves, stats = tiles.merge(results)
    assert stats.area_samples > 4 and len(leaves) > 4


def test_cancel_mid_bake_ends_every_worker_within_a_second(scene, tmp_path):
    obj = noise_plane(scale=12.0, detail=6.0)
    job = TextureBakeJob(texture_request(obj, tmp_path, jobs=2, resolution=64,
                                         tolerance=1 / 256))
    deadline = time.monotonic() + 60
    while "workers" not in job.message:  # tiles are being refined
        assert not job.step(0.05) and time.monotonic() < deadline
    for _ in range(5):
        job.step(0.05)
    pids = list(job._job.worker_pids)
    assert len(pids) == 2 and not gone(pids)
    start = time.monotonic()
    job.cancel()
    assert time.monotonic() - start < 1.0
    assert gone(pids)
    assert not list(tmp_path.iterdir())


def test_a_failing_worker_gives_one_error_and_leaves_no_process(scene):
    obj = noise_plane()
    base = api.Sampler(obj, "emit")
    sampler = FailingSampler(base.graph, base.data, "emit")
    job = BakeJob(sampler, resolution=32, tolerance=1 / 32, jobs=2)
    with pytest.raises(RuntimeError, match=FAILURE_TEXT) as failure:
        job.run()
    assert "bake worker" in str(failure.value.__cause__)
    assert FAILURE_TEXT in str(failure.value.__cause__)  # the worker's traceback
    assert len(job.worker_pids) == 2 and gone(job.worker_pids)
    with pytest.raises(RuntimeError, match=FAILURE_TEXT):  # as in one process
        bake_texture(sampler, 32, tolerance=1 / 32, jobs=1)


def test_a_pbr_set_and_its_udim_tiles_share_one_pool_with_the_bytes_of_one_process(
        scene, tmp_path):
    obj, mat = scenes.udim_plane(tiles=(1001, 1002))
    nt = mat.node_tree
    emission = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeEmission")
    noise = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeTexNoise")
    noise.inputs["Detail"].default_value = 4.0  # enough work for tiles on the workers
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(emission.inputs["Color"].links[0].from_socket, bsdf.inputs["Base Color"])
    nt.links.new(noise.outputs["Fac"], bsdf.inputs["Roughness"])
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    stats = {}
    for jobs in (1, 2):
        job = TextureBakeJob(texture_request(obj, tmp_path / f"j{jobs}", target="pbr",
                                             jobs=jobs, tolerance=1 / 128, margin=0))
        outcome = job.run()
        assert outcome.error is None, outcome.error
        stats[jobs] = outcome.stats
        if jobs == 2:  # four bakes (2 maps x 2 tiles) on one pool of two workers
            assert len(job.workers.pids) == 2 and gone(job.workers.pids)
            assert all(t["workers"]["tiled"] for m in stats[2]["maps"].values()
                       for t in m["udim"].values())
    for stem in ("base_color", "roughness"):
        for tile in ("1001", "1002"):
            one, two = (stats[j]["maps"][stem]["udim"][tile]["files"]["texture"] for j in (1, 2))
            assert open(one, "rb").read() == open(two, "rb").read(), (stem, tile)
