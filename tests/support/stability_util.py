"""Helpers for the stability catalogue (docs/stability.md) and its tests.

Build small materials in bpy, sample them through the public `api.Sampler`, and measure
what each range method does over a grid of UV boxes against dense point samples:

* ``violations``: dense point samples outside the bound (must be 0: conservative);
* ``nan``: NaN bound ends on covered boxes (must be 0);
* ``width``: mean finite bound width, ``unbounded``: boxes with an infinite end;
* ``true``: mean width of the dense-sample range (a lower estimate of the true range).

`stability_measure.py` prints the tables of docs/stability.md with the same functions.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

METHODS = ("aa", "raa", "ia")


# --------------------------------------------------------------------------- bpy building
def fresh_plane(size: float = 2.0):
    """An empty scene holding one UV-mapped plane (UV [0, 1]², object xy [-size/2, size/2])."""
    from affine_bake.tests.support import oracle

    oracle.reset_scene()
    return oracle.add_plane(size)


def emit_material(obj, build, name: str = "Stability"):
    """A material Emission(colour = build(nt)) on `obj`; `build(nt)` returns an output
    socket (or None to leave the colour unlinked). Returns the material."""
    from affine_bake.tests.support import oracle

    mat, color_in = oracle.emission_material(name)
    nt = mat.node_tree
    out = build(nt)
    if out is not None:
        nt.links.new(out, color_in)
    obj.data.materials.append(mat)
    return mat


def uv_components(nt):
    """(U, V) float outputs of Texture Coordinate UV through Separate XYZ."""
    tc = nt.nodes.new("ShaderNodeTexCoord")
    sep = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(tc.outputs["UV"], sep.inputs["Vector"])
    return sep.outputs["X"], sep.outputs["Y"]


def uv_vector(nt, space: str = "UV"):
    """A Texture Coordinate output socket ("UV", "Object", "Generated")."""
    tc = nt.nodes.new("ShaderNodeTexCoord")
    return tc.outputs[space]


def math(nt, op: str, a, b=None, c=None, clamp: bool = False):
    """A Math node `op`; a/b/c are sockets or numbers. Returns its Value output."""
    m = nt.nodes.new("ShaderNodeMath")
    m.operation = op
    m.use_clamp = clamp
    for i, x in enumerate((a, b, c)):
        if x is None:
            continue
        if isinstance(x, (int, float)):
            m.inputs[i].default_value = float(x)
        else:
            nt.links.new(x, m.inputs[i])
    return m.outputs["Value"]


def vmath(nt, op: str, a, b=None, scale=None):
    """A Vector Math node `op`; a/b are sockets or 3-tuples. Returns (Vector, Value)."""
    m = nt.nodes.new("ShaderNodeVectorMath")
    m.operation = op
    for i, x in enumerate((a, b)):
        if x is None:
            continue
        if isinstance(x, (tuple, list)):
            m.inputs[i].default_value = x
        else:
            nt.links.new(x, m.inputs[i])
    if scale is not None:
        m.inputs["Scale"].default_value = scale
    return m.outputs[0], m.outputs[1]  # by index: unavailable sockets hide from names


def combine(nt, x, y, z=0.0):
    """Combine XYZ of sockets or numbers; its Vector output."""
    c = nt.nodes.new("ShaderNodeCombineXYZ")
    for i, v in enumerate((x, y, z)):
        if isinstance(v, (int, float)):
            c.inputs[i].default_value = float(v)
        else:
            nt.links.new(v, c.inputs[i])
    return c.outputs["Vector"]


def texture(nt, bl_idname: str, vector=None, props: dict | None = None,
            values: dict | None = None, out: str | None = None):
    """A texture node with settings; returns its output `out` (default: the first)."""
    t = nt.nodes.new(bl_idname)
    for k, v in (props or {}).items():
        setattr(t, k, v)
    for k, v in (values or {}).items():
        t.inputs[k].default_value = v
    if vector is not None:
        nt.links.new(vector, t.inputs["Vector"])
    return t.outputs[out] if out is not None else t.outputs[0]


def sampler(obj, target: str = "emit", material=None):
    from affine_bake import api

    return api.Sampler(obj, target=target, material=material)


# --------------------------------------------------------------------------- boxes, points
def grid_boxes(n: int, lo=(0.0, 0.0), hi=(1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """n × n boxes tiling [lo, hi], row-major from v = lo: (n², 2) lower and upper corners."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    t = np.arange(n)
    j, i = np.meshgrid(t, t, indexing="ij")
    step = (hi - lo) / n
    blo = lo + np.stack([i.ravel(), j.ravel()], axis=1) * step
    bhi = lo + np.stack([i.ravel() + 1, j.ravel() + 1], axis=1) * step
    bhi[i.ravel() == n - 1, 0] = hi[0]
    bhi[j.ravel() == n - 1, 1] = hi[1]
    return blo, bhi


