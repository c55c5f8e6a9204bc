"""Camera plane (HCI convention), multi-part EXR / PNG / parameters.cfg / stats.json, and one
tiny EEVEE render session of the views."""

from __future__ import annotations

import json
import warnings

import bpy
import numpy as np
import pytest
from bpy_extras.object_utils import world_to_camera_view

from affine_bake.blender import lightfield_views as views
from affine_bake.jobs.lightfield import light_field_sampler
from affine_bake.lightfield import camera_plane, outputs, refine4d
from affine_bake.tests.support import scenes

pytestmark = [pytest.mark.bpy, pytest.mark.eevee]


def test_camera_plane_layout_and_focus(scene):
    bpy.ops.object.camera_add(location=(0.3, -2.0, 1.5), rotation=(0.9, 0.0, 0.1))
    sc = bpy.context.scene
    sc.camera = bpy.context.active_object
    g = camera_plane.grid_from_scene(sc, target=np.zeros(3))
    assert (g.num_x, g.num_y, g.baseline) == (9, 9, 0.05)
    pos = g.positions()
    assert np.allclose(pos[40], sc.camera.location)                     # centre view
    assert np.allclose(np.diff(pos[:9], axis=0), 0.05 * g.right)        # top row, left→right
    assert np.allclose(pos[9] - pos[0], -0.05 * g.up)                   # next row is lower
    assert abs(np.dot(pos[80] - pos[0], g.forward)) < 1e-7              # a plane ⟂ the view
    focus = g.center + g.focus_distance * g.forward
    cam = sc.camera
    for view in (0, 8, 72, 80):                                         # zero disparity there
        s, t = g.grid_coords()[view]
        cam.matrix_world = __import__("mathutils").Matrix(g.matrix_world(s, t).tolist())
        cam.data.shift_x, cam.data.shift_y = (float(x) for x in g.shifts(s, t))
        bpy.context.view_layer.update()
        p = world_to_camera_view(sc, cam, __import__("mathutils").Vector(focus))
        assert abs(p.x - 0.5) < 1e-6 and abs(p.y - 0.5) < 1e-6


def test_outputs_and_eevee(tmp_path):
    sc, obj, mat, grid = scenes.light_field_scene(scenes.glossy, grid_n=2, baseline=0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = light_field_sampler(obj, sc, grid=grid)
    res = 8
    leaves = refine4d.refine(s, res, tolerance=1e-3)
    lf = refine4d.regular(leaves, s, res, dtype=np.float16)
    stats = dict(leaves.stats, regular_samples=refine4d.regular_evaluations(grid, lf.coverage))
    files = outputs.write_light_field(tmp_path, "lf", grid, lf, stats, half=True)
    parts = outputs.read_exr_views(tmp_path / "lf.exr")
    assert sorted(parts) == ["Cam000", "Cam001", "Cam002", "Cam003"]
    assert np.allclose(parts["Cam003"][..., :3], lf.values[3], atol=1e-3)
    cfg = (tmp_path / "parameters.cfg").read_text()
    for key in ("[intrinsics]", "[extrinsics]", "[meta]", "num_cams_x = 2", "baseline_mm = 200"):
        assert key in cfg
    st = json.loads((tmp_path / "lf.stats.json").read_text())
    assert {"views", "view_dependent_fraction", "area_samples", "regular_samples"} <= set(st)
    assert len(list((tmp_path / "lf_png").glob("texture_Cam*.png"))) == 4
    written = views.render_views(sc, obj, grid, lf.values.astype(np.float32), tmp_path,
                                 views=[0, 3], resolution=(16, 16))
    assert [p.split("/")[-1] for p in written] == ["input_Cam000.png", "input_Cam003.png"]
    assert files["stats"].endswith("lf.stats.json")
