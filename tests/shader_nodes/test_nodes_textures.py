"""Wave, Magic, Checker, Brick, Gradient and Image Texture against Cycles' 1-spp EMIT bake.

Every case builds TexCoord → texture → Emission in bpy on a plane and a UV sphere and
checks, through the public api.Sampler: points match Cycles within 1e-4 on every texel
(where the texture jumps, 1% of texels may differ by up to the jump), and the
aa / raa / ia bounds of 16 × 16 UV regions contain every Cycles sample.
"""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32  # bake resolution: point texels, and 16 × 16 regions of 2 × 2 samples for bounds
REGIONS = 16
TOL = 1e-4
METHODS = ("aa", "raa", "ia")
COLORS = {"Color1": (0.9, 0.2, 0.1, 1.0), "Color2": (0.1, 0.3, 0.8, 1.0),
          "Mortar": (0.2, 0.9, 0.3, 1.0)}


def _make_image(kind: str, space: str, translucent: bool = False, size=(13, 9), seed: int = 0):
    """A packed random test image (byte or float) in the given colour space."""
    w, h = size
    img = bpy.data.images.new("TexTest", w, h, alpha=True, float_buffer=(kind == "float"))
    img.colorspace_settings.name = space  # before the pixels: it regenerates a blank image
    px = np.random.default_rng(seed).random((h, w, 4)).astype(np.float32)
    if not translucent:
        px[..., 3] = 1.0
    if kind == "float":
        px[..., :3] *= 2.0
    img.pixels.foreach_set(px.ravel())
    img.pack()
    return img


def _build(mesh: str, bl_idname: str, props: dict, values: dict, out: str, coord: str | None):
    """A fresh scene with `mesh` carrying TexCoord[coord] → node → Emission; the object."""
    oracle.reset_scene()
    obj = oracle.add_plane() if mesh == "plane" else oracle.add_uv_sphere()
    mat, color_in = oracle.emission_material()
    obj.data.materials.append(mat)
    nt = mat.node_tree
    tex = nt.nodes.new(bl_idname)
    for key, value in props.items():
        if key == "image":
            tex.image = _make_image(*value)
        else:
            setattr(tex, key, value)
    for key, value in values.items():
        tex.inputs[key].default_value = value
    if coord is not None:
        tc = nt.nodes.new("ShaderNodeTexCoord")
        nt.links.new(tc.outputs[coord], tex.inputs["Vector"])
    nt.links.new(tex.outputs[out], color_in)
    return obj


def _assert_matches(obj, jumps: bool = False, tol: float = TOL, unbounded: int | dict = 0):
    """Points within `tol` of Cycles (cycles_check.assert_points_match: where the texture
    `jumps`, 1 % of texels may differ by up to the jump) and aa / raa / ia bounds of
    REGIONS × REGIONS UV boxes that contain every Cycles sample."""
    from affine_bake import api

    sampler = api.Sampler(obj)
    cycles = oracle.bake_emit(obj, resolution=RES)[..., :sampler.channels].astype(np.float64)
    covered = oracle.bake_coverage(obj, RES)
    ours = sampler.points(oracle.bake_sample_uvs(RES)).reshape(cycles.shape)
    valid = covered & ~np.isnan(ours).any(-1)
    cycles_check.assert_points_match(ours, cycles, valid, tol, jumps, relative=False)
    for method in METHODS:
        bad, _ = cycles_check.region_violations(sampler, cycles, covered, method, REGIONS,
                                                unbounded)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"


MESHES = ("plane", "sphere")

GRADIENT_TYPES = ("LINEAR", "QUADRATIC", "EASING", "DIAGONAL", "RADIAL", "QUADRATIC_SPHERE",
                  "SPHERICAL")


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("kind", GRADIENT_TYPES)
def test_gradient_matches_cycles(mesh, kind):
    coord = "Object" if kind in ("RADIAL", "DIAGONAL") or mesh == "sphere" else None
    _assert_matches(_build(mesh, "ShaderNodeTexGradient", {"gradient_type": kind}, {}, "Fac",
                           coord), jumps=kind == "RADIAL")  # atan2's branch cut


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("scale", (1.0, 3.7, 8.0))
@pytest.mark.parametrize("out", ("Color", "Fac"))
def test_checker_matches_cycles(mesh, scale, out):
    values = {"Scale": scale, "Color1": COLORS["Color1"], "Color2": COLORS["Color2"]}
    _assert_matches(_build(mesh, "ShaderNodeTexChecker", {}, values, out, None), jumps=True)


