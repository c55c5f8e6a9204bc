"""Property tests: random node graphs over every supported node type and option
(tests/support/graphgen.py) are evaluated on a plane; point samples must lie inside the aa, raa
and ia bounds, no bound is NaN where the box is on the mesh, and a point that is finite
never sits outside a bound; a smaller set is checked against Cycles' 1-spp bake.

Built in bpy (the translator runs) and directly as ir.Graph (bpy-free evaluation of any
socket-to-socket link). Fixed budget: derandomized, max_examples 150 / 150 / 40, no deadline;
a failure prints the graph (hypothesis.note) and hypothesis' reproduction blob. A graph the
sampler refuses is allowed, but each property fails unless 90 % of its graphs are evaluated.
"""

from __future__ import annotations

from collections import Counter

import bpy
import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from affine_bake.blender.materials import new_node_material
from affine_bake.shader_nodes.errors import (
    BakeInputError,
    UnsupportedOptionError,
    UnsupportedVersionError,
)
from affine_bake.tests.support import graphgen, oracle
from affine_bake.tests.support import stability_util as su

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

SETTINGS = dict(deadline=None, derandomize=True, print_blob=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                                       HealthCheck.data_too_large])
GRID = su.grid_boxes(4)
FIXED_LO = np.array([[0.5, 0.5], [0.3125, 0.1], [0.0, 0.0], [0.71, 0.33]])
FIXED_HI = FIXED_LO + np.array([[0.0, 0.0], [1e-6, 1e-6], [1.0, 1.0], [0.02, 0.3]])
BLO = np.concatenate([GRID[0], FIXED_LO])
BHI = np.concatenate([GRID[1], FIXED_HI])


@pytest.fixture(scope="module")
def plane():
    obj = su.fresh_plane()
    yield obj
    oracle.reset_scene()


GRID_CHANNELS = 8 * 8 * 3  # region-channels of the 8 × 8 grid checked against Cycles
CYCLES_EXCLUDE: frozenset = frozenset()  # node types not drawn where Cycles is the judge


def _material(obj, draw, exclude: frozenset = frozenset()):
    for m in list(obj.data.materials):
        obj.data.materials.clear()
        bpy.data.materials.remove(m)
    mat, nt, out = new_node_material("Random")
    out.is_active_output = True
    _, log = graphgen.build_bpy(draw, nt, exclude=exclude)
    obj.data.materials.append(mat)
    return mat, log


def check_sound(s, blo=BLO, bhi=BHI, k=5) -> dict:
    """Dense samples inside every method's bounds; bounds NaN-free; a NaN point (Cycles
    never bakes NaN) only where the bound admits a non-finite value; returns statistics."""
    vals = su.sample(s, su.dense_points(blo, bhi, k))
    stats = {"point_nan": int(np.isnan(vals).sum()), "unbounded": {}}
    ia_lo, ia_hi = s.bounds(blo, bhi, "ia")
    for m in su.METHODS:
        lo, hi = (ia_lo, ia_hi) if m == "ia" else s.bounds(blo, bhi, m)
        if np.isnan(lo).any() or np.isnan(hi).any():
            raise AssertionError(f"{m}: NaN bound")
        assert (lo <= hi).all(), f"{m}: lo > hi"
        nan_pts = np.isnan(vals) & np.isfinite(lo[:, None]) & np.isfinite(hi[:, None])
        assert not nan_pts.any(), f"{m}: {int(nan_pts.sum())} NaN points under finite bounds"
        with np.errstate(invalid="ignore"):
            outside = (vals < lo[:, None]) | (vals > hi[:, None])
        if outside.any():
            b, j, c = np.argwhere(outside)[0]
            raise AssertionError(
                f"{m}: {int(outside.sum())} samples outside; e.g. box {blo[b]}..{bhi[b]} "
                f"channel {c}: value {vals[b, j, c]!r} at {su.dense_points(blo, bhi, k)[b, j]} "
                f"not in [{lo[b, c]!r}, {hi[b, c]!r}]")
        stats["unbounded"][m] = int((~np.isfinite(hi - lo)).any(axis=1).sum())
    return stats


MIN_EVALUATED = 0.9  # share of drawn graphs that must be evaluated, not refused


