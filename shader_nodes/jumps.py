"""Bounds of a box across one jump: each side of the jump on its own.

A jump is a floor() whose input x spans exactly one integer k over the box (floor is k - 1
on x < k, k on x >= k), wider than a rounding tie (an exact integer such as floor(x) / 2
that rounding widens across k is no edge, and splitting there would spend the split on
it), or a comparison a < b (a <= b, and so > and >=) that the box leaves undecided. Its
hull loses what each side knows: fract(x) over the box is [0, 1), and a Color Ramp after
it its whole range, although the values are two narrow bands.
`JumpSplitter` evaluates such boxes twice in one batch, each box's rows doubled: at the
first jump where both copies of a box jump alike, the first copy takes the side y < 0
(floor = k - 1 with y = x - k; the comparison true with y = a - b), the second the other.
Every value before that call holds over the whole box, every value after it over its side,
so the hull of the two copies' bounds holds over the box.

The mean over the box is tighter still: with s the area share of the side y < 0, it is
s [first copy] + (1 - s) [second copy]. y's affine form is an exact linear function of the
box coordinates plus a rest r, so s lies between the shares of two half-planes (`shares`),
and a box across a straight jump is certified by its mean without being split further.

Both copies are split at the same call of the same batch, so they split the same function,
whatever the engine decides batch by batch; a box whose copies do not both jump alike at a
call is not split there (its copies stay bounds over the whole box).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..aa_core.composite import Truth, to_truth
from .mean_bounds import _affine_parts, linear_of_form

COMPARISONS = ("lt", "le")  # gt and ge call them with the arguments swapped
ROUNDING_TIE = 2.0**-20  # a floor input this narrow (16 float32 ulps of k) is a rounding tie
SHARE_SLACK = 1e-9  # >= the area share the rounding of the box coordinates can move
MOMENT_SLACK = 1e-8  # >= the error of `moments` (its cancellation, or its B = 0 limit)


class _Hooks:
    """Installs `_floor` and `_compare` over the arithmetic's floor, lt and le."""

    def __init__(self, ar: Any, n: int) -> None:
        self._ar = ar
        self.n = n
        self._orig = {name: getattr(ar, name) for name in ("floor", *COMPARISONS)}
        ar.floor = self._floor
        for name in COMPARISONS:
            setattr(ar, name, lambda a, b, _name=name: self._compare(_name, a, b))

    def remove(self) -> None:
        for name in self._orig:
            delattr(self._ar, name)

    def _floor(self, x: Any) -> Any:
        out = self._orig["floor"](x)
        lo, hi = (np.broadcast_to(np.asarray(b, dtype=np.float64), (self.n,))
                  for b in self._ar.bounds(x))
        with np.errstate(invalid="ignore"):
            k = np.floor(hi)
            jump = ((np.floor(lo) == k - 1.0) & np.isfinite(lo) & np.isfinite(hi)
                    & (hi - lo > ROUNDING_TIE * (1.0 + np.abs(k))))
        return self._on_floor(x, out, k, jump)

    def _compare(self, name: str, a: Any, b: Any) -> Truth:
        out = to_truth(self._orig[name](a, b))
        t, f = (np.broadcast_to(x, (self.n,)) for x in (out.maybe_true, out.maybe_false))
        return self._on_compare(a, b, Truth(t, f), t & f)


class JumpRecorder(_Hooks):
    """Notes the rows that jump somewhere in the program (the boxes `JumpSplitter` may
    tighten)."""

    def __init__(self, ar: Any, n: int) -> None:
        super().__init__(ar, n)
        self.jumped = np.zeros(n, dtype=bool)

    def _on_floor(self, x, out, k, jump):
        self.jumped |= jump
        return out

    def _on_compare(self, a, b, out, undecided):
        self.jumped |= undecided
        return out


