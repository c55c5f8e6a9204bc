"""Converter nodes against Cycles: every Math operation (with and without Use Clamp), every
Vector Math operation, Map Range (Float and Vector; Linear, Stepped, Smooth Step, Smoother
Step; Clamp; forward and reversed ranges), Clamp (Min Max, Range), Separate/Combine XYZ and
Color (RGB, HSV, HSL), RGB to BW, Wavelength and Blackbody.

Inputs are Object coordinates scaled and offset (by a Vector Math Multiply Add) to sweep
negative, near-zero and large values, on a plane and a UV sphere. Each case bakes Cycles
once at 32² and checks (1) points within 1e-4 (relative above magnitude 1, as float32
allows) on every texel, except that an operation with a jump may differ on 1% of texels by
no more than the jump (cycles_check.assert_points_match), and (2) that
the aa, raa and ia bounds over 8×8 UV regions contain every Cycles sample. Smooth
chains also check that AA is no wider than IA. A summary of errors and width ratios is
written to /tmp/affine_bake_converter_report.json.
"""

from __future__ import annotations

import json
from collections.abc import Callable

import bpy
import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

REGIONS, PER_REGION = 8, 4
RES = REGIONS * PER_REGION
TOL = 1e-4
SHAPES = ("plane", "sphere")
METHODS = ("aa", "raa", "ia")
REPORT: dict[str, dict] = {}


@pytest.fixture(scope="module", autouse=True)
def _report():
    yield
    with open("/tmp/affine_bake_converter_report.json", "w") as fh:
        json.dump(REPORT, fh, indent=1, sort_keys=True)


# --------------------------------------------------------------------------- scene helpers
def sock(collection, identifier: str):
    """A socket by identifier (bpy indexes sockets by name, which repeats on Math)."""
    return next(s for s in collection if s.identifier == identifier)


class Case:
    """A fresh scene with a plane or UV sphere, an emission material and helpers to wire
    an affine sweep of the Object coordinates into the node under test."""

    def __init__(self, shape: str):
        oracle.reset_scene()
        self.obj = oracle.add_plane() if shape == "plane" else oracle.add_uv_sphere()
        self.mat, self.color_in = oracle.emission_material()
        self.obj.data.materials.append(self.mat)
        self.nt = self.mat.node_tree
        self.coords = self.nt.nodes.new("ShaderNodeTexCoord").outputs["Object"]

    def node(self, bl_idname: str, **props):
        n = self.nt.nodes.new(bl_idname)
        for k, v in props.items():
            setattr(n, k, v)
        return n

    def sweep(self, scale, offset):
        """Vector socket p * scale + offset (p = Object coordinates)."""
        m = self.node("ShaderNodeVectorMath", operation="MULTIPLY_ADD")
        self.nt.links.new(self.coords, sock(m.inputs, "Vector"))
        sock(m.inputs, "Vector_001").default_value = scale
        sock(m.inputs, "Vector_002").default_value = offset
        return sock(m.outputs, "Vector")

    def xyz(self, vector_socket):
        """(X, Y, Z) float sockets of a vector."""
        s = self.node("ShaderNodeSeparateXYZ")
        self.nt.links.new(vector_socket, s.inputs["Vector"])
        return s.outputs["X"], s.outputs["Y"], s.outputs["Z"]

    def combine(self, x, y, z):
        """A Combine XYZ of three float sockets (to bake three outputs at once)."""
        c = self.node("ShaderNodeCombineXYZ")
        for s, name in zip((x, y, z), "XYZ", strict=True):
            self.nt.links.new(s, c.inputs[name])
        return c.outputs["Vector"]

    def link(self, out_socket, in_socket):
        self.nt.links.new(out_socket, in_socket)

    def emit(self, socket):
        self.nt.links.new(socket, self.color_in)


# Unbounded region-channels (of 8 × 8 × 3, measured) by case name: division, log, roots
# and powers over ranges through zero, tangent and snap poles, Map Range's equal z edges (IA)
UNBOUNDED: dict[str, int | dict] = {
    "math/COSINE+TANGENT+ARCSINE/plane": 16, "math/COSINE+TANGENT+ARCSINE/sphere": 36,
    "math/DIVIDE+MULTIPLY_ADD+POWER/plane": 18, "math/DIVIDE+MULTIPLY_ADD+POWER/sphere": 43,
    "math/LOGARITHM+SQRT+INVERSE_SQRT/plane": 36, "math/LOGARITHM+SQRT+INVERSE_SQRT/sphere": 54,
    "math/SNAP+PINGPONG+SINE/plane": 8, "math/SNAP+PINGPONG+SINE/sphere": 20,
    "separate_color/HSL/wide/plane": 11,
    "separate_color/HSL/wide/sphere": {"aa": 31, "raa": 31, "ia": 32},
    "separate_color/HSV/wide/sphere": 6,
    "vector/DIVIDE/plane": 16, "vector/DIVIDE/sphere": 51, "vector/POWER/plane": 16,
    "vector/POWER/sphere": 31, "vector/TANGENT/sphere": 58,
    "vector/SNAP/plane": 8, "vector/SNAP/sphere": 28, "vector/TANGENT/plane": 32,
    "vector/WRAP/plane": 8, "vector/WRAP/sphere": 8,
    **{f"map_range_vector/{i}/clamp=False/{s}": {"ia": 64}
       for i in ("LINEAR", "STEPPED") for s in SHAPES},
}


