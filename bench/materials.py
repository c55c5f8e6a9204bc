"""Benchmark materials: the shaders of Heidrich's Table 1 (screen, wood, marble, bumpmap,
eroded) recreated as Blender emission node graphs, plus stressing Voronoi, Wave, Brick,
Magic and 4D-noise materials.

Every material is an Emission (strength 1) into the Material Output, so the EMIT bake
target is the whole look. ``MATERIALS`` maps a name to its builder ``fn(name, detail=None)
-> bpy.types.Material`` (``detail`` overrides the Detail of the material's main noise,
for the Detail sweep; builders without a noise ignore it).

    python bench/materials.py --save DIR   # DIR/<name>.blend: a Plane and a Sphere each
    python bench/materials.py --list

then e.g. ``python -m affine_bake bake DIR/wood.blend --object Plane --out out/``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path

import bpy

PLANE, SPHERE = "Plane", "Sphere"


# --------------------------------------------------------------------------- helpers
class _Tree:
    """A small builder over a fresh emission material's node tree."""

    def __init__(self, name: str):
        self.mat = bpy.data.materials.new(name)
        self.mat.use_nodes = True
        self.nt = self.mat.node_tree
        self.nt.nodes.clear()
        out = self.nt.nodes.new("ShaderNodeOutputMaterial")
        out.is_active_output = True
        self.emission = self.nt.nodes.new("ShaderNodeEmission")
        self.emission.inputs["Strength"].default_value = 1.0
        self.link(self.emission.outputs["Emission"], out.inputs["Surface"])

    def node(self, kind: str, inputs: dict | None = None, **props):
        n = self.nt.nodes.new(kind)
        for k, v in props.items():
            setattr(n, k, v)
        for k, v in (inputs or {}).items():
            sock = n.inputs[k]
            if isinstance(v, bpy.types.NodeSocket):
                self.link(v, sock)
            else:
                sock.default_value = v
        return n

    def link(self, a, b) -> None:
        self.nt.links.new(a, b)

    def math(self, op: str, a, b=None, c=None, clamp: bool = False):
        n = self.node("ShaderNodeMath", operation=op, use_clamp=clamp)
        for i, x in enumerate((a, b, c)):
            if x is None:
                continue
            if isinstance(x, bpy.types.NodeSocket):
                self.link(x, n.inputs[i])
            else:
                n.inputs[i].default_value = x
        return n.outputs[0]

    def vmath(self, op: str, a, b=None, scale: float | None = None):
        n = self.node("ShaderNodeVectorMath", operation=op)
        for i, x in enumerate((a, b)):
            if x is None:
                continue
            if isinstance(x, bpy.types.NodeSocket):
                self.link(x, n.inputs[i])
            else:
                n.inputs[i].default_value = x
        if scale is not None:
            n.inputs["Scale"].default_value = scale
        key = "Value" if op in ("DOT_PRODUCT", "LENGTH", "DISTANCE") else "Vector"
        return n.outputs[key]

    def coords(self, kind: str = "Object"):
        return self.node("ShaderNodeTexCoord").outputs[kind]

    def ramp(self, fac, stops: list[tuple[float, tuple]], interpolation: str = "LINEAR"):
        r = self.node("ShaderNodeValToRGB")
        r.color_ramp.interpolation = interpolation
        els = r.color_ramp.elements
        while len(els) < len(stops):
            els.new(0.5)
        for el, (pos, col) in zip(els, stops, strict=True):
            el.position = pos
            el.color = (*col, 1.0)
        self.link(fac, r.inputs["Fac"])
        return r.outputs["Color"]

    def mix(self, fac, a, b):
        n = self.node("ShaderNodeMix", data_type="RGBA", blend_type="MIX")
        for sock, x in ((n.inputs[0], fac), (n.inputs[6], a), (n.inputs[7], b)):
            if isinstance(x, bpy.types.NodeSocket):
                self.link(x, sock)
            elif isinstance(x, float):
                sock.default_value = x
            else:
                sock.default_value = (*x, 1.0) if len(x) == 3 else x
        return n.outputs[2]

    def emit(self, colour):
        self.link(colour, self.emission.inputs["Color"])
        return self.mat


def _noise(t: _Tree, vector, scale: float, detail: float, dims: str = "3D", **inputs):
    return t.node("ShaderNodeTexNoise", {"Vector": vector, "Scale": scale, "Detail": detail,
                                         **inputs}, noise_dimensions=dims)


