"""Bake core with Blender: real api.Sampler bakes, files loaded by bpy, image datablocks."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.bake import bake_texture
from affine_bake.bake.texels import COVERED_MIN
from affine_bake.tests.support import oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]


def uv_material():
    """Emission colour = the UV coordinates (a smooth, exactly affine shader)."""
    mat, colour = oracle.emission_material("BakeUV")
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["UV"], colour)
    return mat


@pytest.fixture(scope="module")
def plane_bake(tmp_path_factory):
    oracle.reset_scene()
    obj = oracle.add_plane()
    obj.data.materials.append(uv_material())
    out = tmp_path_factory.mktemp("blender_bake")
    r = bake_texture(api.Sampler(obj), resolution=32, margin=2, out_dir=out)
    return obj, r


def test_real_sampler_certified_and_contains_cycles(plane_bake):
    obj, r = plane_bake
    assert r.stats["certified_max_error"] <= r.stats["tolerance"]
    assert r.stats["files"]["texture"].endswith("OraclePlane_BakeUV.exr")
    # the shader is affine, so a texel's mean is its value at the texel centre: the bound
    # (certified by the mean, texel-sized leaves) must hold it
    centre = (np.arange(32) + 0.5) / 32
    mean = np.stack(np.broadcast_arrays(centre[None, :], centre[:, None], 0.0), axis=-1)
    assert (mean >= r.lo).all() and (mean <= r.hi).all()
    # Cycles samples one point per texel, near its centre: within the tolerance
    cycles = oracle.bake_emit(obj, resolution=32).astype(np.float64)
    assert np.abs(cycles - r.value).max() <= r.stats["tolerance"]


def test_bpy_loads_exr_and_png(plane_bake):
    _, r = plane_bake
    img = bpy.data.images.load(r.files["texture"])
    px = np.empty(len(img.pixels), np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(32, 32, 4)
    assert img.type == "IMAGE" and img.is_float
    assert np.array_equal(px[..., :3], r.value.astype(np.float32))
    assert np.array_equal(px[..., 3], r.coverage.astype(np.float32))
    png = bpy.data.images.load(r.files["png"])
    png.colorspace_settings.name = "Non-Color"  # raw encoded values
    q = np.empty(len(png.pixels), np.float32)
    png.pixels.foreach_get(q)
    from affine_bake.bake import pngio

    expect = pngio.quantize(pngio.srgb_encode(r.value), 8) / 255.0
    assert np.abs(q.reshape(32, 32, 4)[..., :3] - expect).max() < 1e-6


def test_create_image_datablock(plane_bake):
    from affine_bake.blender.images import create_image

    _, r = plane_bake
    img = create_image(r, "baked")
    px = np.empty(len(img.pixels), np.float32)
    img.pixels.foreach_get(px)
    assert tuple(img.size) == (32, 32) and img.colorspace_settings.name == "Linear Rec.709"
    assert np.array_equal(px.reshape(32, 32, 4)[..., :3], r.value.astype(np.float32))
    assert create_image(r, "baked") == img  # reused


# Blender from which Cycles' bake writes every texel a face overlaps, not only those whose
# centre lies on one (measured: 5.3.1 covers all 32 x 32 texels of the UV sphere, 5.2.4
# leaves the two pole rows of each end empty)
CYCLES_BAKES_OVERLAPPED = (5, 3, 0)


def test_sphere_coverage_and_margin(tmp_path):
    oracle.reset_scene()
    obj = oracle.add_uv_sphere()
    obj.data.materials.append(uv_material())
    r = bake_texture(api.Sampler(obj), resolution=32, margin=1)
    covered = oracle.bake_coverage(obj, 32)
    # Cycles bakes the texels whose centre lies on a face; 5.3 every texel a face overlaps
    # (at the face point nearest the centre), which is the set our bake writes
    ours = r.coverage > (0.5 if bpy.app.version < CYCLES_BAKES_OVERLAPPED else COVERED_MIN)
    assert (ours != covered).mean() < 0.05  # edges differ only where texels are split
    assert r.stats["certified_max_error"] <= r.stats["tolerance"]