def evaluate_case(case: Case, name: str, bounds: bool = True, jumps=False) -> dict:
    """Bake once; compare points and bounds (every method) with the bake. `jumps`: True, or
    one bool per channel, where the operation is discontinuous
    (cycles_check.assert_points_match).

    Asserts the contract and returns the measured statistics (also kept for the report)."""
    from affine_bake import api

    sampler = api.Sampler(case.obj)
    cycles = oracle.bake_emit(case.obj, resolution=RES).astype(np.float64)
    covered = oracle.bake_coverage(case.obj, RES)
    ours = sampler.points(oracle.bake_sample_uvs(RES)).reshape(RES, RES, -1)
    cycles = cycles[..., : ours.shape[-1]]
    valid = covered & ~np.isnan(ours).any(axis=-1)
    assert valid.sum() > 0.8 * covered.sum(), "points missing where Cycles covers the mesh"
    points = cycles_check.assert_points_match(ours, cycles, valid, TOL, jumps)
    stats = {"max_err": points["max_err"], "off_fraction": points["off"]}
    if bounds:
        for method in METHODS:
            bad, w = cycles_check.region_violations(sampler, cycles, covered, method, REGIONS,
                                                    UNBOUNDED.get(name, 0))
            stats[f"violations_{method}"] = bad
            stats[f"median_width_{method}"] = float(np.nanmedian(w))
            assert bad == 0, (name, method, stats)
    REPORT[name] = stats
    return stats


