"""The mesh domain against Cycles: attributes on a plane, a UV sphere, n-gons, a modifier,
an object transform, two material slots and two UV maps; bounds contain Cycles."""

from __future__ import annotations

import bpy
import numpy as np
import pytest

from affine_bake import api
from affine_bake.tests.support import cycles_check, oracle

pytestmark = [pytest.mark.bpy, pytest.mark.cycles]

RES = 32
TEXCOORD = ["Generated", "Normal", "UV", "Object"]
GEOMETRY = ["Position", "Normal", "True Normal", "Incoming", "Parametric"]


def _material_on(obj, name="M"):
    mat, color = oracle.emission_material(name)
    obj.data.materials.append(mat)
    return mat, color


def _check_outputs(obj, node_type, outputs, tol=1e-4, res=RES):
    mat = obj.active_material
    nt = mat.node_tree
    color = nt.nodes["Emission"].inputs["Color"]
    node = nt.nodes.new(node_type)
    coverage = oracle.bake_coverage(obj, res)
    for out in outputs:
        nt.links.new(node.outputs[out], color)
        ours, cycles, covered = cycles_check.point_errors(obj, res)
        assert np.array_equal(covered, coverage), out
        err = np.abs(ours - cycles)[covered].max()
        assert err < tol, (out, err)


def _cylinder():
    bpy.ops.mesh.primitive_cylinder_add(vertices=7, end_fill_type="NGON")
    return bpy.context.active_object


@pytest.mark.parametrize("make", ["plane", "sphere", "ngons"])
@pytest.mark.parametrize("node_type,outputs", [("ShaderNodeTexCoord", TEXCOORD),
                                               ("ShaderNodeNewGeometry", GEOMETRY)])
def test_attributes_match_cycles(scene, make, node_type, outputs):
    obj = {"plane": oracle.add_plane, "sphere": oracle.add_uv_sphere, "ngons": _cylinder}[make]()
    _material_on(obj)
    _check_outputs(obj, node_type, outputs)


def test_object_transform_and_modifier(scene):
    obj = oracle.add_uv_sphere()
    obj.location = (0.5, -1.0, 2.0)
    obj.rotation_euler = (0.3, 0.7, -0.4)
    obj.scale = (1.5, 0.6, 1.1)
    mod = obj.modifiers.new("Subsurf", "SUBSURF")
    mod.levels = 1
    mod2 = obj.modifiers.new("Twist", "SIMPLE_DEFORM")
    mod2.angle = 0.6
    _material_on(obj)
    _check_outputs(obj, "ShaderNodeTexCoord", TEXCOORD)
    _check_outputs(obj, "ShaderNodeNewGeometry", GEOMETRY)


def test_texcoord_from_object(scene):
    obj = oracle.add_uv_sphere()
    bpy.ops.object.empty_add(location=(1.0, 2.0, -0.5), rotation=(0.2, 0.4, 0.9))
    empty = bpy.context.active_object
    empty.scale = (2.0, 1.0, 0.5)
    mat, color = _material_on(obj)
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    tc.object = empty
    mat.node_tree.links.new(tc.outputs["Object"], color)
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    assert np.abs(ours - cycles)[covered].max() < 1e-4


