"""The materials of the stability catalogue (docs/stability.md), one builder per case.

Each builder takes a node tree and returns the socket wired into the Emission colour of
a plane (UV [0, 1]², object xy [-1, 1]²). Shared by the tests and stability_measure.py.
"""

from __future__ import annotations

from affine_bake.tests.support.stability_util import (
    combine,
    math,
    texture,
    uv_components,
    uv_vector,
    vmath,
)


# --------------------------------------------------------------------------- discontinuities
def checker(nt):
    return texture(nt, "ShaderNodeTexChecker", uv_vector(nt), values={"Scale": 5.0},
                   out="Color")


def floor_(nt):
    u, _ = uv_components(nt)
    return math(nt, "FLOOR", math(nt, "MULTIPLY", u, 7.3))


def fract_(nt):
    u, v = uv_components(nt)
    return math(nt, "FRACT", math(nt, "MULTIPLY_ADD", u, 6.1, math(nt, "MULTIPLY", v, 2.3)))


def modulo(nt):
    u, _ = uv_components(nt)
    return math(nt, "MODULO", math(nt, "SUBTRACT", math(nt, "MULTIPLY", u, 5.0), 2.5), 0.7)


def floored_modulo(nt):
    u, _ = uv_components(nt)
    return math(nt, "FLOORED_MODULO", math(nt, "SUBTRACT", math(nt, "MULTIPLY", u, 5.0), 2.5),
                0.7)


def compare(nt):
    u, _ = uv_components(nt)
    return math(nt, "COMPARE", u, 0.5, 0.1)


def step(nt):
    """Step (Greater Than) along a diagonal line."""
    u, v = uv_components(nt)
    return math(nt, "GREATER_THAN", math(nt, "ADD", u, v), 0.93)


def ramp_constant(nt):
    u, _ = uv_components(nt)
    r = nt.nodes.new("ShaderNodeValToRGB")
    r.color_ramp.interpolation = "CONSTANT"
    r.color_ramp.elements[0].color = (0.1, 0.2, 0.9, 1.0)
    r.color_ramp.elements[1].position = 0.6
    e = r.color_ramp.elements.new(0.3)
    e.color = (0.9, 0.5, 0.1, 1.0)
    nt.links.new(u, r.inputs["Fac"])
    return r.outputs["Color"]


def brick(nt):
    return texture(nt, "ShaderNodeTexBrick", uv_vector(nt), values={"Scale": 3.0},
                   out="Color")


def voronoi_f1_color(nt):
    return texture(nt, "ShaderNodeTexVoronoi", uv_vector(nt), values={"Scale": 6.0},
                   out="Color")


def voronoi_f2_f1(nt):
    """Distance F2 - F1: 0 on every cell border (a crease)."""
    f1 = texture(nt, "ShaderNodeTexVoronoi", uv_vector(nt), values={"Scale": 6.0},
                 out="Distance")
    f2 = texture(nt, "ShaderNodeTexVoronoi", uv_vector(nt), props={"feature": "F2"},
                 values={"Scale": 6.0}, out="Distance")
    return math(nt, "SUBTRACT", f2, f1)


def voronoi_ties(nt):
    """Randomness 0: every cell point on the lattice, so distances tie on whole lines."""
    return texture(nt, "ShaderNodeTexVoronoi", uv_vector(nt),
                   props={"voronoi_dimensions": "2D"},
                   values={"Scale": 4.0, "Randomness": 0.0}, out="Color")


def voronoi_edge(nt):
    return texture(nt, "ShaderNodeTexVoronoi", uv_vector(nt),
                   props={"feature": "DISTANCE_TO_EDGE"}, values={"Scale": 6.0},
                   out="Distance")


def gradient_radial(nt):
    """Radial gradient on object coordinates: its seam (atan2 branch cut) on -x."""
    return texture(nt, "ShaderNodeTexGradient", uv_vector(nt, "Object"),
                   props={"gradient_type": "RADIAL"}, out="Fac")


def wave_saw(nt):
    return texture(nt, "ShaderNodeTexWave", uv_vector(nt),
                   props={"wave_profile": "SAW"}, values={"Scale": 2.0}, out="Color")


DISCONTINUITIES = {
    "checker": checker, "floor": floor_, "fract": fract_, "modulo": modulo,
    "floored_modulo": floored_modulo, "compare": compare, "step": step,
    "ramp_constant": ramp_constant, "brick": brick, "voronoi_f1_color": voronoi_f1_color,
    "voronoi_f2_f1": voronoi_f2_f1, "voronoi_ties": voronoi_ties,
    "voronoi_edge": voronoi_edge, "gradient_radial": gradient_radial, "wave_saw": wave_saw,
}


