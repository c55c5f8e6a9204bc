"""Create baked material: the new material's maps, slots and duplicate; the original and the
.blend stay as they were; undo restores; Cycles renders the applied emit material as the
bake; the command line's --apply saves a new file."""

from __future__ import annotations

import hashlib

import bpy
import numpy as np
import pytest

import affine_bake
from affine_bake import cli
from affine_bake.bake import outputs
from affine_bake.blender.apply import BAKED_SUFFIX, ApplyError, apply_bake
from affine_bake.jobs import texture as jobs
from affine_bake.tests.support import oracle, scenes

pytestmark = pytest.mark.bpy
RES = scenes.TEXTURE_RES


def _fingerprint(material) -> str:
    """Every node, property value and link of a material, as one string."""
    nt = material.node_tree
    parts = []
    for node in sorted(nt.nodes, key=lambda n: n.name):
        parts.append((node.name, node.bl_idname, [
            (s.identifier, tuple(s.default_value) if hasattr(s.default_value, "__len__")
             else s.default_value) for s in node.inputs if hasattr(s, "default_value")]))
    parts += sorted((lk.from_node.name, lk.from_socket.identifier, lk.to_node.name,
                     lk.to_socket.identifier) for lk in nt.links)
    return repr(parts)


def _bake(obj, tmp_path, **kw):
    outcome = jobs.TextureBakeJob(scenes.texture_request(obj, tmp_path, **kw)).run()
    assert outcome.error is None, outcome.error
    return outcome


def _linked(material, socket_name: str):
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    sock = bsdf.inputs[socket_name]
    return sock.links[0].from_node if sock.is_linked else None


