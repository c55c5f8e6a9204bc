"""Noise Texture and White Noise Texture against Cycles' 1-spp EMIT bake.

Direct tests feed the node functions Cycles' own baked Object coordinates (bit-exact
float32 inputs), so they judge the node maths alone; the `api` tests go through the
public Sampler.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.aa_core import arithmetic
from affine_bake.shader_nodes import ir, translate
from affine_bake.shader_nodes.nodes import noise as nz
from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
DEFAULTS = {"W": 0.0, "Scale": 5.0, "Detail": 2.0, "Roughness": 0.5, "Lacunarity": 2.0,
            "Offset": 0.0, "Gain": 1.0, "Distortion": 0.0}
TYPES = ["FBM", "MULTIFRACTAL", "HYBRID_MULTIFRACTAL", "HETERO_TERRAIN", "RIDGED_MULTIFRACTAL"]
DIMS = ["1D", "2D", "3D", "4D"]
# Offsets that give each type a non-degenerate output.
TYPE_OFFSET = {"FBM": 0.0, "MULTIFRACTAL": 0.0, "HYBRID_MULTIFRACTAL": 0.7,
               "HETERO_TERRAIN": 0.5, "RIDGED_MULTIFRACTAL": 1.0}


def _cases() -> list[tuple[dict, dict]]:
    """(node settings, socket values): every type x dimension, then per-option sweeps."""
    cases = []
    for t in TYPES:
        for d in DIMS:
            cases.append(({"noise_type": t, "noise_dimensions": d},
                          {"Offset": TYPE_OFFSET[t], "Detail": 2.5}))
        for detail in (0.0, 1.5, 8.0, 15.0):
            cases.append(({"noise_type": t}, {"Offset": TYPE_OFFSET[t], "Detail": detail}))
        cases.append(({"noise_type": t}, {"Offset": TYPE_OFFSET[t], "Gain": 2.5, "Roughness": 0.7,
                                          "Lacunarity": 2.7, "Detail": 4.3}))
        cases.append(({"noise_type": t}, {"Offset": TYPE_OFFSET[t] + 0.3, "Gain": 0.5,
                                          "Distortion": 0.5, "Scale": 1.0}))
    for rough in (0.0, 0.25, 1.0):
        cases.append(({}, {"Roughness": rough, "Detail": 3.0}))
    for lac in (0.5, 1.5, 3.3):
        cases.append(({}, {"Lacunarity": lac, "Detail": 3.7}))
    for d in DIMS:
        cases.append(({"normalize": False, "noise_dimensions": d}, {"Detail": 2.5}))
        cases.append(({"noise_dimensions": d}, {"Distortion": 3.0, "Detail": 1.5}))
        cases.append(({"noise_dimensions": d}, {"Scale": 50.0, "Detail": 8.0, "Roughness": 0.4}))
        cases.append(({"noise_dimensions": d}, {"Scale": 1.0, "Distortion": 0.5}))
    return cases


def _build(obj, settings: dict, values: dict, white: bool = False):
    """TexCoord(Object) -> Noise -> Emission(Color); 1D and 4D read W from Object X."""
    mat, col = oracle.emission_material()
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    tex = nt.nodes.new("ShaderNodeTexWhiteNoise" if white else "ShaderNodeTexNoise")
    for k, v in settings.items():
        setattr(tex, k, v)
    for k, v in values.items():
        if k in tex.inputs:
            tex.inputs[k].default_value = v
    dims = settings.get("noise_dimensions", "3D")
    if dims != "1D":
        nt.links.new(tc.outputs["Object"], tex.inputs["Vector"])
    if dims in ("1D", "4D"):
        sep = nt.nodes.new("ShaderNodeSeparateXYZ")
        nt.links.new(tc.outputs["Object"], sep.inputs[0])
        nt.links.new(sep.outputs[0], tex.inputs["W"])
    nt.links.new(tex.outputs["Color"], col)
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    return mat


def _props(mat, settings: dict) -> dict:
    """The node settings plus what the translator adds for the running Blender."""
    tex = next(n for n in mat.node_tree.nodes
               if n.bl_idname in ("ShaderNodeTexNoise", "ShaderNodeTexWhiteNoise"))
    return {**settings, **translate.version_props(tex, bpy.app.version)}


def _cycles_coords(obj, res: int) -> np.ndarray:
    """Cycles' own Object coordinates at its bake samples: (res*res, 3) float32."""
    mat, col = oracle.emission_material("Coords")
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["Object"], col)
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    return oracle.bake_emit(obj, resolution=res).reshape(-1, 3)


@pytest.fixture(scope="module")
def scenes():
    """Per mesh: the object, Cycles' sample coordinates and the coverage mask."""
    oracle.reset_scene()
    out = {}
    for name, make in (("plane", oracle.add_plane), ("sphere", oracle.add_uv_sphere)):
        obj = make()
        obj.location = (0.0, 0.0, 0.0) if name == "plane" else (5.0, 0.0, 0.0)
        coords = _cycles_coords(obj, RES)
        covered = oracle.bake_coverage(obj, RES).ravel()
        out[name] = (obj, coords, covered)
    return out


