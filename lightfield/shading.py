"""Shading under fixed scene light, written once against the arithmetic interface `ar`, so
the same code gives Cycles-matching point values and certified bounds over (u, v, s, t).

Direct light only (as a Cycles bake with only the Direct pass), with the object's shadows
on itself (`shadows`); Lambert,
GGX/Beckmann, Multiscatter GGX and Principled BSDFs whose closure `emission` carries the
outgoing radiance. What is modelled and what is approximated: docs/lightfield.md,
"Shading model".
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..shader_nodes import ir
from ..shader_nodes.errors import UnsupportedOptionError
from ..shader_nodes.nodes.inputs import fresnel_dielectric_cos
from ..shader_nodes.program import Program, Step, compile_graph
from ..shader_nodes.values import Closure
from . import ggx_energy, principled_lut

INV_PI = 1.0 / math.pi
WEIGHT_CUTOFF = 1e-5  # Cycles' CLOSURE_WEIGHT_CUTOFF
GLOSSY_TYPES = ("ShaderNodeBsdfAnisotropic", "ShaderNodeBsdfGlossy")


class LightFieldWarning(UserWarning):
    """A material or scene feature the light-field shading approximates or ignores."""


# --------------------------------------------------------------------------- lights
@dataclass
class Light:
    """One light in plain data. `direction` is the unit vector towards a Sun; `axis` the
    emitting axis (the light's −Z) of Spot and Area lights."""

    kind: str                              # "SUN" | "POINT" | "SPOT" | "AREA"
    color: tuple = (1.0, 1.0, 1.0)
    energy: float = 1.0                    # W (Point/Spot/Area) or W/m² (Sun)
    position: tuple = (0.0, 0.0, 0.0)
    direction: tuple = (0.0, 0.0, 1.0)
    axis: tuple = (0.0, 0.0, -1.0)
    spot_size: float = math.pi / 4
    spot_blend: float = 0.15
    name: str = ""

    @property
    def strength(self) -> np.ndarray:
        return np.asarray(self.color, dtype=np.float64) * float(self.energy)


@dataclass
class Lighting:
    """The fixed illumination of a light field: lights plus a constant ambient colour."""

    lights: list[Light] = field(default_factory=list)
    ambient: tuple = (0.0, 0.0, 0.0)

    def to_dict(self) -> dict:
        return {"ambient": [float(x) for x in self.ambient],
                "lights": [{k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in vars(light).items()} for light in self.lights]}


# --------------------------------------------------------------------------- geometry
def _const3(ar: Any, v, n: int) -> tuple:
    return tuple(ar.const(float(x), n) for x in v)


def incident(ar: Any, lighting: Lighting, P: tuple, n: int, shadow=None) -> list[tuple]:
    """Per light: (L, E) with L the unit direction to the light (3 forms) and E its
    irradiance scale per channel (3 forms or floats) before the BSDF's cosine, times the
    light's visibility `shadow(index)` (a form, or None where every row is lit)."""
    out = []
    for index, light in enumerate(lighting.lights):
        L, E = _unshadowed(ar, light, P, n)
        vis = None if shadow is None else shadow(index)
        out.append((L, E if vis is None else tuple(vis * e for e in E)))
    return out


def _unshadowed(ar: Any, light: Light, P: tuple, n: int) -> tuple:
    """One light's (L, E) at P, every point lit."""
    strength = light.strength
    if light.kind == "SUN":
        return _const3(ar, light.direction, n), tuple(float(x) for x in strength)
    d = tuple(float(light.position[k]) - P[k] for k in range(3))
    dist2 = ar.dot(d, d)
    inv = ar.inversesqrt(dist2)
    L = tuple(c * inv for c in d)
    if light.kind in ("POINT", "SPOT"):
        falloff = (1.0 / (4.0 * math.pi)) / dist2
        if light.kind == "SPOT":
            falloff = falloff * _spot_attenuation(ar, light, L)
    else:  # AREA as a point: Lambertian emitter of power P, radiant intensity P cos/π
        cos_l = -ar.dot(L, _const3(ar, light.axis, n))
        falloff = ar.max(cos_l, 0.0) * INV_PI / dist2
    return L, tuple(falloff * float(x) for x in strength)


def _spot_attenuation(ar: Any, light: Light, L: tuple) -> Any:
    """Cycles' spot cone: smoothstep(0, 1, (cos θ − cos_half) / smooth), smooth =
    (1 − cos_half) · blend; θ between the spot axis and the ray from the light."""
    axis = light.axis
    cos_t = -(L[0] * axis[0] + L[1] * axis[1] + L[2] * axis[2])
    cos_half = math.cos(0.5 * light.spot_size)
    smooth = (1.0 - cos_half) * light.spot_blend
    if smooth <= 0.0:
        return ar.step(cos_half, cos_t)
    return ar.smoothstep(0.0, 1.0, (cos_t - cos_half) * (1.0 / smooth))


# --------------------------------------------------------------------------- BSDFs
def lambert(ar: Any, N: tuple, L: tuple) -> Any:
    """Cycles' bsdf_diffuse_eval: max(N·L, 0)/π."""
    return ar.max(ar.dot(N, L), 0.0) * INV_PI


def _lambda(ar: Any, kind: str, alpha2: Any, cos_n: Any) -> Any:
    """Smith Λ of a direction at cos_n to the normal: GGX exactly, Beckmann as Cycles'
    rational approximation (0 below 0.39 of α² tan²)."""
    c2 = cos_n * cos_n
    x = alpha2 * ar.max((1.0 - c2) / c2, 0.0)
    if kind == "GGX":
        return 0.5 * (ar.sqrt(1.0 + x) - 1.0)
    a = ar.inversesqrt(ar.max(x, 0.39))
    rational = ((0.396 * a - 1.259) * a + 1.0) / ((2.181 * a + 3.535) * a)
    return ar.select(ar.lt(x, 0.39), ar.const(0.0, _n(ar, x)), rational)


def _n(ar: Any, x: Any) -> int:
    lo, _ = ar.bounds(x)
    return int(np.size(lo))


def microfacet(ar: Any, kind: str, alpha2: Any, N: tuple, Ng: tuple, V: tuple, L: tuple,
               fresnel=None, n: int = 1) -> Any:
    """Cycles' bsdf_microfacet_eval for reflection (times the light's cosine, as Cycles'
    eval): `F · D / (4 cos_NI) / (1 + Λ_I + Λ_O)`, 0 unless N·V > 0, N·L ≥ 0, Ng·L ≥ 0 and
    α² > 5e-7. `fresnel(cos_HI)` returns a per-channel tuple (None: F = 1)."""
    cos_ni = ar.dot(N, V)
    cos_no = ar.dot(N, L)
    cos_ngo = ar.dot(Ng, L)
    H = ar.normalize(tuple(V[k] + L[k] for k in range(3)))
    cos_nh = ar.dot(N, H)
    c2 = cos_nh * cos_nh
    if kind == "GGX":
        den = 1.0 + (alpha2 - 1.0) * c2
        D = alpha2 * INV_PI / (den * den)
    else:
        D = ar.exp((1.0 - 1.0 / c2) / alpha2) * INV_PI / (alpha2 * c2 * c2)
    common = D * 0.25 / cos_ni / (1.0 + _lambda(ar, kind, alpha2, cos_ni)
                                  + _lambda(ar, kind, alpha2, cos_no))
    valid = ar.logical_and(ar.logical_and(ar.gt(cos_ni, 0.0), ar.ge(cos_no, 0.0)),
                           ar.logical_and(ar.ge(cos_ngo, 0.0), ar.gt(alpha2, 5e-7)))
    zero = ar.const(0.0, n)
    if fresnel is None:
        return (ar.select(valid, common, zero),) * 3
    F = fresnel(ar.dot(H, V))
    return tuple(ar.select(valid, common * f, zero) for f in F)


def F0_from_ior(eta: Any) -> Any:
    r = (eta - 1.0) / (eta + 1.0)
    return r * r


def generalized_schlick_real(ar: Any, f0: tuple, eta: Any, n: int):
    """Cycles' generalized Schlick Fresnel with a negative exponent (Principled v1/v2
    dielectric): s = inverse_lerp(F0(η), 1, F_real(cos)), F = mix(f0, 1, s) per channel."""
    f0_real = F0_from_ior(eta)

    def fresnel(cos_hi: Any) -> tuple:
        s = (fresnel_dielectric_cos(ar, cos_hi, eta, n) - f0_real) / (1.0 - f0_real)
        return tuple(f + (1.0 - f) * s for f in f0)
    return fresnel


def f82_b(f0: tuple, f82: tuple) -> tuple:
    """The F82-tint B per channel: F(1/7) = f82 · Schlick(1/7)."""
    f = 6.0 / 7.0
    f5 = f ** 5
    return tuple((c + (1.0 - c) * f5) * (7.0 / (f5 * f)) * (1.0 - t)
                 for c, t in zip(f0, f82, strict=True))


def f82_fss(f0: tuple, b: tuple) -> tuple:
    """Cycles' `fresnel_f82_Fss`: the cosine-weighted hemispherical mean of the F82 tint
    Fresnel, mix(F0, 1, 1/21) − B/126."""
    return tuple(c + (1.0 - c) * (1.0 / 21.0) - bb * (1.0 / 126.0)
                 for c, bb in zip(f0, b, strict=True))


def gen_schlick_fss(ar: Any, f0: tuple, eta: Any) -> tuple:
    """Cycles' Fss of the generalized Schlick Fresnel with a negative exponent:
    mix(f0, 1, saturate((Fss_real(η) − F0(η)) / (1 − F0(η))))."""
    f0_real = F0_from_ior(eta)
    s = ar.clamp((ggx_energy.fresnel_dielectric_fss(ar, eta) - f0_real) / (1.0 - f0_real),
                 0.0, 1.0)
    return tuple(f + (1.0 - f) * s for f in f0)


def f82_tint(ar: Any, f0: tuple, f82: tuple):
    """Cycles' F82-tint conductor Fresnel: Schlick(μ) − b μ (1 − μ)⁶ with b chosen so that
    F(1/7) = f82 · Schlick(1/7)."""
    b = f82_b(f0, f82)

    def fresnel(cos_hi: Any) -> tuple:
        mu = ar.clamp(cos_hi, 0.0, 1.0)
        m = 1.0 - mu
        m5 = ar.powi(m, 5) if hasattr(ar, "powi") else m * m * m * m * m
        return tuple(c + (1.0 - c) * m5 - bb * mu * m5 * m for c, bb in zip(f0, b, strict=True))
    return fresnel


# --------------------------------------------------------------------------- node fns
LF_FUNCTIONS: dict[str, Any] = {}


def _lf_node(*names):
    def register(fn):
        for name in names:
            LF_FUNCTIONS[name] = fn
        return fn
    return register


def _geometry(ar: Any, inp: dict, ctx: Any) -> tuple[tuple, tuple, tuple, list]:
    N = inp.get("Normal")
    N = ctx.attr("N") if N is None else tuple(ar.normalize(N))
    return N, ctx.attr("Ng"), ctx.attr("I"), ctx.attr("lf:lights")


def _ambient(ctx: Any) -> tuple:
    return tuple(ctx.object_info.get("lf:ambient", (0.0, 0.0, 0.0)))


def _sum3(parts: list[tuple], ar: Any, n: int) -> tuple:
    if not parts:
        z = ar.const(0.0, n)
        return (z, z, z)
    acc = list(parts[0])
    for p in parts[1:]:
        acc = [a + b for a, b in zip(acc, p, strict=True)]
    return tuple(acc)


@_lf_node("ShaderNodeBsdfDiffuse")
def diffuse_bsdf(ar: Any, nd: ir.Node, inp: dict, ctx: Any) -> dict:
    """Lambert under the fixed lights, plus albedo × ambient."""
    N, _, _, lights = _geometry(ar, inp, ctx)
    color = inp["Color"]
    irr = _diffuse_irradiance(ar, N, lights, ctx)
    amb = _ambient(ctx)
    return {"BSDF": Closure(tuple(color[k] * (irr[k] + amb[k]) for k in range(3)))}


def _diffuse_irradiance(ar: Any, N: tuple, lights: list, ctx: Any) -> tuple:
    parts = []
    for L, E in lights:
        f = lambert(ar, N, L)
        parts.append(tuple(f * E[k] for k in range(3)))
    return _sum3(parts, ar, ctx.n)


def _glossy_kind(nd: ir.Node) -> str:
    dist = nd.props.get("distribution", "GGX")
    if dist in ("GGX", "MULTI_GGX"):
        return "GGX"
    if dist == "BECKMANN":
        return "BECKMANN"
    raise UnsupportedOptionError(f"glossy distribution {dist!r} is not supported in light "
                                 "fields; use GGX or Beckmann")


@_lf_node(*GLOSSY_TYPES)
def glossy_bsdf(ar: Any, nd: ir.Node, inp: dict, ctx: Any) -> dict:
    """GGX/Beckmann reflection (no Fresnel: the colour is the weight), as Cycles."""
    kind = _glossy_kind(nd)
    if isinstance(nd.inputs.get("Tangent"), ir.Link):
        raise UnsupportedOptionError("anisotropic glossy (a linked Tangent) is not supported")
    N, Ng, V, lights = _geometry(ar, inp, ctx)
    r = ar.clamp(inp["Roughness"], 0.0, 1.0)
    alpha = r * r
    alpha2 = alpha * alpha
    color = inp["Color"]
    if nd.props.get("distribution") == "MULTI_GGX":
        color = tuple(ar.max(c, 0.0) for c in color)
        # Cycles' constant-Fresnel energy compensation: Fss is the colour
        comp, _ = ggx_energy.compensation(ar, r, ar.dot(N, V), color)
        color = tuple(c * k for c, k in zip(color, comp, strict=True))
    parts = []
    for L, E in lights:
        f = microfacet(ar, kind, alpha2, N, Ng, V, L, None, ctx.n)
        parts.append(tuple(f[k] * E[k] for k in range(3)))
    rad = _sum3(parts, ar, ctx.n)
    amb = _ambient(ctx)
    return {"BSDF": Closure(tuple(color[k] * (rad[k] + amb[k]) for k in range(3)))}


PRINCIPLED_IGNORED = {  # input: why it matters
    "Sheen Weight": "sheen layer", "Coat Weight": "coat layer",
    "Transmission Weight": "transmission lobe", "Subsurface Weight": "subsurface",
    "Thin Film Thickness": "thin film", "Diffuse Roughness": "Oren-Nayar diffuse",
}


@_lf_node("ShaderNodeBsdfPrincipled")
def principled_bsdf(ar: Any, nd: ir.Node, inp: dict, ctx: Any) -> dict:
    """Principled BSDF: metallic (F82 tint) + dielectric specular (generalized Schlick) GGX
    lobes, the diffuse base under the specular albedo, and the emission."""
    n = ctx.n
    N, Ng, V, lights = _geometry(ar, inp, ctx)
    base = inp["Base Color"]
    base_c = tuple(ar.clamp(c, 0.0, 1.0) for c in base)
    metallic = ar.clamp(inp["Metallic"], 0.0, 1.0)
    r = ar.clamp(inp["Roughness"], 0.0, 1.0)
    alpha = r * r
    alpha2 = alpha * alpha
    ior = ar.max(inp["IOR"], 1e-5)
    tint = tuple(ar.max(c, 0.0) for c in inp["Specular Tint"])
    level = ar.max(inp["Specular IOR Level"], 0.0)
    f0 = F0_from_ior(ior)
    eta = ior
    llo, lhi = ar.bounds(level)
    if not (np.all(llo == 0.5) and np.all(hi_eq(lhi, 0.5))):
        f0 = f0 * (2.0 * level)
        sf = ar.sqrt(ar.clamp(f0, 0.0, 1.0 - 1e-7))
        eta_adj = (1.0 + sf) / (1.0 - sf)
        eta = ar.select(ar.lt(ior, 1.0), 1.0 / eta_adj, eta_adj)
    spec_f0 = tuple(ar.clamp(f0 * t, 0.0, 1.0) for t in tint)  # Cycles saturates f0
    f_spec = generalized_schlick_real(ar, spec_f0, eta, n)
    metal_tint = tuple(ar.min(t, 1.0) for t in tint)
    f_metal = f82_tint(ar, base_c, metal_tint)
    amb = _ambient(ctx)
    one = ar.const(1.0, n)
    w_spec = 1.0 - metallic
    cos_nv = ar.dot(N, V)
    # Multiscatter GGX: both lobes scaled by Cycles' energy compensation, the specular
    # layer's weight (hence its albedo in the layering) included
    ms_metal = ms_spec = dark = (1.0, 1.0, 1.0)
    if nd.props.get("distribution", "MULTI_GGX") == "MULTI_GGX":
        ms_metal, _ = ggx_energy.compensation(ar, r, cos_nv,
                                              f82_fss(base_c, f82_b(base_c, metal_tint)))
        ms_spec, e_spec = ggx_energy.compensation(ar, r, cos_nv,
                                                  gen_schlick_fss(ar, spec_f0, eta))
        dark = tuple(m * e_spec for m in ms_spec)  # the weight's darkening
    # the diffuse base under the specular layer's albedo as Cycles estimates it:
    # weight · mix(f0, 1, S(roughness, N·V, z)), S its 16³ lookup table (principled_lut)
    z = ar.sqrt(abs((eta - 1.0) / (eta + 1.0)))
    S = principled_lut.lookup(ar, r, cos_nv, z)
    albedo = tuple((f + (1.0 - f) * S) * d for f, d in zip(spec_f0, dark, strict=True))
    layer = ar.clamp(1.0 - ar.max(ar.max(albedo[0], albedo[1]), albedo[2]), 0.0, 1.0)
    w_diff = w_spec * layer
    spec_on = ar.ne(eta, 1.0)
    irr = _diffuse_irradiance(ar, N, lights, ctx)
    parts = [tuple(base[k] * w_diff * (irr[k] + amb[k]) for k in range(3))]
    for L, E in lights:
        fm = microfacet(ar, "GGX", alpha2, N, Ng, V, L, f_metal, n)
        fs = microfacet(ar, "GGX", alpha2, N, Ng, V, L, f_spec, n)
        parts.append(tuple((metallic * ms_metal[k] * fm[k]
                            + w_spec * ms_spec[k] * ar.select(spec_on, fs[k], 0.0 * one))
                           * E[k] for k in range(3)))
    if any(amb):
        fmn = f_metal(cos_nv)
        parts.append(tuple((metallic * ms_metal[k] * fmn[k] + w_spec * albedo[k]) * amb[k]
                           for k in range(3)))
    em = inp["Emission Color"]
    strength = inp["Emission Strength"]
    parts.append(tuple(em[k] * strength for k in range(3)))
    return {"BSDF": Closure(_sum3(parts, ar, n))}


def hi_eq(a, v) -> np.ndarray:
    return np.asarray(a) == v


# --------------------------------------------------------------------------- programs
def ensure_registered() -> None:
    """Load every node module, so the translator knows every node type."""
    from ..shader_nodes.nodes import load_all

    load_all()


def _const_input(node: ir.Node, name: str):
    v = node.inputs.get(name)
    if isinstance(v, (list, tuple)):
        return v[0] if v else None
    return v  # a Link, a plain constant or None


# Blender from which the Principled BSDF's diffuse under its dielectric specular layer is
# not what principled_lut models (measured on 5.3.1: 0.09% darker at Specular IOR Level
# 0.5, 0.08% brighter at 1, equal with the layer off; 4.5-5.2 match to 1e-7)
PRINCIPLED_LAYERING_CHANGED = (5, 3, 0)


def version_gaps(graph: ir.Graph, version: tuple) -> list[str]:
    """The nodes whose light-field shading does not follow Blender `version`, with why."""
    if tuple(version) < PRINCIPLED_LAYERING_CHANGED:
        return []
    out = []
    for node in graph.nodes.values():
        if node.type != "ShaderNodeBsdfPrincipled":
            continue
        metallic = _const_input(node, "Metallic")
        level = _const_input(node, "Specular IOR Level")
        ior = _const_input(node, "IOR")
        if ((isinstance(metallic, (int, float)) and metallic >= 1.0)
                or (isinstance(level, (int, float)) and level <= 0.0)
                or (isinstance(ior, (int, float)) and ior == 1.0)):
            continue  # no dielectric layer over the diffuse
        out.append(f"node {node.name!r} (type ShaderNodeBsdfPrincipled): Blender "
                   f"{'.'.join(map(str, version[:2]))} weights the diffuse under the "
                   "dielectric specular layer differently from the albedo table Affine "
                   "Bake models (up to 1e-3); bake this light field in Blender 5.2 or "
                   "older, or use Metallic 1 or Specular IOR Level 0")
    return out


def shading_warnings(graph: ir.Graph) -> list[str]:
    """Static warnings for what the shading approximates or ignores in this graph."""
    from ..shader_nodes.nodes.shader import NO_EMISSION_SHADERS

    out = []
    for node in graph.nodes.values():
        if node.type == "ShaderNodeBsdfPrincipled":
            ignored = []
            for name, what in PRINCIPLED_IGNORED.items():
                v = _const_input(node, name)
                if isinstance(v, ir.Link) or (v is not None and float(v) > WEIGHT_CUTOFF):
                    ignored.append(f"{name} ({what})")
            alpha = _const_input(node, "Alpha")
            if isinstance(alpha, ir.Link) or (alpha is not None and float(alpha) < 1.0):
                ignored.append("Alpha (transparency)")
            if ignored:
                out.append(f"Principled BSDF {node.name!r}: ignored inputs: "
                           + ", ".join(ignored))
        elif node.type == "ShaderNodeBsdfDiffuse":
            v = _const_input(node, "Roughness")
            if isinstance(v, ir.Link) or (v is not None and float(v) > 0.0):
                out.append(f"Diffuse BSDF {node.name!r}: roughness ignored (Lambert, "
                           "not Oren-Nayar)")
        elif node.type in NO_EMISSION_SHADERS and node.type not in LF_FUNCTIONS:
            out.append(f"{node.type} {node.name!r} contributes nothing in a light field")
    return out


def light_field_program(graph: ir.Graph, warn: bool = True) -> Program:
    """The graph compiled with the light-field BSDF functions in place of the EMIT-bake
    ones. Needs the context providers "I" (view), "lf:lights" and object_info
    "lf:ambient" (see sampler4d)."""
    ensure_registered()
    program = compile_graph(graph)
    if warn:
        for msg in shading_warnings(graph):
            warnings.warn(LightFieldWarning(msg), stacklevel=2)
    steps = [Step(s.node, LF_FUNCTIONS.get(s.node.type, s.fn), s.inputs)
             for s in program.steps]
    return Program(steps, program.target, program.target_type, program.material)
