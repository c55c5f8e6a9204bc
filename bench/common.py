"""Helpers every benchmark script shares: logging, silencing Cycles, the machine record,
Cycles' bake timed, and k×k block means (the texel-mean reference)."""

from __future__ import annotations

import os
import sys
import time

import numpy as np
from record import machine  # noqa: F401  (re-exported for the benchmarks)

from affine_bake.tests.support import oracle


def log(*a) -> None:
    print(*a, flush=True)


class Quiet:
    """Silence Cycles' per-bake chatter on fd 1 (its C++ prints bypass sys.stdout)."""

    def __enter__(self):
        sys.stdout.flush()
        self.saved = os.dup(1)
        self.null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.null, 1)

    def __exit__(self, *exc):
        sys.stdout.flush()
        os.dup2(self.saved, 1)
        os.close(self.null)
        os.close(self.saved)


def cycles_bake(obj, mat, res: int, spp: int = 1) -> tuple[np.ndarray, float]:
    """One whole bpy.ops.object.bake call (oracle.bake_emit): (H, W, 3) float32, seconds."""
    with Quiet():
        t = time.perf_counter()
        img = oracle.bake_emit(obj, mat, res, spp)
        return img, time.perf_counter() - t


def block_mean(img: np.ndarray, k: int) -> np.ndarray:
    """Means of k×k blocks, in float64."""
    h, w, c = img.shape
    return img.reshape(h // k, k, w // k, k, c).mean(axis=(1, 3), dtype=np.float64)
