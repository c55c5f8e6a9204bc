"""Tape simplification: what is decided over a box (constant outputs, a Mix factor of 0
or 1, ordered Minimum/Maximum operands, a Clamp's side) prunes the program its sub-boxes
evaluate; the pruned bounds must still contain the shader."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake import api
from affine_bake.bake import bake_texture
from affine_bake.bake.refine import MEAN
from affine_bake.shader_nodes.tape import Tape
from affine_bake.tests.support import oracle, scenes

pytestmark = pytest.mark.bpy

METHODS = ["aa", "raa", "ia"]


def grid(n: int):
    j, i = np.mgrid[0:n, 0:n]
    lo = np.stack([i.ravel(), j.ravel()], axis=1) / n
    return lo, lo + 1.0 / n


def halves(lo, hi, axis=0):
    """Both halves of every box along ``axis``, and the parent row of each child."""
    mid = 0.5 * (lo[:, axis] + hi[:, axis])
    hi_a, lo_b = hi.copy(), lo.copy()
    hi_a[:, axis] = mid
    lo_b[:, axis] = mid
    parent = np.concatenate([np.arange(len(lo))] * 2)
    return np.concatenate([lo, lo_b]), np.concatenate([hi_a, hi]), parent


def inside_points(s, lo, hi, k=5, seed=0):
    """(N, k*k, C) values at jittered points inside each box (box corners included)."""
    rng = np.random.default_rng(seed)
    t = rng.random((len(lo), k * k, 2))
    t[:, 0], t[:, 1] = 0.0, 1.0
    uv = lo[:, None] + t * (hi - lo)[:, None]
    return s.points(uv.reshape(-1, 2)).reshape(len(lo), k * k, -1)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("kind", ["checker", "step"])
def test_children_of_decided_mix_run_pruned_program_and_contain_points(scene, method, kind):
    s = scenes.tape_material(kind)
    lo, hi = grid(16)
    tape = s.bounds(lo, hi, method, with_tape=True).tape
    decided = tape.sig >= 0
    if kind == "checker" and method == "ia":
        # IA's mod_floored(0, 2) is [0, 2]: the checker's z parity is never decided there
        pass
    else:
        assert decided.mean() > 0.1
    names = {st.node.name for sg in np.unique(tape.sig[decided])
             for st in s.simplifier.plan(int(sg)).steps}
    if decided.any():
        plans = [s.simplifier.plan(int(sg)) for sg in np.unique(tape.sig[decided])]
        assert all(p.passes for p in plans)
        assert not ({"Voronoi Texture", "Magic Texture"} <= names and len(plans) == 1)
    clo, chi, parent = halves(lo, hi, axis=1)
    before = dict(s.simplifier.counters)
    plo, phi = s.bounds(clo, chi, method, parent_tape=tape.take(parent))
    after = s.simplifier.counters
    if decided.any():
        assert after["node_rows"] - before["node_rows"] < (after["full_node_rows"]
                                                           - before["full_node_rows"])
    flo, fhi = s.bounds(clo, chi, method)
    vals = inside_points(s, clo, chi)
    assert ((vals >= plo[:, None]) & (vals <= phi[:, None])).all()
    # the pruned bounds are as tight as the full ones up to the mix slack
    assert np.nanmax((phi - plo) - (fhi - flo)) <= 1e-4


def test_grandchildren_inherit_pass_throughs(scene):
    s = scenes.tape_material("step")
    lo, hi = grid(8)
    t1 = s.bounds(lo, hi, "aa", with_tape=True).tape
    clo, chi, p1 = halves(lo, hi, 0)
    t2 = s.bounds(clo, chi, "aa", parent_tape=t1.take(p1), with_tape=True).tape
    # every decided parent stays decided (the pruned factor is not evaluated again)
    assert (t2.sig[t1.sig[p1] >= 0] >= 0).all()
    glo, ghi, p2 = halves(clo, chi, 1)
    a, b = s.bounds(glo, ghi, "aa", parent_tape=t2.take(p2))
    vals = inside_points(s, glo, ghi, k=4)
    assert ((vals >= a[:, None]) & (vals <= b[:, None])).all()


def _math_material(op: str, other: float, clamp_node: bool = False):
    obj = oracle.add_plane()
    mat, colour = oracle.emission_material("TapeMath")
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tc.outputs["UV"], sep.inputs["Vector"])
    sine = nt.nodes.new("ShaderNodeMath")
    sine.operation = "SINE"
    scale = nt.nodes.new("ShaderNodeMath")
    scale.operation = "MULTIPLY"
    scale.inputs[1].default_value = 9.0
    nt.links.new(sep.outputs["X"], scale.inputs[0])
    nt.links.new(scale.outputs["Value"], sine.inputs[0])
    if clamp_node:
        node = nt.nodes.new("ShaderNodeClamp")
        node.inputs["Min"].default_value = -other
        node.inputs["Max"].default_value = other
        nt.links.new(sine.outputs["Value"], node.inputs["Value"])
        out = node.outputs["Result"]
    else:
        node = nt.nodes.new("ShaderNodeMath")
        node.operation = op
        node.inputs[1].default_value = other
        nt.links.new(sine.outputs["Value"], node.inputs[0])
        out = node.outputs["Value"]
    nt.links.new(out, colour)
    obj.data.materials.append(mat)
    return api.Sampler(obj)


@pytest.mark.parametrize("case", [("MINIMUM", 0.5, False), ("MAXIMUM", -0.2, False),
                                  ("", 0.6, True)])
def test_min_max_clamp_decisions_are_sound(scene, case):
    s = _math_material(*case)
    assert s.simplifier.rules
    lo, hi = grid(32)
    tape = s.bounds(lo, hi, "aa", with_tape=True).tape
    assert (tape.sig >= 0).mean() > 0.2
    chosen = {c for sg in np.unique(tape.sig[tape.sig >= 0])
              for _, _, c, _ in s.simplifier.plan(int(sg)).passes}
    assert len(chosen) >= 2  # both sides were decided somewhere
    clo, chi, parent = halves(lo, hi)
    a, b = s.bounds(clo, chi, "aa", parent_tape=tape.take(parent))
    vals = inside_points(s, clo, chi, k=6)
    assert ((vals >= a[:, None]) & (vals <= b[:, None])).all()


def test_tape_rows_follow_regions():
    t1 = Tape(np.array([0, -1]), np.array([[1.0, 2.0], [np.nan, np.nan]]))
    t2 = Tape(np.array([3]), np.array([[5.0, 6.0, 7.0]]))
    t = Tape.concat([t1, t2])
    assert t.sig.tolist() == [0, -1, 3] and t.vals.shape == (3, 3)
    assert np.isnan(t.vals[0, 2]) and t.take([2, 0]).sig.tolist() == [3, 0]
    assert len(Tape.none(4)) == 4 and (Tape.none(4).sig == -1).all()


def test_simplify_off_gives_no_tapes(scene):
    s = scenes.tape_material()
    s.simplify = False
    lo, hi = grid(4)
    tape = s.bounds(lo, hi, "aa", with_tape=True).tape
    assert (tape.sig == -1).all()


def test_bake_with_and_without_simplification_agree(scene):
    s = scenes.tape_material("step")
    kw = dict(resolution=16, method="aa", margin=0, max_depth=7)
    full = bake_texture(s, simplify=False, **kw)
    fast = bake_texture(s, simplify=True, **kw)
    assert fast.stats["simplify"] and not full.stats["simplify"]
    assert abs(fast.stats["area_samples"] - full.stats["area_samples"]) \
        <= 0.02 * full.stats["area_samples"]
    assert np.nanmax(np.abs(fast.value - full.value)) < 2 * max(
        full.stats["certified_max_error"], fast.stats["certified_max_error"])
    # each texel's bound contains the shader mean: a range leaf's bound contains its points
    # (a MEAN leaf's bounds only its mean), so a texel made of range leaves contains the mean
    # of any point set spread as its leaves are. Checked on 4 × 4 points per texel and on
    # one point per leaf-texel overlap.
    for result in (full, fast):
        leaves = result.leaves
        ranged = (leaves.flags & MEAN) == 0
        uv = dense_uv(16, 4)
        lo, hi, row = leaf_bounds_at(leaves, uv)
        vals = s.points(uv)
        inside = (vals >= lo - 1e-7) & (vals <= hi + 1e-7)
        assert inside[ranged[row]].all() and ranged[row].mean() > 0.3  # measured 0.39
        mean, only_ranged = leaf_weighted_mean(s, leaves, 16, ranged)
        ok = (mean >= result.lo - 1e-6) & (mean <= result.hi + 1e-6)
        assert ok[only_ranged].all() and only_ranged.mean() > 0.3  # measured 0.375


def dense_uv(n: int, k: int) -> np.ndarray:
    """(n·n·k·k, 2) stratified points, k × k per texel of an n × n texture."""
    t = (np.arange(k) + 0.5) / k
    ou, ov = np.meshgrid(t, t)
    j, i = np.mgrid[0:n, 0:n]
    uv = np.stack([(i[..., None] + ou.ravel()) / n, (j[..., None] + ov.ravel()) / n], -1)
    return uv.reshape(-1, 2)


def leaf_bounds_at(leaves, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi, row) of the leaf holding each point (closed boxes: either on a shared edge)."""
    rows = np.empty(len(uv), dtype=int)
    for a in range(0, len(uv), 256):
        p = uv[a:a + 256, None]
        inside = ((p >= leaves.box_lo) & (p <= leaves.box_hi)).all(axis=-1)
        assert inside.any(axis=1).all()
        rows[a:a + 256] = inside.argmax(axis=1)
    return leaves.lo[rows], leaves.hi[rows], rows


