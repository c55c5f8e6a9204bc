"""Voronoi Texture against Cycles 5.0: every dimension (1D–4D, W for 1D/4D) × feature (F1,
F2, Smooth F1, Distance to Edge, N-Sphere Radius) × metric (Euclidean, Manhattan,
Chebychev, Minkowski), with Randomness (0, 0.5, 1), Exponent (0.5, 1, 2.5), Smoothness,
fractal Detail / Roughness / Lacunarity (0 and fractional detail), Normalize and Scale
rotated through the cases, on a plane and a UV sphere (Generated coordinates, some through
a rotating Mapping), every output each feature provides.

Points: within 1e-4 of Cycles' 1-spp bake except texels whose sample sits on a cell border
or a tie (≤ 1%). Bounds: aa, raa and ia over UV regions contain every Cycles sample, on
small regions (the per-cell lattice bounds) and on huge ones (the cell-free fallback).
A summary (errors, widths) goes to /tmp/affine_bake_voronoi_report.json.
"""

from __future__ import annotations

import itertools
import json

import bpy
import numpy as np
import pytest

from affine_bake.shader_nodes import translate
from affine_bake.shader_nodes.errors import UnsupportedNodeError
from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

METHODS = ("aa", "raa", "ia")
TOL = 1e-4
CELL_OUTPUTS = {"Color", "Position", "W", "Radius"}  # constant per cell: jump at borders
DIMS = ("1D", "2D", "3D", "4D")
FEATURES = ("F1", "F2", "SMOOTH_F1", "DISTANCE_TO_EDGE", "N_SPHERE_RADIUS")
METRICS = ("EUCLIDEAN", "MANHATTAN", "CHEBYCHEV", "MINKOWSKI")
OUTPUTS = {"F1": ("Distance", "Color", "Position", "W"), "F2": ("Distance", "Color", "Position",
           "W"), "SMOOTH_F1": ("Distance", "Color", "Position", "W"),
           "DISTANCE_TO_EDGE": ("Distance",), "N_SPHERE_RADIUS": ("Radius",)}
REPORT: dict[str, dict] = {"points": {}, "bounds": {}}


def sock(collection, identifier: str):
    """A socket by identifier (unavailable sockets are not reachable by name)."""
    return next(s for s in collection if s.identifier == identifier)


def skip_unmodelled(dims: str) -> None:
    """Blender 4.x hashes 2D-4D cells with lookup3: the bake refuses there (tested below)."""
    if dims != "1D" and bpy.app.version < (5, 0, 0):
        pytest.skip(f"{dims} Voronoi is refused on Blender {bpy.app.version_string}")


def outputs_of(dims: str, feature: str) -> tuple[str, ...]:
    """The outputs the node shows: W only in 1D and 4D, no Position in 1D."""
    outs = OUTPUTS[feature]
    if dims == "1D":
        return tuple(o for o in outs if o != "Position")
    return tuple(o for o in outs if o != "W" or dims == "4D")


def voronoi_scene(shape: str, dims: str, feature: str, metric: str, output: str,
                  rotate: bool = False, normalize: bool = False, **inputs):
    """Generated (optionally rotated by a Mapping) → Voronoi → Emission on a plane or sphere."""
    skip_unmodelled(dims)
    oracle.reset_scene()
    obj = oracle.add_plane() if shape == "plane" else oracle.add_uv_sphere()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    coords = nt.nodes.new("ShaderNodeTexCoord").outputs["Generated"]
    if rotate:
        m = nt.nodes.new("ShaderNodeMapping")
        m.inputs["Rotation"].default_value = (0.4, 0.3, 0.7)
        m.inputs["Location"].default_value = (-0.3, 0.2, 0.1)
        nt.links.new(coords, m.inputs["Vector"])
        coords = m.outputs["Vector"]
    v = nt.nodes.new("ShaderNodeTexVoronoi")
    v.voronoi_dimensions, v.feature, v.distance, v.normalize = dims, feature, metric, normalize
    for key, value in inputs.items():
        sock(v.inputs, key).default_value = value
    nt.links.new(coords, sock(v.inputs, "Vector"))
    nt.links.new(sock(v.outputs, output), color_in)
    return obj


def point_check(obj, key: str, jumps: bool) -> None:
    """Points within TOL of Cycles; where the output jumps at cell borders (`jumps`: the
    cell's colour, position, W or radius) 1 % of texels may differ by up to the jump."""
    ours, cycles, covered = cycles_check.point_errors(obj, 32)
    REPORT["points"][key] = cycles_check.assert_points_match(ours, cycles, covered, TOL, jumps)


def bounds_check(obj, key: str, regions: int = 8, per_region: int = 4,
                 unbounded: int = 0) -> dict[str, float]:
    """Zero violations for aa, raa and ia (at most `unbounded` unbounded region-channels);
    returns the median width per method."""
    widths = {}
    for method in METHODS:
        bad, w = cycles_check.bound_violations(obj, method, regions=regions,
                                               per_region=per_region, unbounded=unbounded)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"
        widths[method] = float(np.median(w))
    REPORT["bounds"][key] = widths
    return widths