class JumpSplitter(_Hooks):
    """Over a batch of 2 m rows, box i in rows i and m + i: splits each box at the first
    jump where both its copies jump alike. With the input forms ``u``, ``v`` and the boxes'
    half sizes ``half`` (m, 2) (affine methods), ``share_lo``/``share_hi`` (m,) bound the
    area share of the first copy's side (NaN where a box was not split)."""

    def __init__(self, ar: Any, m: int, u: Any = None, v: Any = None,
                 half: np.ndarray | None = None) -> None:
        super().__init__(ar, 2 * m)
        self.m = m
        self.split = np.zeros(m, dtype=bool)
        self.share_lo = np.full(m, np.nan)
        self.share_hi = np.full(m, np.nan)
        self.moment = np.full((m, 2, 2), np.nan)  # (box, axis, lo/hi)
        self._uv = (u, v, half)

    def _now(self, jump: np.ndarray, same: np.ndarray | bool = True) -> np.ndarray:
        m = self.m
        now = jump[:m] & jump[m:] & same & ~self.split
        self.split |= now
        return now

    def _on_floor(self, x, out, k, jump):
        m = self.m
        now = self._now(jump, k[:m] == k[m:])
        if not now.any():
            return out
        self._shares(now, x, k[:m])
        sides = np.concatenate([k[:m] - 1.0, k[m:]])
        rows = np.concatenate([now, now])
        return self._ar.select(rows, self._ar.const(np.where(rows, sides, 0.0), 2 * m), out)

    def _on_compare(self, a, b, out, undecided):
        now = self._now(undecided)
        if not now.any():
            return out
        self._shares(now, self._ar.sub(a, b), np.zeros(self.m))
        first = np.concatenate([now, np.zeros_like(now)])
        second = np.concatenate([np.zeros_like(now), now])
        return Truth((out.maybe_true | first) & ~second, (out.maybe_false | second) & ~first)

    def _shares(self, now: np.ndarray, x: Any, k: np.ndarray) -> None:
        """The share of {x < k} over the boxes `now`, from x's linear part: x lies within
        [lo, hi] + g . d at the offset d from the box centre, so {x < k} holds
        {g . d < k - hi} and lies in {g . d <= k - lo}."""
        u, v, half = self._uv
        if u is None or _affine_parts(x) is None:
            return
        m = self.m
        lo, hi, g = (a[:m] for a in linear_of_form(x, u, v, 2 * m))
        reach = g * half  # g . d = a X + b Y, X and Y uniform on [-1, 1]
        a, b = np.abs(reach[:, 0]), np.abs(reach[:, 1])
        with np.errstate(invalid="ignore"):
            s_lo = np.clip(shares(a, b, k - hi, closed=False) - SHARE_SLACK, 0.0, 1.0)
            s_hi = np.clip(shares(a, b, k - lo, closed=True) + SHARE_SLACK, 0.0, 1.0)
            # the first moment of the side: the inner half-plane's, and at most the band's
            # share times the box's half size for what the band adds to it
            for axis, (p, q) in enumerate(((a, b), (b, a))):
                inner = np.sign(reach[:, axis]) * moments(p, q, k - hi) * half[:, axis]
                spread = ((s_hi - s_lo) + MOMENT_SLACK) * half[:, axis]
                self.moment[now, axis, 0] = (inner - spread)[now]
                self.moment[now, axis, 1] = (inner + spread)[now]
        self.share_lo[now], self.share_hi[now] = s_lo[now], s_hi[now]


def shares(a: np.ndarray, b: np.ndarray, t: np.ndarray, closed: bool) -> np.ndarray:
    """P(a X + b Y < t) for X, Y uniform on [-1, 1] (a, b >= 0): the area share of a
    half-plane in a box. Where a = b = 0 the step at t = 0 counts as 1 when ``closed``
    (the share of <=). NaN where t is NaN."""
    big, small = np.maximum(a, b), np.minimum(a, b)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        corner = 8.0 * big * small
        rise = (t + big + small) ** 2 / corner
        middle = (t + big) / (2.0 * big)
        fall = 1.0 - (big + small - t) ** 2 / corner
        s = np.where(t < small - big, rise, np.where(t <= big - small, middle, fall))
        s = np.where(t <= -(big + small), 0.0, np.where(t >= big + small, 1.0, s))
    step = (t >= 0.0) if closed else (t > 0.0)
    return np.where(big > 0.0, s, step.astype(np.float64))