# --------------------------------------------------------------------------- Table 1
def screen(name: str = "screen", detail: float | None = None) -> bpy.types.Material:
    """A lattice with square holes (density 0.5: a hole where both fract(6.7 u + 0.1) and
    fract(6.7 v + 0.1) exceed 0.5): a pure discontinuity, fract and step only. The period
    is deliberately not a power-of-two fraction, so texel edges do not align with holes."""
    t = _Tree(name)
    sep = t.node("ShaderNodeSeparateXYZ", {"Vector": t.coords("UV")})
    holes = []
    for axis in ("X", "Y"):
        f = t.math("FRACT", t.math("MULTIPLY_ADD", sep.outputs[axis], 6.7, 0.1))
        holes.append(t.math("GREATER_THAN", f, 0.5))
    hole = t.math("MULTIPLY", holes[0], holes[1])
    return t.emit(t.mix(hole, (0.75, 0.72, 0.65), (0.02, 0.03, 0.05)))


def wood(name: str = "wood", detail: float | None = None) -> bpy.types.Material:
    """Noise-perturbed rings through a colour ramp: fract(6 |xy| + 1.2 noise) -> 3 stops."""
    t = _Tree(name)
    p = t.coords("Object")
    flat = t.node("ShaderNodeMapping", {"Vector": p, "Location": (0.31, -0.17, 0.0),
                                        "Scale": (1.0, 1.0, 0.0)})
    r = t.vmath("LENGTH", flat.outputs["Vector"])
    n = _noise(t, p, 2.5, 4.0 if detail is None else detail, Roughness=0.55)
    ring = t.math("MULTIPLY_ADD", r, 6.0, t.math("MULTIPLY", n.outputs["Fac"], 1.2))
    grain = t.math("FRACT", ring)
    return t.emit(t.ramp(grain, [(0.0, (0.30, 0.15, 0.06)), (0.65, (0.62, 0.38, 0.18)),
                                 (1.0, (0.35, 0.18, 0.07))]))


def marble(name: str = "marble", detail: float | None = None) -> bpy.types.Material:
    """Turbulence through sin and a multi-stop ramp: 0.5 + 0.5 sin(5x + 12 |2 fbm - 1|)."""
    t = _Tree(name)
    p = t.coords("Object")
    n = _noise(t, p, 3.0, 6.0 if detail is None else detail, Roughness=0.5)
    turb = t.math("ABSOLUTE", t.math("MULTIPLY_ADD", n.outputs["Fac"], 2.0, -1.0))
    sep = t.node("ShaderNodeSeparateXYZ", {"Vector": p})
    arg = t.math("MULTIPLY_ADD", turb, 12.0, t.math("MULTIPLY", sep.outputs["X"], 5.0))
    s = t.math("MULTIPLY_ADD", t.math("SINE", arg), 0.5, 0.5)
    return t.emit(t.ramp(s, [(0.0, (0.12, 0.12, 0.16)), (0.3, (0.55, 0.55, 0.6)),
                             (0.55, (0.92, 0.91, 0.88)), (0.8, (0.75, 0.7, 0.66)),
                             (1.0, (0.97, 0.96, 0.95))]))


LIGHT = (0.4, 0.3, 0.866)


def bumpmap(name: str = "bumpmap", detail: float | None = None) -> bpy.types.Material:
    """A noise-perturbed normal lit by a fixed direction:
    clamp(dot(normalize((0,0,1) + 0.8 (noise colour - 0.5)), L)) times a base colour."""
    t = _Tree(name)
    n = _noise(t, t.coords("Object"), 6.0, 2.0 if detail is None else detail)
    d = t.vmath("SUBTRACT", n.outputs["Color"], (0.5, 0.5, 0.5))
    tilt = t.node("ShaderNodeVectorMath", {1: (0.8, 0.8, 0.0), 2: (0.0, 0.0, 1.0)},
                  operation="MULTIPLY_ADD")
    t.link(d, tilt.inputs[0])
    nrm = t.vmath("NORMALIZE", tilt.outputs["Vector"])
    shade = t.math("MAXIMUM", t.vmath("DOT_PRODUCT", nrm, LIGHT), 0.0)
    return t.emit(t.mix(shade, (0.0, 0.0, 0.0), (0.8, 0.6, 0.45)))