# ------------------------------------------------------------------------------ the cases
def _settings(i: int) -> dict:
    """Rotate the sweep values through the cases so every value meets every feature."""
    detail, rough, lac = [(0.0, 0.5, 2.0), (2.5, 0.6, 2.2), (1.0, 0.8, 1.7)][i % 3]
    return dict(
        Randomness=(0.0, 0.5, 1.0)[i % 3], Exponent=(0.5, 1.0, 2.5)[(i // 3) % 3],
        Smoothness=(1.0, 0.3, 2.0)[(i // 2) % 3], Detail=detail, Roughness=rough,
        Lacunarity=lac, Scale=(5.0, 3.7, 8.5)[(i // 4) % 3], W=(0.37, -1.3)[i % 2],
        normalize=bool((i // 5) % 2),
    )


def _grid_cases():
    cases = []
    combos = [(d, f, m) for d, f in itertools.product(DIMS, FEATURES)
              for m in (METRICS if d != "1D" else ("EUCLIDEAN", "MINKOWSKI"))]
    for i, (dims, feature, metric) in enumerate(combos):
        outs = outputs_of(dims, feature)
        shape = "sphere" if i % 3 == 2 else "plane"
        cases.append((shape, dims, feature, metric, outs[i % len(outs)], _settings(i)))
    return cases


SWEEPS = (
    [("plane", "3D", "F1", "MINKOWSKI", "Distance", dict(Randomness=r, Exponent=e))
     for r in (0.0, 0.5, 1.0) for e in (0.5, 1.0, 2.5)]
    + [("plane", d, "SMOOTH_F1", "EUCLIDEAN", o, dict(Smoothness=s))
       for d, o in (("2D", "Distance"), ("3D", "Color")) for s in (0.0, 0.25, 1.0, 2.0)]
    + [("sphere", "2D", f, "EUCLIDEAN", "Distance",
        dict(Detail=dt, Roughness=0.7, Lacunarity=2.3, normalize=nz))
       for f in ("F1", "F2", "SMOOTH_F1", "DISTANCE_TO_EDGE")
       for dt, nz in ((0.0, True), (2.5, False), (2.5, True))]
    + [("plane", "4D", "F2", "CHEBYCHEV", "W", dict(Scale=sc, W=w))
       for sc in (1.5, 12.0) for w in (0.2, 2.7)]
)


def _id(case) -> str:
    shape, dims, feature, metric, output, settings = case
    extra = "-".join(f"{k[:3]}{v}" for k, v in settings.items() if k != "W")
    return f"{shape}-{dims}-{feature}-{metric}-{output}-{extra}"


@pytest.mark.parametrize("case", _grid_cases() + SWEEPS, ids=_id)
def test_points_match_cycles(case):
    shape, dims, feature, metric, output, settings = case
    obj = voronoi_scene(shape, dims, feature, metric, output, **settings)
    point_check(obj, _id(case), output in CELL_OUTPUTS)


BOUND_CASES = (
    [("plane", d, f, "EUCLIDEAN", outputs_of(d, f)[k % len(outputs_of(d, f))],
      dict(Randomness=(1.0, 0.5)[k % 2], Detail=(0.0, 1.5)[(k // 2) % 2]))
     for k, (d, f) in enumerate(itertools.product(DIMS, FEATURES))]
    + [("sphere", d, "F1", m, o, dict(Exponent=1.7))
       for d, m, o in (("3D", "MANHATTAN", "Color"), ("2D", "MINKOWSKI", "Distance"),
                       ("3D", "CHEBYCHEV", "Position"), ("4D", "EUCLIDEAN", "Distance"))]
    + [("plane", "3D", f, "MINKOWSKI", "Distance", dict(Exponent=0.5, Smoothness=0.6,
                                                       normalize=True))
       for f in ("F2", "SMOOTH_F1")]
)


ROTATED = {("2D", "F1"), ("3D", "F2"), ("3D", "SMOOTH_F1"), ("2D", "DISTANCE_TO_EDGE"),
           ("3D", "N_SPHERE_RADIUS")}
ROTATED_CASES = [(c, True) for c in BOUND_CASES[:20] if (c[1], c[2]) in ROTATED]


@pytest.mark.parametrize(("case", "rotate"), [(c, False) for c in BOUND_CASES] + ROTATED_CASES,
                         ids=lambda x: _id(x) if isinstance(x, tuple) else
                         ("rotated" if x else "axis"))
def test_bounds_contain_cycles(case, rotate):
    shape, dims, feature, metric, output, settings = case
    obj = voronoi_scene(shape, dims, feature, metric, output, rotate=rotate, **settings)
    heavy = dims == "4D" and feature in ("SMOOTH_F1", "DISTANCE_TO_EDGE")
    bounds_check(obj, f"{_id(case)}-{'rot' if rotate else 'axis'}",
                 regions=4 if heavy else 8)


@pytest.mark.parametrize("feature", FEATURES)
def test_bounds_fallback_on_huge_regions(feature):
    """Regions spanning dozens of cells take the cell-free bounds: still sound, and finite."""
    obj = voronoi_scene("plane", "3D", feature, "EUCLIDEAN", outputs_of("3D", feature)[0],
                        Scale=200.0, Smoothness=0.5)
    widths = bounds_check(obj, f"fallback-{feature}", regions=2, per_region=16)
    assert all(np.isfinite(w) for w in widths.values())


def test_bounds_are_per_cell_tight():
    """Small regions inside one Voronoi cell get the cell's exact colour: most F1 Color
    bounds over 32×32 regions at scale 2 have zero width."""
    obj = voronoi_scene("plane", "2D", "F1", "EUCLIDEAN", "Color", Scale=2.0)
    _, w = cycles_check.bound_violations(obj, "aa", regions=32, per_region=2)
    assert np.mean(w.max(axis=-1) < 1e-4) > 0.6


def test_linked_randomness_points():
    """Settings fed per texel (Randomness from the X coordinate) are honoured pointwise and
    give sound (if unbounded) range bounds."""
    skip_unmodelled("2D")
    oracle.reset_scene()
    obj = oracle.add_plane()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(nt.nodes.new("ShaderNodeTexCoord").outputs["Generated"], sep.inputs[0])
    v = nt.nodes.new("ShaderNodeTexVoronoi")
    v.voronoi_dimensions = "2D"
    nt.links.new(sep.outputs["X"], sock(v.inputs, "Randomness"))
    nt.links.new(sock(v.outputs, "Distance"), color_in)
    point_check(obj, "linked-randomness", jumps=False)
    bounds_check(obj, "linked-randomness", unbounded=8 * 8 * 3)  # every region-channel


def teardown_module(module):
    with open("/tmp/affine_bake_voronoi_report.json", "w") as fh:
        json.dump(REPORT, fh, indent=1)


@pytest.mark.parametrize("dims,feature,output", [("1D", "F1", "Color"), ("1D", "F2", "W"),
                                                  ("1D", "SMOOTH_F1", "Distance"),
                                                  ("1D", "DISTANCE_TO_EDGE", "Distance"),
                                                  ("1D", "N_SPHERE_RADIUS", "Radius"),
                                                  ("4D", "F1", "Distance")])
def test_linked_w(dims, feature, output):
    """W fed by the X coordinate (scaled by 3), so 1D/4D vary along the surface."""
    skip_unmodelled(dims)
    oracle.reset_scene()
    obj = oracle.add_plane()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    gen = nt.nodes.new("ShaderNodeTexCoord").outputs["Generated"]
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(gen, sep.inputs[0])
    v = nt.nodes.new("ShaderNodeTexVoronoi")
    v.voronoi_dimensions, v.feature = dims, feature
    sock(v.inputs, "Detail").default_value = 1.5
    nt.links.new(gen, sock(v.inputs, "Vector"))
    nt.links.new(sep.outputs["X"], sock(v.inputs, "W"))
    nt.links.new(sock(v.outputs, output), color_in)
    point_check(obj, f"linked-w-{dims}-{feature}", output in CELL_OUTPUTS)
    bounds_check(obj, f"linked-w-{dims}-{feature}")


@pytest.mark.parametrize("dims", DIMS)
def test_voronoi_refused_where_the_hash_is_not_modelled(dims):
    """On Blender 4.x, 2D-4D Voronoi (lookup3 cell hash) is refused up front, naming the
    node; 1D (lookup3 in every version) and Blender 5.0+ (PCG) translate."""
    oracle.reset_scene()
    mat, color_in = oracle.emission_material()
    v = mat.node_tree.nodes.new("ShaderNodeTexVoronoi")
    v.name = "Cells"
    v.voronoi_dimensions = dims
    mat.node_tree.links.new(sock(v.outputs, "Distance"), color_in)
    if dims != "1D" and bpy.app.version < (5, 0, 0):
        with pytest.raises(UnsupportedNodeError, match="'Cells'.*lookup3"):
            translate.translate(mat)
    else:
        assert "Cells" in translate.translate(mat).nodes


def test_version_gap_names_blender_4_voronoi():
    props = {"voronoi_dimensions": "2D"}
    assert "lookup3" in translate.version_gap("ShaderNodeTexVoronoi", props, (4, 5, 3))
    assert translate.version_gap("ShaderNodeTexVoronoi", props, (5, 0, 1)) is None
    assert translate.version_gap("ShaderNodeTexVoronoi", {"voronoi_dimensions": "1D"},
                                 (4, 5, 3)) is None
