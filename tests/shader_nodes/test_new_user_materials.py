"""Materials a new user builds from the nodes added since 4.2 together with the classic ones,
against Cycles' 1-spp EMIT bake on the plane and the UV sphere: points within 1e-4 at
Cycles' sample positions and aa / raa / ia bounds of 4 × 4 UV regions that contain every
Cycles sample. Socket targets (a Principled input, the Material Output's Displacement) are
compared with the same chain baked through the emission."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.shader_nodes.errors import UnsupportedOptionError
from affine_bake.tests.support import cycles_check, oracle, scenes

pytestmark = [pytest.mark.bpy, pytest.mark.cycles,
              pytest.mark.skipif(not hasattr(bpy.types, "ShaderNodeRadialTiling"),
                                 reason="Blender before 5.0 has no Radial Tiling node")]

RES = 16
REGIONS = 4
TOL = 1e-4
METHODS = ("aa", "raa", "ia")
MESHES = ("plane", "sphere")


def _input(node, identifier: str):
    return next(s for s in node.inputs if s.identifier == identifier)


def _output(node, identifier: str):
    return next(s for s in node.outputs if s.identifier == identifier)


_object = scenes.emission_mesh


def _node(nt, kind: str, **props):
    node = nt.nodes.new(kind)
    for key, value in props.items():
        setattr(node, key, value)
    return node


def _gabor(nt, gabor_type: str, vector, scale: float, frequency: float, anisotropy: float):
    tex = _node(nt, "ShaderNodeTexGabor", gabor_type=gabor_type)
    tex.inputs["Scale"].default_value = scale
    tex.inputs["Frequency"].default_value = frequency
    tex.inputs["Anisotropy"].default_value = anisotropy
    nt.links.new(vector, tex.inputs["Vector"])
    return tex


def _gabor_ramp_principled(make: str):
    """Gabor (3D, anisotropic) → Color Ramp → Principled Base Color (target), the same ramp
    also into the emission that Cycles bakes; the shader is Principled + Emission."""
    obj, nt, color = _object(make)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    tex = _gabor(nt, "3D", tc.outputs["Object"], 4.0, 2.0, 0.6)
    tex.inputs["Orientation 3D"].default_value = (0.3, -0.5, 0.8)
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    stops = ramp.color_ramp.elements
    stops[0].position, stops[0].color = 0.3, (0.05, 0.02, 0.01, 1.0)
    stops[1].position, stops[1].color = 0.7, (0.9, 0.6, 0.3, 1.0)
    middle = stops.new(0.5)
    middle.color = (0.4, 0.1, 0.05, 1.0)
    nt.links.new(tex.outputs["Value"], _input(ramp, "Fac"))
    bsdf = nt.nodes.new("ShaderNodeBsdfPrincipled")
    nt.links.new(ramp.outputs["Color"], bsdf.inputs["Base Color"])
    nt.links.new(ramp.outputs["Color"], color)
    add = nt.nodes.new("ShaderNodeAddShader")
    nt.links.new(bsdf.outputs[0], add.inputs[0])
    nt.links.new(color.node.outputs[0], add.inputs[1])
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(add.outputs[0], out.inputs["Surface"])
    return obj, f"{bsdf.name}:Base Color", False


def _radial_voronoi_checker(make: str):
    """Radial Tiling's segments drive a Voronoi distance (in segment coordinates, scale from
    the segment width through Math) and a Checker (scale from the segment ID through Math),
    multiplied in a Mix."""
    obj, nt, color = _object(make)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    tile = nt.nodes.new("ShaderNodeRadialTiling")
    tile.inputs["Sides"].default_value = 6.0
    tile.inputs["Roundness"].default_value = 0.2
    nt.links.new(tc.outputs["Object"], tile.inputs["Vector"])
    width_scale = _node(nt, "ShaderNodeMath", operation="MULTIPLY_ADD")
    width_scale.inputs[1].default_value = 3.0
    width_scale.inputs[2].default_value = 2.0
    nt.links.new(tile.outputs["Segment Width"], width_scale.inputs[0])
    vor = nt.nodes.new("ShaderNodeTexVoronoi")
    nt.links.new(tile.outputs["Segment Coordinates"], vor.inputs["Vector"])
    nt.links.new(width_scale.outputs[0], vor.inputs["Scale"])
    id_scale = _node(nt, "ShaderNodeMath", operation="MULTIPLY_ADD")
    id_scale.inputs[1].default_value = 0.5
    id_scale.inputs[2].default_value = 2.0
    nt.links.new(tile.outputs["Segment ID"], id_scale.inputs[0])
    checker = nt.nodes.new("ShaderNodeTexChecker")
    nt.links.new(tc.outputs["Object"], checker.inputs["Vector"])
    nt.links.new(id_scale.outputs[0], checker.inputs["Scale"])
    mix = _node(nt, "ShaderNodeMix", data_type="RGBA", blend_type="MULTIPLY")
    _input(mix, "Factor_Float").default_value = 1.0
    nt.links.new(vor.outputs["Distance"], _input(mix, "A_Color"))
    nt.links.new(checker.outputs["Color"], _input(mix, "B_Color"))
    nt.links.new(_output(mix, "Result_Color"), color)
    return obj, "emit", True


def _color_attribute_noise(make: str):
    """Color Attribute (corner, byte) × Noise colour through a Mix whose factor is the
    Noise's Fac."""
    obj, nt, color = _object(make)
    attr = obj.data.color_attributes.new("Paint", "BYTE_COLOR", "CORNER")
    rng = np.random.default_rng(7)
    attr.data.foreach_set("color", rng.uniform(0, 1, 4 * len(attr.data)).astype(np.float32))
    obj.data.color_attributes.default_color_name = "Paint"
    paint = _node(nt, "ShaderNodeVertexColor", layer_name="Paint")
    tc = nt.nodes.new("ShaderNodeTexCoord")
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 3.0
    noise.inputs["Detail"].default_value = 3.0
    nt.links.new(tc.outputs["Object"], noise.inputs["Vector"])
    mix = _node(nt, "ShaderNodeMix", data_type="RGBA", blend_type="MULTIPLY")
    nt.links.new(_output(noise, "Fac"), _input(mix, "Factor_Float"))
    nt.links.new(paint.outputs["Color"], _input(mix, "A_Color"))
    nt.links.new(noise.outputs["Color"], _input(mix, "B_Color"))
    nt.links.new(_output(mix, "Result_Color"), color)
    return obj, "emit", False