def _ours(settings: dict, values: dict, coords: np.ndarray, white: bool = False) -> np.ndarray:
    """Our node function in point arithmetic at the given coordinates: (N, 3) colour."""
    ar = arithmetic("point")
    n = coords.shape[0]
    full = {"W": 0.0} if white else dict(DEFAULTS)
    full.update({k: v for k, v in values.items() if k in full})
    inp = {k: ar.const(v, n) for k, v in full.items()}
    c = coords.astype(np.float64)
    inp["Vector"] = (c[:, 0], c[:, 1], c[:, 2])
    if settings.get("noise_dimensions", "3D") in ("1D", "4D"):
        inp["W"] = c[:, 0]
    nd = ir.Node("tex", "ShaderNodeTexNoise", props=dict(settings))
    fn = nz.tex_white_noise if white else nz.tex_noise
    out = fn(ar, nd, inp, None)
    value = out["Value" if white else "Fac"]
    color = np.stack(out["Color"], axis=-1)
    assert np.array_equal(value, color[:, 0]) or white
    return color


def _compare(scenes, settings, values, white=False, jumps=False):
    """Relative errors (N, 3) of our points on the covered texels of every scene, after
    cycles_check.assert_points_match (`jumps`: the settings make the noise discontinuous)."""
    errs = []
    for obj, coords, covered in scenes.values():
        props = _props(_build(obj, settings, values, white), settings)
        cycles = oracle.bake_emit(obj, resolution=RES).reshape(-1, 3).astype(np.float64)
        ours = _ours(props, values, coords, white)
        image = (RES, RES, 3)
        cycles_check.assert_points_match(ours.reshape(image), cycles.reshape(image),
                                         covered.reshape(RES, RES), 1e-4, jumps or white)
        scale = np.maximum(1.0, np.abs(cycles))
        errs.append((np.abs(ours - cycles) / scale)[covered])
    return np.concatenate(errs)


# Hybrid Multifractal's octave loop stops where its weight falls below 0.001: a jump that
# float32 evaluation order can move across a sample
JUMPY_TYPES = {"HYBRID_MULTIFRACTAL"}


@pytest.mark.parametrize("settings,values", _cases(),
                         ids=[f"{s}-{v}" for s, v in _cases()])
def test_noise_points_match_cycles(scenes, settings, values):
    err = _compare(scenes, settings, values, jumps=settings.get("noise_type") in JUMPY_TYPES)
    assert np.median(err) < 1e-5


def test_noise_offsets_rounding_follows_blender(scenes):
    """Blender 5.1+ rounds the seeded offsets 100 + 100 * hash once (a fused multiply-add);
    the translator tells the node which rounding the running Blender uses."""
    obj = scenes["plane"][0]
    mat = _build(obj, {"noise_dimensions": "3D"}, {"Distortion": 3.0})
    graph = translate.translate(mat)
    props = next(n.props for n in graph.nodes.values() if n.type == "ShaderNodeTexNoise")
    assert props.get("fused_offsets", False) == (bpy.app.version >= (5, 1, 0))
    assert nz.random_offset(0, 3, fused=True)[2] != nz.random_offset(0, 3)[2]


@pytest.mark.parametrize("scale", [3.0e5, 2.0e6])
@pytest.mark.parametrize("dims", DIMS)
def test_noise_large_coordinates_wrap(scenes, dims, scale):
    """fmod(p, 1e5) and the +0.5 shift at |p| >= 1e6, as in Cycles >= 4.2 (a jump at the
    wrap)."""
    _compare(scenes, {"noise_dimensions": dims}, {"Scale": scale, "Detail": 1.0}, jumps=True)


@pytest.mark.parametrize("dims", DIMS)
def test_white_noise_matches_cycles(scenes, dims):
    err = _compare(scenes, {"noise_dimensions": dims}, {}, white=True)
    assert err.max() < 1e-6


# --------------------------------------------------------------------------- bounds
METHODS = ["ia", "aa", "raa"]


BOUND_CASES = [
    ({"noise_type": "FBM", "noise_dimensions": "3D"}, {"Detail": 2.5}),
    ({"noise_type": "FBM", "noise_dimensions": "2D"}, {"Detail": 0.0, "Scale": 2.0}),
    ({"noise_type": "FBM", "noise_dimensions": "1D"}, {"Detail": 3.0}),
    ({"noise_type": "FBM", "noise_dimensions": "4D"}, {"Detail": 1.5, "W": 0.2}),
    ({"noise_type": "FBM", "noise_dimensions": "3D", "normalize": False},
     {"Detail": 8.0, "Distortion": 0.5}),
    ({"noise_type": "MULTIFRACTAL"}, {"Detail": 3.5}),
    ({"noise_type": "HYBRID_MULTIFRACTAL"}, {"Detail": 4.0, "Offset": 0.7, "Gain": 2.0}),
    ({"noise_type": "HETERO_TERRAIN"}, {"Detail": 2.5, "Offset": 0.5}),
    ({"noise_type": "RIDGED_MULTIFRACTAL"}, {"Detail": 4.0, "Offset": 1.0, "Gain": 2.0}),
    ({"noise_type": "FBM", "noise_dimensions": "3D"}, {"Detail": 1.0, "Scale": 3.0e5}),
]