def dense_points(blo: np.ndarray, hi: np.ndarray, k: int) -> np.ndarray:
    """(N, k*k, 2): a k × k grid in each box, corners and edges included."""
    t = np.linspace(0.0, 1.0, k)
    tu, tv = np.meshgrid(t, t)
    off = np.stack([tu.ravel(), tv.ravel()], axis=1)  # (k*k, 2)
    return blo[:, None, :] + off[None] * (hi - blo)[:, None, :]


def centre_points(blo, bhi, k: int) -> np.ndarray:
    """(N, k*k, 2): cell-centred k × k samples (what a k²-spp point bake sees)."""
    t = (np.arange(k) + 0.5) / k
    tu, tv = np.meshgrid(t, t)
    off = np.stack([tu.ravel(), tv.ravel()], axis=1)
    return blo[:, None, :] + off[None] * (bhi - blo)[:, None, :]


def sample(s, pts: np.ndarray) -> np.ndarray:
    """s.points over (N, M, 2) -> (N, M, C)."""
    n, m, _ = pts.shape
    return s.points(pts.reshape(-1, 2)).reshape(n, m, s.channels)


# --------------------------------------------------------------------------- measuring
@dataclass
class MethodStats:
    violations: int
    nan: int
    unbounded: int
    width: float  # mean finite width over boxes and channels (finite boxes only)
    seconds: float
    worst_excess: float = 0.0  # largest distance of a sample outside the bound
    ratio: float = float("nan")  # mean finite width / mean dense-range width (finite boxes)


@dataclass
class Measurement:
    boxes: int
    true: float  # mean dense-sample range width
    straddle: float  # share of boxes whose dense range exceeds `tol`
    point_miss: float  # share of straddling boxes where a 2×2 centred sample sees < half
    methods: dict[str, MethodStats] = field(default_factory=dict)
    point_nan: int = 0
    values: Any = None  # dense values (N, M, C)


def measure(s, blo: np.ndarray, bhi: np.ndarray, k: int = 9, methods=METHODS,
            tol: float = 1e-3, excess_tol: float = 0.0) -> Measurement:
    """Bounds of every method against k × k dense point samples per box."""
    vals = sample(s, dense_points(blo, bhi, k))
    with np.errstate(all="ignore"):
        dmin, dmax = np.nanmin(vals, axis=1), np.nanmax(vals, axis=1)
        true_w = dmax - dmin
        few = sample(s, centre_points(blo, bhi, 2))
        few_w = np.nanmax(few, axis=1) - np.nanmin(few, axis=1)
    straddle = true_w > tol
    miss = (few_w < 0.5 * true_w) & straddle
    finite_true = np.isfinite(true_w)
    out = Measurement(len(blo), float(np.mean(true_w[finite_true])) if finite_true.any()
                      else float("nan"), float(straddle.mean()),
                      float(miss.sum() / max(straddle.sum(), 1)),
                      point_nan=int(np.isnan(vals).sum()), values=vals)
    for m in methods:
        t = time.perf_counter()
        lo, hi = s.bounds(blo, bhi, method=m)
        dt = time.perf_counter() - t
        with np.errstate(all="ignore"):
            below = np.maximum(lo[:, None, :] - vals, 0.0)
            above = np.maximum(vals - hi[:, None, :], 0.0)
            excess = np.maximum(below, above)
            nanv = np.isnan(vals) & ~(np.isinf(lo) & np.isinf(hi))[:, None, :]
        bad = (excess > excess_tol) | nanv
        w = hi - lo
        fin = np.isfinite(w)
        ratio = float(np.mean(w[fin]) / np.mean(true_w[fin])) if fin.any() and np.mean(
            true_w[fin]) > 0 else float("nan")
        out.methods[m] = MethodStats(
            violations=int(bad.sum()), nan=int(np.isnan(lo).sum() + np.isnan(hi).sum()),
            unbounded=int((~fin).any(axis=1).sum()),
            width=float(np.mean(w[fin])) if fin.any() else float("inf"), seconds=dt,
            worst_excess=float(np.nanmax(excess)) if excess.size else 0.0, ratio=ratio)
    return out


