"""The light-field glue: `affine_bake lightfield …` (files, exit codes, signals), the job, the
operator in background mode, and the EEVEE preview's camera-following drivers.

One EEVEE session: the happy path renders the 3 × 3 views (≈ 2.5 s each with software GL);
everything else is --texture-only."""

from __future__ import annotations

import configparser
import json
import os
import signal

import bpy
import mathutils
import numpy as np
import OpenEXR
import pytest
from PIL import Image

import affine_bake
from affine_bake import cli
from affine_bake.bake import errorplot
from affine_bake.blender import lightfield_preview as lfp
from affine_bake.cli import terminal as headless
from affine_bake.jobs import lightfield as lightfield_job
from affine_bake.jobs.lightfield import light_field_sampler
from affine_bake.lightfield import camera_plane, refine4d
from affine_bake.tests.support import oracle, scenes

pytestmark = [pytest.mark.bpy, pytest.mark.eevee]

RES = 16
TOL = 1e-3


@pytest.fixture(scope="module")
def blend(tmp_path_factory):
    path = tmp_path_factory.mktemp("lf_blend") / "scene.blend"
    scenes.glossy_plane_scene()
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return str(path)


def _args(blend, out, *extra):
    return ["lightfield", blend, "--object", "Plane", "--grid", "3x3", "--baseline", "0.1",
            "--resolution", str(RES), "--tolerance", str(TOL), "--out", str(out), "--quiet",
            *extra]


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_cli_happy_path_files(blend, tmp_path, capsys):
    out = tmp_path / "lf"
    assert cli.main(_args(blend, out)) == cli.EXIT_OK
    printed = capsys.readouterr().out
    assert "Light field 3x3 views, 16x16 (aa)" in printed
    assert "direct light with the object's shadows" in printed
    # multi-part EXR, one part per view, readable with OpenEXR
    with OpenEXR.File(str(out / "lightfield.exr"), separate_channels=True) as f:
        names = [p.name() for p in f.parts]
        cam4 = {c: f.parts[4].channels[c].pixels for c in "RGBA"}
    assert names == [f"Cam{v:03d}" for v in range(9)]
    assert cam4["R"].shape == (RES, RES) and cam4["R"].dtype == np.float32
    with OpenEXR.File(str(out / "lightfield.bounds.exr"), separate_channels=True) as f:
        assert [p.name() for p in f.parts] == names
        lo, hi = f.parts[4].channels["lo.R"].pixels, f.parts[4].channels["hi.R"].pixels
        half = np.stack([np.max([0.5 * (p.channels[f"hi.{c}"].pixels.astype(np.float64)
                                        - p.channels[f"lo.{c}"].pixels) for c in "RGB"],
                                axis=0) for p in f.parts])
    assert np.all(lo <= cam4["R"]) and np.all(cam4["R"] <= hi)
    # the texture of view 4 is the shaded radiance at its texel centres (row 0 = top)
    sc = bpy.context.scene
    grid = camera_plane.grid_from_scene(sc, target=bpy.data.objects["Plane"], num_x=3,
                                        num_y=3, baseline=0.1)
    s = light_field_sampler(bpy.data.objects["Plane"], sc, grid=grid)
    ref = s.view_texture(4, RES)[..., 0]
    assert np.abs(np.flipud(cam4["R"]) - ref).max() <= 2 * TOL
    assert np.all(cam4["A"] == 1.0)
    # HCI parameters.cfg
    cfg = configparser.ConfigParser()
    cfg.read(out / "parameters.cfg")
    assert set(cfg.sections()) == {"intrinsics", "extrinsics", "meta"}
    assert cfg["extrinsics"]["num_cams_x"] == "3" and cfg["extrinsics"]["num_cams_y"] == "3"
    assert float(cfg["extrinsics"]["baseline_mm"]) == 100.0
    assert abs(float(cfg["extrinsics"]["focus_distance_m"]) - grid.focus_distance) < 1e-4
    assert cfg["intrinsics"]["image_resolution_x_px"] == "16"
    for key in ("focal_length_mm", "sensor_size_mm", "fstop"):
        assert key in cfg["intrinsics"]
    for key in ("center_cam_x_m", "center_cam_rx_rad"):
        assert key in cfg["extrinsics"]
    assert float(cfg["meta"]["disp_min"]) <= float(cfg["meta"]["disp_max"])
    # stats
    st = json.loads((out / "lightfield.stats.json").read_text())
    for key in ("views", "view_dependent_fraction", "area_samples", "regular_samples",
                "certified_max_error", "resolution", "num_cams", "baseline", "focus_distance",
                "adaptive_evaluations", "savings", "lighting", "grid", "files", "wall_s"):
        assert key in st, key
    assert st["views"] == 9 and st["resolution"] == [RES, RES]
    assert st["regular_samples"] == 9 * RES * RES
    assert 0.0 <= st["view_dependent_fraction"] <= 1.0
    assert st["files"]["texture"] == str(out / "lightfield.exr")
    # every texel-view within the tolerance, as the bounds file says
    assert st["texel_views"] == half.size and st["texel_views_over_tolerance"] == 0
    assert half.max() <= TOL and "over the tolerance" not in printed
    # PNG textures and the EEVEE views (HCI names); nothing else, no staging left over
    pngs = [f"lightfield_png/texture_Cam{v:03d}.png" for v in range(9)]
    views = [f"input_Cam{v:03d}.png" for v in range(9)]
    assert _tree(out) == sorted(["lightfield.exr", "lightfield.bounds.exr", "lightfield_png",
                                 "lightfield_error.png", "parameters.cfg",
                                 "lightfield.stats.json", "lightfield_sweep.gif", *pngs, *views])
    assert _tree(tmp_path) == sorted(["lf", *("lf/" + p for p in _tree(out))])
    view4 = bpy.data.images.load(str(out / "input_Cam004.png"))
    assert tuple(view4.size) == (16, 16)
    bpy.data.images.remove(view4)
    # the sweep: every rendered view once, serpentine across the grid, read by Pillow
    assert st["files"]["sweep"] == str(out / "lightfield_sweep.gif")
    with Image.open(out / "lightfield_sweep.gif") as gif:
        assert gif.n_frames == 9 and gif.size == (16, 16) and gif.info["loop"] == 0
        for frame, view in enumerate([0, 1, 2, 5, 4, 3, 6, 7, 8]):
            gif.seek(frame)
            got = np.asarray(gif.convert("RGB"), dtype=np.float64) / 255.0
            with Image.open(out / f"input_Cam{view:03d}.png") as png:
                want = np.asarray(png.convert("RGB"), dtype=np.float64) / 255.0
            assert np.abs(got.mean(axis=(0, 1)) - want.mean(axis=(0, 1))).max() < 0.02, view
            assert np.abs(got - want).max() <= 0.21, view  # one palette step, dithered

    # existing outputs without --overwrite: exit 2, nothing touched
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    assert cli.main(_args(blend, out, "--texture-only")) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "already exists" in err and "--overwrite" in err
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    # --overwrite --texture-only replaces the textures and keeps the views
    assert cli.main(_args(blend, out, "--texture-only", "--overwrite")) == cli.EXIT_OK
    assert (out / "lightfield.exr").stat().st_mtime_ns > before[out / "lightfield.exr"]
    assert (out / "input_Cam000.png").stat().st_mtime_ns == before[out / "input_Cam000.png"]