MAGIC_CASES = [(0, 5.0, 1.0), (1, 2.0, 0.5), (2, 5.0, 1.0), (4, 1.3, 2.0), (7, 3.0, 0.8),
               (10, 2.0, 0.5), (3, 4.0, 0.0)]


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("depth,scale,distortion", MAGIC_CASES)
def test_magic_matches_cycles(mesh, depth, scale, distortion):
    values = {"Scale": scale, "Distortion": distortion}
    # IA has no finite bound anywhere for depth 3 without distortion (measured: every
    # region-channel on the plane, 672 of 768 on the sphere)
    # distortion 0 divides by zero: IA is unbounded on every covered region; Blender 5.3
    # bakes every texel a face overlaps, so the sphere's covered regions are all of them
    sphere = 768 if bpy.app.version >= (5, 3, 0) else 672
    ia_unbounded = {"plane": 768, "sphere": sphere}[mesh] if (depth, distortion) == (3, 0.0) else 0
    _assert_matches(_build(mesh, "ShaderNodeTexMagic", {"turbulence_depth": depth}, values,
                           "Color", None), unbounded={"ia": ia_unbounded})


WAVE_SHAPES = [("BANDS", "bands_direction", d) for d in ("X", "Y", "Z", "DIAGONAL")] + [
    ("RINGS", "rings_direction", d) for d in ("X", "Y", "Z", "SPHERICAL")]


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("profile", ("SIN", "SAW", "TRI"))
@pytest.mark.parametrize("wave_type,dir_prop,direction", WAVE_SHAPES)
def test_wave_matches_cycles(mesh, profile, wave_type, dir_prop, direction):
    props = {"wave_type": wave_type, dir_prop: direction, "wave_profile": profile}
    values = {"Scale": 2.3, "Phase Offset": 0.7}
    _assert_matches(_build(mesh, "ShaderNodeTexWave", props, values, "Fac", None),
                    jumps=profile == "SAW")


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("distortion,detail,dscale,rough", [(2.0, 2.0, 1.0, 0.5),
                                                             (5.0, 0.0, 2.5, 0.7),
                                                             (1.0, 3.5, 1.0, 0.3)])
def test_wave_distortion_matches_cycles(mesh, distortion, detail, dscale, rough):
    props = {"wave_type": "BANDS", "bands_direction": "X", "wave_profile": "SIN"}
    values = {"Scale": 2.0, "Distortion": distortion, "Detail": detail,
              "Detail Scale": dscale, "Detail Roughness": rough}
    _assert_matches(_build(mesh, "ShaderNodeTexWave", props, values, "Fac", None))


BRICK_LAYOUTS = [(0.5, 2, 1.0, 2), (0.3, 3, 0.7, 2), (0.0, 1, 1.5, 1), (0.75, 1, 0.6, 3)]
BRICK_INPUTS = [(5.0, 0.1, 0.0, 0.02), (3.0, 0.0, 0.3, 0.05), (7.0, 0.6, -0.4, 0.1),
                (2.0, 1.0, 0.0, 0.0)]


# every layout with two of the input sets, every input set with two layouts
BRICK_CASES = [(lay, BRICK_INPUTS[(i + k) % len(BRICK_INPUTS)])
               for i, lay in enumerate(BRICK_LAYOUTS) for k in (0, 1)]


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("layout,inputs", BRICK_CASES)
def test_brick_matches_cycles(mesh, layout, inputs):
    scale, smooth, bias, size = inputs
    offset, offset_freq, squash, squash_freq = layout
    props = {"offset": offset, "offset_frequency": offset_freq, "squash": squash,
             "squash_frequency": squash_freq}
    values = {"Scale": scale, "Mortar Smooth": smooth, "Bias": bias, "Mortar Size": size,
              "Brick Width": 0.5 if layout[0] != 0.75 else 0.37, "Row Height": 0.25, **COLORS}
    obj = _build(mesh, "ShaderNodeTexBrick", props, values, "Color", None)
    # a smooth mortar ramps over size · smooth: Cycles' float32 coordinates (ulp ~ 2^-23 ·
    # scale) move it by up to slope · ulp, which is the tolerance such steep ramps get
    slope = 1.5 / (size * smooth) if size * smooth > 0 else 0.0
    _assert_matches(obj, jumps=True, tol=max(TOL, 4.0 * slope * scale * 2.0**-23))