def assert_sound(meas: Measurement, methods=METHODS) -> None:
    """Every method conservative against the dense samples and NaN-free."""
    for m in methods:
        st = meas.methods[m]
        assert st.nan == 0, f"{m}: {st.nan} NaN bound ends"
        assert st.violations == 0, (f"{m}: {st.violations} samples outside the bounds "
                                    f"(worst by {st.worst_excess:g})")


def cycles_violations(obj, method: str, regions: int = 8, per_region: int = 4,
                      target: str = "emit", unbounded: int = 0) -> tuple[int, np.ndarray]:
    """Cycles 1-spp samples outside our bounds (cycles_check.bound_violations; at most
    `unbounded` region-channels may have an infinite-width bound)."""
    from affine_bake.tests.support import cycles_check

    return cycles_check.bound_violations(obj, method, regions, per_region, target=target,
                                         unbounded=unbounded)


def peak_memory(fn, *args, **kw) -> tuple[Any, float, float]:
    """(result, seconds, peak MiB traced by tracemalloc) of fn(*args, **kw)."""
    import tracemalloc

    tracemalloc.start()
    t = time.perf_counter()
    try:
        result = fn(*args, **kw)
        dt = time.perf_counter() - t
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return result, dt, peak / 2**20


# --------------------------------------------------------------------------- IR, no bpy
def plane_mesh(n: int = 1, size: float = 2.0, uv_scale: float = 1.0, uv_offset=(0.0, 0.0)):
    """A bpy-free MeshData: an n × n grid of quads (2 triangles each) on the plane z = 0,
    object xy in [-size/2, size/2], UV in uv_offset + [0, uv_scale]²."""
    from affine_bake.shader_nodes import mesh

    t = np.linspace(0.0, 1.0, n + 1)
    gx, gy = np.meshgrid(t, t)
    uv_v = np.stack([gx.ravel(), gy.ravel()], axis=1)
    co = np.concatenate([(uv_v - 0.5) * size, np.zeros((len(uv_v), 1))], axis=1)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    a = (j * (n + 1) + i).ravel()
    b, c, d = a + 1, a + n + 2, a + n + 1
    tri_v = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    loop_vert = tri_v.ravel()
    tri_loops = np.arange(loop_vert.size).reshape(-1, 3)
    uv = uv_v[loop_vert] * uv_scale + np.asarray(uv_offset, float)
    normals = np.tile([0.0, 0.0, 1.0], (loop_vert.size, 1))
    return mesh.MeshData(
        tri_loops=tri_loops, smooth=np.zeros(len(tri_loops), bool), loop_vert=loop_vert,
        co=co, corner_normal=normals, uvs={"UVMap": uv}, colors={}, bake_uv="UVMap",
        render_uv="UVMap", matrix_world=np.eye(4), texspace_location=np.zeros(3),
        texspace_size=np.array([size / 2, size / 2, 1.0]),
        object_info={"name": "plane", "color": [1.0, 1.0, 1.0, 1.0],
                     "location": [0.0, 0.0, 0.0], "pass_index": 0, "material_pass_index": 0},
        name="plane")


def ir_math(g, name: str, op: str, a, b=0.0, c=0.0):
    """Add a Math node `name` (operation `op`, inputs a, b, c: constants or ir.Links) to
    IR graph `g`; returns the link to its Value."""
    from affine_bake.shader_nodes import ir

    g.add(ir.Node(name, "ShaderNodeMath", props={"operation": op, "use_clamp": False},
                  inputs={"Value": a, "Value_001": b, "Value_002": c},
                  input_types=dict.fromkeys(("Value", "Value_001", "Value_002"), "VALUE"),
                  output_types={"Value": "VALUE"}))
    return ir.Link(name, "Value")