def test_cli_inside_blender_mc_texture_only(blend, tmp_path):
    """`blender -b FILE -c affine_bake lightfield …`: the file is already open."""
    headless.open_blend_safely(blend)
    out = tmp_path / "mc"
    argv = ["lightfield", "--object", "Plane", "--grid", "2x1", "--baseline", "0.2",
            "--method", "mc", "--resolution", "8", "--texture-only", "--out", str(out),
            "--quiet", "--name", "pts"]
    assert cli._blender_cli(argv) == cli.EXIT_OK  # what `blender -c affine_bake …` calls
    assert _tree(out) == sorted(["pts.exr", "pts_png", "pts_png/texture_Cam000.png",
                                 "pts_png/texture_Cam001.png", "parameters.cfg",
                                 "pts.stats.json"])
    st = json.loads((out / "pts.stats.json").read_text())
    assert st["certified_max_error"] is None and st["method"] == "mc"
    assert st["point_samples"] == st["regular_samples"] == 2 * 8 * 8


def test_cli_counts_and_plots_the_texel_views_over_the_tolerance(blend, tmp_path, capsys):
    out, tol = tmp_path / "lf", 3e-6  # below what the glossy lobe's bounds reach
    assert cli.main(_args(blend, out, "--texture-only", "--tolerance", str(tol))) == 0
    printed = capsys.readouterr().out
    st = json.loads((out / "lightfield.stats.json").read_text())
    with OpenEXR.File(str(out / "lightfield.bounds.exr"), separate_channels=True) as f:
        half = np.stack([np.max([0.5 * (p.channels[f"hi.{c}"].pixels.astype(np.float64)
                                        - p.channels[f"lo.{c}"].pixels) for c in "RGB"],
                                axis=0) for p in f.parts])
    over = int(np.count_nonzero(half > tol))
    assert st["texel_views"] == half.size and 0 < st["texel_views_over_tolerance"] == over
    assert over < half.size
    assert st["certified_max_error"] == pytest.approx(half.max(), rel=1e-6)
    assert st["leaf_max_error"] > st["certified_max_error"]  # the sampled ones are tighter
    assert f"{over} of {half.size} texel-views over the tolerance" in printed
    assert st["files"]["error_plot"] == str(out / "lightfield_error.png")
    with Image.open(out / "lightfield_error.png") as plot:
        rgb = np.asarray(plot.convert("RGB"))
    assert rgb.shape[1] == 256 and rgb.shape[0] > 256  # 16² upscaled, the legend below
    worst = np.flipud(half.max(axis=0))  # per texel over the views, row 0 at the bottom
    body = rgb[:256][::-1][::16, ::16]  # the plot's body, one pixel per texel, bottom first
    red = np.all(body == np.round(np.array(errorplot.OVER) * 255), axis=-1)
    assert red.any() and np.array_equal(red, worst > tol)