def assert_mostly_evaluated(counts: Counter) -> None:
    """A refusal is allowed, but a generator whose graphs are mostly refused tests nothing."""
    assert counts["evaluated"] >= MIN_EVALUATED * counts["drawn"], dict(counts)


@pytest.mark.slow
def test_random_bpy_graphs(plane):
    counts = Counter()

    @settings(max_examples=150, **SETTINGS)
    @given(data=st.data())
    def check(data):
        mat, log = _material(plane, data.draw)
        counts["drawn"] += 1  # a graph was built (draws the generator rejects do not count)
        note(graphgen.describe(log))
        try:
            s = su.sampler(plane)
        except (UnsupportedOptionError, UnsupportedVersionError) as exc:  # documented refusal
            note(f"refused: {exc}")
            assert mat.name in str(exc)
            return
        note(s.graph.to_json())
        check_sound(s)
        counts["evaluated"] += 1

    check()
    assert_mostly_evaluated(counts)


@pytest.mark.slow
def test_random_ir_graphs():
    from affine_bake import api

    counts = Counter()

    @settings(max_examples=150, **SETTINGS)
    @given(data=st.data())
    def check(data):
        graph, log = graphgen.build_ir(data.draw)
        counts["drawn"] += 1
        note(graphgen.describe(log))
        try:
            s = api.Sampler.from_parts(graph, su.plane_mesh())
        except BakeInputError as exc:  # e.g. a link from an output the options disable
            note(f"refused: {exc}")
            return
        check_sound(s)
        counts["evaluated"] += 1

    check()
    assert_mostly_evaluated(counts)


def test_random_graphs_against_cycles(plane):
    """Cycles' 1-spp samples of 8 × 8 regions (2 × 2 samples each) inside the aa bounds."""
    counts = Counter()

    @settings(max_examples=40, **SETTINGS)
    @given(data=st.data())
    def check(data):
        mat, log = _material(plane, data.draw, CYCLES_EXCLUDE)
        counts["drawn"] += 1
        note(graphgen.describe(log))
        try:
            s = su.sampler(plane)
        except (UnsupportedOptionError, UnsupportedVersionError):
            return
        check_sound(s, GRID[0], GRID[1], k=3)
        for m in ("aa", "ia"):
            # a random graph may divide by a range through zero: any region may be unbounded
            bad, _ = su.cycles_violations(plane, m, regions=8, per_region=2,
                                          unbounded=GRID_CHANNELS)
            assert bad == 0, f"{bad} Cycles samples outside the {m} bounds"
        counts["evaluated"] += 1

    check()
    assert_mostly_evaluated(counts)


# --------------------------------------------------------------------------- found by the generator
def _wave_with_varying_detail(nt):
    u, _ = su.uv_components(nt)
    t = nt.nodes.new("ShaderNodeTexWave")
    t.inputs["Distortion"].default_value = 1.0
    nt.links.new(su.math(nt, "MULTIPLY", u, 4.0), t.inputs["Detail"])
    nt.links.new(su.uv_vector(nt), t.inputs["Vector"])
    return t.outputs["Fac"]


def _noise_with_constant_detail(nt):
    """Detail linked to a constant subgraph (Value × 2): accepted."""
    t = nt.nodes.new("ShaderNodeTexNoise")
    val = nt.nodes.new("ShaderNodeValue")
    val.outputs[0].default_value = 1.5
    nt.links.new(su.math(nt, "MULTIPLY", val.outputs[0], 2.0), t.inputs["Detail"])
    nt.links.new(su.uv_vector(nt), t.inputs["Vector"])
    return t.outputs["Fac"]


def test_varying_octave_input_refused_at_construction(plane):
    """A range-dependent refusal (sampler._range_checked: a linked Detail, Roughness, ...)
    comes from the Sampler's construction, naming material, node and socket; a linked but
    constant Detail is accepted and bounds hold the points."""
    for _m in list(plane.data.materials):
        plane.data.materials.clear()
    mat = su.emit_material(plane, _wave_with_varying_detail)
    with pytest.raises(UnsupportedOptionError) as exc:
        su.sampler(plane)
    assert "Detail" in str(exc.value) and mat.name in str(exc.value)
    assert "Wave Texture" in str(exc.value)
    plane.data.materials.clear()
    su.emit_material(plane, _noise_with_constant_detail)
    check_sound(su.sampler(plane), GRID[0], GRID[1], k=3)


