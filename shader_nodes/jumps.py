"""Bounds of a box across one jump of floor(): each side of the jump on its own.

Over a box where a floor() input x spans exactly one integer k (floor is k - 1 on x < k, k on
x >= k), floor's hull [k - 1, k] loses what each side knows: fract(x) over the box is the
hull [0, 1), and a Color Ramp after it its whole range, although the values are two narrow
bands (x - k + 1 near 1, x - k near 0). `split_bounds` evaluates such boxes twice in one
batch, each box's rows doubled: at the first floor() call where both copies of a box span
the same single integer k, the first copy takes floor = k - 1 (true where x < k), the second
floor = k (true where x >= k). Every value before that call holds over the whole box, every
value after it over its side, so the hull of the two copies' bounds holds over the box.

Both copies are split at the same call of the same batch, so they split the same function
x, whatever the engine decides batch by batch; a box whose copies do not both span the same
integer at a call is not split there (its copies stay bounds over the whole box).
"""

from __future__ import annotations

from typing import Any

import numpy as np


class JumpRecorder:
    """Installed as `ar.floor`: notes the rows whose floor() input spans exactly one
    integer somewhere in the program (the boxes `split_bounds` may tighten)."""

    def __init__(self, ar: Any, n: int) -> None:
        self._floor = ar.floor
        self._ar = ar
        self.jumped = np.zeros(n, dtype=bool)
        ar.floor = self

    def __call__(self, x: Any) -> Any:
        k, jump = _single_jump(self._ar, x, len(self.jumped))
        self.jumped |= jump
        return self._floor(x)

    def remove(self) -> None:
        del self._ar.floor


class JumpSplitter:
    """Installed as `ar.floor` over a batch of 2 m rows, box i in rows i and m + i: splits
    each box at the first call where both its copies span the same single integer."""

    def __init__(self, ar: Any, m: int) -> None:
        self._floor = ar.floor
        self._ar = ar
        self.m = m
        self.split = np.zeros(m, dtype=bool)
        ar.floor = self

    def __call__(self, x: Any) -> Any:
        out = self._floor(x)
        m = self.m
        k, jump = _single_jump(self._ar, x, 2 * m)
        now = jump[:m] & jump[m:] & (k[:m] == k[m:]) & ~self.split
        if not now.any():
            return out
        self.split |= now
        sides = np.concatenate([k[:m] - 1.0, k[m:]])
        rows = np.concatenate([now, now])
        return self._ar.select(rows, self._ar.const(np.where(rows, sides, 0.0), 2 * m), out)

    def remove(self) -> None:
        del self._ar.floor


def _single_jump(ar: Any, x: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(k, rows whose x spans exactly the one integer k: floor(lo) = k - 1, floor(hi) = k)."""
    lo, hi = (np.broadcast_to(np.asarray(b, dtype=np.float64), (n,)) for b in ar.bounds(x))
    with np.errstate(invalid="ignore"):
        k = np.floor(hi)
        jump = (np.floor(lo) == k - 1.0) & np.isfinite(lo) & np.isfinite(hi)
    return k, jump
