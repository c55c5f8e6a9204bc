"""The Shader Editor's inspection in bpy: the operators and functions the Node Ranges panel
calls, labels written and restored exactly (and undone), unsupported nodes listed and
selected, one output socket baked and previewed, output sockets as targets, the background
worker, and `affine_bake inspect` (its JSON as docs/api.md documents it)."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import types

import bpy
import numpy as np
import pytest

import affine_bake
from affine_bake import api
from affine_bake.bake.pool import BackgroundCall, call_message
from affine_bake.blender import live_ranges, node_ranges, preview
from affine_bake.tests.support import oracle

pytestmark = pytest.mark.bpy

AS_A_BUTTON = ("INVOKE_DEFAULT", True)  # execution context, undo: what a UI button does
FAC = ("Fac", "Factor")  # the Noise output's name before Blender 5.0 and since


@pytest.fixture
def registered():
    affine_bake.register()
    yield
    affine_bake.unregister()


def _noise_ramp_plane():
    """Noise -> Color Ramp (stops at 0.05 and 0.95) -> Emission, a Clamp on Noise Fac and
    an Ambient Occlusion (unsupported) into a Math node beside them; custom labels on two."""
    obj = oracle.add_plane()
    mat, color = oracle.emission_material("Ranges")
    obj.data.materials.append(mat)
    nt = mat.node_tree
    noise = nt.nodes.new("ShaderNodeTexNoise")
    noise.inputs["Scale"].default_value = 4.0
    noise.inputs["Detail"].default_value = 15.0
    noise.inputs["Roughness"].default_value = 0.4
    ramp = nt.nodes.new("ShaderNodeValToRGB")
    ramp.color_ramp.elements[0].position = 0.05
    ramp.color_ramp.elements[1].position = 0.95
    ramp.label = "Wood tone"
    nt.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
    nt.links.new(ramp.outputs["Color"], color)
    clamp = nt.nodes.new("ShaderNodeClamp")
    clamp.inputs["Min"].default_value = 0.0
    clamp.inputs["Max"].default_value = 2.0
    nt.links.new(noise.outputs["Fac"], clamp.inputs["Value"])
    ao = nt.nodes.new("ShaderNodeAmbientOcclusion")
    math = nt.nodes.new("ShaderNodeMath")
    math.label = "uses AO"
    nt.links.new(ao.outputs["AO"], math.inputs[0])
    bpy.context.view_layer.objects.active = obj
    return obj, mat


def _labels(mat) -> dict:
    return {n.name: n.label for n in mat.node_tree.nodes}


def test_inspect_operator_gives_ranges_that_contain_the_samples(scene, registered):
    obj, mat = _noise_ramp_plane()
    assert bpy.ops.affine_bake.inspect_material() == {"FINISHED"}
    report = live_ranges.report_for(obj, mat)
    (fac,) = [r for r in report.rows_of("Noise Texture") if r.output in FAC]
    (lo,), (hi,) = fac.certified
    (slo,), (shi,) = fac.sampled
    assert lo <= slo < shi <= hi and 0.0 <= lo + 1e-6 and hi <= 1.0 + 1e-6
    assert (hi - lo) < 2.0 * (shi - slo)  # the coarse probe is close to the true range
    points = api.Sampler(obj, target="out:Noise Texture:Fac").points(
        oracle.bake_sample_uvs(32))
    assert lo <= np.nanmin(points) and np.nanmax(points) <= hi
    shares = {r.node: r.time_share for r in report.rows}
    assert shares["Noise Texture"] > 0.5  # 15 octaves: the costliest node by far
    widths = {r.node: r.width_share for r in report.rows}
    assert widths["Clamp"] == 0.0  # not upstream of the emission
    assert widths["Noise Texture"] > 0 and widths["Color Ramp"] > 0
    parts = sum(widths.values()) + report.width_from_region + report.width_from_rounding
    assert 0.99 < parts <= 1.0 + 1e-9  # the rest: Cycles' implicit coordinates, no row
    assert any("Detail 15: octaves beyond" in line for line in report.advice)
    assert any(n.startswith("Clamp 'Clamp'") and "never clamps" in n for n in report.notes)


def test_ramp_stops_outside_the_input_range_get_a_note(scene):
    obj, mat = _noise_ramp_plane()
    noise = mat.node_tree.nodes["Noise Texture"]
    noise.inputs["Roughness"].default_value = 0.0  # one octave: Fac stays near 0.5
    noise.inputs["Detail"].default_value = 0.0
    report = api.inspect(obj, mat)
    (note,) = [n for n in report.notes if n.startswith("Color Ramp")]
    assert "stops below" in note and "above" in note and "never reached" in note


def test_unsupported_nodes_are_listed_with_reasons_and_can_be_selected(scene, registered):
    obj, mat = _noise_ramp_plane()
    report = node_ranges.inspect_material(obj, mat)
    assert "Ambient Occlusion" in report.unsupported
    assert "rays" in report.unsupported["Ambient Occlusion"]
    assert not report.rows_of("Math")  # it needs the AO: not evaluated
    assert report.rows_of("Color Ramp")  # the rest is
    nt = mat.node_tree
    nt.links.new(nt.nodes["Ambient Occlusion"].outputs["Color"], nt.nodes["Emission"].inputs[0])
    blocked = node_ranges.inspect_material(obj, mat)  # the bake target needs the AO now
    assert blocked.rows_of("Noise Texture") and blocked.target == ""
    assert all(r.width_share == 0.0 for r in blocked.rows)
    mat.node_tree.nodes["Color Ramp"].select = True
    assert bpy.ops.affine_bake.select_node(node="Ambient Occlusion") == {"FINISHED"}
    nodes = mat.node_tree.nodes
    assert nodes.active.name == "Ambient Occlusion"
    assert [n.name for n in nodes if n.select] == ["Ambient Occlusion"]


def test_a_setting_refused_while_evaluating_leaves_the_rest_inspected(scene):
    obj, mat = _noise_ramp_plane()
    normal_map = mat.node_tree.nodes.new("ShaderNodeNormalMap")
    normal_map.space, normal_map.uv_map = "TANGENT", "NoSuchMap"
    report = node_ranges.inspect_material(obj, mat)
    assert "no tangents" in report.unsupported["Normal Map"]
    assert not report.rows_of("Normal Map") and report.rows_of("Noise Texture")


def test_labels_are_written_and_restored_exactly(scene, registered):
    obj, mat = _noise_ramp_plane()
    before = _labels(mat)
    assert bpy.ops.affine_bake.write_node_labels() == {"FINISHED"}
    written = _labels(mat)
    assert written["Noise Texture"].startswith(("Noise Texture · Fac [",
                                                "Noise Texture · Factor ["))
    assert written["Color Ramp"].startswith("Wood tone · Color [")  # its own label kept
    assert written["Math"] == "uses AO"  # not evaluated: untouched
    assert bpy.ops.affine_bake.write_node_labels() == {"FINISHED"}  # twice: same text
    assert _labels(mat) == written
    assert bpy.ops.affine_bake.restore_node_labels() == {"FINISHED"}
    assert _labels(mat) == before
    assert not node_ranges.has_written_labels(mat)


def test_undo_takes_the_written_labels_back(scene, registered):
    _noise_ramp_plane()
    bpy.ops.ed.undo_push(message="before labels")
    before = _labels(bpy.data.materials["Ranges"])
    assert bpy.ops.affine_bake.write_node_labels(*AS_A_BUTTON) == {"FINISHED"}
    written = _labels(bpy.data.materials["Ranges"])
    assert written != before
    assert bpy.ops.ed.undo() == {"FINISHED"}
    assert _labels(bpy.data.materials["Ranges"]) == before  # data reloaded: look up afresh
    assert bpy.ops.ed.redo() == {"FINISHED"}
    assert _labels(bpy.data.materials["Ranges"]) == written


def test_output_sockets_are_targets_with_in_and_out_prefixes(scene):
    obj, mat = _noise_ramp_plane()
    nt = mat.node_tree
    math = nt.nodes["Math"]
    nt.links.remove(math.inputs[0].links[0])
    math.operation, math.inputs[0].default_value = "ADD", 0.25
    nt.links.new(nt.nodes["Noise Texture"].outputs["Fac"], math.inputs[1])
    uv = oracle.bake_sample_uvs(8)
    noise = api.Sampler(obj, target="Noise Texture:Fac").points(uv)  # output only
    assert np.array_equal(noise, api.Sampler(obj, target="out:Noise Texture:Fac").points(uv))
    # "Value" is both Math's first input and its output: no prefix means the input
    assert np.allclose(api.Sampler(obj, target="Math:Value").points(uv), 0.25)
    assert np.allclose(api.Sampler(obj, target="in:Math:Value").points(uv), 0.25)
    out = api.Sampler(obj, target="out:Math:Value").points(uv)
    assert np.allclose(out, noise + 0.25, atol=1e-6)
    with pytest.raises(affine_bake.shader_nodes.errors.TargetError, match="no output"):
        api.Sampler(obj, target="out:Math:Nope")


def test_bake_socket_bakes_the_active_nodes_output_and_previews_it(scene, registered,
                                                                   tmp_path):
    obj, mat = _noise_ramp_plane()
    settings = bpy.context.scene.affine_bake
    settings.output_dir, settings.auto_resolution, settings.resolution = str(tmp_path), False, 16
    settings.tolerance = 1.0 / 32
    mat.node_tree.nodes.active = mat.node_tree.nodes["Noise Texture"]
    fac = mat.node_tree.nodes["Noise Texture"].outputs[0].name
    assert bpy.ops.affine_bake.bake_socket(output=fac, preview=True) == {"FINISHED"}
    assert settings.target == "socket" and settings.socket == f"Noise Texture:{fac}"
    assert json.loads(settings.last_stats)["resolution"] == [16, 16]
    assert preview.has_preview_material(obj)  # shown in EEVEE
    assert not settings.preview_after_bake


def test_the_background_worker_gives_the_same_report(scene):
    obj, mat = _noise_ramp_plane()
    parts = node_ranges.inspection_parts(obj, mat)
    here = node_ranges.inspect_material(obj, mat)
    worker = BackgroundCall()
    try:
        worker.submit(call_message(live_ranges.FUNCTION, *parts))
        deadline = time.monotonic() + 120
        done, there = False, None
        while not done and time.monotonic() < deadline:
            done, there = worker.poll()
            time.sleep(0.05)
    finally:
        worker.close()
    assert done and not worker.alive
    assert [r.as_json()["certified"] for r in there.rows] == \
        [r.as_json()["certified"] for r in here.rows]


def test_a_change_is_inspected_again_after_a_quiet_moment(scene, registered):
    obj, mat = _noise_ramp_plane()
    bpy.context.scene.affine_bake.live_ranges = True
    live_ranges.refresh_now()
    try:
        deadline = time.monotonic() + 120
        while live_ranges.report_for(obj, mat) is None and time.monotonic() < deadline:
            live_ranges.tick()
            time.sleep(0.05)
        first = live_ranges.report_for(obj, mat)
        assert first is not None
        mat.node_tree.nodes["Noise Texture"].inputs["Scale"].default_value = 9.0
        live_ranges.mark_changed()
        live_ranges.tick()
        assert live_ranges.STATE.running is None  # within the quiet time: not yet
        while live_ranges.report_for(obj, mat) is first and time.monotonic() < deadline:
            live_ranges.tick()
            time.sleep(0.05)
        assert live_ranges.report_for(obj, mat) is not first
    finally:
        live_ranges.unregister()


def test_a_timer_context_finds_the_active_material(scene):
    """Timers run with a context that has a view layer but no active_object."""
    obj, mat = _noise_ramp_plane()
    timer_like = types.SimpleNamespace(view_layer=bpy.context.view_layer)
    assert live_ranges.active_pair(timer_like) == (obj, mat)


def test_inspect_command_prints_the_documented_json(scene, tmp_path):
    obj, _ = _noise_ramp_plane()
    blend = tmp_path / "ranges.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    proc = subprocess.run([sys.executable, "-m", "affine_bake", "inspect", str(blend),
                           "--object", obj.name, "--json"], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout[proc.stdout.index("{"):])
    rows = {(r["node"], r["output"]): r for r in data["nodes"]}
    (fac,) = [rows[("Noise Texture", name)] for name in FAC if ("Noise Texture", name) in rows]
    assert set(fac) == {"node", "output", "certified", "sampled", "time_share",
                        "width_share"}
    assert len(fac["certified"][0]) == 1 and len(rows[("Color Ramp", "Color")]["sampled"][1]) == 3
    assert fac["certified"][0][0] <= fac["sampled"][0][0]
    assert {"node": "Ambient Occlusion"}.items() <= data["unsupported"][0].items()
    bad = subprocess.run([sys.executable, "-m", "affine_bake", "inspect", str(blend),
                          "--object", "Nope"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "No object named \"Nope\"" in bad.stderr
    assert "Traceback" not in bad.stderr
