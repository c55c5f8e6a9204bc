"""Baked textures against a dense Cycles reference of texel means.

The reference is Cycles' 1-spp bake at K× the resolution averaged over K×K blocks (a
multi-sample Cycles bake is not a texel mean); its own error is estimated against 2K.
"""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake import api
from affine_bake.bake import bake_texture, read_exr
from affine_bake.shader_nodes.contract import Capabilities
from affine_bake.tests.support import oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
K = 8
TOL = 1.0 / 64


def _reference(obj, k: int) -> np.ndarray:
    dense = oracle.bake_emit(obj, resolution=RES * k).astype(np.float64)
    return dense.reshape(RES, k, RES, k, 3).mean(axis=(1, 3))


def _smooth_plane():
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material("Smooth")
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    sine = nt.nodes.new("ShaderNodeMath")
    sine.operation = "SINE"
    scale = nt.nodes.new("ShaderNodeMath")
    scale.operation = "MULTIPLY"
    scale.inputs[1].default_value = 5.0
    mix = nt.nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    mix.inputs["A"].default_value = (0.1, 0.2, 0.8, 1.0)
    mix.inputs["B"].default_value = (0.9, 0.6, 0.1, 1.0)
    remap = nt.nodes.new("ShaderNodeMapRange")
    remap.inputs["From Min"].default_value = -1.0
    nt.links.new(coords.outputs["UV"], sep.inputs["Vector"])
    nt.links.new(sep.outputs["X"], scale.inputs[0])
    nt.links.new(scale.outputs["Value"], sine.inputs[0])
    nt.links.new(sine.outputs["Value"], remap.inputs["Value"])
    nt.links.new(remap.outputs["Result"], mix.inputs["Factor"])
    nt.links.new(mix.outputs["Result"], colour)
    obj.data.materials.append(mat)
    return obj


def _checker_plane():
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material("Edges")
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord")
    checker = nt.nodes.new("ShaderNodeTexChecker")
    checker.inputs["Scale"].default_value = 1.7
    nt.links.new(coords.outputs["UV"], checker.inputs["Vector"])
    nt.links.new(checker.outputs["Color"], colour)
    obj.data.materials.append(mat)
    return obj


def test_smooth_material_within_tolerance_of_dense_reference_everywhere(scene, tmp_path):
    obj = _smooth_plane()
    ref = _reference(obj, K)
    ref_error = np.abs(ref - _reference(obj, 2 * K)).max()
    assert ref_error < TOL / 10
    result = bake_texture(api.Sampler(obj), resolution=RES, tolerance=TOL, margin=0,
                          out_dir=tmp_path)
    assert result.stats["certified_max_error"] <= TOL
    assert result.stats["pixels_over_tolerance"] == 0
    covered = result.coverage > 0.999
    assert covered.all()
    err = np.abs(result.value - ref)[covered]
    assert err.max() <= TOL + ref_error
    # the certified bounds contain the reference means
    assert np.all(result.lo[covered] <= ref[covered] + ref_error)
    assert np.all(result.hi[covered] >= ref[covered] - ref_error)


def test_material_with_edges_within_tolerance_for_99_percent(scene, tmp_path):
    obj = _checker_plane()
    k = 32  # a straight edge through a texel: K×K point means are off by <= jump / (2K)
    ref = _reference(obj, k)
    ref_error = 0.6 / (2 * k)
    # refine edge texels to 1/64 texel so their certified means are tight too
    result = bake_texture(api.Sampler(obj), resolution=RES, tolerance=TOL, margin=0,
                          subtexel_levels=6)
    err = np.abs(result.value - ref).max(axis=-1)
    assert np.mean(err <= TOL + ref_error) >= 0.99
    over = int((result.error > TOL).sum())
    assert result.stats["pixels_over_tolerance"] == over


@pytest.mark.parametrize("method", ["aa", "raa", "ia"])
def test_exr_reads_back_identical_to_the_result(scene, tmp_path, method):
    obj = _smooth_plane()
    result = bake_texture(api.Sampler(obj), resolution=16, tolerance=TOL, method=method,
                          out_dir=tmp_path, margin=0)
    planes = read_exr(result.files["texture"])
    stored = np.stack([planes[c] for c in "RGB"], axis=-1)
    np.testing.assert_array_equal(stored, result.value.astype(np.float32))
    np.testing.assert_array_equal(planes["A"], result.coverage.astype(np.float32))


class _PointwiseBounds:
    """The same sampler without mean bounds: the refinement must then certify texel
    means with pointwise bounds only (the comparison for the mean bound)."""

    capabilities = Capabilities(axis_weights=True, tape=True)

    def __init__(self, sampler):
        self._s = sampler
        self.channels, self.points = sampler.channels, sampler.points
        self.on_faces = sampler.on_faces
        self.uv_island_bboxes, self.is_colour = sampler.uv_island_bboxes, sampler.is_colour
        self.name, self.target = sampler.name, sampler.target
        self.set_texel_size, self.bake_warnings = sampler.set_texel_size, sampler.bake_warnings

    def bounds(self, uv_lo, uv_hi, method="aa", *, with_axis_weights=False, with_mean=False,
               with_tape=False, parent_tape=None):
        return self._s.bounds(uv_lo, uv_hi, method, with_axis_weights=with_axis_weights,
                              with_tape=with_tape, parent_tape=parent_tape)


def test_texels_certified_by_the_mean_bound_contain_the_reference(scene):
    """A steep smooth shader: sub-texel leaves converge on the bound of their mean (flag
    MEAN) long before their pointwise bound would; the texel bounds still hold the dense
    reference mean, and the pointwise-only bake cannot certify it at the same depth."""
    obj = _smooth_plane()
    scale = obj.active_material.node_tree.nodes["Math.001"]
    scale.inputs[1].default_value = 40.0
    tol = 1.0 / 256
    ref = _reference(obj, K)
    ref_error = np.abs(ref - _reference(obj, 2 * K)).max()
    assert ref_error < tol / 4
    s = api.Sampler(obj)
    mean = bake_texture(s, resolution=RES, tolerance=tol, margin=0)
    pointwise = bake_texture(_PointwiseBounds(s), resolution=RES, tolerance=tol, margin=0)
    assert mean.stats["pixels_over_tolerance"] == 0 < pointwise.stats["pixels_over_tolerance"]
    assert mean.stats["area_samples"] < pointwise.stats["area_samples"]
    assert np.all(mean.lo <= ref + ref_error) and np.all(mean.hi >= ref - ref_error)
    assert np.abs(mean.value - ref).max() <= tol + ref_error
