"""Bake outputs: EXR/PNG round trips, stats.json, overwrite refusal, atomic write, cancel."""

from __future__ import annotations

import io
import json

import numpy as np
import OpenEXR
import pytest
from PIL import Image

from affine_bake.bake import BakeCancelled, BakeJob, bake_texture, outputs, pngio
from affine_bake.bake.errorplot import error_plot, text_mask
from affine_bake.bake.synthetic import FunctionSampler
from affine_bake.tests.support.pngread import decode_png

STATS_KEYS = {"resolution", "tolerance", "method", "target", "wall_s", "area_samples",
              "band_samples", "point_samples", "leaves", "max_depth_reached", "certified_max_error",
              "pixels_over_tolerance", "files"}
FILE_KEYS = {"texture", "png", "bounds", "error_plot", "preview", "stats"}


def wave(ar, u, v):
    return [0.5 + 0.4 * ar.sin(u * 6.0) * ar.cos(v * 4.0), 0.3 + 0.5 * u * v, u * 0.0 + 0.25]


class Counting(FunctionSampler):
    """Counts calls, to prove work did or did not happen."""

    calls = 0

    def bounds(self, uv_lo, uv_hi, method="aa", **requests):
        self.calls += 1
        return super().bounds(uv_lo, uv_hi, method, **requests)


@pytest.fixture(scope="module")
def baked(tmp_path_factory):
    out = tmp_path_factory.mktemp("bake")
    s = FunctionSampler(wave, 3, disk=(0.5, 0.5, 0.4), name="wave")
    r = bake_texture(s, resolution=32, method="aa", margin=3, out_dir=out, max_depth=10)
    return r, out


def test_files_and_stats(baked):
    r, out = baked
    assert set(r.files) == FILE_KEYS
    assert sorted(p.name for p in out.iterdir()) == sorted(
        f"wave{suffix}" for suffix in outputs.SUFFIXES.values())
    stats = json.loads((out / "wave.stats.json").read_text())
    assert STATS_KEYS <= set(stats) and set(stats["files"]) == FILE_KEYS
    assert stats["resolution"] == [32, 32] and stats["method"] == "aa"
    assert stats["certified_max_error"] <= stats["tolerance"]
    assert all(v.startswith(str(out.resolve())) for v in stats["files"].values())


def test_exr_round_trip(baked):
    r, _ = baked
    planes = outputs.read_exr(r.files["texture"])
    assert sorted(planes) == ["A", "B", "G", "R"]
    for i, c in enumerate("RGB"):
        assert np.array_equal(planes[c], r.value[..., i].astype(np.float32))
    assert np.array_equal(planes["A"], r.coverage.astype(np.float32))
    with OpenEXR.File(r.files["texture"]) as f:  # the file's own top row is v = 1
        rgba = f.channels()["RGBA"].pixels
    assert np.array_equal(rgba[::-1, :, 0], planes["R"])


def test_bounds_exr_is_outward_float32(baked):
    r, _ = baked
    b = outputs.read_exr(r.files["bounds"])
    assert sorted(b) == ["hi.B", "hi.G", "hi.R", "lo.B", "lo.G", "lo.R"]
    on = r.coverage > 0
    for i, c in enumerate("RGB"):
        assert (b[f"lo.{c}"][on] <= r.lo[..., i][on]).all()
        assert (b[f"hi.{c}"][on] >= r.hi[..., i][on]).all()
        assert np.isnan(b[f"lo.{c}"][~on]).all()


def test_png_is_srgb_encoded(baked):
    r, _ = baked
    img = np.asarray(Image.open(r.files["png"]))[::-1]  # PIL: top row first
    expect = pngio.quantize(pngio.srgb_encode(r.value), 8)
    assert img.dtype == np.uint8 and np.array_equal(img, expect)


@pytest.mark.parametrize("bits", [8, 16])
@pytest.mark.parametrize("channels", [1, 3, 4])
def test_png_round_trip(bits, channels):
    rng = np.random.default_rng(bits + channels)
    px = rng.integers(0, 2**bits, size=(5, 7, channels)).astype(np.uint8 if bits == 8 else
                                                                   np.uint16)
    data = pngio.encode_png(px)
    assert np.array_equal(decode_png(data, 5, 7, channels, bits), px)
    if bits == 8 or channels == 1:  # PIL keeps 16 bits only for grey
        img = np.asarray(Image.open(io.BytesIO(data))).reshape(5, 7, channels)[::-1]
        assert np.array_equal(img.astype(np.int64), px.astype(np.int64))


