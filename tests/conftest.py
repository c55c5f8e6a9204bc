"""Shared fixtures: a fresh, empty Blender scene per test that asks for one."""

from __future__ import annotations

import pytest

from affine_bake.shader_nodes.errors import UnsupportedVersionError
from affine_bake.tests.support import oracle


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A test whose material the running Blender refuses for a version difference (e.g.
    Voronoi on 4.x, docs/versions.md) is reported as skipped, with the refusal as the
    reason; the refusals themselves are asserted by their own tests."""
    outcome = yield
    rep = outcome.get_result()
    if call.excinfo is not None and call.excinfo.errisinstance(UnsupportedVersionError):
        rep.outcome = "skipped"
        _, line, _ = item.location
        rep.longrepr = (str(item.path), line, f"refused on this Blender: {call.excinfo.value}")


@pytest.fixture
def scene():
    """An empty factory scene (oracle.reset_scene) before the test."""
    oracle.reset_scene()
    yield