IMAGE_KINDS = [("byte", "sRGB"), ("byte", "Non-Color"), ("float", "Linear Rec.709"),
               ("float", "sRGB")]


INTERPOLATIONS = ("Closest", "Linear", "Cubic", "Smart")
EXTENSIONS = ("REPEAT", "EXTEND", "CLIP", "MIRROR")


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("interpolation", INTERPOLATIONS)
@pytest.mark.parametrize("extension", EXTENSIONS)
def test_image_matches_cycles(mesh, interpolation, extension):
    i, e = INTERPOLATIONS.index(interpolation), EXTENSIONS.index(extension)
    kind = IMAGE_KINDS[(i + e) % len(IMAGE_KINDS)]  # every kind meets every option
    props = {"image": kind, "interpolation": interpolation, "extension": extension}
    coord = "Object" if mesh == "plane" else "UV"  # plane: Object coords reach outside [0, 1]
    _assert_matches(_build(mesh, "ShaderNodeTexImage", props, {}, "Color", coord),
                    jumps=interpolation == "Closest" or extension == "CLIP")


@pytest.mark.parametrize("kind", IMAGE_KINDS)
@pytest.mark.parametrize("out", ("Color", "Alpha"))
def test_image_colour_spaces_match_cycles(kind, out):
    props = {"image": kind, "interpolation": "Linear", "extension": "REPEAT"}
    _assert_matches(_build("plane", "ShaderNodeTexImage", props, {}, out, "Object"))


@pytest.mark.parametrize("kind", IMAGE_KINDS[:3])
@pytest.mark.parametrize("interpolation", ("Closest", "Cubic"))
def test_translucent_image_colour_is_premultiplied_like_cycles(kind, interpolation):
    props = {"image": (*kind, True), "interpolation": interpolation, "extension": "MIRROR"}
    _assert_matches(_build("sphere", "ShaderNodeTexImage", props, {}, "Color", "UV"),
                    jumps=interpolation == "Closest")


@pytest.mark.parametrize("kind", (("byte", "sRGB"), ("float", "Linear Rec.709")))
@pytest.mark.parametrize("out", ("Color", "Alpha"))
def test_translucent_image_with_alpha_used_is_unassociated_like_cycles(out, kind):
    """Byte images (and float ones from Blender 5.1) are associated at load; with Alpha
    used, Cycles divides the looked-up colour by alpha again."""
    props = {"image": (*kind, True), "interpolation": "Linear", "extension": "REPEAT"}
    obj = _build("plane", "ShaderNodeTexImage", props, {}, out, "Object")
    nt = obj.active_material.node_tree
    tex = nt.nodes["Image Texture"]
    emission = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeEmission")
    other = "Alpha" if out == "Color" else "Color"
    nt.links.new(tex.outputs[other], emission.inputs["Strength"])
    _assert_matches(obj)


def test_image_without_datablock_is_cycles_magenta():
    obj = _build("plane", "ShaderNodeTexImage", {}, {}, "Color", None)
    _assert_matches(obj)


def _missing_file_image():
    img = bpy.data.images.new("Gone", 4, 4)
    img.source = "FILE"
    img.filepath = "/nonexistent/affine_bake/gone.png"
    return img


@pytest.mark.parametrize("mesh", MESHES)
@pytest.mark.parametrize("out", ["Color", "Alpha"])
def test_image_with_missing_file_is_cycles_magenta_with_a_warning(mesh, out):
    from affine_bake import api

    obj = _build(mesh, "ShaderNodeTexImage", {}, {}, out, "UV")
    obj.active_material.node_tree.nodes["Image Texture"].image = _missing_file_image()
    _assert_matches(obj)
    sampler = api.Sampler(obj)
    ours = sampler.points(oracle.bake_sample_uvs(4))
    assert np.all(ours == ((1.0, 0.0, 1.0) if out == "Color" else 1.0))
    (warning,) = sampler.bake_warnings((4, 4))
    assert "'Gone'" in warning and "/nonexistent/affine_bake/gone.png" in warning
    assert "magenta" in warning


def test_image_non_flat_projection_is_rejected():
    from affine_bake import api
    from affine_bake.shader_nodes.errors import BakeInputError

    props = {"image": ("byte", "sRGB"), "projection": "SPHERE"}
    obj = _build("plane", "ShaderNodeTexImage", props, {}, "Color", None)
    with pytest.raises(BakeInputError, match="projection"):
        api.Sampler(obj)
