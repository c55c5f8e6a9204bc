"""Colour nodes against Cycles: Mix (Float, Vector uniform/non-uniform, Color in every blend
mode with and without factor/result clamping), legacy MixRGB, Invert, Hue/Saturation/Value,
Brightness/Contrast and Gamma, pointwise on a plane and a UV sphere (every texel within 1e-4;
blend modes with a jump may differ on 1 % of texels, by no more than the jump), and bounds
(aa, raa, ia) that contain every Cycles sample."""

from __future__ import annotations

import pytest

from affine_bake.tests.support.cycles_check import assert_matches
from affine_bake.tests.support.scenes import node_scene as scene
from affine_bake.tests.support.scenes import shaped, sock

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

BLEND_MODES = ["MIX", "DARKEN", "MULTIPLY", "BURN", "LIGHTEN", "SCREEN", "DODGE", "ADD",
               "OVERLAY", "SOFT_LIGHT", "LINEAR_LIGHT", "DIFFERENCE", "EXCLUSION", "SUBTRACT",
               "DIVIDE", "HUE", "SATURATION", "COLOR", "VALUE"]
# blend modes with a jump: division by zero, Burn/Dodge's cut-offs, a hue taken from HSV
JUMP_MODES = {"DIVIDE", "BURN", "DODGE", "HUE", "SATURATION", "COLOR"}
# unbounded region-channels (of 8 × 8 × 3, measured) without clamping: division by a colour
# range through zero; IA's HSV round trip through a zero chroma
UNBOUNDED = {("DIVIDE", "plane"): 13, ("DIVIDE", "sphere"): {"aa": 33, "raa": 33, "ia": 51},
             ("HUE", "sphere"): {"ia": 3}, ("SATURATION", "sphere"): {"ia": 3},
             ("VALUE", "sphere"): {"ia": 3}}
GAMMA_UNBOUNDED = {"plane": 15, "sphere": {"aa": 33, "raa": 33, "ia": 47}}  # x^-0.5 at x = 0


# --------------------------------------------------------------------------- colour inputs
def colour_inputs(nt, tc):
    """Two colours with channels around [-0.2, 1.2] and a factor around [-0.3, 1.3]."""
    a = shaped(nt, tc.outputs["Object"], loc=(0.5, 0.45, 0.4), rot=(0.3, 0.2, 0.9),
               scale=(0.7, 0.6, 0.5))
    b = shaped(nt, tc.outputs["Object"], loc=(0.55, 0.5, 0.6), rot=(-0.7, 0.4, 2.1),
               scale=(0.6, 0.8, 0.7))
    fac = shaped(nt, tc.outputs["Object"], loc=(0.5, 0.5, 0.5), rot=(0.0, 0.0, 0.5),
                 scale=(1.2, 1.0, 1.0))
    return a, b, fac


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("mode", BLEND_MODES)
@pytest.mark.parametrize("clamp", [False, True])
def test_mix_color_blend_modes_match_cycles(shape, mode, clamp):
    obj, nt, tc, out = scene(shape)
    a, b, fac = colour_inputs(nt, tc)
    mix = nt.nodes.new("ShaderNodeMix")
    mix.data_type = "RGBA"
    mix.blend_type = mode
    mix.clamp_factor = clamp
    mix.clamp_result = clamp
    nt.links.new(a, sock(mix.inputs, "A_Color"))
    nt.links.new(b, sock(mix.inputs, "B_Color"))
    nt.links.new(fac, sock(mix.inputs, "Factor_Float"))
    nt.links.new(sock(mix.outputs, "Result_Color"), out)
    assert_matches(obj, jumps=mode in JUMP_MODES,
                   unbounded=0 if clamp else UNBOUNDED.get((mode, shape), 0))


@pytest.mark.parametrize("shape,clamp", [("plane", False), ("plane", True), ("sphere", True)])
@pytest.mark.parametrize("mode", ["MIX", "BURN", "DODGE", "OVERLAY", "DIVIDE", "HUE"])
def test_legacy_mix_rgb_matches_cycles(shape, mode, clamp):
    obj, nt, tc, out = scene(shape)
    a, b, fac = colour_inputs(nt, tc)
    mix = nt.nodes.new("ShaderNodeMixRGB")
    mix.blend_type = mode
    mix.use_clamp = clamp
    nt.links.new(a, mix.inputs["Color1"])
    nt.links.new(b, mix.inputs["Color2"])
    nt.links.new(fac, mix.inputs["Fac"])
    nt.links.new(mix.outputs["Color"], out)
    assert_matches(obj, jumps=mode in JUMP_MODES,
                   unbounded=0 if clamp else UNBOUNDED.get((mode, shape), 0))


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("data_type,factor_mode", [("FLOAT", "UNIFORM"), ("VECTOR", "UNIFORM"),
                                                   ("VECTOR", "NON_UNIFORM")])
