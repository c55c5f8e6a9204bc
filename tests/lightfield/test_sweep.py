"""The sweep GIF without Blender: Pillow reads it back frame by frame, colours within one
palette step (the mean within a fraction of it), the order serpentine, big frames shrunk."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from affine_bake.lightfield import sweep


def test_serpentine_order():
    assert sweep.sweep_order(3, 2) == [0, 1, 2, 5, 4, 3]
    assert sweep.sweep_order(1, 3) == [0, 1, 2]
    assert sorted(sweep.sweep_order(5, 4)) == list(range(20))


def test_gif_reads_back(tmp_path):
    rng = np.random.default_rng(0)
    frames = [np.clip(rng.random((37, 53, 3)) * 0.3 + k / 8, 0, 1) for k in range(7)]
    path = tmp_path / "s.gif"
    assert sweep.write_gif(iter(frames), path, fps=5) == 7
    with Image.open(path) as im:
        assert im.n_frames == 7 and im.size == (53, 37)
        assert im.info["loop"] == 0 and im.info["duration"] == 200
        for k, want in enumerate(frames):
            im.seek(k)
            got = np.asarray(im.convert("RGB"), dtype=np.float64) / 255.0
            assert np.abs(got - want).max() <= 0.21
            assert np.abs(got.mean(axis=(0, 1)) - want.mean(axis=(0, 1))).max() < 0.01


def test_palette_colours_are_exact(tmp_path):
    pal = sweep.palette()[:252] / 255.0
    frame = np.repeat(pal[None, :, :], 4, axis=0)  # every palette colour, 4 rows
    path = tmp_path / "p.gif"
    sweep.write_gif([frame], path)
    with Image.open(path) as im:
        got = np.asarray(im.convert("RGB"), dtype=np.float64) / 255.0
    assert np.array_equal(got, frame)


def test_large_frames_are_shrunk_and_sizes_must_agree(tmp_path):
    path = tmp_path / "big.gif"
    sweep.write_gif([np.full((1100, 700, 4), 0.5)], path)
    with Image.open(path) as im:
        assert im.size == (233, 366)  # 1100 / 3 ≤ 512
    with pytest.raises(ValueError, match="sweep"):
        sweep.write_gif([np.zeros((8, 8, 3)), np.zeros((8, 9, 3))], path)
    with pytest.raises(ValueError, match="at least one frame"):
        sweep.write_gif([], path)