def eroded(name: str = "eroded", detail: float | None = None) -> bpy.types.Material:
    """Noise-thresholded coverage: metal where fbm > 0.42 + 0.16 u, rust elsewhere."""
    t = _Tree(name)
    n = _noise(t, t.coords("Object"), 4.0, 6.0 if detail is None else detail, Roughness=0.6)
    sep = t.node("ShaderNodeSeparateXYZ", {"Vector": t.coords("UV")})
    thr = t.math("MULTIPLY_ADD", sep.outputs["X"], 0.16, 0.42)
    cover = t.math("GREATER_THAN", n.outputs["Fac"], thr)
    return t.emit(t.mix(cover, (0.35, 0.14, 0.05), (0.7, 0.72, 0.75)))


# --------------------------------------------------------------------------- stressing
def voronoi(name: str = "voronoi", detail: float | None = None) -> bpy.types.Material:
    """3D Voronoi F1 (Euclidean, fBm detail 2): cell colour darkened by the distance."""
    t = _Tree(name)
    v = t.node("ShaderNodeTexVoronoi", {"Vector": t.coords("Object"), "Scale": 5.0,
                                        "Detail": 2.0 if detail is None else detail},
               voronoi_dimensions="3D", feature="F1", distance="EUCLIDEAN")
    dark = t.math("SUBTRACT", 1.0, v.outputs["Distance"], clamp=True)
    n = t.node("ShaderNodeMix", data_type="RGBA", blend_type="MULTIPLY")
    n.inputs[0].default_value = 1.0
    t.link(v.outputs["Color"], n.inputs[6])
    t.link(dark, n.inputs[7])
    return t.emit(n.outputs[2])


def wave(name: str = "wave", detail: float | None = None) -> bpy.types.Material:
    """Wave bands (diagonal, saw profile) with noise distortion 6, Detail 3."""
    t = _Tree(name)
    w = t.node("ShaderNodeTexWave", {"Vector": t.coords("Object"), "Scale": 2.0,
                                     "Distortion": 6.0, "Detail": 3.0 if detail is None
                                     else detail, "Detail Scale": 1.5},
               wave_type="BANDS", bands_direction="DIAGONAL", wave_profile="SAW")
    return t.emit(t.ramp(w.outputs["Color"], [(0.0, (0.05, 0.1, 0.3)),
                                              (1.0, (0.9, 0.85, 0.5))]))


def brick(name: str = "brick", detail: float | None = None) -> bpy.types.Material:
    """Blender's Brick texture (offset 0.5, mortar 0.02, smooth 0.1) on UVs, scale 6."""
    t = _Tree(name)
    b = t.node("ShaderNodeTexBrick", {"Vector": t.coords("UV"), "Scale": 6.0,
                                      "Mortar Size": 0.02, "Mortar Smooth": 0.1,
                                      "Color1": (0.6, 0.2, 0.1, 1.0),
                                      "Color2": (0.45, 0.15, 0.08, 1.0),
                                      "Mortar": (0.8, 0.78, 0.72, 1.0)})
    return t.emit(b.outputs["Color"])


def magic(name: str = "magic", detail: float | None = None) -> bpy.types.Material:
    """Blender's Magic texture, depth 4, distortion 2.5, scale 3."""
    t = _Tree(name)
    m = t.node("ShaderNodeTexMagic", {"Vector": t.coords("Object"), "Scale": 3.0,
                                      "Distortion": 2.5}, turbulence_depth=4)
    return t.emit(m.outputs["Color"])


def noise4d(name: str = "noise4d", detail: float | None = None) -> bpy.types.Material:
    """4D fBm noise (W = 0.37, Detail 5, distortion 0.3) through a 3-stop ramp."""
    t = _Tree(name)
    n = _noise(t, t.coords("Object"), 4.0, 5.0 if detail is None else detail, dims="4D",
               W=0.37, Distortion=0.3)
    return t.emit(t.ramp(n.outputs["Fac"], [(0.3, (0.05, 0.2, 0.1)), (0.5, (0.4, 0.6, 0.2)),
                                            (0.7, (0.95, 0.9, 0.6))]))