def _bake_all_slots(obj, materials, res):
    """Cycles' bake with one target image active in every material (all faces baked)."""
    scene = bpy.context.scene
    oracle.setup_cycles(scene)
    image = bpy.data.images.new("slots", res, res, float_buffer=True, alpha=True)
    for mat in materials:
        tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
        tex.image = image
        mat.node_tree.nodes.active = tex
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.bake(type="EMIT", use_clear=True, margin=0)
    px = np.empty(res * res * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    return px.reshape(res, res, 4)[..., :3].astype(np.float64)


def test_two_material_slots_sample_only_their_faces(scene):
    obj = oracle.add_uv_sphere()
    mat_a, color_a = _material_on(obj, "A")
    mat_b, color_b = _material_on(obj, "B")
    color_a.default_value = (1.0, 0.5, 0.25, 1.0)
    color_b.default_value = (0.1, 0.2, 0.3, 1.0)
    for poly in obj.data.polygons:
        poly.material_index = int(poly.center.z > 0.2)
    cycles = _bake_all_slots(obj, [mat_a, mat_b], RES)
    uv = oracle.bake_sample_uvs(RES)
    a = api.Sampler(obj, material="A").points(uv).reshape(RES, RES, 3)
    b = api.Sampler(obj, material=mat_b).points(uv).reshape(RES, RES, 3)
    on_a, on_b = ~np.isnan(a[..., 0]), ~np.isnan(b[..., 0])
    assert on_a.sum() > 50 and on_b.sum() > 50
    assert np.abs(a - cycles)[on_a].max() < 1e-4
    assert np.abs(b - cycles)[on_b].max() < 1e-4


def test_two_uv_maps(scene):
    obj = oracle.add_plane()
    me = obj.data
    second = me.uv_layers.new(name="Second")
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    me.uv_layers[0].data.foreach_get("uv", uv)
    uv2 = uv.reshape(-1, 2)[:, ::-1] * 0.5 + 0.25  # swapped and shrunk
    second.data.foreach_set("uv", uv2.ravel())
    me.uv_layers.active = second  # bake rasterises the active map; "UV" reads the render one
    assert me.uv_layers[0].active_render
    mat, color = _material_on(obj)
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["UV"], color)
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    assert covered.sum() == (RES // 2) ** 2
    assert np.abs(ours - cycles)[covered].max() < 1e-4
    uvmap = mat.node_tree.nodes.new("ShaderNodeUVMap")
    uvmap.uv_map = "Second"
    mat.node_tree.links.new(uvmap.outputs["UV"], color)
    ours, cycles, covered = cycles_check.point_errors(obj, RES)
    assert np.abs(ours - cycles)[covered].max() < 1e-4
    s = api.Sampler(obj, uv_map="UVMap")
    assert not np.isnan(s.points(oracle.bake_sample_uvs(8))).any()


def test_points_off_the_mesh_are_nan_and_udim_uvs_work(scene):
    obj = oracle.add_plane()
    me = obj.data
    uv = np.empty(len(me.loops) * 2, dtype=np.float32)
    me.uv_layers[0].data.foreach_get("uv", uv)
    me.uv_layers[0].data.foreach_set("uv", uv + np.tile([1.0, 0.0], len(me.loops)))  # tile 1002
    mat, color = _material_on(obj)
    tc = mat.node_tree.nodes.new("ShaderNodeTexCoord")
    mat.node_tree.links.new(tc.outputs["UV"], color)
    s = api.Sampler(obj)
    out = s.points([[0.5, 0.5], [1.25, 0.75], [3.0, 3.0]])
    assert np.isnan(out[0]).all() and np.isnan(out[2]).all()
    assert np.allclose(out[1], (1.25, 0.75, 0.0))
    lo, hi = s.bounds([[0.0, 0.0], [1.0, 0.0], [0.5, 0.0]], [[0.5, 0.5], [1.5, 1.0], [1.5, 1.0]],
                      method="ia")
    assert np.isnan(lo[0]).all()
    assert np.allclose(lo[1], (1.0, 0.0, 0.0), atol=1e-4)
    assert np.allclose(hi[1], (1.5, 1.0, 0.0), atol=1e-4)
    assert np.allclose(lo[2], lo[1]) and np.allclose(hi[2], hi[1])


METHODS = ["ia", "aa", "raa"]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("make", ["plane", "sphere", "transformed"])
def test_bounds_contain_cycles(scene, method, make):
    obj = oracle.add_plane() if make == "plane" else oracle.add_uv_sphere()
    if make == "transformed":
        obj.rotation_euler = (0.3, 0.7, -0.4)
        obj.scale = (1.5, 0.6, 1.1)
    mat, color = _material_on(obj)
    nt = mat.node_tree
    tc = nt.nodes.new("ShaderNodeTexCoord")
    geo = nt.nodes.new("ShaderNodeNewGeometry")
    for node, out in [(tc, "Generated"), (tc, "Normal"), (geo, "Normal"), (geo, "Position")]:
        nt.links.new(node.outputs[out], color)
        # IA cannot exclude a zero length when normalising the transformed sphere's normals
        allowed = 9 if (method, make, out) == ("ia", "transformed", "Normal") else 0
        bad, widths = cycles_check.bound_violations(obj, method, regions=4, per_region=8,
                                                    unbounded=allowed)
        assert bad == 0, (out, bad)


def test_packed_normals_follow_cycles_octahedral_16_bit_grid():
    from affine_bake.shader_nodes.mesh import packed_normals

    rng = np.random.default_rng(5)
    n = rng.normal(size=(20000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    packed = packed_normals(n)
    angle = np.linalg.norm(np.cross(n, packed), axis=1)
    assert np.abs(np.linalg.norm(packed, axis=1) - 1.0).max() < 1e-6
    assert 1e-5 < angle.max() < 1e-4  # 16 bits per octahedral coordinate (measured 6.3e-5)
    # +Z lands on code 32768 of 65535 in x and y: 32768 * 2 / 65535 - 1 = 1 / 65535
    assert np.allclose(packed_normals(np.array([0.0, 0.0, 1.0]))[:2], 1.0 / 65535, rtol=1e-4)


def test_cycles_normals_are_packed_from_blender_5_1():
    from affine_bake.shader_nodes import translate

    obj = oracle.add_uv_sphere()
    mat, _ = _material_on(obj)
    data = translate.extract_mesh(obj, mat)
    assert data.packed_normals == (bpy.app.version >= (5, 1, 0))
    assert data.bake_differential == (1.0 if bpy.app.version >= (5, 2, 0) else 0.5)
