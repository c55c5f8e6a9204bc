"""Rows where Cycles computes NaN at some node: a range cannot carry a NaN through later
nodes (0 × an unbounded range is 0 for reals, NaN in Cycles, which its film bakes as 0),
so the target's bound there is unbounded, and the tape decides nothing over such a box."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.shader_nodes import ir
from affine_bake.shader_nodes.sampler import Sampler
from affine_bake.shader_nodes.values import TARGET
from affine_bake.tests.support.stability_util import plane_mesh


def _gabor_times_zero(orientation: list[float]) -> ir.Graph:
    """UV -> Gabor 3D (Orientation 3D as given) -> Value × 0 + 5 -> the target."""
    g = ir.Graph(material="non-finite")
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    g.add(ir.Node("Gabor", "ShaderNodeTexGabor", props={"gabor_type": "3D"},
                  inputs={"Vector": ir.Link("UV", "UV"), "Scale": 5.0, "Frequency": 2.0,
                          "Anisotropy": 1.0, "Orientation 2D": 0.0,
                          "Orientation 3D": orientation},
                  input_types={"Vector": "VECTOR", "Scale": "VALUE", "Frequency": "VALUE",
                               "Anisotropy": "VALUE", "Orientation 2D": "VALUE",
                               "Orientation 3D": "VECTOR"},
                  output_types={"Value": "VALUE", "Phase": "VALUE", "Intensity": "VALUE"}))
    math_types = {"Value": "VALUE", "Value_001": "VALUE", "Value_002": "VALUE"}
    g.add(ir.Node("Zero", "ShaderNodeMath", props={"operation": "MULTIPLY", "use_clamp": False},
                  inputs={"Value": ir.Link("Gabor", "Value"), "Value_001": 0.0,
                          "Value_002": 0.0},
                  input_types=math_types, output_types={"Value": "VALUE"}))
    g.add(ir.Node("Five", "ShaderNodeMath", props={"operation": "ADD", "use_clamp": False},
                  inputs={"Value": ir.Link("Zero", "Value"), "Value_001": 5.0,
                          "Value_002": 0.0},
                  input_types=math_types, output_types={"Value": "VALUE"}))
    g.add(ir.Node("T", TARGET, inputs={"Value": ir.Link("Five", "Value")},
                  input_types={"Value": "VALUE"}, output_types={"Value": "VALUE"}))
    g.target = ir.Link("T", "Value")
    return g


def _boxes(k: int = 4):
    edges = np.linspace(0.0, 1.0, k + 1)
    lo = np.stack(np.meshgrid(edges[:-1], edges[:-1], indexing="ij"), -1).reshape(-1, 2)
    return lo, lo + 1.0 / k


@pytest.mark.parametrize("method", ["aa", "raa", "ia"])
def test_nan_times_zero_is_unbounded_and_holds_the_baked_value(method):
    sampler = Sampler.from_parts(_gabor_times_zero([0.0, 0.0, 0.0]), plane_mesh())
    lo, hi = _boxes()
    points = sampler.points((lo + hi) / 2)
    assert np.all(points == 0.0)  # NaN × 0 + 5 is NaN, baked as 0
    bounds = sampler.bounds(lo, hi, method=method, with_tape=True)
    assert np.all(bounds.lo <= 0.0) and np.all(bounds.hi >= 0.0)
    assert np.all(np.isinf(bounds.lo)) and np.all(np.isinf(bounds.hi))
    # the sub-boxes of such a box run the whole program again (nothing was folded)
    child = sampler.bounds(lo, lo + 0.5 / 4, method=method, parent_tape=bounds.tape)
    assert np.all(child.lo <= 0.0) and np.all(child.hi >= 0.0)


@pytest.mark.parametrize("method", ["aa", "ia"])
def test_a_finite_direction_keeps_the_exact_bound(method):
    sampler = Sampler.from_parts(_gabor_times_zero([0.3, -0.5, 0.8]), plane_mesh())
    lo, hi = _boxes()
    assert np.all(sampler.points((lo + hi) / 2) == 5.0)
    bounds = sampler.bounds(lo, hi, method=method)
    assert np.all(bounds.lo <= 5.0) and np.all(bounds.hi >= 5.0)
    assert np.all(bounds.hi - bounds.lo < 1e-4)