@pytest.mark.parametrize("extra, needle", [
    (["--object", "Nope"], 'No object named "Nope"'),
    (["--grid", "3by3"], "--grid must be like 9x9"),
    (["--baseline", "0"], "--baseline must be > 0"),
    (["--baseline", "abc"], "--baseline: invalid float value"),
    (["--focus", "-1"], "--focus must be > 0"),
    (["--camera", "Nope"], 'Camera "Nope" does not exist'),
    (["--camera", "Sun"], 'Camera "Sun" is not a camera'),
    (["--resolution", "4"], "--resolution 4 is outside"),
    (["--method", "mc", "--resolution", "auto"], "--method mc needs an explicit"),
    (["--views-only", "--texture-only"], "not allowed with"),
    (["--grid", "100x1"], "each side must be 1..64"),
    (["--jobs", "-1"], "--jobs must be a number of processes >= 0"),
])
def test_cli_bad_input_exits_2_and_touches_nothing(blend, tmp_path, capsys, extra, needle):
    out = tmp_path / "out"
    assert cli.main(_args(blend, out, *extra)) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err and err.count("\n") == 1, err
    assert not out.exists() and _tree(tmp_path) == []


def test_cli_bad_files(tmp_path, capsys):
    not_blend = tmp_path / "x.blend"
    not_blend.write_text("hello")
    a_file = tmp_path / "file"
    a_file.write_text("")
    cases = [(["lightfield", str(tmp_path / "missing.blend")], "no such .blend file"),
             (["lightfield", str(not_blend)], "not a .blend file")]
    for argv, needle in cases:
        argv = argv + ["--object", "Plane", "--out", str(tmp_path / "o")]
        assert cli.main(argv) == cli.EXIT_BAD_INPUT
        assert needle in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "x.blend"]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_cli_signal_cancels_and_writes_nothing(blend, tmp_path, capsys, monkeypatch, sig):
    class SignalOnFirstProgress:
        def __init__(self, quiet):
            self.sent = False

        def __call__(self, fraction, message):
            if not self.sent:
                self.sent = True
                os.kill(os.getpid(), sig)

    monkeypatch.setattr(headless, "ProgressBar", SignalOnFirstProgress)
    handler = signal.getsignal(sig)
    out = tmp_path / "out"
    argv = _args(blend, out, "--texture-only")
    argv[argv.index("--resolution") + 1] = "64"
    argv[argv.index("--grid") + 1] = "5x5"
    assert cli.main(argv) == cli.EXIT_FAILURE
    assert "cancelled: nothing was written" in capsys.readouterr().err
    assert _tree(tmp_path) == []
    assert signal.getsignal(sig) is handler  # the handlers are put back


