"""Channel packing (bake.packing): presets and custom layouts, packed values equal to their
sources, bounds packed alike, and the certificate of what the file stores."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from affine_bake.bake import outputs, packing
from affine_bake.tests.support.pngread import decode_png

H, W = 6, 9


def _map(seed: int, channels: int = 1, covered: bool = True) -> packing.MapData:
    """A baked map: value in [0, 1], bounds around it (float32 as read from its EXRs)."""
    rng = np.random.default_rng(seed)
    value = rng.uniform(0.0, 1.0, (H, W, channels)).astype(np.float32)
    half = rng.uniform(0.0, 0.004, (H, W, channels)).astype(np.float32)
    coverage = np.ones((H, W), np.float32)
    if not covered:
        coverage[0, :3] = 0.0
    return packing.MapData(value, value - half, value + half, coverage)


@pytest.fixture
def maps():
    return {"roughness": _map(1), "metallic": _map(2), "base_color": _map(3, 3),
            "occlusion_baked": _map(4)}


def test_presets_name_the_layouts_engines_read():
    assert [s.describe() for s in packing.parse_packing("gltf")] == [
        "occlusion", "roughness", "metallic"]
    assert packing.parse_packing("Unreal") == packing.parse_packing("gltf")
    hdrp = packing.parse_packing("hdrp")
    assert [s.describe() for s in hdrp] == ["metallic", "occlusion", "detail_mask",
                                            "1-roughness"]
    custom = packing.parse_packing("R=base_color.g, G=0.25, B=1-metallic, A=roughness")
    assert custom[0] == packing.Source(name="base_color", channel=1)
    assert custom[1] == packing.Source(constant=0.25)
    assert custom[2] == packing.Source(name="metallic", invert=True)


@pytest.mark.parametrize("text,words", [
    ("orm", "preset"), ("R=a,G=b", "R, G, B"), ("G=a,R=b,B=c", "R, G, B"),
    ("R=a,G=b,B=c d", "B='c d'")])
def test_bad_packings_are_named(text, words):
    with pytest.raises(packing.PackingError, match=words.replace("(", r"\(")):
        packing.parse_packing(text)


def test_packed_channels_equal_their_sources_bit_for_bit(maps):
    sources = packing.parse_packing("R=roughness,G=base_color.b,B=0.5,A=metallic")
    p = packing.pack(sources, maps)
    assert p.value.dtype == np.float32 and p.value.shape == (H, W, 4)
    assert np.array_equal(p.value[..., 0], maps["roughness"].value[..., 0])
    assert np.array_equal(p.value[..., 1], maps["base_color"].value[..., 2])
    assert np.array_equal(p.lo[..., 1], maps["base_color"].lo[..., 2])
    assert np.array_equal(p.hi[..., 3], maps["metallic"].hi[..., 0])
    assert np.all(p.value[..., 2] == 0.5) and np.all(p.lo[..., 2] == p.hi[..., 2])


def test_one_minus_swaps_and_flips_the_bounds(maps):
    p = packing.pack(packing.parse_packing("hdrp"), maps)
    r = maps["roughness"]
    smooth_lo, smooth_hi = p.lo[..., 3].astype(np.float64), p.hi[..., 3].astype(np.float64)
    assert np.all(smooth_lo <= 1.0 - r.hi[..., 0].astype(np.float64))
    assert np.all(smooth_hi >= 1.0 - r.lo[..., 0].astype(np.float64))
    assert np.all(smooth_lo <= p.value[..., 3]) and np.all(p.value[..., 3] <= smooth_hi)
    # no map named occlusion or detail_mask: the preset's defaults, exactly
    assert np.all(p.value[..., 1] == 1.0) and np.all(p.value[..., 2] == 1.0)


def test_constant_maps_fill_their_channel(maps):
    maps["metallic"] = packing.MapData(*(np.array([0.0], np.float32),) * 3)
    p = packing.pack(packing.parse_packing("gltf"), maps)
    assert np.all(p.value[..., 2] == 0.0) and np.all(p.hi[..., 2] == 0.0)


@pytest.mark.parametrize("spec,words", [
    ("R=rough,G=metallic,B=0", "no map named 'rough'"),
    ("R=base_color,G=metallic,B=0", "base_color.r"),
    ("R=0,G=1,B=0.5", "nothing to pack")])
def test_unpackable_sources_are_named(maps, spec, words):
    with pytest.raises(packing.PackingError, match=words):
        packing.pack(packing.parse_packing(spec), maps)


def test_maps_of_different_sizes_are_refused(maps):
    small = _map(9)
    maps["metallic"] = packing.MapData(*(x[:3, :3] for x in (small.value, small.lo,
                                                            small.hi)), small.coverage[:3, :3])
    with pytest.raises(packing.PackingError, match="differ in size.*--resolution"):
        packing.pack(packing.parse_packing("gltf"), maps)


@pytest.mark.parametrize("bits", ["8", "16", "half", "float"])
def test_written_files_hold_the_packed_values_and_their_certificate(tmp_path, maps, bits):
    maps["roughness"] = _map(1, covered=False)
    p = packing.pack(packing.parse_packing("hdrp"), maps)
    paths = packing.packed_paths(tmp_path, "Mat_hdrp_mask", bits)
    outputs.write_atomic(packing.packed_payloads(paths, p, bits, {"packing": "hdrp"}))
    if bits in ("8", "16"):
        data = paths["image"].read_bytes()
        img = decode_png(data, H, W, 4, int(bits)).astype(np.float64) / (2 ** int(bits) - 1)
        if bits == "8":  # and an independent reader agrees
            pil = np.asarray(Image.open(paths["image"]))[::-1]
            assert np.array_equal(pil.astype(np.float64) / 255.0, img)
        assert np.abs(img - p.value).max() <= 0.5 / (2 ** int(bits) - 1) + 1e-7
    else:
        img = np.stack([outputs.read_exr(paths["image"])[c] for c in "RGBA"], axis=-1)
        if bits == "float":
            assert np.array_equal(img, p.value)
        else:
            assert img.dtype == np.float16
            assert np.array_equal(img, p.value.astype(np.float16))
    bounds = outputs.read_exr(paths["bounds"])
    assert np.array_equal(bounds["lo.A"], p.lo[..., 3])
    assert np.array_equal(bounds["hi.R"], p.hi[..., 0])
    err = outputs.read_exr(paths["errors"])
    stats = json.loads(paths["stats"].read_text())
    covered = p.coverage > 0
    for k, c in enumerate("RGBA"):
        # the certificate is of the stored value: its distance to the farther bound end
        stored = img[..., k].astype(np.float64)
        want = np.maximum(stored - p.lo[..., k], p.hi[..., k] - stored)
        assert np.allclose(err[c][covered], want[covered], rtol=0, atol=1e-7)
        assert np.isnan(err[c][~covered]).all()
        assert stats["channels"][c]["certified_max_error"] == pytest.approx(
            float(want[covered].max()), abs=1e-7)
    assert stats["channels"]["A"]["source"] == "1-roughness" and stats["bits"] == bits
    assert stats["certified"] is True


def test_packing_an_mc_bake_reports_spreads_not_certificates(tmp_path, maps):
    p = packing.pack(packing.parse_packing("gltf"), maps)
    paths = packing.packed_paths(tmp_path, "Mat_gltf_orm", "8")
    payloads = packing.packed_payloads(paths, p, "8", {}, certified=False)
    stats = payloads[paths["stats"]]
    assert stats["certified"] is False
    assert set(stats["channels"]["G"]) == {"source", "max_spread"}