def ir_uv_graph(material: str):
    """An IR graph holding UV -> Separate XYZ; returns (graph, link to X, link to Y)."""
    from affine_bake.shader_nodes import ir

    g = ir.Graph(material=material)
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    g.add(ir.Node("XYZ", "ShaderNodeSeparateXYZ", inputs={"Vector": ir.Link("UV", "UV")},
                  input_types={"Vector": "VECTOR"},
                  output_types={"X": "VALUE", "Y": "VALUE", "Z": "VALUE"}))
    return g, ir.Link("XYZ", "X"), ir.Link("XYZ", "Y")


def ir_value_sampler(g, value):
    """A bpy-free Sampler of IR graph `g` whose target is the float link `value`, on the
    unit plane (plane_mesh)."""
    from affine_bake.shader_nodes import ir
    from affine_bake.shader_nodes.sampler import Sampler
    from affine_bake.shader_nodes.values import TARGET

    g.add(ir.Node("T", TARGET, inputs={"Value": value}, input_types={"Value": "VALUE"},
                  output_types={"Value": "VALUE"}))
    g.target = ir.Link("T", "Value")
    return Sampler.from_parts(g, plane_mesh())


def bounds_with(s, blo: np.ndarray, bhi: np.ndarray, ar) -> tuple[np.ndarray, np.ndarray, int]:
    """Sampler.bounds with a given arithmetic object (e.g. arithmetic("aa", symbol_cap=8)),
    all pairs in one chunk; also returns the largest symbol count of an output form."""
    region, tri, clo, chi = s.domain.pairs(blo, bhi)
    u, v = ar.inputs(clo, chi)
    forms = s.program.run_channels(ar, s.domain.context(ar, tri, u, v))
    n, c = len(blo), s.channels
    lo, hi = np.full((n, c), np.inf), np.full((n, c), -np.inf)
    symbols = 0
    for k, f in enumerate(forms):
        a, b = ar.bounds(f)
        np.minimum.at(lo[:, k], region, np.broadcast_to(a, region.shape))
        np.maximum.at(hi[:, k], region, np.broadcast_to(b, region.shape))
        symbols = max(symbols, int(getattr(getattr(f, "ids", None), "size", 0)))
    return lo, hi, symbols


def texel_samples(s, n: int, k: int = 8) -> np.ndarray:
    """(n, n, k*k, C) cell-centred samples in each texel of an n × n bake, row 0 at v = 0."""
    blo, bhi = grid_boxes(n)
    return sample(s, centre_points(blo, bhi, k)).reshape(n, n, k * k, s.channels)


def check_bake(s, result, k: int = 8, range_slack: float = 2.0, rel_slack: float = 1e-9,
               mask=None) -> dict:
    """A bake_texture result against k × k samples per texel: NaN counts on covered texels
    and texels whose bound misses the sampled texel mean by more than the midpoint rule's
    slack, range_slack · range / k (a jump inside the texel) + rel_slack · |mean|. `mask`
    (n, n) restricts the mean check to some texels."""
    n = result.resolution[0]
    vals = texel_samples(s, n, k)
    cov = result.coverage > 0
    with np.errstate(all="ignore"):
        mean = np.nanmean(vals, axis=2)
        rng = np.nanmax(vals, axis=2) - np.nanmin(vals, axis=2)
        slack = range_slack * rng / k + rel_slack * (1.0 + np.abs(mean))
        outside = ((mean < result.lo - slack) | (mean > result.hi + slack)) & cov[..., None]
        if mask is not None:
            outside &= mask[..., None]
    return {
        "nan_value": int(np.isnan(result.value[cov]).sum()),
        "nan_bounds": int(np.isnan(result.lo[cov]).sum() + np.isnan(result.hi[cov]).sum()),
        "outside": int(outside.sum()),
        "covered": int(cov.sum()),
    }


def mesh_object(verts, faces, uvs, name: str = "StabilityMesh"):
    """A mesh object from vertex positions, faces (vertex index lists) and per-corner UVs
    (one (u, v) per face corner, in face order); linked to the scene and active."""
    import bpy

    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(v) for v in verts], [], [tuple(f) for f in faces])
    layer = me.uv_layers.new(name="UVMap")
    flat = np.asarray(uvs, dtype=np.float32).reshape(-1)
    layer.data.foreach_set("uv", flat)
    me.update()
    obj = bpy.data.objects.new(name, me)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def socket(node, identifier: str, outputs: bool = False):
    """A node's socket by identifier, available or not (name lookup skips unavailable ones)."""
    return next(s for s in (node.outputs if outputs else node.inputs)
                if s.identifier == identifier)