def _vector_transform_wave(make: str):
    """Object coordinates → Vector Transform (point, object → world) → Wave (sine bands,
    distorted) on a moved, rotated, scaled object."""
    obj, nt, color = _object(make, transformed=True)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    vt = _node(nt, "ShaderNodeVectorTransform", vector_type="POINT", convert_from="OBJECT",
               convert_to="WORLD")
    nt.links.new(tc.outputs["Object"], vt.inputs["Vector"])
    wave = _node(nt, "ShaderNodeTexWave", wave_type="BANDS", bands_direction="DIAGONAL",
                 wave_profile="SIN")
    wave.inputs["Scale"].default_value = 2.0
    wave.inputs["Distortion"].default_value = 1.5
    nt.links.new(vt.outputs["Vector"], wave.inputs["Vector"])
    nt.links.new(wave.outputs["Color"], color)
    return obj, "emit", False


def _tangent_normal_map_range(make: str):
    """Tangent (UV map) → Normal's Dot → Map Range (smoothstep, clamped) on a moved,
    rotated, scaled object."""
    obj, nt, color = _object(make, transformed=True)
    tangent = _node(nt, "ShaderNodeTangent", direction_type="UV_MAP", uv_map="UVMap")
    normal = nt.nodes.new("ShaderNodeNormal")
    normal.outputs["Normal"].default_value = (0.3, -0.5, 0.8)
    nt.links.new(tangent.outputs["Tangent"], normal.inputs["Normal"])
    remap = _node(nt, "ShaderNodeMapRange", interpolation_type="SMOOTHSTEP", clamp=True)
    remap.inputs["From Min"].default_value = -1.0
    remap.inputs["From Max"].default_value = 1.0
    remap.inputs["To Min"].default_value = 0.1
    remap.inputs["To Max"].default_value = 0.9
    nt.links.new(normal.outputs["Dot"], remap.inputs["Value"])
    nt.links.new(remap.outputs["Result"], color)
    return obj, "emit", False


def _camera_ray_gabor_displacement(make: str):
    """Light Path's Is Camera Ray × Gabor (2D) → Displacement Height, into the Material
    Output's Displacement (target) and the emission Cycles bakes (see _bake_reference)."""
    obj, nt, color = _object(make)
    tc = nt.nodes.new("ShaderNodeTexCoord")
    tex = _gabor(nt, "2D", tc.outputs["UV"], 6.0, 1.5, 0.8)
    path = nt.nodes.new("ShaderNodeLightPath")
    mul = _node(nt, "ShaderNodeMath", operation="MULTIPLY")
    nt.links.new(_output(path, "Is Camera Ray"), mul.inputs[0])
    nt.links.new(tex.outputs["Value"], mul.inputs[1])
    disp = _node(nt, "ShaderNodeDisplacement", space="OBJECT")
    disp.inputs["Midlevel"].default_value = 0.5
    disp.inputs["Scale"].default_value = 0.3
    nt.links.new(mul.outputs[0], disp.inputs["Height"])
    nt.links.new(disp.outputs["Displacement"], color)
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(disp.outputs["Displacement"], out.inputs["Displacement"])
    return obj, f"{out.name}:Displacement", False


