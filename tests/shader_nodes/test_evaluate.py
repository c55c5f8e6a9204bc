"""The evaluator on hand-built IR graphs (no Blender needed): order, conversions,
constants, errors naming the node, and one program reused across arithmetics."""

from __future__ import annotations

import numpy as np
import pytest

from affine_bake.aa_core import arithmetic
from affine_bake.shader_nodes import ir
from affine_bake.shader_nodes.errors import UnsupportedNodeError, UnsupportedOptionError
from affine_bake.shader_nodes.program import Context, compile_graph
from affine_bake.shader_nodes.tape import Simplifier, Tape
from affine_bake.shader_nodes.values import TARGET, Closure, convert, convert_constant


def _ctx(ar, u, v):
    zero = ar.const(0.0, len(np.atleast_1d(ar.mid(u))))
    return Context(len(np.atleast_1d(ar.mid(u))), {"uv": lambda: (u, v, zero)})


def _uv_graph(target_type: str, sink_type: str) -> ir.Graph:
    """UV Map -> [conversion] -> Target, as the translator would build it."""
    g = ir.Graph(material="hand")
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    g.add(ir.Node("T", TARGET, inputs={"Value": ir.Link("UV", "UV")},
                  input_types={"Value": sink_type}, output_types={"Value": target_type}))
    g.target = ir.Link("T", "Value")
    return g


def test_vector_into_float_socket_is_the_mean():
    prog = compile_graph(_uv_graph("VALUE", "VALUE"))
    ar = arithmetic("point")
    u, v = ar.const(np.array([0.3, 0.9]), 2), ar.const(np.array([0.6, 0.0]), 2)
    out = prog.run(ar, _ctx(ar, u, v))
    assert np.allclose(out, [0.3, 0.3])
    assert prog.channels == 1


def test_colour_to_float_uses_cycles_luminance():
    ar = arithmetic("point")
    one = ar.const(1.0, 1)
    lum = convert(ar, (one, one * 0.0, one * 0.0), "RGBA", "VALUE", 1)
    # Cycles' bake of pure red / green through an implicit conversion (float32 output)
    assert np.allclose(lum, 0.21263912320137024, rtol=2e-7, atol=0)
    g = convert_constant([0.0, 1.0, 0.0, 1.0], "RGBA", "VALUE")
    assert g == pytest.approx(0.7151691317558289, rel=2e-7)
    assert convert_constant(0.5, "VALUE", "RGBA") == [0.5, 0.5, 0.5, 1.0]
    assert convert_constant([1.0, 2.0, 3.0], "VECTOR", "VALUE") == 2.0


def test_float_and_colour_into_shader_become_emission():
    ar = arithmetic("point")
    x = ar.const(2.0, 1)
    closure = convert(ar, x, "VALUE", "SHADER", 1)
    assert isinstance(closure, Closure) and np.allclose(closure.emission, 2.0)


def test_program_runs_in_every_arithmetic_and_bounds_contain_points():
    prog = compile_graph(_uv_graph("RGBA", "RGBA"))
    lo = np.array([[0.1, 0.2], [0.5, 0.5]])
    hi = np.array([[0.2, 0.4], [0.9, 0.6]])
    for name in ("ia", "aa", "raa"):
        ar = arithmetic(name)
        u, v = ar.inputs(lo, hi)
        out = prog.run_channels(ar, _ctx(ar, u, v))
        blo, bhi = ar.bounds(out[0])
        assert np.all(blo <= lo[:, 0] + 1e-12) and np.all(bhi >= hi[:, 0] - 1e-12)


def test_unknown_node_type_is_reported():
    g = _uv_graph("VALUE", "VALUE")
    g.nodes["UV"].type = "ShaderNodeNoSuchThing"
    with pytest.raises(UnsupportedNodeError, match="ShaderNodeNoSuchThing"):
        compile_graph(g)