def test_apply_to_the_slot_wires_every_map_and_keeps_the_original(scene, tmp_path):
    obj, mat = scenes.pbr_plane("ApplyPBR")
    before = _fingerprint(mat)
    outcome = _bake(obj, tmp_path, target="pbr", packing="gltf", bits="float")
    done = apply_bake(obj, outcome.stats, outcome.images, "SLOT")
    baked = done.material
    assert baked.name == mat.name + BAKED_SUFFIX and obj.material_slots[0].material == baked
    assert _fingerprint(mat) == before and mat.users >= 1  # untouched, not dropped on save
    assert _linked(baked, "Base Color").image == outcome.images["base_color"]
    sep = _linked(baked, "Roughness")  # the packed ORM's G through Separate Color
    assert sep.bl_idname == "ShaderNodeSeparateColor"
    assert sep.inputs["Color"].links[0].from_node.image == outcome.images["packed"]
    bsdf = next(n for n in baked.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    assert bsdf.inputs["Roughness"].links[0].from_socket.name == "Green"
    assert bsdf.inputs["Metallic"].default_value == pytest.approx(0.25)  # unlinked: kept


def _upstream_images(socket) -> list:
    """The Image Texture nodes that feed `socket`, through any nodes."""
    found = []
    for link in socket.links:
        node = link.from_node
        if node.bl_idname == "ShaderNodeTexImage":
            found.append(node)
        for sock in node.inputs:
            found += _upstream_images(sock)
    return found


def test_applied_material_reads_the_maps_as_each_engine_renders_them_faithfully(scene,
                                                                               tmp_path):
    obj, _ = scenes.pbr_plane("ApplyEngines")
    outcome = _bake(obj, tmp_path, target="pbr", packing="gltf")
    nodes = apply_bake(obj, outcome.stats, outcome.images).material.node_tree.nodes
    outputs_ = {n.target: n for n in nodes if n.bl_idname == "ShaderNodeOutputMaterial"}
    assert set(outputs_) == {"EEVEE", "ALL"} and outputs_["ALL"].is_active_output
    for target, interpolation in (("EEVEE", "Cubic"), ("ALL", "Linear")):
        images = _upstream_images(outputs_[target].inputs["Surface"])
        assert {i.image.name for i in images} == {outcome.images[k].name for k in
                                                  ("base_color", "packed")}, target
        assert {i.interpolation for i in images} == {interpolation}, target


def test_apply_to_a_duplicate_leaves_the_object_as_it_was(scene, tmp_path):
    obj, mat = scenes.gradient_plane("ApplyDup")
    outcome = _bake(obj, tmp_path)
    done = apply_bake(obj, outcome.stats, outcome.images, "DUPLICATE")
    assert done.object is not obj and done.object.data is not obj.data
    assert obj.material_slots[0].material == mat
    assert done.object.material_slots[0].material == done.material
    assert set(done.object.users_collection) == set(obj.users_collection)


def test_apply_refuses_an_object_without_the_baked_material(scene, tmp_path):
    obj, _ = scenes.gradient_plane("ApplyOther")
    outcome = _bake(obj, tmp_path)
    other = oracle.add_plane(name="Unrelated")
    with pytest.raises(ApplyError, match='"Unrelated" has no slot with material'):
        apply_bake(other, outcome.stats, outcome.images)


@pytest.mark.cycles
def test_cycles_renders_the_applied_emit_material_as_the_bake(scene, tmp_path):
    obj, _ = scenes.gradient_plane("ApplyEmit")
    outcome = _bake(obj, tmp_path, margin=0)
    done = apply_bake(obj, outcome.stats, outcome.images)
    again = oracle.bake_emit(obj, done.material, RES)
    tex = outputs.read_exr(outcome.stats["files"]["texture"])
    # Cycles samples each texel at (0.501, 0.502) of it: bilinear there, clamped at the edge
    fx, fy = (o - 0.5 for o in oracle.BAKE_SAMPLE_OFFSET)
    for k, c in enumerate("RGB"):
        t = tex[c].astype(np.float64)
        right = np.concatenate([t[:, 1:], t[:, -1:]], axis=1)
        row = (1 - fx) * t + fx * right
        up = np.concatenate([row[1:], row[-1:]], axis=0)
        want = (1 - fy) * row + fy * up
        assert np.abs(again[..., k] - want).max() <= 2e-6


def test_the_operator_applies_and_undo_restores(scene, tmp_path):
    affine_bake.register()
    try:
        obj, mat = scenes.gradient_plane("ApplyUndo")
        bpy.context.view_layer.objects.active = obj
        bpy.context.scene.affine_bake.last_stats = ""
        assert not bpy.ops.affine_bake.apply_bake.poll()  # nothing baked yet
        assert not bpy.ops.affine_bake.export_gltf.poll()
        outcome = _bake(obj, tmp_path)
        bpy.context.scene.affine_bake.last_stats = outcome.stats_json
        assert bpy.ops.affine_bake.export_gltf.poll()
        names = {m.name for m in bpy.data.materials}
        bpy.ops.ed.undo_push(message="before apply")
        assert bpy.ops.affine_bake.apply_bake(assign="SLOT") == {"FINISHED"}
        bpy.ops.ed.undo_push(message="after apply")
        name = obj.name
        assert obj.material_slots[0].material.name == mat.name + BAKED_SUFFIX
        bpy.ops.ed.undo()  # reloads the file state: look everything up again
        assert bpy.data.objects[name].material_slots[0].material.name == "ApplyUndo"
        assert {m.name for m in bpy.data.materials} == names
    finally:
        affine_bake.unregister()


def test_command_line_apply_saves_a_new_file_and_leaves_the_original(scene, tmp_path, capsys):
    obj, _ = scenes.gradient_plane("ApplyCli")
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    digest = hashlib.sha256(blend.read_bytes()).hexdigest()
    args = ["bake", "--object", obj.name, "--resolution", str(RES), "--tolerance",
            str(1 / 64), "--apply", "duplicate", "--out", str(tmp_path / "out"), "--quiet"]
    assert cli._blender_cli(args) == 0, capsys.readouterr().err
    saved = tmp_path / "scene_baked.blend"
    assert saved.is_file() and hashlib.sha256(blend.read_bytes()).hexdigest() == digest
    assert bpy.data.filepath == str(blend)  # the open file is still the original
    # a second run would overwrite scene_baked.blend: refused before any work
    assert cli._blender_cli([*args[:-3], "--out", str(tmp_path / "out2"), "--quiet"]) == 2
    assert "scene_baked.blend exists" in capsys.readouterr().err
    assert not (tmp_path / "out2").exists()
    with bpy.data.libraries.load(str(saved)) as (data_from, _):
        assert "ApplyCli" + BAKED_SUFFIX in data_from.materials
        assert "ApplyCli" in data_from.materials