MATERIALS = {"gabor_ramp_principled": _gabor_ramp_principled,
             "radial_voronoi_checker": _radial_voronoi_checker,
             "color_attribute_noise": _color_attribute_noise,
             "vector_transform_wave": _vector_transform_wave,
             "tangent_normal_map_range": _tangent_normal_map_range,
             "camera_ray_gabor_displacement": _camera_ray_gabor_displacement}

def _bake_reference(obj) -> np.ndarray:
    """Cycles' EMIT bake at RES², with the Material Output's Displacement unlinked while it
    bakes: linked, Cycles bumps the shading normal by it, which the emission's Displacement
    node then reads (test_emission_under_bump_displacement_matches_cycles), while the socket
    receives the displacement over the surface's own normal."""
    out = next(n for n in obj.active_material.node_tree.nodes
               if n.bl_idname == "ShaderNodeOutputMaterial")
    links = obj.active_material.node_tree.links
    sources = [link.from_socket for link in out.inputs["Displacement"].links]
    for link in list(out.inputs["Displacement"].links):
        links.remove(link)
    try:
        return oracle.bake_emit(obj, resolution=RES).astype(np.float64)
    finally:
        for source in sources:
            links.new(source, out.inputs["Displacement"])


@pytest.mark.parametrize("make", MESHES)
@pytest.mark.parametrize("material", MATERIALS)
def test_new_user_material_matches_cycles(scene, material, make):
    from affine_bake import api

    obj, target, jumps = MATERIALS[material](make)
    sampler = api.Sampler(obj, target=target)
    cycles = _bake_reference(obj)[..., :sampler.channels]
    covered = oracle.bake_coverage(obj, RES)
    if (material, make) != ("tangent_normal_map_range", "plane"):  # the plane's is constant
        assert np.ptp(cycles[covered], axis=0).max() > 0.01  # the material varies
    ours = sampler.points(oracle.bake_sample_uvs(RES)).reshape(cycles.shape)
    valid = covered & ~np.isnan(ours).any(-1)
    assert valid.sum() > 0.5 * covered.sum()
    stats = cycles_check.assert_points_match(ours, cycles, valid, TOL, jumps)
    for method in METHODS:  # no region-channel may be unbounded (measured: none is)
        bad, widths = cycles_check.region_violations(sampler, cycles, covered, method, REGIONS)
        assert bad == 0, f"{method}: {bad} Cycles samples outside the bounds"
        stats[method] = float(np.nanmedian(widths))
        stats[f"{method}_unbounded"] = int(np.isinf(widths).sum())
    cycles_check.record_stats(stats)


@pytest.mark.parametrize("make", MESHES)
def test_a_normal_read_under_bump_displacement_is_refused(scene, make):
    """Geometry Normal → Emission with a Noise height into the Material Output's
    Displacement: Cycles shades with the bumped normal (0.57 off the unbumped one,
    measured), which is not modelled, so the bake refuses naming the output; a target that
    reads no normal bakes; Displacement Only (a moved surface) refuses the normal too."""
    obj, nt, color = _object(make)
    geometry = nt.nodes.new("ShaderNodeNewGeometry")
    nt.links.new(geometry.outputs["Normal"], color)
    noise = nt.nodes.new("ShaderNodeTexNoise")
    disp = nt.nodes.new("ShaderNodeDisplacement")
    disp.inputs["Scale"].default_value = 0.3
    nt.links.new(_output(noise, "Fac"), disp.inputs["Height"])
    out = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeOutputMaterial")
    nt.links.new(disp.outputs["Displacement"], out.inputs["Displacement"])
    assert obj.active_material.displacement_method == "BUMP"
    with pytest.raises(UnsupportedOptionError, match="Material Output.*Displacement linked"):
        api.Sampler(obj)
    api.Sampler(obj, target=f"{out.name}:Displacement")  # reads no shading normal
    obj.active_material.displacement_method = "DISPLACEMENT"
    with pytest.raises(UnsupportedOptionError, match=r"\(DISPLACEMENT\)"):
        api.Sampler(obj)


def test_tangent_of_a_non_affine_uv_map_matches_cycles(scene):
    """Tangent along a second UV map that is not affine over the sphere's quads."""
    obj, nt, color = _object("sphere")
    me = obj.data
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    me.uv_layers[0].data.foreach_get("uv", uv)
    u, v = uv.reshape(-1, 2).T
    warped = np.stack([u + 0.3 * v * v, v + 0.2 * np.sin(3.0 * u)], axis=1)
    me.uv_layers.new(name="Warped").data.foreach_set("uv", warped.astype(np.float32).ravel())
    me.uv_layers.active = me.uv_layers[0]
    tangent = _node(nt, "ShaderNodeTangent", direction_type="UV_MAP", uv_map="Warped")
    nt.links.new(tangent.outputs["Tangent"], color)
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    assert np.abs(ours - cycles)[covered].max() < TOL
