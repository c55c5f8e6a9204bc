"""Soundness of every aa_core operation in IA, AA and RAA against dense point samples.

For each operation, random boxes of several kinds (tiny 1e-9 wide, unit, huge
1e6, straddling zero, hugging integers, exact zeros) are bounded once in each
range arithmetic; corner, centre and random samples inside each box are
evaluated with the point arithmetic (Cycles' formulas in float64, and float32
for single smooth ops). Every finite-or-infinite sample must lie within the
bounds, and bounds of finite inputs are never NaN.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from affine_bake.aa_core import arithmetic

RANGE = ("ia", "aa", "raa")
N_BOXES = 480
N_SAMPLES = 24
CHECKED: dict[str, int] = {}  # op -> point samples compared with its bounds (all arithmetics)


def make_boxes(rng: np.random.Generator, n: int, dim: int, scale: float = 1.0):
    """(lo, hi) of shape (n, dim) mixing box kinds: width 1e-9, small, wide, straddling
    zero, hugging an integer, huge, exact points, near multiples of pi/2."""
    kind = rng.integers(0, 8, size=(n, dim))
    c = rng.uniform(-5, 5, size=(n, dim)) * scale
    w = np.empty((n, dim))
    w[kind == 0] = 1e-9
    m = kind == 1
    w[m] = 10.0 ** rng.uniform(-6, 0, m.sum())
    m = kind == 2
    w[m] = rng.uniform(0, 10, m.sum())
    c[m] *= 4
    m = kind == 3  # straddles zero
    c[m] = rng.uniform(-1, 1, m.sum()) * 0.5
    w[m] = rng.uniform(0.1, 3, m.sum())
    m = kind == 4  # hugs an integer (discontinuities)
    c[m] = rng.integers(-5, 6, m.sum()) + rng.uniform(-1e-6, 1e-6, m.sum())
    w[m] = 10.0 ** rng.uniform(-7, -3, m.sum())
    m = kind == 5  # huge
    c[m] = rng.uniform(-1e6, 1e6, m.sum())
    w[m] = 10.0 ** rng.uniform(0, 6, m.sum())
    m = kind == 6  # exact zero / exact points
    c[m] = np.where(rng.random(m.sum()) < 0.5, 0.0, np.round(c[m]))
    w[m] = 0.0
    m = kind == 7  # near pi/2 multiples and +-1 (asin/tan edges)
    c[m] = rng.integers(-3, 4, m.sum()) * (np.pi / 2) + rng.choice([-1.0, 1.0], m.sum()) * 0.0
    w[m] = 10.0 ** rng.uniform(-8, -1, m.sum())
    lo, hi = c - 0.5 * w, c + 0.5 * w
    return lo, hi


def make_samples(rng, lo, hi, s):
    """(n*s, dim): corners/ends, centre and uniform samples, box-major."""
    n, dim = lo.shape
    t = rng.random((n, s, dim))
    t[:, 0, :] = 0.0
    t[:, 1, :] = 1.0
    t[:, 2, :] = 0.5
    if dim > 1:
        t[:, 3, :] = rng.integers(0, 2, (n, dim))
    x = lo[:, None, :] + t * (hi - lo)[:, None, :]
    x = np.clip(x, lo[:, None, :], hi[:, None, :])
    return x.reshape(n * s, dim)


# operation table: name -> (arity, fn(ar, args, aux)) ---------------------------
U = {
    "neg": lambda ar, a, k: -a[0],
    "add_scalar": lambda ar, a, k: a[0] + 1.5,
    "rsub_scalar": lambda ar, a, k: 2.5 - a[0],
    "mul_scalar": lambda ar, a, k: a[0] * -3.0,
    "div_scalar": lambda ar, a, k: a[0] / 4.0,
    "rdiv_scalar": lambda ar, a, k: 1.0 / a[0],
    "add_array": lambda ar, a, k: a[0] + k,
    "rmul_array": lambda ar, a, k: k * a[0],
    "rdiv_array": lambda ar, a, k: k / a[0],
    "sqr": lambda ar, a, k: a[0] * a[0],
    "abs": lambda ar, a, k: ar.abs(a[0]),
    "sign": lambda ar, a, k: ar.sign(a[0]),
    "sqrt": lambda ar, a, k: ar.sqrt(a[0]),
    "safe_sqrt": lambda ar, a, k: ar.safe_sqrt(a[0]),
    "inversesqrt": lambda ar, a, k: ar.inversesqrt(a[0]),
    "exp": lambda ar, a, k: ar.exp(a[0]),
    "log": lambda ar, a, k: ar.log(a[0]),
    "safe_log1": lambda ar, a, k: ar.safe_log(a[0]),
    "sin": lambda ar, a, k: ar.sin(a[0]),
    "cos": lambda ar, a, k: ar.cos(a[0]),
    "tan": lambda ar, a, k: ar.tan(a[0]),
    "asin": lambda ar, a, k: ar.asin(a[0]),
    "acos": lambda ar, a, k: ar.acos(a[0]),
    "safe_asin": lambda ar, a, k: ar.safe_asin(a[0]),
    "safe_acos": lambda ar, a, k: ar.safe_acos(a[0]),
    "atan": lambda ar, a, k: ar.atan(a[0]),
    "sinh": lambda ar, a, k: ar.sinh(a[0]),
    "cosh": lambda ar, a, k: ar.cosh(a[0]),
    "tanh": lambda ar, a, k: ar.tanh(a[0]),
    "floor": lambda ar, a, k: ar.floor(a[0]),
    "ceil": lambda ar, a, k: ar.ceil(a[0]),
    "round": lambda ar, a, k: ar.round(a[0]),
    "trunc": lambda ar, a, k: ar.trunc(a[0]),
    "fract": lambda ar, a, k: ar.fract(a[0]),
    "fract_affine": lambda ar, a, k: ar.fract(a[0] * 0.3) - a[0] * 0.3,
    "powi3": lambda ar, a, k: ar.powi(a[0], 3),
    "powi4": lambda ar, a, k: ar.powi(a[0], 4),
    "powi_m2": lambda ar, a, k: ar.powi(a[0], -2),
    "powi_m1": lambda ar, a, k: ar.powi(a[0], -1),
    "pow_half": lambda ar, a, k: ar.pow(a[0], 0.5),
    "pow_m1_5": lambda ar, a, k: ar.pow(a[0], -1.5),
    "pow_2_5": lambda ar, a, k: ar.pow(a[0], 2.5),
    "safe_pow_const": lambda ar, a, k: ar.safe_pow(a[0], 1.7),
    "safe_pow_int": lambda ar, a, k: ar.safe_pow(a[0], 3.0),
    "step": lambda ar, a, k: ar.step(0.5, a[0]),
    "smoothstep_c": lambda ar, a, k: ar.smoothstep(-1.0, 2.0, a[0]),
    "smootherstep_c": lambda ar, a, k: ar.smootherstep(-1.0, 2.0, a[0]),
    "clamp_c": lambda ar, a, k: ar.clamp(a[0], -0.5, 0.75),
    "wrap_c": lambda ar, a, k: ar.wrap(a[0], 1.0, -0.5),
    "pingpong_c": lambda ar, a, k: ar.pingpong(a[0], 0.7),
    "snap_c": lambda ar, a, k: ar.snap(a[0], 0.25),
    "fmod_c": lambda ar, a, k: ar.fmod(a[0], 1.3),
    "mod_floored_c": lambda ar, a, k: ar.mod_floored(a[0], -0.6),
    "sin_sq_cos_sq": lambda ar, a, k: ar.sin(a[0]) * ar.sin(a[0]) + ar.cos(a[0]) * ar.cos(a[0]),
    "select_self": lambda ar, a, k: ar.select(ar.lt(a[0], 0.0), -a[0], a[0]),
    "linear": lambda ar, a, k: ar.linear(0.5, [(2.0, a[0]), (k, a[0])], 0.0),
    "const_div": lambda ar, a, k: ar.const(3.0, len(k)) / (a[0] * a[0] + 1.0),
}
B = {
    "add": lambda ar, a, k: a[0] + a[1],
    "sub": lambda ar, a, k: a[0] - a[1],
    "mul": lambda ar, a, k: a[0] * a[1],
    "div": lambda ar, a, k: a[0] / a[1],
    "min": lambda ar, a, k: ar.min(a[0], a[1]),
    "max": lambda ar, a, k: ar.max(a[0], a[1]),
    "atan2": lambda ar, a, k: ar.atan2(a[0], a[1]),
    "pow": lambda ar, a, k: ar.pow(a[0], a[1]),
    "safe_pow": lambda ar, a, k: ar.safe_pow(a[0], a[1]),
    "safe_divide": lambda ar, a, k: ar.safe_divide(a[0], a[1]),
    "safe_log2": lambda ar, a, k: ar.safe_log(a[0], a[1]),
    "fmod": lambda ar, a, k: ar.fmod(a[0], a[1]),
    "mod_floored": lambda ar, a, k: ar.mod_floored(a[0], a[1]),
    "safe_modulo": lambda ar, a, k: ar.safe_modulo(a[0], a[1]),
    "safe_floored_modulo": lambda ar, a, k: ar.safe_floored_modulo(a[0], a[1]),
    "pingpong": lambda ar, a, k: ar.pingpong(a[0], a[1]),
    "snap": lambda ar, a, k: ar.snap(a[0], a[1]),
    "step2": lambda ar, a, k: ar.step(a[0], a[1]),
    "compare": lambda ar, a, k: ar.compare(a[0], a[1], 0.05),
    "select_lt": lambda ar, a, k: ar.select(ar.lt(a[0], a[1]), a[0] * 2.0, a[1] - 1.0),
    "select_le_ge": lambda ar, a, k: ar.select(ar.logical_or(ar.le(a[0], a[1]), ar.ge(a[0], 3.0)),
                                               ar.sin(a[0]), a[1]),
    "select_and_not": lambda ar, a, k: ar.select(
        ar.logical_and(ar.gt(a[0], 0.0), ar.logical_not(ar.eq(a[1], 1.0, 0.25))), a[1], k),
    "mul_corr": lambda ar, a, k: (a[0] + a[1]) * (a[0] - a[1]),
    "diff_sq": lambda ar, a, k: a[0] * a[0] - a[1] * a[1],
}
T3 = {
    "wrap": lambda ar, a, k: ar.wrap(a[0], a[1], a[2]),
    "smoothstep": lambda ar, a, k: ar.smoothstep(a[0], a[1], a[2]),
    "smootherstep": lambda ar, a, k: ar.smootherstep(a[0], a[1], a[2]),
    "clamp": lambda ar, a, k: ar.clamp(a[0], a[1], a[2]),
    "mix": lambda ar, a, k: ar.mix(a[0], a[1], a[2]),
    "compare3": lambda ar, a, k: ar.compare(a[0], a[1], a[2]),
}
V6 = {
    "dot": lambda ar, a, k: ar.dot(a[:3], a[3:]),
    "cross_x": lambda ar, a, k: ar.cross(a[:3], a[3:])[0],
    "length": lambda ar, a, k: ar.length(a[:3]),
    "distance": lambda ar, a, k: ar.distance(a[:3], a[3:]),
    "normalize_y": lambda ar, a, k: ar.normalize(a[:3])[1],
    "reflect_z": lambda ar, a, k: ar.reflect(a[:3], a[3:])[2],
}


def _shader(ar, a, k):
    """A small shader-like chain exercising correlation, select and condensation."""
    u, v = a[0], a[1]
    w = ar.sin(u * 3.0 + v) * ar.cos(v * 2.0 - u) + 0.5 * u * v
    w = ar.select(ar.gt(w, 0.1), ar.sqrt(ar.abs(w)), w * w - 0.2)
    w = ar.mix(w, ar.fract(u * 2.0 + v), ar.smoothstep(-1.0, 1.0, v))
    return ar.exp(-w * w) + ar.tanh(u - v) / (1.0 + v * v)


OPS = {}
OPS.update({k: (1, f) for k, f in U.items()})
OPS.update({k: (2, f) for k, f in B.items()})
OPS.update({k: (3, f) for k, f in T3.items()})
OPS.update({k: (6, f) for k, f in V6.items()})
OPS["shader"] = (2, _shader)

SMOOTH32 = ("sqrt", "exp", "log", "sin", "cos", "tan", "atan", "sinh", "cosh", "tanh",
            "abs", "neg", "sqr", "add", "sub", "mul", "div", "asin", "acos", "floor")


def _run(name, seed, n=N_BOXES, s=N_SAMPLES, scale=1.0, check32=True):
    arity, fn = OPS[name]
    rng = np.random.default_rng(seed)
    lo, hi = make_boxes(rng, n, arity, scale)
    aux = rng.uniform(-2, 2, n)
    results = {}
    for kind in RANGE:
        ar = arithmetic(kind, symbol_cap=6) if name == "shader" else arithmetic(kind)
        out = fn(ar, ar.inputs(lo, hi), aux)
        blo, bhi = ar.bounds(out)
        blo = np.broadcast_to(blo, (n,))
        bhi = np.broadcast_to(bhi, (n,))
        assert not np.isnan(blo).any() and not np.isnan(bhi).any(), (name, kind, "NaN bound")
        assert (blo <= bhi).all(), (name, kind, "inverted bounds")
        results[kind] = (blo, bhi)
    x = make_samples(rng, lo, hi, s)
    ks = np.repeat(aux, s)
    pt = arithmetic("point")
    with np.errstate(all="ignore"):
        vals = np.broadcast_to(pt.mid(fn(pt, pt.inputs(x), ks)), (n * s,))
    evals = [vals]
    if check32 and name in SMOOTH32:
        x32 = x.astype(np.float32)
        inside = ((x32 >= np.repeat(lo, s, 0)) & (x32 <= np.repeat(hi, s, 0))).all(axis=1)
        p32 = arithmetic("point", dtype=np.float32)
        v32 = fn(p32, [x32[:, i] for i in range(arity)], ks.astype(np.float32))
        evals.append(np.where(inside, np.asarray(v32, dtype=np.float64), np.nan))
    checked = 0
    for kind, (blo, bhi) in results.items():
        rl, rh = np.repeat(blo, s), np.repeat(bhi, s)
        for v in evals:
            real = ~np.isnan(v)
            checked += int(real.sum())
            bad = real & ((v < rl) | (v > rh))
            if bad.any():
                i = np.flatnonzero(bad)[0]
                b = i // s
                pytest.fail(f"{name}/{kind}: {bad.sum()} violations; box {lo[b]}..{hi[b]} "
                            f"x={x[i]} value={v[i]!r} bounds=({rl[i]!r}, {rh[i]!r})")
    return results, checked


@pytest.mark.parametrize("name", sorted(OPS))
def test_op_contains_samples(name):
    """Every sample of every op lies inside the IA, AA and RAA bounds."""
    res, CHECKED[name] = _run(name, seed=zlib.crc32(name.encode()))
    # RAA and AA never wider than IA (they intersect with the same interval hull)
    wi = res["ia"][1] - res["ia"][0]
    for kind in ("aa", "raa"):
        wk = res[kind][1] - res[kind][0]
        finite = np.isfinite(wi)
        excess = wk[finite] - wi[finite]
        assert (excess <= wi[finite] * 1e-9 + 1e-300).all(), (name, kind, excess.max())


@pytest.mark.parametrize("name", ["sin", "tan", "exp", "fract", "div", "shader", "pingpong",
                                  "wrap", "smoothstep", "reflect_z", "safe_pow", "mul_corr"])
@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.sampled_from([1e-3, 0.1, 1.0, 10.0]))
def test_op_contains_samples_hypothesis(name, seed, scale):
    """Hypothesis-driven seeds and scales for the most intricate ops."""
    _run(name, seed=seed, n=64, s=16, scale=scale, check32=False)


def test_sample_count_reached():
    """test_op_contains_samples compares at least 10^6 point samples (non-NaN, counted across
    arithmetics) with the bounds; ops it has not run in this session are run here."""
    for name in sorted(set(OPS) - set(CHECKED)):
        _, CHECKED[name] = _run(name, seed=zlib.crc32(name.encode()))
    assert sum(CHECKED.values()) >= 1e6, CHECKED
