"""Memory: a bake too large for this machine is refused up front, before any
work, with the estimate and what to do; the estimate is honest (at least the measured peak
of a real bake above Blender's own, and at most 9 % more). Sizes too large for this machine
are derived from its free memory, so every test runs on any host. The 8192² measurement itself is
bench/bench_memory.py (speed and size are measured in bench/, not in tests)."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from bench_memory import LAUNCHER  # noqa: E402 - a small parent, so ru_maxrss is the bake's

from affine_bake.jobs import texture as jobs
from affine_bake.jobs.scene import MEMORY_SHARE, available_memory, memory_estimate
from affine_bake.tests.support import oracle
from affine_bake.tests.support.scenes import uv_gradient_blend

pytestmark = pytest.mark.bpy


def _peak_rss(args: list[str], cwd) -> tuple[int, int]:
    """(exit code, peak resident bytes) of one CLI run in its own small-parented process."""
    proc = subprocess.run([sys.executable, "-c", LAUNCHER, *args], cwd=cwd,
                          stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    return proc.returncode, int(proc.stdout.split()[-1]) * 1024


def _too_big(channels: int, **kw) -> int:
    """A size whose estimate exceeds this machine's available memory."""
    per_texel = memory_estimate(1024, channels, **kw) / 1024**2
    return 2 ** math.ceil(math.log2(math.sqrt(available_memory() / per_texel)) + 1)


def test_too_large_a_bake_is_refused_before_any_work(scene, tmp_path):
    name = uv_gradient_blend(tmp_path / "s.blend")
    n = _too_big(3)
    out = tmp_path / "out"
    with pytest.raises(jobs.BakeInputError) as info:
        jobs.TextureBakeJob(jobs.BakeRequest(object_name=name, resolution=n,
                                             out_dir=str(out)))
    message = str(info.value)
    need = memory_estimate(n, 3) / 2**30
    assert f"{n}²" in message and f"{need:.1f} GiB" in message
    assert "available" in message and "smaller resolution" in message
    fits = int(re.search(r"at most (\d+)²", message).group(1))
    assert fits < n and memory_estimate(fits, 3) <= (
        MEMORY_SHARE * available_memory())
    assert not out.exists()


def _impossible_mc_samples(n: int) -> int:
    """MC samples per texel that make an n² RGB bake's estimate exceed the free memory."""
    per_sample = memory_estimate(n, 3, samples=1) - memory_estimate(n, 3)
    return max(1, math.ceil((available_memory() - memory_estimate(n, 3)) / per_sample) + 1)


def test_cli_refuses_an_impossible_size_with_exit_2(tmp_path):
    """16384² with as many MC samples per texel as it takes to exceed this machine's memory."""
    n, samples = 16384, _impossible_mc_samples(16384)
    assert memory_estimate(n, 3, samples=samples) > available_memory()
    blend = tmp_path / "s.blend"
    name = uv_gradient_blend(blend)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "affine_bake", "bake", str(blend), "--object",
                           name, "--resolution", str(n), "--method", "mc", "--samples",
                           str(samples), "--out", str(out)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr[-1500:]
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and f"{n}²" in errors[0] and "GiB" in errors[0]
    assert "refining" not in proc.stderr and "Traceback" not in proc.stderr
    assert not out.exists()


def test_mc_samples_count_in_the_estimate(scene, tmp_path):
    """Monte Carlo holds every sample before reducing: many samples per texel at a size the
    certified bake can do is refused. The size: the largest power of two the certified bake
    fits in a quarter of this machine's free memory (at most 2048²)."""
    name = uv_gradient_blend(tmp_path / "s.blend")
    n = 2048
    while memory_estimate(n, 3) > MEMORY_SHARE * available_memory() / 4:
        n //= 2
    assert n >= 64, available_memory()
    samples = _impossible_mc_samples(n)
    jobs.TextureBakeJob(jobs.BakeRequest(object_name=name, resolution=n))  # accepted
    with pytest.raises(jobs.BakeInputError, match="GiB"):
        jobs.TextureBakeJob(jobs.BakeRequest(object_name=name, resolution=n, method="mc",
                                             samples=samples))


ESTIMATE_OVER_PEAK = 1.09  # jobs/scene.py: the estimate is ~6-9 % over the measured peaks


@pytest.mark.parametrize("n", [1024])
def test_estimate_is_at_least_the_measured_peak(tmp_path, n):
    """A real CLI bake's peak resident memory above a 16² bake's (Python, bpy, the file)
    stays within the estimate, and the estimate is at most 9 % over the measurement of
    the costliest case: leaves without a linear part (method ia), whose rasteriser holds
    the most per overlap. The default bake of the same gradient, whose few LINEAR leaves
    rasterise in smaller chunks, stays within it too."""
    blend = tmp_path / "s.blend"
    name = uv_gradient_blend(blend)
    oracle.reset_scene()
    common = ["bake", str(blend), "--object", name, "--quiet", "--margin", "16"]
    rc0, base = _peak_rss([*common, "--resolution", "16", "--out", str(tmp_path / "a")],
                          tmp_path)
    estimate = memory_estimate(n, 3)
    for method, out in (("ia", "b"), ("aa", "c")):
        rc1, peak = _peak_rss([*common, "--resolution", str(n), "--method", method,
                               "--out", str(tmp_path / out)], tmp_path)
        assert rc0 == 0 and rc1 == 0
        print(f"{method}: estimate / measured peak: {estimate / (peak - base):.3f}")
        assert peak - base <= estimate, (method, peak - base, estimate)
        if method == "ia":
            assert estimate <= ESTIMATE_OVER_PEAK * (peak - base), (peak - base, estimate)


def test_available_memory_is_plausible():
    physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert 0 < available_memory() <= physical
