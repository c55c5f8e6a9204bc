"""Tiles on a Dask distributed cluster: a LocalCluster on 127.0.0.1 with two worker
processes bakes the same bytes as one process; a missing scheduler or package is one
clear message."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import pytest

from affine_bake.bake import bake_texture
from affine_bake.bake.cluster import ClusterError
from affine_bake.tests.bake.test_linear_leaves import _wave_sampler

distributed = pytest.importorskip("distributed")

PACKAGE_PARENT = str(Path(__file__).resolve().parents[3])  # where `affine_bake` imports


@pytest.fixture(scope="module")
def cluster():
    """Two single-threaded worker processes that can import this package."""
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [PACKAGE_PARENT, *filter(None, [os.environ.get("PYTHONPATH")])])
    with distributed.LocalCluster(host="127.0.0.1", n_workers=2, threads_per_worker=1,
                                  processes=True, dashboard_address=None) as lc:
        yield lc.scheduler_address


def test_cluster_bakes_the_same_bytes_as_one_process(cluster):
    sampler = _wave_sampler()
    one = bake_texture(sampler, 64, tolerance=1 / 512, margin=0)
    far = bake_texture(sampler, 64, tolerance=1 / 512, margin=0, scheduler=cluster)
    assert far.stats["workers"]["tiled"] and far.stats["workers"]["scheduler"] == cluster
    for name in ("value", "lo", "hi", "error"):
        assert np.array_equal(getattr(one, name), getattr(far, name), equal_nan=True), name
    assert one.stats["area_samples"] == far.stats["area_samples"]
    assert one.stats["leaves"] == far.stats["leaves"]


def test_no_scheduler_at_the_address_is_one_clear_message():
    with pytest.raises(ClusterError, match="no Dask scheduler answers at 'tcp://127.0.0.1:9"):
        bake_texture(_wave_sampler(), 16, margin=0, scheduler="tcp://127.0.0.1:9")


def test_missing_distributed_is_one_clear_message(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if absent
    with pytest.raises(ClusterError, match="pip install distributed"):
        bake_texture(_wave_sampler(), 16, margin=0, scheduler="tcp://127.0.0.1:8786")


def test_an_error_on_a_cluster_worker_ends_the_bake_with_it(cluster):
    """A sampler that raises over u >= 0.5 (tests/support/failing.py): the worker's
    exception reaches the baking process, as it does in one process."""
    from affine_bake.tests.support.failing import FAILURE_TEXT, FailingSampler

    base = _wave_sampler()
    sampler = FailingSampler(base.graph, base.data, "emit")
    with pytest.raises(RuntimeError, match=FAILURE_TEXT):
        bake_texture(sampler, 32, tolerance=1 / 32, margin=0, scheduler=cluster)
    with pytest.raises(RuntimeError, match=FAILURE_TEXT):
        bake_texture(sampler, 32, tolerance=1 / 32, margin=0)