def _region_bounds(method, settings, values, regions, white=False):
    """Our bounds over a regions x regions grid of the plane (object coords 2uv - 1)."""
    ar = arithmetic(method)
    edges = np.linspace(-1.0, 1.0, regions + 1)
    gx, gy = np.meshgrid(edges[:-1], edges[:-1])
    lo = np.stack([gx.ravel(), gy.ravel()], axis=1)
    hi = lo + 2.0 / regions
    x, y = ar.inputs(lo, hi)
    n = lo.shape[0]
    full = {"W": 0.0} if white else dict(DEFAULTS)
    full.update({k: v for k, v in values.items() if k in full})
    inp = {k: ar.const(v, n) for k, v in full.items()}
    inp["Vector"] = (x, y, ar.const(0.0, n))
    if settings.get("noise_dimensions", "3D") in ("1D", "4D"):
        inp["W"] = x
    nd = ir.Node("tex", "ShaderNodeTexNoise", props=dict(settings))
    out = (nz.tex_white_noise if white else nz.tex_noise)(ar, nd, inp, None)
    bounds = [ar.bounds(c) for c in out["Color"]]
    blo = np.stack([b[0] for b in bounds], -1).reshape(regions, regions, 3)
    bhi = np.stack([b[1] for b in bounds], -1).reshape(regions, regions, 3)
    return blo, bhi


def _violations(method, settings, values, regions=8, per_region=8, white=False):
    oracle.reset_scene()
    obj = oracle.add_plane()
    props = _props(_build(obj, settings, values, white), settings)
    res = regions * per_region
    cycles = oracle.bake_emit(obj, resolution=res).astype(np.float64)
    blo, bhi = _region_bounds(method, props, values, regions, white)
    rl = np.repeat(np.repeat(blo, per_region, 0), per_region, 1)
    rh = np.repeat(np.repeat(bhi, per_region, 0), per_region, 1)
    bad = (cycles < rl) | (cycles > rh) | np.isnan(rl)
    return int(bad.sum()), bhi - blo


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("settings,values", BOUND_CASES, ids=[str(c) for c in BOUND_CASES])
def test_noise_bounds_contain_cycles(method, settings, values):
    bad, widths = _violations(method, settings, values)
    assert bad == 0
    assert np.all(np.isfinite(widths))


@pytest.mark.parametrize("method", METHODS)
def test_noise_bounds_small_regions_are_tight(method):
    """Regions much smaller than a lattice cell bound far tighter than the global range."""
    bad, widths = _violations(method, {"noise_dimensions": "3D"}, {"Detail": 0.0, "Scale": 1.0},
                              regions=16, per_region=4)
    assert bad == 0
    assert np.median(widths[..., 0]) < 0.2


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("dims", DIMS)
def test_white_noise_bounds(method, dims):
    bad, widths = _violations(method, {"noise_dimensions": dims}, {}, white=True)
    assert bad == 0


def test_aa_tighter_than_ia_on_small_regions():
    """AA keeps the cell polynomial's correlation with the input; report the ratio."""
    settings, values = {"noise_dimensions": "3D"}, {"Detail": 1.0, "Scale": 1.0}
    ia_lo, ia_hi = _region_bounds("ia", settings, values, 32)
    aa_lo, aa_hi = _region_bounds("aa", settings, values, 32)
    ratio = np.median((aa_hi - aa_lo)[..., 0] / (ia_hi - ia_lo)[..., 0])
    print(f"median AA/IA width ratio: {ratio:.3f}")
    assert ratio < 0.95


# --------------------------------------------------------------------------- api
@pytest.mark.parametrize("mesh", ["plane", "sphere"])
@pytest.mark.parametrize("settings,values", [
    ({"noise_dimensions": "3D"}, {"Detail": 2.5}),
    ({"noise_dimensions": "3D", "noise_type": "RIDGED_MULTIFRACTAL"}, {"Offset": 1.0}),
    ({"noise_dimensions": "2D", "noise_type": "HETERO_TERRAIN"}, {"Offset": 0.5}),
])
def test_noise_through_api(mesh, settings, values):
    oracle.reset_scene()
    obj = oracle.add_plane() if mesh == "plane" else oracle.add_uv_sphere()
    _build(obj, settings, values)
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    # the api's own coordinates may differ from Cycles' by an ulp: far below 1e-4
    cycles_check.assert_points_match(ours, cycles, covered, 1e-4, relative=False)
    for method in METHODS:
        bad, _ = cycles_check.bound_violations(obj, method)
        assert bad == 0, method