def test_unsupported_output_raises_naming_node_when_read():
    g = ir.Graph(material="hand")
    g.add(ir.Node("TC", "ShaderNodeTexCoord", output_types={"Camera": "VECTOR"}))
    g.add(ir.Node("T", TARGET, inputs={"Value": ir.Link("TC", "Camera")},
                  input_types={"Value": "VECTOR"}, output_types={"Value": "VECTOR"}))
    g.target = ir.Link("T", "Value")
    prog = compile_graph(g)
    ar = arithmetic("point")
    with pytest.raises(UnsupportedOptionError, match="TC"):
        prog.run(ar, Context(1, {}))


def test_cycle_is_an_error():
    g = _uv_graph("VALUE", "VALUE")
    g.nodes["UV"].inputs["X"] = ir.Link("T", "Value")
    with pytest.raises(Exception, match="cycle"):
        compile_graph(g)


def test_json_round_trip_keeps_links_and_constants():
    g = _uv_graph("VALUE", "VALUE")
    g.nodes["T"].inputs["Other"] = [0.1, 0.2, 0.3, 1.0]
    again = ir.Graph.from_json(g.to_json())
    assert again.nodes["T"].inputs["Value"] == ir.Link("UV", "UV")
    assert again.nodes["T"].inputs["Other"] == [0.1, 0.2, 0.3, 1.0]
    assert again.target == g.target


def test_json_round_trip_keeps_arrays():
    """Node props may hold arrays (an Image Texture's pixels): same values and dtype."""
    g = _uv_graph("VALUE", "VALUE")
    pixels = np.arange(24, dtype=np.float32).reshape(2, 3, 4) / 7
    g.nodes["T"].props["pixels"] = pixels
    again = ir.Graph.from_json(g.to_json())
    back = again.nodes["T"].props["pixels"]
    assert back.dtype == np.float32 and np.array_equal(back, pixels)


def _min_graph() -> ir.Graph:
    """UV Map -> Separate XYZ -> Math Minimum(X, 0.5) -> Target (hand-built IR)."""
    g = ir.Graph(material="hand")
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    g.add(ir.Node("Sep", "ShaderNodeSeparateXYZ", inputs={"Vector": ir.Link("UV", "UV")},
                  input_types={"Vector": "VECTOR"},
                  output_types={"X": "VALUE", "Y": "VALUE", "Z": "VALUE"}))
    g.add(ir.Node("Min", "ShaderNodeMath", props={"operation": "MINIMUM"},
                  inputs={"Value": ir.Link("Sep", "X"), "Value_001": 0.5, "Value_002": 0.0},
                  input_types={"Value": "VALUE", "Value_001": "VALUE", "Value_002": "VALUE"},
                  output_types={"Value": "VALUE"}))
    g.add(ir.Node("T", TARGET, inputs={"Value": ir.Link("Min", "Value")},
                  input_types={"Value": "VALUE"}, output_types={"Value": "VALUE"}))
    g.target = ir.Link("T", "Value")
    return g


