"""Elementary operations per sample (Table 1 of docs/benchmarks.md): the point arithmetic
with counters.

``count_point_ops(sampler, n)`` evaluates the sampler's program at ``n`` points through a
``CountingPointArithmetic`` and returns, per sample:

* ``ufunc_ops``: numpy element operations executed (every ufunc call - the form operators
  ``+ - * /``, comparisons, ``np.sin`` ... - and every ``np.where``/``np.select``/
  ``np.clip``, counted by output elements / n), i.e. the scalar floating-point operations
  a compiled kernel would execute for one sample (a vector op on 3 channels counts 3);
* ``ar_calls``: calls of the arithmetic's functions (``ar.mul``, ``ar.sin``,
  ``ar.smoothstep`` ... including nested ones), the operation count at the level of the
  interface the node functions are written against.

Forms are wrapped in ``Counted`` (an ndarray subclass whose ``__array_ufunc__`` /
``__array_function__`` count); the counting is bench-only and leaves aa_core untouched.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from affine_bake import api
from affine_bake.aa_core.point import PointArithmetic
from affine_bake.shader_nodes import sampler as core_sampler

_COUNTED_FUNCS = {np.where, np.select, np.clip, np.maximum, np.minimum, np.fmod,
                  np.floor, np.ceil, np.abs}


class _Tally:
    elements = 0
    ar_calls = 0


TALLY = _Tally()


class Counted(np.ndarray):
    """A float array that counts the elements every numpy operation on it produces."""

    def __array_ufunc__(self, ufunc, method, *inputs, **kw):
        args = [x.view(np.ndarray) if isinstance(x, Counted) else x for x in inputs]
        if "out" in kw:
            kw["out"] = tuple(o.view(np.ndarray) if isinstance(o, Counted) else o
                              for o in kw["out"])
        res = getattr(ufunc, method)(*args, **kw)
        return _wrap(res)

    def __array_function__(self, func, types, args, kwargs):
        res = super().__array_function__(func, types, args, kwargs)
        if func in _COUNTED_FUNCS:
            _count(res)
        return res if func is np.shape else _wrap(res, count=False)


def _count(res: Any) -> None:
    for r in res if isinstance(res, tuple) else (res,):
        if isinstance(r, np.ndarray):
            TALLY.elements += r.size


def _wrap(res: Any, count: bool = True) -> Any:
    if isinstance(res, tuple):
        return tuple(_wrap(r, count) for r in res)
    if isinstance(res, np.ndarray) and res.dtype.kind in "fcbiu" and res.ndim >= 1:
        if count:
            TALLY.elements += res.size
        return res.view(Counted) if not isinstance(res, Counted) else res
    if count and isinstance(res, np.ndarray | np.generic):
        TALLY.elements += np.size(res)
    return res


def _counting(fn):
    @functools.wraps(fn)
    def wrapper(*a, **kw):
        TALLY.ar_calls += 1
        return fn(*a, **kw)

    return wrapper


_CONSTRUCTION = {"inputs", "const", "from_range", "bounds", "mid", "intersect"}


class CountingPointArithmetic(PointArithmetic):
    """Point arithmetic whose forms are ``Counted`` and whose functions count calls."""

    def inputs(self, lo, hi=None):
        return [x.view(Counted) for x in super().inputs(lo, hi)]

    def const(self, value, n: int):
        return super().const(value, n).view(Counted)


for _name in dir(PointArithmetic):
    _attr = getattr(PointArithmetic, _name)
    if _name.startswith("_") or not callable(_attr) or _name in _CONSTRUCTION:
        continue
    setattr(CountingPointArithmetic, _name, _counting(_attr))


_ASARRAY, _ARRAY = np.asarray, np.array


def _keep_asarray(a, *args, **kw):
    """np.asarray that keeps a Counted input Counted (node kernels cast to float32)."""
    out = _ASARRAY(a, *args, **kw)
    return out.view(Counted) if isinstance(a, Counted) and out.ndim >= 1 else out


def _keep_array(a, *args, **kw):
    out = _ARRAY(a, *args, **kw)
    return out.view(Counted) if isinstance(a, Counted) and out.ndim >= 1 else out


def count_point_ops(sampler: api.Sampler, n: int = 256, seed: int = 3) -> dict:
    """Per-sample elementary operations of ``sampler.points`` at ``n`` random UV points."""
    uv = np.random.default_rng(seed).uniform(0, 1, (n, 2))
    saved = core_sampler._arithmetic
    core_sampler._arithmetic = (
        lambda name: CountingPointArithmetic() if name == "point" else saved(name))
    np.asarray, np.array = _keep_asarray, _keep_array
    TALLY.elements = TALLY.ar_calls = 0
    try:
        counted = sampler.points(uv)
    finally:
        core_sampler._arithmetic = saved
        np.asarray, np.array = _ASARRAY, _ARRAY
    plain = sampler.points(uv)
    agree = bool(np.allclose(np.asarray(counted), plain, equal_nan=True))
    return {"n": n, "ufunc_ops": TALLY.elements / n, "ar_calls": TALLY.ar_calls,
            "same_values": agree}