def _principled_emission(colour):
    def build(nt):
        rgb = nt.nodes.new("ShaderNodeCombineColor")
        for i, c in enumerate(colour):
            rgb.inputs[i].default_value = c
        return rgb.outputs[0]
    return build


def _varying_colour(nt):
    u, _ = su.uv_components(nt)
    rgb = nt.nodes.new("ShaderNodeCombineColor")
    nt.links.new(su.math(nt, "ADD", u, -2.0), rgb.inputs[0])
    rgb.inputs[1].default_value = rgb.inputs[2].default_value = -1.0
    return rgb.outputs[0]


def _varying_strength(nt):
    u, _ = su.uv_components(nt)
    return su.math(nt, "SUBTRACT", u, 0.5)


@pytest.mark.parametrize("colour, strength, emits", [
    (_principled_emission((-1.0, -0.5, -1.0)), 2.0, False),  # constant colour <= cutoff
    (_principled_emission((0.5, -1.0, 1.7)), 2.0, True),  # largest component > cutoff
    (_principled_emission((1.0, 1.0, 1.0)), -1.0, False),  # constant strength <= cutoff
    (_principled_emission((4e-6, 4e-6, 4e-6)), 4.0, False),  # each tested, not the product
    (_principled_emission((1e-9, 1e-9, 1e-9)), 1e6, False),  # 5.2: kept, 1e-3 emitted
    (_varying_colour, 1.0, True),  # linked: emitted even where negative
    (_principled_emission((-1.0, -1.0, -1.0)), _varying_strength, False),
    (_principled_emission((1.0, 0.5, 0.2)), _varying_strength, True),
])
def test_principled_emission_cutoff_matches_cycles(plane, colour, strength, emits):
    """Cycles compiles a Principled BSDF's emission only if Emission Color and Emission
    Strength are each linked or a constant (after its constant folding) above
    CLOSURE_WEIGHT_CUTOFF (has_surface_emission). Points match Cycles' bake; every
    method's bounds hold Cycles' samples."""
    from affine_bake.tests.support import cycles_check

    for _m in list(plane.data.materials):
        plane.data.materials.clear()
    mat, nt, out = new_node_material("PrincipledCutoff")
    p = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(colour(nt), p.inputs["Emission Color"])
    if callable(strength):
        nt.links.new(strength(nt), p.inputs["Emission Strength"])
    else:
        p.inputs["Emission Strength"].default_value = strength
    nt.links.new(p.outputs[0], out.inputs["Surface"])
    plane.data.materials.append(mat)
    ours, cycles, covered = cycles_check.point_errors(plane, resolution=4)
    assert np.abs(ours - cycles)[covered].max() < 1e-5
    # Blender 5.2 keeps an emission whose colour and strength are both constant
    both_constant = not callable(strength) and colour is not _varying_colour
    kept = bpy.app.version >= (5, 2, 0) and both_constant
    assert bool(np.abs(cycles[covered]).max() > 0) == (emits or kept)
    for m in su.METHODS:
        bad, _ = su.cycles_violations(plane, m, regions=4, per_region=2)
        assert bad == 0, m


def _pure_colour_to_float(i: int, node_type: str):
    def build(nt):
        rgb = nt.nodes.new("ShaderNodeRGB")
        rgb.outputs[0].default_value = [float(i == k) for k in range(3)] + [1.0]
        if node_type == "ShaderNodeRGBToBW":
            to_float = nt.nodes.new(node_type)
        else:  # an implicit colour -> float conversion into a Math input
            to_float = nt.nodes.new("ShaderNodeMath")
            to_float.operation = "ADD"
            to_float.inputs[1].default_value = 0.0
        nt.links.new(rgb.outputs[0], to_float.inputs[0])
        return to_float.outputs[0]
    return build