@pytest.mark.parametrize("method", ["ia", "aa", "raa"])
def test_simplifier_decides_minimum_and_folds_constants(method):
    prog = compile_graph(_min_graph())
    simp = Simplifier(prog)
    assert [name for name, _ in simp.rules] == ["Min"]
    lo = np.array([[0.1, 0.0], [0.6, 0.0], [0.4, 0.0]])
    hi = np.array([[0.2, 1.0], [0.9, 1.0], [0.6, 1.0]])
    ar = arithmetic(method)
    u, v = ar.inputs(lo, hi)
    target, trace = simp.run(ar, _ctx(ar, u, v), None)
    acc = simp.record(ar, trace, np.arange(3), 3, None, (u, v))
    tape = simp.decide(acc, Tape.none(3), 3)
    assert tape.sig[2] == -1 and tape.sig[0] >= 0 and tape.sig[1] >= 0
    p0, p1 = simp.plan(int(tape.sig[0])), simp.plan(int(tape.sig[1]))
    assert [c for _, _, c, _ in p0.passes] == [0]  # X < 0.5: Minimum = X
    # X > 0.5 over the box: Minimum = 0.5, so the whole target folds to that constant
    assert p1.steps == [] and ("T", "Value") in [key for _, key, _, _ in p1.folds]
    # children of the first box evaluate the pruned program and contain their points
    clo, chi = lo[:2] + [0.01, 0.0], hi[:2] - [0.01, 0.0]
    ar = arithmetic(method)
    u, v = ar.inputs(clo, chi)
    child, _ = simp.run(ar, _ctx(ar, u, v), p0, tape.vals[:1].repeat(2, 0))
    blo, bhi = ar.bounds(child)
    assert blo[0] <= clo[0, 0] and bhi[0] >= chi[0, 0]
    const, _ = simp.run(ar, _ctx(ar, u, v), p1, tape.vals[1:2].repeat(2, 0))
    clo1, chi1 = ar.bounds(const)
    assert np.all(clo1 <= 0.5) and np.all(chi1 >= 0.5) and np.all(chi1 - clo1 < 1e-5)


_TEXTURES = {
    "noise": ("ShaderNodeTexNoise", {"noise_dimensions": "2D"},
              {"Detail": 3.0, "Offset": 0.0, "Gain": 1.0, "Distortion": 0.0},
              {"Fac": "VALUE", "Color": "RGBA"}),
    "voronoi": ("ShaderNodeTexVoronoi", {"voronoi_dimensions": "2D", "feature": "F1"},
                {"Detail": 2.0, "Smoothness": 1.0, "Exponent": 0.5, "Randomness": 1.0},
                {"Distance": "VALUE", "Color": "RGBA", "Position": "VECTOR", "W": "VALUE"}),
}


def _texture_graph(texture: str, output: str) -> ir.Graph:
    """UV Map -> a Noise or Voronoi Texture ("Tex") -> Target (its `output`)."""
    kind, props, inputs, outputs = _TEXTURES[texture]
    g = ir.Graph(material="hand")
    g.add(ir.Node("UV", "ShaderNodeUVMap", props={"uv_map": ""},
                  output_types={"UV": "VECTOR"}))
    inputs = {"Vector": ir.Link("UV", "UV"), "W": 0.0, "Scale": 7.0, "Roughness": 0.5,
              "Lacunarity": 2.0, **inputs}
    g.add(ir.Node("Tex", kind, props=props, inputs=inputs, input_types={"Vector": "VECTOR"},
                  output_types=outputs))
    g.add(ir.Node("T", TARGET, inputs={"Value": ir.Link("Tex", output)},
                  input_types={"Value": outputs[output]},
                  output_types={"Value": outputs[output]}))
    g.target = ir.Link("T", "Value")
    return g


def _texture_outputs(prog, ar, lo, hi) -> tuple[dict, object]:
    """The texture node's outputs {name: bounds} and the target's value."""
    seen = {}

    def observe(step, out, _seconds):
        if step.node.name == "Tex":
            seen.update({k: [ar.bounds(x) for x in (v if isinstance(v, tuple) else (v,))]
                         for k, v in out.items()})

    u, v = ar.inputs(lo, hi)
    return seen, prog.run(ar, _ctx(ar, u, v), observe=observe)


