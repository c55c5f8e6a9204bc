"""LINEAR leaves: a box whose rest beside its exact linear part is within the tolerance
certifies every texel it covers, each from the linear part over its footprint. Checked
against texel means known in closed form (sin(a u) cos(b v), whose box means integrate
exactly), at power-of-two and other sizes, against the same bake without them."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.bake import bake_texture
from affine_bake.bake.refine import LINEAR
from affine_bake.shader_nodes import ir
from affine_bake.shader_nodes.sampler import Sampler
from affine_bake.shader_nodes.values import TARGET
from affine_bake.tests.support.stability_util import plane_mesh

A, B = 5.0, 3.0  # radians across the UV square


def _math(g: ir.Graph, name: str, op: str, a, b=0.0) -> ir.Link:
    g.add(ir.Node(name, "ShaderNodeMath", props={"operation": op, "use_clamp": False},
                  inputs={"Value": a, "Value_001": b, "Value_002": 0.0},
                  input_types=dict.fromkeys(("Value", "Value_001", "Value_002"), "VALUE"),
                  output_types={"Value": "VALUE"}))
    return ir.Link(name, "Value")


def _wave_sampler() -> Sampler:
    """sin(A u) cos(B v) + 0.5 as an emission value."""
    g = ir.Graph(material="linear")
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    g.add(ir.Node("XYZ", "ShaderNodeSeparateXYZ", inputs={"Vector": ir.Link("UV", "UV")},
                  input_types={"Vector": "VECTOR"},
                  output_types={"X": "VALUE", "Y": "VALUE", "Z": "VALUE"}))
    s = _math(g, "S", "SINE", _math(g, "Au", "MULTIPLY", ir.Link("XYZ", "X"), A))
    c = _math(g, "C", "COSINE", _math(g, "Bv", "MULTIPLY", ir.Link("XYZ", "Y"), B))
    out = _math(g, "Out", "ADD", _math(g, "SC", "MULTIPLY", s, c), 0.5)
    g.add(ir.Node("T", TARGET, inputs={"Value": out}, input_types={"Value": "VALUE"},
                  output_types={"Value": "VALUE"}))
    g.target = ir.Link("T", "Value")
    return Sampler.from_parts(g, plane_mesh())


def _exact_means(width: int, height: int) -> np.ndarray:
    """(H, W) exact texel means of sin(A u) cos(B v) + 0.5 (row 0 at v = 0)."""
    u = np.arange(width + 1) / width
    v = np.arange(height + 1) / height
    su = -(np.cos(A * u[1:]) - np.cos(A * u[:-1])) / A * width
    cv = (np.sin(B * v[1:]) - np.sin(B * v[:-1])) / B * height
    return cv[:, None] * su[None, :] + 0.5


@pytest.mark.parametrize("size", [(64, 64), (48, 40)])
def test_linear_leaves_certify_exact_texel_means(size):
    sampler = _wave_sampler()
    tol = 1 / 256
    result = bake_texture(sampler, size, tolerance=tol, margin=0)
    exact = _exact_means(*size)
    lo, hi = result.lo[..., 0], result.hi[..., 0]
    assert np.all(lo <= exact) and np.all(exact <= hi)
    assert np.all(result.error <= tol * (1 + 1e-9))
    leaves = result.leaves
    linear = (leaves.flags & LINEAR) != 0
    texel = 1.0 / np.asarray(size, dtype=float)
    spans = np.any(leaves.box_hi - leaves.box_lo > texel, axis=1)
    assert (linear & spans).sum() > 10  # boxes that certified several texels at once
    assert np.all(result.value[..., 0] >= lo) and np.all(result.value[..., 0] <= hi)


def test_linear_leaves_need_fewer_regions_for_the_same_certificate():
    sampler = _wave_sampler()
    on = bake_texture(sampler, 128, tolerance=1 / 256, margin=0)
    off = bake_texture(sampler, 128, tolerance=1 / 256, margin=0, linear=False)
    assert on.stats["area_samples"] < 0.5 * off.stats["area_samples"]
    exact = _exact_means(128, 128)
    for r in (on, off):
        assert np.all(r.lo[..., 0] <= exact) and np.all(exact <= r.hi[..., 0])
        assert np.nanmax(r.error) <= 1 / 256 * (1 + 1e-9)
    assert np.abs(on.value - off.value).max() < 2 / 256