def test_srgb_transfer():
    x = np.array([0.0, 0.002, 0.0031308, 0.18, 0.5, 1.0])
    assert np.allclose(pngio.srgb_decode(pngio.srgb_encode(x)), x, atol=1e-12)
    assert abs(pngio.srgb_encode(np.array([0.5]))[0] - 0.7353569830524495) < 1e-12


def test_data_maps_are_linear_16bit(tmp_path):
    s = FunctionSampler(lambda ar, u, v: [u * 0.5 + 0.25], 1, target="roughness", name="r")
    r = bake_texture(s, resolution=16, method="ia", out_dir=tmp_path, png_bits=16, margin=0)
    img = np.asarray(Image.open(r.files["png"]))[::-1]
    assert r.stats["colorspace"] == "linear"
    assert np.array_equal(img.astype(np.uint16), pngio.quantize(r.value[..., 0], 16))


def test_error_plot_and_font(baked):
    r, _ = baked
    img = np.asarray(Image.open(r.files["error_plot"]))
    assert img.shape[1] >= 256 and img.shape[0] > img.shape[1]  # legend strip below
    plot = error_plot(r.error, 1 / 256)
    assert plot.shape[2] == 3 and np.isfinite(plot).all()
    assert text_mask("1.0E-3", 1).shape == (5, 6 * 4 - 1)


def test_overwrite_refused_before_any_work(baked):
    _, out = baked
    s = Counting(wave, 3, name="wave")
    before = (out / "wave.png").read_bytes()
    with pytest.raises(FileExistsError, match="wave"):
        bake_texture(s, resolution=16, out_dir=out)
    assert s.calls == 0 and (out / "wave.png").read_bytes() == before
    bake_texture(s, resolution=16, out_dir=out, overwrite=True, margin=0)
    assert s.calls > 0 and json.loads((out / "wave.stats.json").read_text())["resolution"] == [
        16, 16]


def test_failed_write_leaves_nothing(tmp_path, monkeypatch):
    real = outputs._write_one

    def fail_on_json(path, payload):
        if path.suffix == ".json":
            raise OSError("disk full")
        real(path, payload)

    monkeypatch.setattr(outputs, "_write_one", fail_on_json)
    with pytest.raises(OSError, match="disk full"):
        bake_texture(FunctionSampler(wave, 3), resolution=16, out_dir=tmp_path, margin=0)
    assert list(tmp_path.iterdir()) == []  # neither final nor temporary files


def test_cancel_writes_nothing(tmp_path):
    calls = iter(range(1000))
    with pytest.raises(BakeCancelled):
        bake_texture(FunctionSampler(wave, 3), resolution=32, out_dir=tmp_path, chunk=64,
                     cancel=lambda: next(calls) >= 3)
    assert list(tmp_path.iterdir()) == []
    job = BakeJob(FunctionSampler(wave, 3), resolution=32, out_dir=tmp_path, chunk=64)
    job.step()
    job.cancel()
    with pytest.raises(BakeCancelled):
        job.step()
    assert list(tmp_path.iterdir()) == []


def test_progress_reports(tmp_path):
    seen = []
    bake_texture(FunctionSampler(wave, 3), resolution=16, chunk=128, margin=0,
                 progress=lambda f, m: seen.append((f, m)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert all(isinstance(m, str) and m for _, m in seen)


def _fast_wave(ar, u, v):
    return [0.5 + 0.5 * ar.sin(u * 400.0), u * 0.0, v * 0.0]


@pytest.mark.parametrize("limit, kw, words", [
    ("depth", {"max_depth": 5}, ("maximum depth (level 5", "--max-depth")),
    ("budget", {"max_regions": 300}, ("region budget (300 evaluations)", "--max-regions")),
])
def test_a_limit_that_leaves_texels_over_is_named_with_how_to_lift_it(limit, kw, words):
    """sin(400 u) at 16²: no texel converges before the limit; the warning names the limit,
    counts the texels it left over the tolerance and says which setting lifts it."""
    r = bake_texture(FunctionSampler(_fast_wave, 3), 16, margin=0, **kw)
    over = r.stats["pixels_over_tolerance"]
    assert over > 0
    named = [w for w in r.stats["warnings"] if words[0] in w]
    assert len(named) == 1 and words[1] in named[0]
    assert int(named[0].split()[0]) == over  # every texel over is there because of it
    other = "budget" if limit == "depth" else "maximum depth"
    assert not any(other in w for w in r.stats["warnings"])


def test_no_limit_warning_when_every_texel_is_within_tolerance():
    r = bake_texture(FunctionSampler(wave, 3), 16, tolerance=1 / 32, margin=0)
    assert r.stats["pixels_over_tolerance"] == 0
    assert not any("over the tolerance" in w for w in r.stats["warnings"])
