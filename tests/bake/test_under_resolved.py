"""The bake says when the texture is coarser than the shader's detail (bake/texels.py
`under_resolved`, the job's resolution warning): how much of the area, what certifying
those texels' means cost, and the size that shows the detail. No Blender needed."""

from __future__ import annotations

import pytest

from affine_bake.bake import bake_texture
from affine_bake.bake.synthetic import FunctionSampler


def _fine(ar, u, v):
    return [0.5 + 0.4 * ar.sin(u * 90.0) * ar.cos(v * 70.0)]


def _smooth(ar, u, v):
    return [0.5 + 0.4 * ar.sin(u * 3.0) * ar.cos(v * 2.0)]


def _step(ar, u, v):
    return [ar.select(ar.gt(u + 0.3 * v, 0.37), 0.9, 0.1)]


def _bake(fn, res):
    return bake_texture(FunctionSampler(fn, 1), res, tolerance=1 / 64, margin=0, jobs=1)


def test_detail_finer_than_a_texel_is_named_with_its_cost():
    r = _bake(_fine, 16)
    u = r.stats["under_resolved"]
    assert u["area_share"] > 0.9
    assert u["leaves_per_texel"] >= 16  # 1/16 texel or less each
    assert u["needs"] >= 128
    text = [w for w in r.stats["warnings"] if "under-resolves" in w]
    assert len(text) == 1
    assert "16×16 under-resolves the shader on" in text[0]
    assert f"At {u['needs']}²" in text[0]


@pytest.mark.parametrize("fn,res", [(_smooth, 32), (_step, 32), (_fine, 512)])
def test_resolved_shaders_and_jumps_are_not_called_under_resolved(fn, res):
    """A smooth shader at a size that shows it, a jump (its slivers are an edge, not
    detail) and the fine shader at a size that shows it: no such warning."""
    r = _bake(fn, res)
    assert r.stats["under_resolved"]["area_share"] <= 0.01
    assert not any("under-resolves" in w for w in r.stats["warnings"])