@pytest.mark.parametrize("node_type", ["ShaderNodeRGBToBW", "ShaderNodeMath"])
def test_rgb_to_bw_weights_match_cycles(plane, node_type):
    """Cycles' rgb_to_y (derived from the OCIO config, nodes/converter.py): pure R, G and B
    through RGB to BW and through an implicit conversion bake to our weights within
    2 float32 ulp, and every method's bound of the constant holds Cycles' sample."""
    from affine_bake.tests.support import cycles_check

    for i in range(3):
        for _m in list(plane.data.materials):
            plane.data.materials.clear()
        su.emit_material(plane, _pure_colour_to_float(i, node_type))
        ours, cycles, covered = cycles_check.point_errors(plane, resolution=2)
        assert np.abs(ours - cycles)[covered].max() <= 2.5e-7 * abs(cycles[covered]).max()
        for m in su.METHODS:
            bad, _ = su.cycles_violations(plane, m, regions=2, per_region=1)
            assert bad == 0, (i, m)


def test_generator_covers_the_registry():
    """Every registered node type is generated (value nodes) or used to finish a graph
    (shaders), and every enum option Blender offers is drawable (minus the documented
    unsupported ones), so the property tests exercise the whole node set."""
    from affine_bake.shader_nodes import registry

    specs = graphgen.specs()
    value = set(graphgen.value_types())
    finishing = {"ShaderNodeEmission", "ShaderNodeMixShader", "ShaderNodeAddShader",
                 "ShaderNodeBsdfPrincipled", "ShaderNodeBsdfDiffuse"}
    shaders = set(graphgen.shader_types())
    registered = {n for n in registry.NODE_FUNCTIONS  # bpy.types: not aliases (BsdfGlossy)
                  if not n.startswith("affine_bake.") and hasattr(bpy.types, n)}
    registered -= graphgen.EXCLUDED
    assert registered - value - shaders == set()
    assert finishing <= shaders | value
    assert len(value) >= 40
    for (node_type, prop), bad in graphgen.UNSUPPORTED.items():
        assert not bad & set(specs[node_type].enums[prop])
    assert "MINKOWSKI" in specs["ShaderNodeTexVoronoi"].enums["distance"]
    assert len(specs["ShaderNodeMath"].enums["operation"]) == 41
    # Vector Math Round arrived in Blender 5.1
    assert len(specs["ShaderNodeVectorMath"].enums["operation"]) == (
        30 if bpy.app.version >= (5, 1, 0) else 29)


@pytest.mark.cycles
@pytest.mark.parametrize("strength", [-1.0, 1e-6, 0.0])
def test_principled_gated_strength_with_linked_colour_matches_cycles(plane, strength):
    """A linked Emission Color with a constant Emission Strength at most the cutoff: Blender
    5.2+ emits the Color socket's own value x Strength (the link ignored), older ones 0
    (found by test_random_graphs). Points match Cycles; bounds hold its samples."""
    from affine_bake.tests.support import cycles_check

    for _m in list(plane.data.materials):
        plane.data.materials.clear()
    mat, nt, out = new_node_material("PrincipledGated")
    p = nt.nodes.new("ShaderNodeBsdfPrincipled")
    p.inputs["Emission Color"].default_value = (0.2, 0.5, 0.7, 1.0)
    nt.links.new(_varying_colour(nt), p.inputs["Emission Color"])
    p.inputs["Emission Strength"].default_value = strength
    nt.links.new(p.outputs[0], out.inputs["Surface"])
    plane.data.materials.append(mat)
    ours, cycles, covered = cycles_check.point_errors(plane, resolution=4)
    assert np.abs(ours - cycles)[covered].max() < 1e-5
    own = bpy.app.version >= (5, 2, 0)
    expected = np.array([0.2, 0.5, 0.7]) * strength if own else np.zeros(3)
    assert np.allclose(cycles[covered], expected, rtol=1e-6, atol=1e-12)
    for m in su.METHODS:
        bad, _ = su.cycles_violations(plane, m, regions=4, per_region=2)
        assert bad == 0, m


def test_uv_map_from_instancer_refused(plane):
    """UV Map with From Instancer reads the instancer's UV (Cycles bakes 0 without one, in
    5.0-5.2): refused naming the node, as Texture Coordinate's (found by the generator)."""
    def build(nt):
        n = nt.nodes.new("ShaderNodeUVMap")
        n.from_instancer = True
        return n.outputs[0]

    plane.data.materials.clear()
    su.emit_material(plane, build)
    with pytest.raises(UnsupportedOptionError, match="'UV Map'.*From Instancer"):
        su.sampler(plane)
