"""Stability catalogue, growth (docs/stability.md §4): Detail 15 noise, long chains of
non-affine nodes, nested node groups and deep dependency reuse (AA symbol growth).

Bounds stay conservative and NaN-free; evaluation time and traced memory stay bounded;
the AA symbol cap holds the number of symbols per form, and condensation keeps the bound
about as tight as without a cap.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from affine_bake.aa_core import arithmetic
from affine_bake.tests.support import stability_cases as sc
from affine_bake.tests.support import stability_util as su

pytestmark = pytest.mark.bpy


def _sampler(build):
    obj = su.fresh_plane()
    su.emit_material(obj, build)
    return obj, su.sampler(obj)


@pytest.mark.cycles
@pytest.mark.parametrize("kind", ["FBM", "RIDGED_MULTIFRACTAL", "HETERO_TERRAIN"])
def test_detail_15_noise(kind):
    """16 octaves: conservative, finite, and about 10 ms per box (documented); the test
    allows 0.5 s per box on a loaded machine."""
    obj, s = _sampler(sc.noise_detail(15.0, kind=kind))
    blo, bhi = su.grid_boxes(4)
    t = time.perf_counter()
    meas = su.measure(s, blo, bhi, k=9)
    assert time.perf_counter() - t < 0.5 * len(blo) * 3
    su.assert_sound(meas)
    for st in meas.methods.values():
        assert st.unbounded == 0
    bad, _ = su.cycles_violations(obj, "aa", regions=4, per_region=4)
    assert bad == 0


@pytest.mark.cycles
def test_fifty_math_nodes():
    """A chain of 50 non-affine Math nodes (92 steps): conservative against dense samples
    and Cycles; AA stays within 10 % of the sampled range while IA is wider."""
    obj, s = _sampler(sc.math_chain(50))
    assert len(s.program.steps) > 90
    meas = su.measure(s, *su.grid_boxes(8), k=9)
    su.assert_sound(meas)
    aa, ia = meas.methods["aa"], meas.methods["ia"]
    assert aa.width <= ia.width
    assert aa.ratio < 1.1  # measured 1.001 (IA 1.013)
    for m in su.METHODS:
        bad, _ = su.cycles_violations(obj, m, regions=8, per_region=2)
        assert bad == 0, m


def test_hundred_math_nodes_aa_beats_ia():
    """At 100 nodes the dependency problem shows: IA is ~2.9× the sampled range, AA ~1.03×."""
    _, s = _sampler(sc.math_chain(100))
    meas = su.measure(s, *su.grid_boxes(4), k=9)
    su.assert_sound(meas)
    assert meas.methods["aa"].ratio < 1.2
    assert meas.methods["ia"].ratio > 2.0


def test_nested_groups_match_flat():
    """8 nested node groups flatten to the same program as the flat graph: same steps, the
    same bounds bit for bit, inner node names prefixed by their groups."""
    _, nested = _sampler(sc.nested_groups(8))
    _, flat = _sampler(sc.flat_equivalent(8))
    names = [st.node.name for st in nested.program.steps]
    assert any(n.count("/") == 7 for n in names), names
    assert len(nested.program.steps) == len(flat.program.steps)
    blo, bhi = su.grid_boxes(8)
    for m in su.METHODS:
        a, b = nested.bounds(blo, bhi, m), flat.bounds(blo, bhi, m)
        np.testing.assert_array_equal(a.lo, b.lo)
        np.testing.assert_array_equal(a.hi, b.hi)
    su.assert_sound(su.measure(nested, blo, bhi, k=5))


BOXES = su.grid_boxes(32)  # 1024 boxes (1056 region-triangle pairs on the plane)


def _reuse(n):
    return _sampler(sc.reuse_dag(n))[1]


def test_symbol_cap_holds_and_condensation_is_tight():
    """Deep reuse (40 steps, 80 non-affine operations): without a cap the output form has
    126 symbols; with the default cap 48 (and with 8) it has at most the cap, the bound
    widens by < 1 % (cap 48) and peak traced memory and time drop (measured 302 → 196 MiB,
    2.1 → 1.1 s at 4096 boxes)."""
    s = _reuse(40)
    out = {}
    for cap in (8, 48, 10**6):
        (lo, hi, k), dt, peak = su.peak_memory(su.bounds_with, s, *BOXES,
                                                arithmetic("aa", symbol_cap=cap))
        assert not np.isnan(lo).any()
        out[cap] = (k, float(np.mean(hi - lo)), peak)
    assert out[8][0] <= 8 and out[48][0] <= 48 and out[10**6][0] > 100
    assert out[48][1] <= out[10**6][1] * 1.01
    assert out[8][2] < out[48][2] < out[10**6][2]
    meas = su.measure(s, *su.grid_boxes(8), k=7)
    su.assert_sound(meas)


def test_memory_linear_not_explosive():
    """With the cap, peak memory per node is constant: doubling the graph at most doubles
    the traced peak (+30 % slack); uncapped, the peak grows faster (symbols grow too)."""
    small, big = _reuse(20), _reuse(40)
    peaks = {}
    for cap in (48, 10**6):
        for name, s in (("small", small), ("big", big)):
            _, _, peak = su.peak_memory(su.bounds_with, s, *BOXES,
                                        arithmetic("aa", symbol_cap=cap))
            peaks[cap, name] = peak
    capped = peaks[48, "big"] / peaks[48, "small"]
    uncapped = peaks[10**6, "big"] / peaks[10**6, "small"]
    assert capped < 2.6, peaks
    assert uncapped > capped, peaks


def test_memory_flat_in_graph_size():
    """Each value is dropped after its last reader (Liveness), so AA memory does
    not grow with the graph: measured 3 -> 5 MiB traced from 10 to 40 reuse steps at 1056
    pairs. With a tape recorded,
    each traced value is kept only as its bounds: O(nodes × boxes), without the symbols."""
    small, big = _reuse(10), _reuse(40)
    _, _, p_small = su.peak_memory(small.bounds, *BOXES, "aa")
    _, _, p_big = su.peak_memory(big.bounds, *BOXES, "aa")
    assert p_big < 2.0 * p_small, (p_small, p_big)
    taped = [su.peak_memory(s.bounds, *BOXES, "aa", with_tape=True)[2] for s in (small, big)]
    assert taped[1] < 4.0 * taped[0], taped  # at most linear in nodes (measured 4 -> 11 MiB)