def leaf_weighted_mean(s, leaves, n: int, ranged: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, n, C) texel means of a point set spread as the leaves are (the shader at the
    centre of every leaf-texel overlap, weighted by the overlap's area), and (n, n) True
    where a texel overlaps range leaves only."""
    centres, weights, texel = [], [], []
    mixed = np.zeros(n * n, dtype=bool)
    for lo, hi, is_range in zip(leaves.box_lo, leaves.box_hi, ranged, strict=True):
        i0, j0 = np.floor(lo * n).astype(int)
        i1, j1 = np.ceil(hi * n).astype(int)
        for j in range(j0, j1):
            for i in range(i0, i1):
                a = np.maximum(lo, np.array([i, j]) / n)
                b = np.minimum(hi, np.array([i + 1, j + 1]) / n)
                if (b > a).all():
                    centres.append(0.5 * (a + b))
                    weights.append(np.prod(b - a))
                    texel.append(j * n + i)
                    mixed[j * n + i] |= not is_range
    vals = s.points(np.array(centres)) * np.array(weights)[:, None]
    sums = np.zeros((n * n, vals.shape[1]))
    area = np.zeros(n * n)
    np.add.at(sums, np.array(texel), vals)
    np.add.at(area, np.array(texel), weights)
    return (sums / area[:, None]).reshape(n, n, -1), ~mixed.reshape(n, n)