# --------------------------------------------------------------------------- singular ops
def _centered(nt):
    """(x, y) = 2 (u, v) - 1: object-like coordinates through 0 at the plane's centre."""
    u, v = uv_components(nt)
    return math(nt, "MULTIPLY_ADD", u, 2.0, -1.0), math(nt, "MULTIPLY_ADD", v, 2.0, -1.0)


def divide_zero(nt):
    """1 / x through x = 0 (Blender's safe division: 0 there)."""
    x, _ = _centered(nt)
    return math(nt, "DIVIDE", 1.0, x)


def divide_self(nt):
    """x / x over a range through 0: 1 or 0, never anything else."""
    x, _ = _centered(nt)
    return math(nt, "DIVIDE", x, x)


def sqrt_edge(nt):
    x, _ = _centered(nt)
    return math(nt, "SQRT", x)


def log_edge(nt):
    x, _ = _centered(nt)
    return math(nt, "LOGARITHM", x, 2.718281828)


def pow_edge(nt):
    """x ** 0.5 at negative x (safe_powf: 0) and 0."""
    x, _ = _centered(nt)
    return math(nt, "POWER", x, 0.5)


def pow_negative_exponent(nt):
    x, _ = _centered(nt)
    return math(nt, "POWER", x, -2.0)


def pow_varying(nt):
    """x ** y with both varying through 0."""
    x, y = _centered(nt)
    return math(nt, "POWER", x, math(nt, "MULTIPLY", y, 3.0))


def tan_pole(nt):
    """tan over [0, 3.2]: a pole at pi/2 inside the plane."""
    u, _ = uv_components(nt)
    return math(nt, "TANGENT", math(nt, "MULTIPLY", u, 3.2))


def asin_outside(nt):
    """asin of [-2, 2] (Blender: safe_asinf clamps)."""
    x, _ = _centered(nt)
    return math(nt, "ARCSINE", math(nt, "MULTIPLY", x, 2.0))


def acos_outside(nt):
    x, _ = _centered(nt)
    return math(nt, "ARCCOSINE", math(nt, "MULTIPLY", x, 2.0))


def atan2_origin(nt):
    x, y = _centered(nt)
    return math(nt, "ARCTAN2", y, x)


def normalize_zero(nt):
    """normalize of (x, y, 0) through the origin (safe_normalize: 0 there)."""
    x, y = _centered(nt)
    return vmath(nt, "NORMALIZE", combine(nt, x, y, 0.0))[0]


def inverse_sqrt_zero(nt):
    x, _ = _centered(nt)
    return math(nt, "INVERSE_SQRT", x)


SINGULAR = {
    "divide_zero": divide_zero, "divide_self": divide_self, "sqrt": sqrt_edge,
    "log": log_edge, "pow_half": pow_edge, "pow_minus2": pow_negative_exponent,
    "pow_varying": pow_varying, "tan_pole": tan_pole, "asin": asin_outside,
    "acos": acos_outside, "atan2_origin": atan2_origin, "normalize_zero": normalize_zero,
    "inverse_sqrt": inverse_sqrt_zero,
}


# --------------------------------------------------------------------------- numeric edges
def offset_uv(nt, offset: float, scale: float = 1.0):
    """UV * scale + (offset, offset, 0) through Vector Math."""
    vec = uv_vector(nt)
    if scale != 1.0:
        vec = vmath(nt, "SCALE", vec, scale=scale)[0]
    return vmath(nt, "ADD", vec, (offset, offset, 0.0))[0]


def noise_at(offset: float, scale: float = 1.0, dims: str = "3D"):
    def build(nt):
        return texture(nt, "ShaderNodeTexNoise", offset_uv(nt, offset),
                       props={"noise_dimensions": dims},
                       values={"Scale": scale, "Detail": 2.0}, out="Fac")
    build.__name__ = f"noise_at_{offset:g}"
    return build


def texture_scaled(bl_idname: str, scale: float, out: str, props: dict | None = None):
    def build(nt):
        return texture(nt, bl_idname, uv_vector(nt), props=props or {},
                       values={"Scale": scale}, out=out)
    build.__name__ = f"{bl_idname}_{scale:g}"
    return build


def sine_scaled(factor: float):
    def build(nt):
        u, v = uv_components(nt)
        return math(nt, "SINE", math(nt, "MULTIPLY", math(nt, "ADD", u, v), factor))
    return build