@pytest.mark.parametrize("clamp", [False, True])
def test_mix_float_and_vector_match_cycles(shape, data_type, factor_mode, clamp):
    obj, nt, tc, out = scene(shape)
    a, b, fac = colour_inputs(nt, tc)
    mix = nt.nodes.new("ShaderNodeMix")
    mix.data_type = data_type
    mix.factor_mode = factor_mode
    mix.clamp_factor = clamp
    kind = "Float" if data_type == "FLOAT" else "Vector"
    nt.links.new(a, sock(mix.inputs, f"A_{kind}"))
    nt.links.new(b, sock(mix.inputs, f"B_{kind}"))
    non_uniform = factor_mode == "NON_UNIFORM" and kind == "Vector"
    fac_in = "Factor_Vector" if non_uniform else "Factor_Float"
    nt.links.new(fac, sock(mix.inputs, fac_in))
    nt.links.new(sock(mix.outputs, f"Result_{kind}"), out)
    assert_matches(obj)


@pytest.mark.parametrize("shape", ["plane", "sphere"])
def test_invert_matches_cycles(shape):
    obj, nt, tc, out = scene(shape)
    a, _, fac = colour_inputs(nt, tc)
    node = nt.nodes.new("ShaderNodeInvert")
    nt.links.new(a, node.inputs["Color"])
    nt.links.new(fac, node.inputs["Fac"])
    nt.links.new(node.outputs["Color"], out)
    assert_matches(obj)


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("hue,sat,val,fac", [(0.5, 1.0, 1.0, 1.0), (0.2, 1.5, 0.7, 0.8),
                                             (0.9, 0.3, 1.3, 1.0), (0.65, 2.0, 1.0, 0.5)])
def test_hue_saturation_value_matches_cycles(shape, hue, sat, val, fac):
    obj, nt, tc, out = scene(shape)
    a, _, _ = colour_inputs(nt, tc)
    node = nt.nodes.new("ShaderNodeHueSaturation")
    for name, value in (("Hue", hue), ("Saturation", sat), ("Value", val), ("Fac", fac)):
        node.inputs[name].default_value = value
    nt.links.new(a, node.inputs["Color"])
    nt.links.new(node.outputs["Color"], out)
    assert_matches(obj)


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("bright,contrast", [(0.0, 0.0), (0.2, 0.5), (-0.1, -0.4), (0.3, 1.5)])
def test_brightness_contrast_matches_cycles(shape, bright, contrast):
    obj, nt, tc, out = scene(shape)
    a, _, _ = colour_inputs(nt, tc)
    node = nt.nodes.new("ShaderNodeBrightContrast")
    node.inputs["Bright"].default_value = bright
    node.inputs["Contrast"].default_value = contrast
    nt.links.new(a, node.inputs["Color"])
    nt.links.new(node.outputs["Color"], out)
    assert_matches(obj)


@pytest.mark.parametrize("shape", ["plane", "sphere"])
@pytest.mark.parametrize("gamma", [0.0, 0.45, 1.0, 2.2, -0.5])
def test_gamma_matches_cycles(shape, gamma):
    obj, nt, tc, out = scene(shape)
    a, _, _ = colour_inputs(nt, tc)
    node = nt.nodes.new("ShaderNodeGamma")
    node.inputs["Gamma"].default_value = gamma
    nt.links.new(a, node.inputs["Color"])
    nt.links.new(node.outputs["Color"], out)
    assert_matches(obj, unbounded=GAMMA_UNBOUNDED[shape] if gamma < 0 else 0)


def test_gamma_with_a_varying_exponent_matches_cycles():
    obj, nt, tc, out = scene("plane")
    a, _, fac = colour_inputs(nt, tc)
    node = nt.nodes.new("ShaderNodeGamma")
    nt.links.new(a, node.inputs["Color"])
    nt.links.new(fac, node.inputs["Gamma"])
    nt.links.new(node.outputs["Color"], out)
    assert_matches(obj, unbounded=15)  # the factor's range reaches negative exponents
