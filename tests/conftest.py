"""Shared fixtures, and collection without bpy.

A test file that needs bpy says so with a module-level ``pytestmark`` holding
``pytest.mark.bpy``. Where bpy cannot be imported, such a file is left uncollected only when
the run deselects it (``-m "not bpy"``); any other run collects it and fails on the import,
so a missing or broken bpy never turns into skipped tests.
"""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest
from _pytest.mark.expression import Expression

from affine_bake.shader_nodes.errors import UnsupportedVersionError

BPY_IMPORTABLE = importlib.util.find_spec("bpy") is not None


def module_marks(path: Path) -> set[str]:
    """The marker names in a test file's module-level ``pytestmark`` (read, not imported)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    names: set[str] = set()
    for stmt in tree.body:
        if isinstance(stmt, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == "pytestmark" for t in stmt.targets):
            for node in ast.walk(stmt.value):
                if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute)
                        and node.value.attr == "mark"):
                    names.add(node.attr)
    return names


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Skip collecting a bpy file only where bpy cannot import and the run deselects it."""
    if BPY_IMPORTABLE or collection_path.suffix != ".py" or \
            not collection_path.name.startswith("test_"):
        return None
    marks = module_marks(collection_path)
    expr = config.getoption("markexpr")
    if "bpy" in marks and expr and \
            not Expression.compile(expr).evaluate(lambda name, **_: name in marks):
        return True
    return None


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
    from affine_bake.tests.support import oracle

    oracle.reset_scene()
    yield