@pytest.fixture
def registered():
    affine_bake.register()
    yield
    affine_bake.unregister()


def test_operator_background_bake_and_preview(registered, tmp_path):
    sc, obj = scenes.glossy_plane_scene()
    s = sc.affine_bake
    s.lf_grid_x, s.lf_grid_y, s.lf_baseline = 3, 2, 0.1
    s.lf_auto_resolution, s.lf_resolution, s.lf_render_views = False, RES, False
    s.lf_output_dir = str(tmp_path / "op")
    assert bpy.ops.affine_bake.bake_light_field.poll()
    assert bpy.ops.affine_bake.bake_light_field() == {"FINISHED"}
    stats = json.loads(s.lf_last_stats)
    assert stats["num_cams"] == [3, 2] and stats["views"] == 6
    assert (tmp_path / "op" / "lightfield.exr").is_file()
    assert "Light field 3x2 views" in s.lf_status
    # failure (outputs exist, no overwrite): nothing in the scene changes
    before = scenes.scene_state()
    with pytest.raises(RuntimeError, match="already exists"):
        bpy.ops.affine_bake.bake_light_field()
    assert scenes.scene_state() == before
    # the EEVEE preview follows the scene camera; the toggle restores the original
    original = obj.active_material
    nodes_before = sorted(n.name for n in original.node_tree.nodes)
    assert bpy.ops.affine_bake.preview_light_field() == {"FINISHED"}
    mat = obj.material_slots[0].material
    assert mat is not original and lfp.is_light_field_preview(mat)
    grid = camera_plane.CameraGrid.from_dict(stats["grid"])
    _move_camera(sc, grid, 2, 1)
    assert _picked(mat) == {(2, 1): 1.0}
    assert bpy.ops.affine_bake.preview_light_field() == {"FINISHED"}
    assert obj.material_slots[0].material == original
    # a picked view stays put as the camera moves, and follows the S, T settings
    s.lf_preview_follow, s.lf_preview_s, s.lf_preview_t = "PICK", 1, 1
    assert bpy.ops.affine_bake.preview_light_field() == {"FINISHED"}
    mat = obj.material_slots[0].material
    _move_camera(sc, grid, 0, 0)
    assert _picked(mat) == {(1, 1): 1.0}
    s.lf_preview_s, s.lf_preview_t = 5, 0  # beyond the grid: the last column
    bpy.context.view_layer.update()
    assert _picked(mat) == {(2, 0): 1.0}
    assert bpy.ops.affine_bake.preview_light_field() == {"FINISHED"}
    assert obj.material_slots[0].material == original
    assert sorted(n.name for n in original.node_tree.nodes) == nodes_before
    assert scenes.scene_state() == before


def _move_camera(sc, grid, s, t):
    sc.camera.matrix_world = mathutils.Matrix(grid.matrix_world(s, t).tolist())
    bpy.context.view_layer.update()  # evaluates the drivers (depsgraph)