NEAR_WRAP = {  # Cycles' noise precision wrap: fmod(p, 1e5), + 0.5 beyond 1e6
    "noise_1e5": noise_at(99999.5), "noise_1e5_2d": noise_at(99999.5, dims="2D"),
    "noise_1e6": noise_at(999999.5), "noise_1e5_4d": noise_at(99999.5, dims="4D"),
    "noise_neg_1e5": noise_at(-100000.5), "noise_3e6": noise_at(3e6),
}

LARGE_SCALE = {
    "noise_1e6": texture_scaled("ShaderNodeTexNoise", 1e6, "Fac"),
    "voronoi_1e6": texture_scaled("ShaderNodeTexVoronoi", 1e6, "Distance"),
    "checker_1e7": texture_scaled("ShaderNodeTexChecker", 1e7, "Fac"),
    "wave_1e6": texture_scaled("ShaderNodeTexWave", 1e6, "Fac"),
    "magic_1e6": texture_scaled("ShaderNodeTexMagic", 1e6, "Fac"),
    "brick_1e6": texture_scaled("ShaderNodeTexBrick", 1e6, "Fac"),
    "sine_1e8": sine_scaled(1e8),
}


# --------------------------------------------------------------------------- growth
CHAIN_OPS = ("SINE", "MULTIPLY", "COSINE", "ADD", "TANH", "MULTIPLY_ADD", "SQRT", "EXPONENT")


def math_chain(n: int = 50):
    """n non-affine Math nodes in a row (sin, ×v, cos, +v/2, tanh, ·0.9+0.3, sqrt, exp),
    each fed by the previous one (plus a scaling Math node before most)."""
    def build(nt):
        u, v = uv_components(nt)
        x = u
        for i in range(n):
            op = CHAIN_OPS[i % len(CHAIN_OPS)]
            if op == "MULTIPLY":
                x = math(nt, op, x, v)
            elif op == "ADD":
                x = math(nt, op, x, math(nt, "MULTIPLY", v, 0.5))
            elif op == "MULTIPLY_ADD":
                x = math(nt, op, x, 0.9, 0.3)
            elif op == "EXPONENT":
                x = math(nt, op, math(nt, "MULTIPLY", x, -0.5))
            elif op == "SQRT":
                x = math(nt, op, math(nt, "ADD", x, 1.5))
            else:
                x = math(nt, op, math(nt, "MULTIPLY", x, 1.3))
        return x
    return build


def reuse_dag(n: int = 40):
    """x[k+1] = sin(1.1 x[k] + x[k-1] x[k-2]): every value read by three later nodes, so
    the affine forms share and accumulate symbols (2 non-affine ops per step)."""
    def build(nt):
        u, v = uv_components(nt)
        xs = [u, v, math(nt, "MULTIPLY", u, v)]
        for _ in range(n):
            a = math(nt, "MULTIPLY", xs[-2], xs[-3])
            xs.append(math(nt, "SINE", math(nt, "MULTIPLY_ADD", xs[-1], 1.1, a)))
        return xs[-1]
    return build


def nested_groups(depth: int = 8):
    """`depth` node groups nested in each other; each level computes sin(1.3 x + 0.2) of
    its input around the next level. The innermost is fed u."""
    import bpy

    def build(nt):
        u, _ = uv_components(nt)
        inner = None
        for level in range(depth):
            g = bpy.data.node_groups.new(f"Level{level}", "ShaderNodeTree")
            g.interface.new_socket("In", in_out="INPUT", socket_type="NodeSocketFloat")
            g.interface.new_socket("Out", in_out="OUTPUT", socket_type="NodeSocketFloat")
            gi = g.nodes.new("NodeGroupInput")
            go = g.nodes.new("NodeGroupOutput")
            x = gi.outputs[0]
            if inner is not None:
                node = g.nodes.new("ShaderNodeGroup")
                node.node_tree = inner
                g.links.new(x, node.inputs[0])
                x = node.outputs[0]
            x = math(g, "SINE", math(g, "MULTIPLY_ADD", x, 1.3, 0.2))
            g.links.new(x, go.inputs[0])
            inner = g
        top = nt.nodes.new("ShaderNodeGroup")
        top.node_tree = inner
        nt.links.new(u, top.inputs[0])
        return top.outputs[0]
    return build


def flat_equivalent(depth: int = 8):
    def build(nt):
        x, _ = uv_components(nt)
        for _ in range(depth):
            x = math(nt, "SINE", math(nt, "MULTIPLY_ADD", x, 1.3, 0.2))
        return x
    return build


def noise_detail(detail: float, out: str = "Fac", kind: str = "FBM", scale: float = 5.0):
    def build(nt):
        return texture(nt, "ShaderNodeTexNoise", uv_vector(nt), props={"noise_type": kind},
                       values={"Scale": scale, "Detail": detail}, out=out)
    return build