def moments(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    """E[X 1{a X + b Y < t}] for X, Y uniform on [-1, 1] (a, b >= 0): the first moment
    along X of a half-plane in the box, within MOMENT_SLACK. For fixed Y it is
    -(1 - q^2)+ / 4 with q = (t - b Y) / a; averaged over Y that is an integral of
    (1 - w^2)+, s - s^3 / 3 at the clipped ends (docs/design.md, "Across a jump"). Where
    b < 1e-8 a, the b = 0 value, off by at most b / (2 a)."""
    def primitive(w):
        c = np.clip(w, -1.0, 1.0)
        return c - c**3 / 3.0

    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        thin = b < 1e-8 * a
        q = t / a
        flat = np.maximum(1.0 - q * q, 0.0)
        spread = a / (2.0 * b) * (primitive((t + b) / a) - primitive((t - b) / a))
        out = -0.25 * np.where(thin, flat, spread)
    return np.where(a > 0.0, np.nan_to_num(out, nan=0.0), 0.0)


def linear_mean_across(share_lo: np.ndarray, share_hi: np.ndarray, moment: np.ndarray,
                       first: tuple, second: tuple, offset: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on the box mean s m1 + (1 - s) m2 when each side's form is linear: f_i in
    [lo_i, hi_i] + g_i . d (``first``, ``second``: (lo, hi, g (m, 2)) from
    `mean_bounds.linear_of_form`). The side y < 0 has share s and first moment M (per
    axis, ``moment`` (m, 2, 2) lo/hi, as a share of the box), the other side -M + the
    box centre's offset from the forms' centre (``offset`` (m, 2) bound on it): the mean
    is s [lo1, hi1] + (1 - s) [lo2, hi2] + (g1 - g2) . M + g2 . offset."""
    lo, hi = mean_across(share_lo, share_hi, first[:2], second[:2])
    dg = first[2] - second[2]
    with np.errstate(invalid="ignore", over="ignore"):
        ends = dg[:, :, None] * moment
        tilt_lo = np.min(ends, axis=2).sum(axis=1)
        tilt_hi = np.max(ends, axis=2).sum(axis=1)
        shift = (np.abs(second[2]) * offset).sum(axis=1)
        mag = np.abs(ends).max(axis=2).sum(axis=1)
        lo = lo + tilt_lo - shift - 4 * 2.0**-53 * (np.abs(lo) + mag) - 1e-300
        hi = hi + tilt_hi + shift + 4 * 2.0**-53 * (np.abs(hi) + mag) + 1e-300
    return np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)


def mean_across(share_lo: np.ndarray, share_hi: np.ndarray, first: tuple, second: tuple
                ) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on s f1 + (1 - s) f2 for s in [share_lo, share_hi], f1 in ``first`` and f2 in
    ``second`` ((lo, hi) each): linear in s, so its ends are at the shares' ends. Rounded
    outward; unbounded where a side is."""
    with np.errstate(invalid="ignore", over="ignore"):
        ends = [s * f + (1.0 - s) * g for s in (share_lo, share_hi)
                for f, g in ((first[0], second[0]), (first[1], second[1]))]
        lo, hi = np.minimum(ends[0], ends[2]), np.maximum(ends[1], ends[3])
        mag = np.abs(first[0]) + np.abs(first[1]) + np.abs(second[0]) + np.abs(second[1])
        lo, hi = lo - 4 * 2.0**-53 * mag - 1e-300, hi + 4 * 2.0**-53 * mag + 1e-300
    lo, hi = np.where(np.isnan(lo), -np.inf, lo), np.where(np.isnan(hi), np.inf, hi)
    return lo, hi