# --------------------------------------------------------------------------- Math
DEFAULT_SWEEP = ((3.0, 2.0, 1.0), (0.2, -0.3, 0.5))
MATH_SWEEPS: dict[str, tuple] = {
    "DIVIDE": ((3.0, 2.0, 1.0), (0.0, 0.1, 0.0)),
    "POWER": ((2.0, 3.0, 1.0), (0.5, 0.0, 0.0)),
    "LOGARITHM": ((3.0, 2.0, 1.0), (2.0, 1.5, 0.0)),
    "SQRT": ((2.0, 1.0, 1.0), (1.0, 0.0, 0.0)),
    "INVERSE_SQRT": ((2.0, 1.0, 1.0), (1.0, 0.0, 0.0)),
    "EXPONENT": ((4.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "COMPARE": ((3.0, 2.0, 0.3), (0.2, -0.3, 0.4)),
    "SMOOTH_MIN": ((3.0, 2.0, 0.5), (0.2, -0.3, 0.8)),
    "SMOOTH_MAX": ((3.0, 2.0, 0.5), (0.2, -0.3, 0.8)),
    "ROUND": ((3.5, 1.0, 1.0), (0.13, 0.0, 0.0)),
    "FLOOR": ((3.5, 1.0, 1.0), (0.13, 0.0, 0.0)),
    "CEIL": ((3.5, 1.0, 1.0), (0.13, 0.0, 0.0)),
    "TRUNC": ((3.5, 1.0, 1.0), (0.13, 0.0, 0.0)),
    "FRACT": ((3.5, 1.0, 1.0), (0.13, 0.0, 0.0)),
    "MODULO": ((5.0, 2.0, 1.0), (0.1, 0.15, 0.0)),
    "FLOORED_MODULO": ((5.0, 2.0, 1.0), (0.1, 0.15, 0.0)),
    "WRAP": ((5.0, 1.0, 0.5), (0.1, 1.2, -0.8)),
    "SNAP": ((5.0, 1.2, 1.0), (0.1, 0.2, 0.0)),
    "PINGPONG": ((5.0, 1.2, 1.0), (0.1, 0.2, 0.0)),
    "SINE": ((10.0, 1.0, 1.0), (0.3, 0.0, 0.0)),
    "COSINE": ((10.0, 1.0, 1.0), (0.3, 0.0, 0.0)),
    "TANGENT": ((3.0, 1.0, 1.0), (0.1, 0.0, 0.0)),
    "ARCSINE": ((1.5, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "ARCCOSINE": ((1.5, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "ARCTANGENT": ((10.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "ARCTAN2": ((2.0, 2.0, 1.0), (0.0, -0.3, 0.0)),
    "SINH": ((4.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "COSH": ((4.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "TANH": ((4.0, 1.0, 1.0), (0.0, 0.0, 0.0)),
    "RADIANS": ((300.0, 1.0, 1.0), (20.0, 0.0, 0.0)),
    "DEGREES": ((6.0, 1.0, 1.0), (0.5, 0.0, 0.0)),
}
MATH_OPERATIONS = ["ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "POWER",
                   "LOGARITHM", "SQRT", "INVERSE_SQRT", "ABSOLUTE", "EXPONENT", "MINIMUM",
                   "MAXIMUM", "LESS_THAN", "GREATER_THAN", "SIGN", "COMPARE", "SMOOTH_MIN",
                   "SMOOTH_MAX", "ROUND", "FLOOR", "CEIL", "TRUNC", "FRACT", "MODULO",
                   "FLOORED_MODULO", "WRAP", "SNAP", "PINGPONG", "SINE", "COSINE", "TANGENT",
                   "ARCSINE", "ARCCOSINE", "ARCTANGENT", "ARCTAN2", "SINH", "COSH", "TANH",
                   "RADIANS", "DEGREES"]


def test_every_math_operation_is_covered():
    """The test list is Blender 5.0's full Math operation enum."""
    import bpy

    items = bpy.types.ShaderNodeMath.bl_rna.properties["operation"].enum_items
    assert sorted(i.identifier for i in items) == sorted(MATH_OPERATIONS)


def _math_output(case: Case, op: str, clamp: bool):
    """The Value output of a Math node fed by the op's sweep (A, B, C = swept x, y, z)."""
    a, b, c = case.xyz(case.sweep(*MATH_SWEEPS.get(op, DEFAULT_SWEEP)))
    m = case.node("ShaderNodeMath", operation=op, use_clamp=clamp)
    for s, ident in zip((a, b, c), ("Value", "Value_001", "Value_002"), strict=True):
        case.link(s, sock(m.inputs, ident))
    return m.outputs["Value"]


def _math_case(shape: str, ops: tuple[str, ...], clamp: bool) -> Case:
    """Up to three operations baked at once, one per colour channel."""
    case = Case(shape)
    outs = [_math_output(case, op, clamp) for op in ops]
    outs += [outs[-1]] * (3 - len(outs))
    case.emit(case.combine(*outs))
    return case


# Math operations with a jump in the swept range: comparisons, rounding, periodic folds,
# safe division, log, powers and roots of non-positive values, poles, branch cuts.
MATH_JUMPS = {"DIVIDE", "POWER", "LOGARITHM", "INVERSE_SQRT", "LESS_THAN", "GREATER_THAN",
              "SIGN", "COMPARE", "ROUND", "FLOOR", "CEIL", "TRUNC", "FRACT", "MODULO",
              "FLOORED_MODULO", "WRAP", "SNAP", "TANGENT", "ARCSINE", "ARCCOSINE", "ARCTAN2"}


def _math_jumps(ops: tuple[str, ...]) -> list[bool]:
    """Per baked channel: whether its operation jumps (the last op fills the rest)."""
    ops = ops + (ops[-1],) * (3 - len(ops))
    return [op in MATH_JUMPS for op in ops]


MATH_TRIPLES = [tuple(MATH_OPERATIONS[i:i + 3]) for i in range(0, len(MATH_OPERATIONS), 3)]


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("ops", MATH_TRIPLES, ids="+".join)
def test_math(ops: tuple[str, ...], shape: str):
    evaluate_case(_math_case(shape, ops, False), f"math/{'+'.join(ops)}/{shape}",
                  jumps=_math_jumps(ops))


@pytest.mark.parametrize("ops", MATH_TRIPLES, ids="+".join)
def test_math_use_clamp(ops: tuple[str, ...]):
    evaluate_case(_math_case("plane", ops, True), f"math_clamp/{'+'.join(ops)}/plane",
                  jumps=_math_jumps(ops))


def test_math_unlinked_defaults():
    """Unlinked inputs reach the kernel as constants (one linked, two defaults)."""
    case = Case("plane")
    a, _, _ = case.xyz(case.sweep((3.0, 1.0, 1.0), (0.0, 0.0, 0.0)))
    m = case.node("ShaderNodeMath", operation="WRAP")
    case.link(a, sock(m.inputs, "Value"))
    sock(m.inputs, "Value_001").default_value = 1.3
    sock(m.inputs, "Value_002").default_value = -0.4
    case.emit(m.outputs["Value"])
    evaluate_case(case, "math/WRAP_defaults/plane", jumps=True)


# --------------------------------------------------------------------------- Vector Math
VECTOR_OPERATIONS = ["ADD", "SUBTRACT", "MULTIPLY", "DIVIDE", "MULTIPLY_ADD", "CROSS_PRODUCT",
                     "PROJECT", "REFLECT", "REFRACT", "FACEFORWARD", "DOT_PRODUCT",
                     "DISTANCE", "LENGTH", "SCALE", "NORMALIZE", "ABSOLUTE", "POWER", "SIGN",
                     "MINIMUM", "MAXIMUM", "FLOOR", "CEIL", "FRACTION", "MODULO", "WRAP",
                     "SNAP", "SINE", "COSINE", "TANGENT"]
if bpy.app.version >= (5, 1, 0):  # Vector Math Round arrived in Blender 5.1
    VECTOR_OPERATIONS.append("ROUND")
VALUE_OUTPUT = {"DOT_PRODUCT", "DISTANCE", "LENGTH"}
# with a jump: safe division, rounding and folds, sign, poles, zero-length normalisation,
# total internal reflection, the face-forward flip, powers of negative bases
VECTOR_JUMPS = {"DIVIDE", "PROJECT", "REFRACT", "FACEFORWARD", "NORMALIZE", "POWER", "SIGN",
                "FLOOR", "CEIL", "FRACTION", "MODULO", "WRAP", "SNAP", "TANGENT"}
VECTOR_SWEEPS: dict[str, tuple] = {
    "POWER": (((1.5, 1.2, 1.0), (0.6, 0.4, 0.5)), ((1.5, 2.0, 1.0), (0.0, 1.0, 2.0))),
    "SNAP": (((3.0, -2.0, 1.5), (0.2, 0.1, 0.5)), ((0.5, 0.7, 1.0), (0.7, 0.1, 0.9))),
    "WRAP": (((3.0, -2.0, 1.5), (0.2, 0.1, 0.5)), ((0.5, 0.7, 1.0), (1.2, 0.9, 1.1))),
    "SINE": (((7.0, -6.0, 5.0), (0.2, 0.1, 0.5)), ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))),
    "COSINE": (((7.0, -6.0, 5.0), (0.2, 0.1, 0.5)), ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))),
}
DEFAULT_VECTOR_SWEEPS = (((3.0, -2.0, 1.5), (0.2, 0.1, 0.5)),
                         ((-1.5, 2.0, 0.7), (0.3, -0.2, 0.4)))
C_SWEEP = ((0.8, -1.1, 0.6), (-0.6, -0.5, -0.3))


def test_every_vector_operation_is_covered():
    import bpy

    items = bpy.types.ShaderNodeVectorMath.bl_rna.properties["operation"].enum_items
    assert sorted(i.identifier for i in items) == sorted(VECTOR_OPERATIONS)


def _vector_case(shape: str, op: str, scale: float) -> Case:
    case = Case(shape)
    (sa, oa), (sb, ob) = VECTOR_SWEEPS.get(op, DEFAULT_VECTOR_SWEEPS)
    m = case.node("ShaderNodeVectorMath", operation=op)
    case.link(case.sweep(sa, oa), sock(m.inputs, "Vector"))
    case.link(case.sweep(sb, ob), sock(m.inputs, "Vector_001"))
    if op in ("MULTIPLY_ADD", "WRAP", "FACEFORWARD"):
        case.link(case.sweep(*C_SWEEP), sock(m.inputs, "Vector_002"))
    sock(m.inputs, "Scale").default_value = scale
    case.emit(sock(m.outputs, "Value" if op in VALUE_OUTPUT else "Vector"))
    return case


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("op", VECTOR_OPERATIONS)
def test_vector_math(op: str, shape: str):
    evaluate_case(_vector_case(shape, op, -1.7), f"vector/{op}/{shape}",
                  jumps=op in VECTOR_JUMPS)


@pytest.mark.parametrize("eta", [0.4, 0.9, 1.5])
def test_vector_refract_ior(eta: float):
    """Refract with and without total internal reflection in the swept range."""
    evaluate_case(_vector_case("sphere", "REFRACT", eta), f"vector/REFRACT_{eta}/sphere",
                  jumps=True)


def test_vector_scale_linked():
    """Scale driven by a coordinate rather than a constant."""
    case = Case("plane")
    m = case.node("ShaderNodeVectorMath", operation="SCALE")
    case.link(case.sweep((3.0, -2.0, 1.5), (0.2, 0.1, 0.5)), sock(m.inputs, "Vector"))
    x, _, _ = case.xyz(case.sweep((2.0, 1.0, 1.0), (0.5, 0.0, 0.0)))
    case.link(x, sock(m.inputs, "Scale"))
    case.emit(sock(m.outputs, "Vector"))
    evaluate_case(case, "vector/SCALE_linked/plane")


# --------------------------------------------------------------------------- Map Range
INTERPOLATIONS = ["LINEAR", "STEPPED", "SMOOTHSTEP", "SMOOTHERSTEP"]


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("reverse", [False, True])
@pytest.mark.parametrize("interp", INTERPOLATIONS)
def test_map_range_float(interp: str, reverse: bool, shape: str):
    """Channels: Clamp off; Clamp on; Clamp on with To Min > To Max. A linked From edge."""
    case = Case(shape)
    x, y, _ = case.xyz(case.sweep((3.0, 0.4, 1.0), (0.1, -0.9, 0.0)))
    outs = []
    for clamp, to_range in ((False, (-0.5, 2.0)), (True, (-0.5, 2.0)), (True, (2.0, -0.5))):
        m = case.node("ShaderNodeMapRange", data_type="FLOAT", interpolation_type=interp,
                      clamp=clamp)
        case.link(x, m.inputs["Value"])
        fmin_sock, fmax_sock = sock(m.inputs, "From Min"), sock(m.inputs, "From Max")
        if reverse:
            fmin_sock, fmax_sock = fmax_sock, fmin_sock
        case.link(y, fmin_sock)  # a linked edge in [-1.3, -0.5]
        fmax_sock.default_value = 1.5
        sock(m.inputs, "To Min").default_value = to_range[0]
        sock(m.inputs, "To Max").default_value = to_range[1]
        sock(m.inputs, "Steps").default_value = 3.5
        outs.append(m.outputs["Result"])
    case.emit(case.combine(*outs))
    evaluate_case(case, f"map_range/{interp}/rev={reverse}/{shape}", jumps=interp == "STEPPED")


def test_map_range_float_equal_edges():
    """From Min == From Max gives 0 (and To Min > To Max clamps by range)."""
    case = Case("plane")
    x, _, _ = case.xyz(case.sweep((3.0, 1.0, 1.0), (0.0, 0.0, 0.0)))
    m = case.node("ShaderNodeMapRange", data_type="FLOAT", clamp=True)
    case.link(x, m.inputs["Value"])
    sock(m.inputs, "From Min").default_value = 0.5
    sock(m.inputs, "From Max").default_value = 0.5
    case.emit(m.outputs["Result"])
    evaluate_case(case, "map_range/equal_edges/plane")


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("clamp", [False, True])
@pytest.mark.parametrize("interp", INTERPOLATIONS)
def test_map_range_vector(interp: str, clamp: bool, shape: str):
    case = Case(shape)
    m = case.node("ShaderNodeMapRange", data_type="FLOAT_VECTOR", interpolation_type=interp,
                  clamp=clamp)
    case.link(case.sweep((3.0, -2.5, 2.0), (0.1, 0.2, 0.3)), sock(m.inputs, "Vector"))
    case.link(case.sweep((0.3, 0.2, 0.0), (-1.0, 1.0, 0.0)), sock(m.inputs, "From_Min_FLOAT3"))
    sock(m.inputs, "From_Max_FLOAT3").default_value = (1.5, -1.2, 0.0)  # z: equal edges
    sock(m.inputs, "To_Min_FLOAT3").default_value = (-0.5, 2.0, 0.3)
    sock(m.inputs, "To_Max_FLOAT3").default_value = (2.0, -1.0, 1.0)
    sock(m.inputs, "Steps_FLOAT3").default_value = (3.5, 2.0, 0.0)
    case.emit(sock(m.outputs, "Vector"))
    evaluate_case(case, f"map_range_vector/{interp}/clamp={clamp}/{shape}",
                  jumps=interp == "STEPPED")


# --------------------------------------------------------------------------- Clamp, XYZ
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("swapped", [False, True])
def test_clamp(swapped: bool, shape: str):
    """Channels: Min Max, Range, Range with both edges linked. Swapped: Min > Max."""
    case = Case(shape)
    x, y, z = case.xyz(case.sweep((3.0, 0.5, 0.5), (0.1, -0.2, 1.3)))
    outs = []
    for clamp_type, both_linked in (("MINMAX", False), ("RANGE", False), ("RANGE", True)):
        m = case.node("ShaderNodeClamp", clamp_type=clamp_type)
        case.link(x, m.inputs["Value"])
        lo, hi = (m.inputs["Max"], m.inputs["Min"]) if swapped else (m.inputs["Min"],
                                                                       m.inputs["Max"])
        case.link(y, lo)  # a linked edge in [-0.7, 0.3]
        if both_linked:
            case.link(z, hi)  # in [0.8, 1.8] on the sphere, 1.3 on the plane
        else:
            hi.default_value = 1.2
        outs.append(m.outputs["Result"])
    case.emit(case.combine(*outs))
    evaluate_case(case, f"clamp/swapped={swapped}/{shape}")


@pytest.mark.parametrize("shape", SHAPES)
def test_separate_combine_xyz(shape: str):
    case = Case(shape)
    x, y, z = case.xyz(case.sweep((3.0, -2.0, 1.5), (0.2, 0.1, 0.5)))
    case.emit(case.combine(z, x, y))
    evaluate_case(case, f"xyz/{shape}")


# --------------------------------------------------------------------------- colour
COLOR_SWEEPS = {
    "wide": ((1.2, -0.9, 0.8), (0.4, 0.5, 0.3)),      # negative and > 1 channels
    "unit": ((0.45, -0.4, 0.35), (0.5, 0.5, 0.5)),     # inside [0, 1]
}


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sweep", sorted(COLOR_SWEEPS))
@pytest.mark.parametrize("mode", ["RGB", "HSV", "HSL"])
def test_separate_color(mode: str, sweep: str, shape: str):
    case = Case(shape)
    s = case.node("ShaderNodeSeparateColor", mode=mode)
    case.link(case.sweep(*COLOR_SWEEPS[sweep]), s.inputs["Color"])
    case.emit(case.combine(s.outputs["Red"], s.outputs["Green"], s.outputs["Blue"]))
    evaluate_case(case, f"separate_color/{mode}/{sweep}/{shape}", jumps=mode != "RGB")


HSV_SWEEPS = {
    "unit": ((0.5, 0.45, 0.4), (0.5, 0.5, 0.55)),      # h, s, v in [0, 1]
    "wide": ((0.8, 0.8, 0.9), (0.45, 0.4, 0.6)),       # h < 0 and > 1, s < 0, v > 1
}


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sweep", sorted(HSV_SWEEPS))
@pytest.mark.parametrize("mode", ["RGB", "HSV", "HSL"])
def test_combine_color(mode: str, sweep: str, shape: str):
    case = Case(shape)
    h, s, v = case.xyz(case.sweep(*HSV_SWEEPS[sweep]))
    c = case.node("ShaderNodeCombineColor", mode=mode)
    for src, name in zip((h, s, v), ("Red", "Green", "Blue"), strict=True):
        case.link(src, c.inputs[name])
    case.emit(c.outputs["Color"])
    evaluate_case(case, f"combine_color/{mode}/{sweep}/{shape}", jumps=mode != "RGB")


@pytest.mark.parametrize("shape", SHAPES)
def test_rgb_to_bw(shape: str):
    case = Case(shape)
    n = case.node("ShaderNodeRGBToBW")
    case.link(case.sweep(*COLOR_SWEEPS["wide"]), n.inputs["Color"])
    case.emit(n.outputs["Val"])
    evaluate_case(case, f"rgb_to_bw/{shape}")


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sweep", [(250.0, 560.0), (4.0, 377.0), (12.0, 600.0)])
def test_wavelength(sweep: tuple[float, float], shape: str):
    """Visible range and beyond, the 375 nm table start, and a narrow slice."""
    if bpy.app.version < (5, 0, 0):
        pytest.skip("Wavelength is refused before Blender 5.0 (test_wavelength_refused)")
    case = Case(shape)
    x, _, _ = case.xyz(case.sweep((sweep[0], 1.0, 1.0), (sweep[1], 0.0, 0.0)))
    n = case.node("ShaderNodeWavelength")
    case.link(x, n.inputs["Wavelength"])
    case.emit(n.outputs["Color"])
    evaluate_case(case, f"wavelength/{sweep}/{shape}")


def test_wavelength_refused_before_blender_5():
    """Cycles 4.x's Wavelength differs from 5.0's (R -1.7e-4, B +2.4e-4 relative inside
    the visible range, other values beyond it): refused there, naming the node."""
    from affine_bake.shader_nodes import translate
    from affine_bake.shader_nodes.errors import UnsupportedNodeError

    case = Case("plane")
    n = case.node("ShaderNodeWavelength")
    n.name = "Spectrum"
    case.emit(n.outputs["Color"])
    mat = case.obj.active_material
    if bpy.app.version < (5, 0, 0):
        with pytest.raises(UnsupportedNodeError, match="'Spectrum'.*Wavelength"):
            translate.translate(mat)
    else:
        assert "Spectrum" in translate.translate(mat).nodes
    assert translate.version_gap("ShaderNodeWavelength", {}, (4, 5, 0))
    assert translate.version_gap("ShaderNodeWavelength", {}, (5, 0, 0)) is None
    case = Case("plane")
    n = case.node("ShaderNodeBlackbody")
    n.name = "Glow"
    case.emit(n.outputs["Color"])
    if bpy.app.version < (5, 0, 0):
        with pytest.raises(UnsupportedNodeError, match="'Glow'.*constant Blackbody"):
            translate.translate(case.obj.active_material)
    assert "constant" in translate.version_gap("ShaderNodeBlackbody", {}, (4, 5, 0))
    assert translate.version_gap("ShaderNodeBlackbody", {}, (4, 5, 0),
                                 frozenset({"Temperature"})) is None
    assert translate.version_gap("ShaderNodeBlackbody", {}, (5, 0, 0)) is None


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sweep", [(6000.0, 6500.0), (300.0, 1100.0), (100.0, 6400.0)])
def test_blackbody(sweep: tuple[float, float], shape: str):
    """Every fitted piece and both constant ends; narrow sweeps across piece edges."""
    case = Case(shape)
    x, _, _ = case.xyz(case.sweep((sweep[0], 1.0, 1.0), (sweep[1], 0.0, 0.0)))
    n = case.node("ShaderNodeBlackbody")
    case.link(x, n.inputs["Temperature"])
    case.emit(n.outputs["Color"])
    evaluate_case(case, f"blackbody/{sweep}/{shape}")


@pytest.mark.parametrize("temperature", [1500.0, 6500.0])
def test_blackbody_constant_temperature(temperature: float):
    """A constant Temperature is folded by Cycles' compiler without the 5.1+ kernel's
    rec709_to_rgb: points and bounds follow the folded value from Blender 5.0 (4.x folds
    it 6e-6 off and is refused: reported as skipped)."""
    case = Case("plane")
    n = case.node("ShaderNodeBlackbody")
    n.inputs["Temperature"].default_value = temperature
    case.emit(n.outputs["Color"])
    evaluate_case(case, f"blackbody/constant {temperature}")


# --------------------------------------------------------------------------- AA vs IA
def _chain_sin_product(case: Case):
    """sin(a · b) + exp(y / 3) · x: products, a transcendental, correlated inputs."""
    a = case.sweep((1.2, -0.8, 0.5), (0.2, 0.1, 0.3))
    b = case.sweep((-0.6, 0.9, 0.4), (0.3, -0.2, 0.1))
    d = case.node("ShaderNodeVectorMath", operation="DOT_PRODUCT")
    case.link(a, sock(d.inputs, "Vector"))
    case.link(b, sock(d.inputs, "Vector_001"))
    s = case.node("ShaderNodeMath", operation="SINE")
    case.link(sock(d.outputs, "Value"), sock(s.inputs, "Value"))
    x, y, _ = case.xyz(case.coords)
    e = case.node("ShaderNodeMath", operation="MULTIPLY_ADD")
    case.link(y, sock(e.inputs, "Value"))
    sock(e.inputs, "Value_001").default_value = 1.0 / 3.0
    sock(e.inputs, "Value_002").default_value = 0.0
    ex = case.node("ShaderNodeMath", operation="EXPONENT")
    case.link(e.outputs["Value"], sock(ex.inputs, "Value"))
    mul = case.node("ShaderNodeMath", operation="MULTIPLY")
    case.link(ex.outputs["Value"], sock(mul.inputs, "Value"))
    case.link(x, sock(mul.inputs, "Value_001"))
    add = case.node("ShaderNodeMath", operation="ADD")
    case.link(s.outputs["Value"], sock(add.inputs, "Value"))
    case.link(mul.outputs["Value"], sock(add.inputs, "Value_001"))
    return add.outputs["Value"]


def _chain_hsv_roundtrip(case: Case):
    """Combine HSV of a smooth sweep, then its length and a map range: colour maths."""
    h, s, v = case.xyz(case.sweep((0.3, 0.2, 0.2), (0.5, 0.6, 0.7)))
    c = case.node("ShaderNodeCombineColor", mode="HSL")
    for src, name in zip((h, s, v), ("Red", "Green", "Blue"), strict=True):
        case.link(src, c.inputs[name])
    bw = case.node("ShaderNodeRGBToBW")
    case.link(c.outputs["Color"], bw.inputs["Color"])
    m = case.node("ShaderNodeMapRange", interpolation_type="SMOOTHERSTEP")
    case.link(bw.outputs["Val"], m.inputs["Value"])
    return m.outputs["Result"]


def _chain_vector(case: Case):
    """normalize(cross(a, b)) · c, then tanh: vector maths with square roots."""
    a = case.sweep((1.2, -0.8, 0.5), (0.9, 0.1, 0.3))
    b = case.sweep((-0.6, 0.9, 0.4), (0.3, -1.2, 0.1))
    cr = case.node("ShaderNodeVectorMath", operation="CROSS_PRODUCT")
    case.link(a, sock(cr.inputs, "Vector"))
    case.link(b, sock(cr.inputs, "Vector_001"))
    nm = case.node("ShaderNodeVectorMath", operation="NORMALIZE")
    case.link(sock(cr.outputs, "Vector"), sock(nm.inputs, "Vector"))
    d = case.node("ShaderNodeVectorMath", operation="DOT_PRODUCT")
    case.link(sock(nm.outputs, "Vector"), sock(d.inputs, "Vector"))
    case.link(case.sweep((0.5, 0.5, 0.5), (0.2, 0.7, -0.4)), sock(d.inputs, "Vector_001"))
    t = case.node("ShaderNodeMath", operation="TANH")
    case.link(sock(d.outputs, "Value"), sock(t.inputs, "Value"))
    return t.outputs["Value"]


CHAINS: dict[str, Callable] = {"sin_product": _chain_sin_product,
                               "hsl_luma": _chain_hsv_roundtrip, "vector": _chain_vector}


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("chain", sorted(CHAINS))
def test_smooth_chain_aa_not_wider_than_ia(chain: str, shape: str):
    """Sound bounds on smooth chains, and the AA / IA median width ratio (reported)."""
    case = Case(shape)
    case.emit(CHAINS[chain](case))
    stats = evaluate_case(case, f"chain/{chain}/{shape}")
    if "median_width_aa" in stats and "median_width_ia" in stats:
        ratio = stats["median_width_aa"] / max(stats["median_width_ia"], 1e-300)
        stats["aa_ia_ratio"] = ratio
        assert ratio <= 1.0 + 1e-9, stats


# --------------------------------------------------------------------------- random boxes
def _random_boxes(n_in: int, centre: float, seed: int, n: int = 160):
    """n random boxes in n_in dimensions: centres in ±centre, widths 1e-3 .. 2 (log)."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1.0, 1.0, (n, n_in)) * centre
    w = 10.0 ** rng.uniform(-3.0, 0.3, (n, n_in))
    return c - w / 2, c + w / 2, rng


def _as_list(value):
    return list(value) if isinstance(value, tuple) else [value]


def assert_boxes_contain_points(fn: Callable, n_in: int, centre: float = 3.0, seed: int = 0):
    """Bounds of fn over random boxes (every range arithmetic) contain fn at 33 points of
    each box (corners, centre and random points), evaluated in point arithmetic."""
    from affine_bake.aa_core import arithmetic

    lo, hi, rng = _random_boxes(n_in, centre, seed)
    n = len(lo)
    corners = np.array(np.meshgrid(*[[0.0, 1.0]] * n_in)).reshape(n_in, -1).T[:16]
    ts = np.concatenate([corners, [[0.5] * n_in], rng.uniform(0, 1, (32 - len(corners), n_in))])
    pa = arithmetic("point")
    samples = []
    for t in ts:
        p = np.clip(lo + t * (hi - lo), lo, hi)  # inside the box despite rounding
        values = _as_list(fn(pa, *pa.inputs(p, p)))
        samples.append([np.asarray(v, dtype=np.float64) for v in values])
    for method in METHODS:
        ar = arithmetic(method)
        outs = _as_list(fn(ar, *ar.inputs(lo, hi)))
        for k, form in enumerate(outs):
            blo, bhi = (np.broadcast_to(b, (n,)) for b in ar.bounds(form))
            for s in samples:
                v = np.broadcast_to(s[k], (n,))
                bad = ~np.isnan(v) & ((v < blo) | (v > bhi))
                assert not bad.any(), (method, k, lo[bad][:3], hi[bad][:3], v[bad][:3],
                                       blo[bad][:3], bhi[bad][:3])


@pytest.mark.parametrize("centre", [0.5, 3.0, 30.0])
@pytest.mark.parametrize("op", MATH_OPERATIONS)
def test_math_random_boxes(op: str, centre: float):
    from affine_bake.shader_nodes.nodes.converter_math import math_operation

    assert_boxes_contain_points(lambda ar, a, b, c: math_operation(ar, op, a, b, c), 3,
                                centre=centre)


@pytest.mark.parametrize("op", VECTOR_OPERATIONS)
def test_vector_math_random_boxes(op: str):
    from affine_bake.shader_nodes.nodes.converter_math import vector_math_operation

    def fn(ar, *x):
        vector, value = vector_math_operation(ar, op, x[0:3], x[3:6], x[6:9], x[9])
        return (*vector, value)

    assert_boxes_contain_points(fn, 10, centre=2.0)


@pytest.mark.parametrize("clamp", [False, True])
@pytest.mark.parametrize("interp", INTERPOLATIONS)
def test_map_range_random_boxes(interp: str, clamp: bool):
    from affine_bake.shader_nodes.nodes import converter as cv

    def fn(ar, v, fmin, fmax, tmin, tmax, steps):
        return (cv.map_range_float(ar, interp, v, fmin, fmax, tmin, tmax, steps + 3.0, clamp),
                cv.map_range_vector_component(ar, interp, v, fmin, fmax, tmin, tmax,
                                              steps + 3.0, clamp))

    assert_boxes_contain_points(fn, 6, centre=2.0)


@pytest.mark.parametrize("name", ["rgb_to_hsv", "hsv_to_rgb", "rgb_to_hsl", "hsl_to_rgb"])
@pytest.mark.parametrize("centre", [0.5, 2.0])
def test_colorspace_random_boxes(name: str, centre: float):
    from affine_bake.shader_nodes.nodes import colorspace

    fn = getattr(colorspace, name)
    assert_boxes_contain_points(lambda ar, a, b, c: fn(ar, (a + 0.5, b + 0.5, c + 0.5)), 3,
                                centre=centre)


@pytest.mark.parametrize("centre", [400.0, 6000.0])
def test_blackbody_wavelength_random_boxes(centre: float):
    from affine_bake.shader_nodes.nodes import converter as cv

    def fn(ar, x):
        t = x * 1000.0 + centre
        bb = cv.blackbody_node(ar, None, {"Temperature": t}, None)["Color"]
        wl = cv.wavelength_node(ar, None, {"Wavelength": x * 60.0 + 0.1 * centre}, None)["Color"]
        return (*bb, *wl)

    assert_boxes_contain_points(fn, 1, centre=3.0)