def checker_magic(name: str = "checker_magic", detail: float | None = None
                  ) -> bpy.types.Material:
    """A new user's blend: a UV Checker at scale 8 (its edges on texel boundaries at every
    power-of-two size up to 8 × 2^k) mixed half and half with a Magic texture (depth 2,
    distortion 1, scale 2) on UVs. Not one of the ten: an edge case for bench_jumps."""
    t = _Tree(name)
    ch = t.node("ShaderNodeTexChecker", {"Vector": t.coords("UV"), "Scale": 8.0,
                                         "Color1": (0.9, 0.9, 0.9, 1.0),
                                         "Color2": (0.1, 0.1, 0.1, 1.0)})
    mg = t.node("ShaderNodeTexMagic", {"Vector": t.coords("UV"), "Scale": 2.0,
                                       "Distortion": 1.0}, turbulence_depth=2)
    return t.emit(t.mix(0.5, ch.outputs["Color"], mg.outputs["Color"]))


def chain(n: int, name: str = "chain") -> bpy.types.Material:
    """Graph length: x = 3u + v, then ``n`` non-affine Math nodes alternating sin(2x + 1)
    (one MULTIPLY_ADD feeding one SINE counts as the SINE) and x * x, into grey."""
    t = _Tree(f"{name}{n}")
    sep = t.node("ShaderNodeSeparateXYZ", {"Vector": t.coords("UV")})
    x = t.math("MULTIPLY_ADD", sep.outputs["X"], 3.0, sep.outputs["Y"])
    for i in range(n):
        x = t.math("SINE", t.math("MULTIPLY_ADD", x, 2.0, 1.0)) if i % 2 == 0 else \
            t.math("MULTIPLY", x, x)
    grey = t.node("ShaderNodeCombineXYZ", {"X": x, "Y": x, "Z": x})
    return t.emit(grey.outputs["Vector"])


def build_chain(n: int):
    """An empty file with ``chain(n)`` on a Plane: returns (plane, material)."""
    reset()
    mat = chain(n)
    return add_plane(mat), mat


MATERIALS: dict[str, Callable[..., bpy.types.Material]] = {
    "screen": screen, "wood": wood, "marble": marble, "bumpmap": bumpmap, "eroded": eroded,
    "voronoi": voronoi, "wave": wave, "brick": brick, "magic": magic, "noise4d": noise4d,
}
TABLE1 = ("screen", "wood", "marble", "bumpmap", "eroded")
EDGE_CASES: dict[str, Callable[..., bpy.types.Material]] = {"checker_magic": checker_magic}


# --------------------------------------------------------------------------- scenes
def reset() -> None:
    bpy.ops.wm.read_homefile(use_empty=True, app_template="")


def add_plane(material: bpy.types.Material, name: str = PLANE) -> bpy.types.Object:
    """A 2x2 plane at the origin, UV [0,1]^2 (object coordinates [-1,1]^2, z = 0)."""
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    obj = bpy.context.active_object
    obj.name = name
    obj.data.materials.append(material)
    return obj


def add_sphere(material: bpy.types.Material, name: str = SPHERE,
               location=(3.0, 0.0, 0.0)) -> bpy.types.Object:
    """A smooth UV sphere of radius 1 (32 x 16) with Blender's default UVs."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=1.0,
                                         location=location)
    obj = bpy.context.active_object
    obj.name = name
    bpy.ops.object.shade_smooth()
    obj.data.materials.append(material)
    return obj


def build_scene(name: str, detail: float | None = None, sphere: bool = True):
    """An empty file with the material on a Plane (and a Sphere): returns (plane, material)."""
    reset()
    mat = {**MATERIALS, **EDGE_CASES}[name](name, detail)
    plane = add_plane(mat)
    if sphere:
        add_sphere(mat)
    bpy.context.view_layer.objects.active = plane
    return plane, mat


def save_all(out_dir: str | Path, names=None) -> list[Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in names or MATERIALS:
        build_scene(name)
        path = (out / f"{name}.blend").resolve()
        bpy.ops.wm.save_as_mainfile(filepath=str(path), check_existing=False)
        paths.append(path)
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--save", metavar="DIR", help="save DIR/<name>.blend for each material")
    ap.add_argument("--only", nargs="*", help="material names (default: all)")
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args(argv)
    if a.list or not a.save:
        for n, fn in MATERIALS.items():
            print(f"{n:8s} {fn.__doc__.splitlines()[0]}")
        return 0
    for p in save_all(a.save, a.only):
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