def _picked(mat) -> dict:
    """{(s, t): weight} of the views the preview blends, from the driven node values."""
    nodes = mat.node_tree.nodes
    s0 = round(nodes["LF Tile"].inputs["X"].default_value)
    t0 = round(nodes["LF Tile"].inputs["Y"].default_value)
    fs0 = lfp.mix_factor(nodes["LF Mix s0"]).default_value
    fs1 = lfp.mix_factor(nodes["LF Mix s1"]).default_value
    ft = lfp.mix_factor(nodes["LF Mix t"]).default_value
    assert abs(fs0 - fs1) < 1e-6
    w = {(s0, t0): (1 - fs0) * (1 - ft), (s0 + 1, t0): fs0 * (1 - ft),
         (s0, t0 + 1): (1 - fs0) * ft, (s0 + 1, t0 + 1): fs0 * ft}
    return {k: round(v, 5) for k, v in w.items() if v > 1e-6}


def test_preview_drivers_pick_the_view_under_the_camera(scene):
    sc = bpy.context.scene
    obj = oracle.add_plane(2.0)
    original = bpy.data.materials.new("Original")
    if original.node_tree is None:  # Blender < 5.0 starts without nodes
        original.use_nodes = True
    obj.data.materials.append(original)
    bpy.ops.object.camera_add(location=(0.3, -2.0, 1.5), rotation=(0.9, 0.0, 0.1))
    sc.camera = bpy.context.active_object
    grid = camera_plane.grid_from_scene(sc, target=obj, num_x=3, num_y=2, baseline=0.1)
    rng = np.random.default_rng(7)
    values = rng.random((6, 4, 4, 3)).astype(np.float32)
    mat = lfp.show(sc, obj, values, grid)
    assert obj.material_slots[0].material == mat
    assert original.users >= 1  # kept alive by the preview while unassigned (saving is safe)
    drivers = mat.node_tree.animation_data.drivers
    assert len(drivers) == 5 and all(d.driver.is_simple_expression for d in drivers)
    for view in range(grid.views):  # every grid position shows exactly its own view
        s, t = grid.grid_coords()[view]
        _move_camera(sc, grid, s, t)
        assert _picked(mat) == {(int(s), int(t)): 1.0}, view
    _move_camera(sc, grid, 0.5, 0.25)  # between views: bilinear weights
    assert _picked(mat) == {(0, 0): 0.375, (1, 0): 0.375, (0, 1): 0.125, (1, 1): 0.125}
    _move_camera(sc, grid, 5.0, -3.0)  # off the grid: clamped to the nearest corner
    assert _picked(mat) == {(2, 0): 1.0}
    # the tile the drivers pick is the view's texture in the atlas, edge-padded
    nodes = mat.node_tree.nodes
    inner = next(n for n in nodes if n.bl_idname == "ShaderNodeVectorMath"
                 and n.inputs[0].links and n.inputs[0].links[0].from_node.bl_idname
                 == "ShaderNodeUVMap")
    atlas = nodes["LF View +0+0"].image
    w, h = atlas.size
    pix = np.empty(w * h * 4, dtype=np.float32)
    atlas.pixels.foreach_get(pix)
    pix = pix.reshape(h, w, 4)
    uv = oracle.pixel_centres(4)
    for view in (0, 4, 5):
        t, s = divmod(view, 3)
        a = (np.array([s, t]) * np.array([1 / 3, 1 / 2]) + uv * np.array(inner.inputs[1]
             .default_value[:2]) + np.array(inner.inputs[2].default_value[:2]))
        px = np.floor(a * np.array([w, h])).astype(int)
        got = pix[px[:, 1], px[:, 0], :3]
        assert np.allclose(got, values[view].reshape(-1, 3)), view
    # nearest view instead of a blend
    lfp.restore(obj)
    mat = lfp.show(sc, obj, values, grid, blend="NEAREST")
    _move_camera(sc, grid, 1.6, 0.4)
    assert _picked(mat) == {(2, 0): 1.0}
    # follow the view: no drivers, the tile and factors are linked from shader nodes
    lfp.restore(obj)
    mat = lfp.show(sc, obj, values, grid, follow="VIEW")
    assert mat.node_tree.animation_data is None or not mat.node_tree.animation_data.drivers
    nodes = mat.node_tree.nodes
    assert nodes["LF Tile"].inputs["X"].is_linked and lfp.mix_factor(nodes["LF Mix t"]).is_linked
    lfp.restore(obj)
    assert obj.material_slots[0].material == original
    assert not any(lfp.is_light_field_preview(m) for m in bpy.data.materials)
    assert not any(i.name.startswith(lfp.ATLAS_PREFIX) for i in bpy.data.images)
    assert not original.node_tree.animation_data


