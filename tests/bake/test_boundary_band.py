"""Jumps on texel edges: a lattice whose holes start and end on texel boundaries (a
UV-aligned pattern at a power-of-two scale) has every texel's mean exact, and the bake
certifies each one at the texel level from the mean over the texel less a thin boundary
band, instead of refining the edges down to the maximum depth."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.bake import bake_texture
from affine_bake.bake.refine import LIMIT
from affine_bake.shader_nodes import ir
from affine_bake.shader_nodes.sampler import Sampler
from affine_bake.shader_nodes.values import TARGET
from affine_bake.tests.support.stability_util import plane_mesh

PERIOD = 8  # holes per UV unit: edges at multiples of 1/16


def _math(g: ir.Graph, name: str, op: str, a, b=0.0) -> ir.Link:
    g.add(ir.Node(name, "ShaderNodeMath", props={"operation": op, "use_clamp": False},
                  inputs={"Value": a, "Value_001": b, "Value_002": 0.0},
                  input_types=dict.fromkeys(("Value", "Value_001", "Value_002"), "VALUE"),
                  output_types={"Value": "VALUE"}))
    return ir.Link(name, "Value")


def _lattice(offset: float = 0.0) -> Sampler:
    """A hole (value 1) where fract(PERIOD u + offset) and fract(PERIOD v + offset) both
    exceed 0.5, else 0.25."""
    g = ir.Graph(material="lattice")
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    g.add(ir.Node("XYZ", "ShaderNodeSeparateXYZ", inputs={"Vector": ir.Link("UV", "UV")},
                  input_types={"Vector": "VECTOR"},
                  output_types={"X": "VALUE", "Y": "VALUE", "Z": "VALUE"}))
    holes = []
    for axis in ("X", "Y"):
        scaled = _math(g, f"{axis}s", "MULTIPLY_ADD", ir.Link("XYZ", axis), PERIOD)
        g.nodes[f"{axis}s"].inputs["Value_002"] = offset
        f = _math(g, f"{axis}f", "FRACT", scaled)
        holes.append(_math(g, f"{axis}h", "GREATER_THAN", f, 0.5))
    hole = _math(g, "hole", "MULTIPLY", *holes)
    out = _math(g, "out", "MULTIPLY_ADD", hole, 0.75)
    g.nodes["out"].inputs["Value_002"] = 0.25
    g.add(ir.Node("T", TARGET, inputs={"Value": out}, input_types={"Value": "VALUE"},
                  output_types={"Value": "VALUE"}))
    g.target = ir.Link("T", "Value")
    return Sampler.from_parts(g, plane_mesh())


def _exact(res: int) -> np.ndarray:
    """(res, res) texel means: each texel lies in one cell (edges on texel boundaries)."""
    c = (np.arange(res) + 0.5) / res
    hole = (np.mod(PERIOD * c, 1.0) > 0.5).astype(float)
    return 0.25 + 0.75 * hole[:, None] * hole[None, :]


@pytest.mark.parametrize("res", [64, 128])
def test_aligned_lattice_is_certified_at_the_texel_level(res):
    tol = 1 / 256
    result = bake_texture(_lattice(), res, tolerance=tol, margin=0)
    exact = _exact(res)
    assert np.all(result.lo[..., 0] <= exact) and np.all(exact <= result.hi[..., 0])
    assert np.nanmax(result.error) <= tol
    assert result.stats["pixels_over_tolerance"] == 0
    assert not (result.leaves.flags & LIMIT).any()  # nothing chased to the maximum depth
    assert result.stats["area_samples"] < 3 * res * res
    assert np.abs(result.value[..., 0] - exact).max() <= tol


def test_a_jump_inside_the_texels_is_not_hidden_by_the_band():
    """The same lattice shifted by a quarter texel: its edges cross texels, whose means
    are not constant; the band does not certify them, the refinement still bounds them."""
    res = 64
    shift = 0.25 / res * PERIOD
    result = bake_texture(_lattice(shift), res, tolerance=1 / 256, margin=0)
    c = (np.arange(res * 64) + 0.5) / (res * 64)
    hole = (np.mod(PERIOD * c + shift, 1.0) > 0.5).astype(float)
    fine = 0.25 + 0.75 * hole[:, None] * hole[None, :]
    exact = fine.reshape(res, 64, res, 64).mean(axis=(1, 3))  # exact: edges on the grid
    assert np.all(result.lo[..., 0] <= exact + 1e-12)
    assert np.all(exact <= result.hi[..., 0] + 1e-12)
    assert (result.leaves.flags & LIMIT).any()
