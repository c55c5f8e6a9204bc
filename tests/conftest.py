"""Shared fixtures: a fresh, empty Blender scene per test that asks for one."""

from __future__ import annotations

import pytest

from affine_bake.tests.support import oracle


@pytest.fixture
def scene():
    """An empty factory scene (oracle.reset_scene) before the test."""
    oracle.reset_scene()
    yield