def test_refine_steps_progress_reaches_one_and_matches_refine(scene):
    sc, obj = scenes.glossy_plane_scene()
    grid = camera_plane.grid_from_scene(sc, target=obj, num_x=2, num_y=2, baseline=0.1)
    s = light_field_sampler(obj, sc, grid=grid)
    steps = refine4d.refine_steps(s, 8, tolerance=TOL, batch=16)
    fractions = []
    while True:
        try:
            fractions.append(next(steps))
        except StopIteration as done:
            leaves = done.value
            break
    assert fractions == sorted(fractions) and abs(fractions[-1] - 1.0) < 1e-9
    whole = refine4d.refine(s, 8, tolerance=TOL)
    assert len(whole) == len(leaves)
    assert refine4d.auto_resolution(whole, 256, 16) in (16, 32, 64, 128, 256)


def test_job_cancel_restores_scene_and_writes_nothing(tmp_path):
    sc, obj = scenes.glossy_plane_scene()
    before = scenes.scene_state()
    req = lightfield_job.LightFieldRequest(object_name="Plane", out_dir=str(tmp_path / "o"),
                                           grid=(2, 2), resolution=8)
    job = lightfield_job.LightFieldJob(req)
    assert job.grid.views == 4 and not (tmp_path / "o").exists()
    # drive it in slices up to the first view render: the scene is then set up for EEVEE
    # (a temporary camera and emission material) and files are staged, not yet rendered
    while not job.message.startswith("rendering view 1/"):
        assert not job.step(0.0)
    assert obj.material_slots[0].material.name == "_lf_emission"
    assert _tree(tmp_path) != []  # the hidden staging folder
    job.cancel()
    assert scenes.scene_state() == before and sc.camera.name == "Camera"
    assert _tree(tmp_path) == []
    sc.camera = None
    with pytest.raises(lightfield_job.BakeInputError, match="no camera"):
        lightfield_job.LightFieldJob(req)


def test_panel_section_names_real_settings(registered):
    from affine_bake.panels import sidebar

    settings = bpy.context.scene.affine_bake
    names = []

    class Layout:
        def __getattr__(self, name):
            return lambda *a, **k: self

        def panel(self, *a, **k):
            return self, self

        def prop(self, data, name, **k):
            assert hasattr(data, name), name
            names.append(name)

        def operator(self, idname, **k):
            mod, op = idname.split(".")
            assert hasattr(getattr(bpy.ops, mod), op), idname

        def label(self, text="", **k):
            names.append(text)

    class Ctx:
        scene = bpy.context.scene

    settings.lf_last_stats = json.dumps({"num_cams": [3, 3], "resolution": [16, 16],
                                         "certified_max_error": 1e-3,
                                         "view_dependent_fraction": 0.1, "texel_views": 2304,
                                         "texel_views_over_tolerance": 7})
    sidebar.draw_light_field_section(Layout(), Ctx())
    for key in ("lf_grid_x", "lf_grid_y", "lf_baseline", "lf_focus", "lf_camera", "jobs",
                "7 of 2304 texel-views over the tolerance (error plot)"):
        assert key in names
    assert any("own shadows" in n for n in names)
