"""Normals: the Normal Map node as Cycles computes it (kernel/svm/tex_coord.h
svm_node_normal_map) and the tangent-space conversion of Blender's NORMAL bake
(render/intern/bake.cc RE_bake_normal_world_to_tangent), as a target wrapper node.

Tangent frames come from the mesh: per corner MikkTSpace tangent (object space) and
bitangent sign, and the object-space normal, all interpolated unnormalised over each
triangle (affine in the bake UV), exactly as both Cycles and the bake do.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import ir
from ..errors import UnsupportedOptionError
from ..registry import node, props

TANGENT_NORMAL = "affine_bake.TangentNormal"
TANGENT_SUFFIX = "@tangent"  # "Principled BSDF:Normal@tangent": the bake's tangent colour
DIRECTX_SUFFIX = "@tangent-directx"  # the same with green down (DirectX, Unreal)
BAKE_BIAS = 1e-5  # bake.cc normal_compress adds 1e-5 so that flat maps round to 128

Vec = tuple[Any, Any, Any]


def _cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Vec, b: Vec) -> Any:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _mat_vec(m: np.ndarray, v: Vec) -> Vec:
    """A constant 3x3 matrix times a vector of forms."""
    return tuple(v[0] * float(m[i, 0]) + v[1] * float(m[i, 1]) + v[2] * float(m[i, 2])
                 for i in range(3))


def _tangent_frame(ar: Any, ctx: Any, key: str, bake_sign: bool,
                   unit_normal: bool = False) -> tuple[Vec, Vec, Vec]:
    """(T, B, N): interpolated object-space tangent, bitangent sign x cross(N, T), and
    the object-space normal. ``bake_sign``: bake.cc's frame (its normals, the sign
    thresholded: < 0 -> -1, else 1); otherwise Cycles' (its normals, the sign interpolated
    as an attribute). ``unit_normal``: the interpolated normal normalised, as Cycles'
    Normal Map from Blender 5.1 (measured: 3e-3 closer on a UV sphere), else as is."""
    if not ctx.has(key):
        raise UnsupportedOptionError(
            f"no tangents for the {key.partition(':')[2] or key[8:] or 'render'!r} UV map: "
            "the mesh has no such UV map; pick one of its UV maps in the node")
    t = ctx.attr(key)
    sign = ctx.attr(key.replace("tangent", "tangent_sign", 1))[0]
    if bake_sign:
        one = ar.const(1.0, ctx.n)
        sign = ar.select(ar.lt(sign, 0.0), -one, one)
    n = ctx.attr("N_object" if bake_sign else "N_object_cycles")
    if unit_normal:
        n = tuple(ar.normalize(n))
    b = tuple(sign * c for c in _cross(n, t))
    return t, b, n


@props("ShaderNodeNormalMap")
def _normal_map_props(nd: Any) -> dict[str, Any]:
    return {"uv_map": str(getattr(nd, "uv_map", "") or "")}


@node("ShaderNodeNormalMap")
def normal_map(ar: Any, nd: ir.Node, inp: dict, ctx: Any) -> dict[str, Any]:
    """Cycles svm_node_normal_map (front-facing): tangent, object or world space."""
    space = nd.props.get("space", "TANGENT")
    color = [2.0 * (x - 0.5) for x in inp["Color"]]
    strength = inp["Strength"]
    if nd.props.get("convention", "OPENGL") == "DIRECTX":
        color[1] = -color[1]
    info = ctx.object_info
    minv_t = np.asarray(info["matrix_world_inv"], dtype=np.float64)[:3, :3].T
    if space == "TANGENT":
        uv = nd.props.get("uv_map", "")
        t, b, n = _tangent_frame(ar, ctx, f"tangent:{uv}" if uv else "tangent", False,
                                 nd.props.get("unit_normal", False))
        # Blender 5.0 applies the strength in tangent space (measured: xy scaled, z mixed
        # towards 1 by the saturated strength), not as a mix with the shading normal.
        cx, cy = color[0] * strength, color[1] * strength
        cz = 1.0 + (color[2] - 1.0) * ar.clamp(strength, 0.0, 1.0)
        local = tuple(cx * t[k] + cy * b[k] + cz * n[k] for k in range(3))
        world = ar.normalize(_mat_vec(minv_t, tuple(ar.normalize(local))))
        return {"Normal": tuple(world)}
    if space in ("BLENDER_OBJECT", "BLENDER_WORLD"):
        color[1], color[2] = -color[1], -color[2]
    if space in ("OBJECT", "BLENDER_OBJECT"):
        out = ar.normalize(_mat_vec(minv_t, tuple(color)))
    elif space in ("WORLD", "BLENDER_WORLD"):
        out = ar.normalize(tuple(color))
    else:
        raise UnsupportedOptionError(f"Normal Map space {space!r} is not supported")
    sd_n = ctx.attr("N")
    s = ar.max(strength, 0.0)
    mixed = tuple(sd_n[k] + (out[k] - sd_n[k]) * s for k in range(3))
    return {"Normal": tuple(ar.normalize(mixed))}


def specular_normal(ar: Any, n: Vec, ng: Vec, wi: Vec) -> tuple[Any, Vec]:
    """(truth "Cycles corrects n", the corrected normal): Cycles'
    ensure_valid_specular_reflection(Ng, I, N) (closure/bsdf_util.h). Where the mirror
    reflection R = 2 (N.I) N - I of the view I has Ng.R < t = min(0.9 Ng.I, 0.01), N is
    turned in the (X, Ng) plane, X = normalize(N - (N.Ng) Ng), to N' = Nx X + Nz Ng with
    Ng.R' = t: Nz^2 = (b -+ sqrt(b^2 - 4ac)) / 4a (+ where I.X < 0), a = (I.X)^2 + (I.Ng)^2,
    b = 2 (a + (I.Ng) t), c = (t + I.Ng)^2."""
    d = ar.dot(n, wi)
    refl = tuple(2.0 * d * n[k] - wi[k] for k in range(3))
    iz = ar.dot(wi, ng)
    t = ar.min(iz * 0.9, 0.01)
    invalid = ar.lt(ar.dot(ng, refl), t)
    along = ar.dot(n, ng)
    x = ar.normalize(tuple(n[k] - along * ng[k] for k in range(3)))
    ix = ar.dot(wi, x)
    a = ix * ix + iz * iz
    b = 2.0 * (a + iz * t)
    c = (t + iz) * (t + iz)
    root = ar.safe_sqrt(b * b - 4.0 * a * c)
    nz2 = ar.safe_divide(ar.select(ar.lt(ix, 0.0), b + root, b - root) * 0.25, a)
    nx, nz = ar.safe_sqrt(1.0 - nz2), ar.safe_sqrt(nz2)
    return invalid, tuple(nx * x[k] + nz * ng[k] for k in range(3))


def _with_specular_correction(ar: Any, world: Vec, ctx: Any) -> tuple[Any, Vec]:
    """(truth "Cycles corrects the normal here", the world normal bounded as the NORMAL
    bake may see it). The bake view is I = the smooth normal (init_from_bake.h: the ray
    comes down along -N), Ng the face normal. Where Cycles corrects, its Principled gives
    the specular closures (specular, metal, transmission, subsurface) N' and the diffuse N,
    and the pass writes normalize(sum_i |w_i| N_i) (surface_shader_average_normal): with
    N' = sin(p) X + cos(p) Ng and N = sin(q) X + cos(q) Ng, 0 <= p < q (Ng.R is
    A cos(2 angle - alpha) in the plane, >= t at angle 0 and < t at q: p, its only root in
    [0, q], is below q), every such average is normalize((1 - s) N' + s N) for some
    s in [0, 1] -- a positive combination of two vectors of one plane less than pi apart
    lies in their cone. Range arithmetics take s as a fresh symbol over [0, 1], so the
    bound holds whatever the closure weights; points keep our N (weights not modelled)."""
    invalid, spec = specular_normal(ar, world, ctx.attr("Ng"), ctx.attr("I"))
    if getattr(ar, "name", "point") == "point":
        return invalid, world
    s = ar.from_range(np.zeros(ctx.n), np.ones(ctx.n))
    arc = ar.normalize(tuple(spec[k] + (world[k] - spec[k]) * s for k in range(3)))
    return invalid, tuple(ar.select(invalid, arc[k], world[k]) for k in range(3))


@node(TANGENT_NORMAL)
def tangent_normal(ar: Any, nd: ir.Node, inp: dict, ctx: Any) -> dict[str, Any]:
    """The colour Blender's tangent-space NORMAL bake writes for a world normal: to object
    space by M^T (mul_transposed_mat3_m4_v3), through the inverse of the interpolated
    (T, B, N) frame, normalised, n / 2 + 0.5 + 1e-5 (swizzle +X +Y +Z, or +X -Y +Z with
    props["green_down"]). Bounds include
    Cycles' specular-normal correction (_with_specular_correction); props["output"] ==
    "tilt" returns 1 where it may apply, 0 elsewhere (tilt_share)."""
    world = inp.get("Value") if nd.props.get("linked", True) else None
    if world is None:
        world = ctx.attr("N")
    world = tuple(ar.normalize(tuple(world)))
    invalid, world = _with_specular_correction(ar, world, ctx)
    if nd.props.get("output") == "tilt":
        one, zero = ar.const(1.0, ctx.n), ar.const(0.0, ctx.n)
        return {"Value": (ar.select(invalid, one, zero),) * 3}
    m3 = np.asarray(ctx.object_info["matrix_world"], dtype=np.float64)[:3, :3]
    n_obj = _mat_vec(m3.T, world)
    t, b, n = _tangent_frame(ar, ctx, "tangent_bake", True)
    # inverse(T B N) n = adj n / det, det = sign (|T|^2 |N|^2 - (T.N)^2): only the sign of
    # det survives the normalisation, and it is the bitangent sign.
    sign = ctx.attr("tangent_sign_bake")[0]
    one = ar.const(1.0, ctx.n)
    s = ar.select(ar.lt(sign, 0.0), -one, one)
    coef = (_dot(n_obj, _cross(b, n)), _dot(n_obj, _cross(n, t)), _dot(n_obj, _cross(t, b)))
    unit = ar.normalize(tuple(s * c for c in coef))
    unit = [ar.intersect(x, -1.0, 1.0) for x in unit]  # components of a unit (or 0) vector
    if nd.props.get("green_down", False):  # swizzle +X -Y +Z
        unit[1] = -unit[1]
    return {"Value": tuple(x * 0.5 + (0.5 + BAKE_BIAS) for x in unit)}


def _filter_width(nd: ir.Node) -> float:
    """Cycles compiles the Filter Width into the offset coordinates: it must be a constant."""
    value = nd.inputs.get("Filter Width", 0.1)
    if isinstance(value, ir.Link):
        raise UnsupportedOptionError("a linked Filter Width is not supported (Cycles reads "
                                     "it as a constant); unlink it and type a value")
    return max(float(value), 0.0) if value is not None else 0.1


def _bump(ar: Any, nd: ir.Node, inp: dict, ctx: Any) -> dict[str, Any]:
    """Cycles svm_node_set_bump (Mikkelsen's surface gradient) with the height also
    evaluated at the bake's offset points (see MeshDomain._bump_offsets)."""
    normal = inp["Normal"] if isinstance(nd.inputs.get("Normal"), ir.Link) else ctx.attr("N")
    h_c = inp["Height"]
    fw = _filter_width(nd)
    program = inp.get("Height@program")
    ctx_dx, ctx_dy, dpdx, dpdy = ctx.attr("bump_offsets")(fw)
    if program is None:
        h_x = h_y = h_c
    else:
        from ..values import convert

        h_x, h_y = (convert(ar, program.run(ar, c), program.target_type, "VALUE", ctx.n)
                    for c in (ctx_dx, ctx_dy))
    dx = tuple(dpdx[:, k] for k in range(3))
    dy = tuple(dpdy[:, k] for k in range(3))
    rx = _cross(dy, normal)
    ry = _cross(normal, dx)
    det = _dot(dx, rx)
    surfgrad = tuple((h_x - h_c) * rx[k] + (h_y - h_c) * ry[k] for k in range(3))
    scale = -inp["Distance"] if nd.props.get("invert", False) else inp["Distance"]
    sdet = ar.sign(det)
    adet = ar.abs(det)
    raw = ar.normalize(tuple(normal[k] * adet * fw - surfgrad[k] * scale * sdet
                             for k in range(3)))
    strength = ar.max(inp["Strength"], 0.0)
    out = ar.normalize(tuple(raw[k] * strength + normal[k] * (1.0 - strength)
                             for k in range(3)))
    return {"Normal": tuple(out)}


_bump.subprograms = ("Height",)
node("ShaderNodeBump")(_bump)


def split_tangent_target(target: str) -> tuple[str, str | None]:
    """("Node:Input", convention) for a "Node:Input@tangent" target ("opengl") or a
    "Node:Input@tangent-directx" one ("directx"), else (target, None)."""
    for suffix, convention in ((TANGENT_SUFFIX, "opengl"), (DIRECTX_SUFFIX, "directx")):
        if target.endswith(suffix):
            return target[:-len(suffix)], convention
    return target, None


def wrap_tangent_space(graph: ir.Graph, convention: str = "opengl") -> ir.Graph:
    """Make the graph's target the tangent-space bake colour of its (world) normal: +Y
    green (OpenGL, Blender's default) or -Y (DirectX, Blender's bake with G = -Y)."""
    sink = graph.nodes[graph.target.node]
    linked = isinstance(sink.inputs.get("Value"), ir.Link)
    name = "affine_bake:TangentNormal"
    graph.add(ir.Node(name, TANGENT_NORMAL, props={"linked": linked,
                                                   "green_down": convention == "directx"},
                      inputs={"Value": graph.target}, input_types={"Value": "VECTOR"},
                      output_types={"Value": "VECTOR"}))
    graph.target = ir.Link(name, "Value")
    return graph


def tilt_share(sampler: Any, size: tuple[int, int], cap: int = 256) -> float | None:
    """The share of covered texel centres (at most cap x cap of them) where Cycles'
    specular-normal correction applies to a tangent-space target; None for other targets."""
    import copy

    from ...aa_core import arithmetic
    from ..program import compile_graph

    graph = getattr(sampler, "graph", None)
    names = [k for k, nd in (graph.nodes.items() if graph else ()) if nd.type == TANGENT_NORMAL]
    if not names:
        return None
    graph = copy.deepcopy(graph)
    graph.nodes[names[0]].props["output"] = "tilt"
    program = compile_graph(graph)
    w, h = (min(int(x), cap) for x in size)
    uu, vv = np.meshgrid((np.arange(w) + 0.5) / w, (np.arange(h) + 0.5) / h)
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1)
    tri, _ = sampler.domain.locate(uv)
    hit = np.flatnonzero(tri >= 0)
    if not len(hit):
        return 0.0
    ar = arithmetic("point")
    u, v = ar.inputs(uv[hit], uv[hit])
    flag = program.run_channels(ar, sampler.domain.context(ar, tri[hit], u, v))[0]
    return float(np.mean(np.asarray(flag) > 0.5))


def tilt_warnings(sampler: Any, size: tuple[int, int]) -> list[str]:
    """The bake's warning where the normal tilts past Cycles' specular limit."""
    share = tilt_share(sampler, size)
    if not share:
        return []
    target = getattr(sampler, "target", "")
    material = getattr(getattr(sampler, "material", None), "name", "") or "the material"
    return [f"{material} {split_tangent_target(target)[0]}: the normal tilts beyond "
            f"Cycles' specular limit (about 45 deg) at {share:.1%} of texels: Cycles turns "
            "the specular closures' normal towards the face there and bakes a weighted "
            "mean; the certified error covers it (wider there)"]