def test_a_node_skips_the_outputs_nothing_reads():
    lo = np.array([[0.1, 0.2], [0.5, 0.5]])
    hi = np.array([[0.15, 0.3], [0.9, 0.6]])
    ar = arithmetic("aa")
    fac = compile_graph(_texture_graph("noise", "Fac"))
    assert fac.steps[1].node.read_outputs == {"Fac"}
    outs, value = _texture_outputs(fac, ar, lo, hi)
    assert set(outs) == {"Fac"}  # the Color's two more fractals are not evaluated
    # an inspected node (a root) computes every output; its Fac is the same
    every = compile_graph(_texture_graph("noise", "Fac"), roots=["Tex"])
    outs, again = _texture_outputs(every, ar, lo, hi)
    assert set(outs) == {"Fac", "Color"}
    assert np.array_equal(ar.bounds(value), ar.bounds(again))
    colour = compile_graph(_texture_graph("noise", "Color"))
    assert set(_texture_outputs(colour, ar, lo, hi)[0]) == {"Fac", "Color"}
    assert "read_outputs" not in _texture_graph("noise", "Fac").to_json()


def test_voronoi_bounds_only_the_outputs_read():
    lo = np.array([[0.1, 0.2], [0.5, 0.5]])
    hi = np.array([[0.15, 0.3], [0.9, 0.6]])
    ar = arithmetic("aa")
    every, _ = _texture_outputs(compile_graph(_texture_graph("voronoi", "Distance"),
                                              roots=["Tex"]), ar, lo, hi)
    assert all(np.isfinite(b).all() and (b[1] > b[0]).any() for b in every["Color"])
    for output, kept in (("Distance", ()), ("Color", ("Color",)), ("W", ("Position", "W"))):
        outs, _ = _texture_outputs(compile_graph(_texture_graph("voronoi", output)), ar, lo, hi)
        for name in ("Distance", *kept):  # what is read is what the whole node gives
            assert np.array_equal(outs[name], every[name]), (output, name)
        for name in {"Color", "Position"} - set(kept):  # the rest is not bounded (left 0)
            assert not np.any(outs[name]), (output, name)


@pytest.mark.parametrize("kind", ["POINT", "TEXTURE", "VECTOR", "NORMAL"])
def test_an_unrotated_mapping_is_no_rotation_in_ranges(kind):
    """Zero angles are Cycles' identity matrix: over boxes the Mapping is then its scale
    and location alone (no cos/sin halos), and still contains the point values."""
    from affine_bake.shader_nodes.nodes import vector
    from affine_bake.shader_nodes.values import constant

    lo = np.array([[0.1, 0.2], [0.5, 0.5], [0.7, 0.05]])
    hi = lo + np.array([[0.05, 0.1], [0.3, 0.1], [1e-4, 1e-4]])
    loc, scale = [0.31, -0.17, 0.2], [2.0, 1.0, 0.5]
    nd = ir.Node("M", "ShaderNodeMapping", props={"vector_type": kind},
                 inputs={"Vector": None, "Location": loc, "Rotation": [0.0, 0.0, 0.0],
                         "Scale": scale})

    def run(ar, a, b, rotation):
        u, v = ar.inputs(a, b)
        n = len(a)
        inp = {"Vector": (u, v, u * 0.5 + 0.25), "Location": constant(ar, loc, "VECTOR", n),
               "Rotation": constant(ar, rotation, "VECTOR", n),
               "Scale": constant(ar, scale, "VECTOR", n)}
        return vector.mapping(ar, nd, inp, None)["Vector"]

    ar, pt = arithmetic("aa"), arithmetic("point")
    boxes = run(ar, lo, hi, [0.0, 0.0, 0.0])
    u, v = ar.inputs(lo, hi)
    direct = vector.mapping_vector(ar, kind, (u, v, u * 0.5 + 0.25), constant(ar, loc, "VECTOR", 3),
                                   None, constant(ar, scale, "VECTOR", 3))
    for got, want in zip(boxes, direct, strict=True):
        assert np.array_equal(ar.bounds(got), ar.bounds(want))
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = lo + rng.uniform(0, 1, lo.shape) * (hi - lo)
        for got, x in zip(boxes, run(pt, p, p, [0.0, 0.0, 0.0]), strict=True):
            blo, bhi = ar.bounds(got)
            assert np.all((blo <= x) & (x <= bhi))
