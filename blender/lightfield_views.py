"""EEVEE renders of the light field's camera views, each with its view's UV texture applied
as emission (HCI layout: input_Cam000.png … row-major from the top row).

Runs in the current Blender session (bpy); EEVEE's first render compiles shaders (≈ 10–60 s
headless). The scene is modified only between `ViewRenderer.open()` and `close()` (a
temporary camera, emission material and image; the render settings) and restored by
`close()`, which the job calls on success, failure and cancel alike.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..lightfield.camera_plane import CameraGrid
from ..lightfield.outputs import part_name
from .materials import new_node_material

# The views are pure emission: EEVEE's shadows, ray tracing, GI and large pools only cost
# time (≈ 5 s → 2.7 s per render with software OpenGL). Set while rendering, then restored.
FAST_EEVEE = {"use_shadows": False, "use_raytracing": False, "use_fast_gi": False,
              "shadow_pool_size": "16", "gi_irradiance_pool_size": "16",
              "gi_cubemap_resolution": "128", "volumetric_samples": 1}


class ViewRenderer:
    """Renders one view at a time (so a job can interleave them with other work)."""

    def __init__(self, scene, obj, grid: CameraGrid, resolution: tuple[int, int] | None = None,
                 samples: int = 1) -> None:
        self.scene, self.obj, self.grid = scene, obj, grid
        self.resolution, self.samples = resolution, samples
        self._state = None

    def open(self, texture_res: int) -> None:
        import bpy

        scene, grid = self.scene, self.grid
        img = bpy.data.images.new("_lf_view", texture_res, texture_res, float_buffer=True,
                                  alpha=True)
        mat, nt, o = new_node_material("_lf_emission")
        em = nt.nodes.new("ShaderNodeEmission")
        tex = nt.nodes.new("ShaderNodeTexImage")
        tex.image, tex.interpolation = img, "Closest"
        nt.links.new(tex.outputs["Color"], em.inputs["Color"])
        nt.links.new(em.outputs[0], o.inputs["Surface"])
        cam_data = bpy.data.cameras.new("_lf_cam")
        cam = bpy.data.objects.new("_lf_cam", cam_data)
        r = scene.render
        saved = (scene.camera, r.engine, r.resolution_x, r.resolution_y,
                 r.resolution_percentage, r.filepath, scene.view_settings.view_transform)
        eevee = getattr(scene, "eevee", None)
        fast = {"taa_render_samples": self.samples, **FAST_EEVEE}
        saved_eevee = {k: getattr(eevee, k) for k in fast if hasattr(eevee, k)}
        self._state = dict(img=img, mat=mat, cam=cam, cam_data=cam_data, saved=saved,
                           eevee=saved_eevee, slots=[s.material for s in self.obj.material_slots])
        scene.collection.objects.link(cam)
        for slot in self.obj.material_slots:
            slot.material = mat
        cam_data.lens, cam_data.sensor_width = grid.lens, grid.sensor_width
        cam_data.sensor_height, cam_data.sensor_fit = grid.sensor_height, grid.sensor_fit
        cam_data.clip_start, cam_data.clip_end = grid.clip_start, grid.clip_end
        scene.camera = cam
        r.engine = "BLENDER_EEVEE"
        for key in saved_eevee:
            setattr(eevee, key, fast[key])
        rx, ry = self.resolution or (grid.resolution_x, grid.resolution_y)
        r.resolution_x, r.resolution_y, r.resolution_percentage = rx, ry, 100
        scene.view_settings.view_transform = "Standard"

    def render(self, view: int, texture: np.ndarray, path: Path) -> str:
        """Render `view` with `texture` (res, res, ≥3) as emission to `path` (PNG)."""
        import bpy
        import mathutils

        st = self._state
        rgba = np.concatenate([np.nan_to_num(texture[..., :3]),
                               np.ones(texture.shape[:2] + (1,))], axis=-1)
        st["img"].pixels.foreach_set(rgba.astype(np.float32).ravel())
        st["img"].update()
        s, t = self.grid.grid_coords()[view]
        st["cam"].matrix_world = mathutils.Matrix(self.grid.matrix_world(s, t).tolist())
        sx, sy = self.grid.shifts(s, t)
        st["cam_data"].shift_x, st["cam_data"].shift_y = float(sx), float(sy)
        self.scene.render.filepath = str(path)
        bpy.ops.render.render(write_still=True)
        return str(path)

    def close(self) -> None:
        """Put the scene back as it was; safe to call twice."""
        import bpy

        st, self._state = self._state, None
        if st is None:
            return
        scene, r = self.scene, self.scene.render
        (scene.camera, r.engine, r.resolution_x, r.resolution_y, r.resolution_percentage,
         r.filepath, scene.view_settings.view_transform) = st["saved"]
        for key, value in st["eevee"].items():
            setattr(scene.eevee, key, value)
        for slot, m in zip(self.obj.material_slots, st["slots"], strict=True):
            slot.material = m
        bpy.data.objects.remove(st["cam"])
        bpy.data.cameras.remove(st["cam_data"])
        bpy.data.materials.remove(st["mat"])
        bpy.data.images.remove(st["img"])


def read_render(path: Path) -> np.ndarray:
    """A rendered PNG as (H, W, 4) floats in [0, 1], row 0 at the top."""
    import bpy

    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        w, h = img.size
        px = np.empty(w * h * img.channels, dtype=np.float32)
        img.pixels.foreach_get(px)
    finally:
        bpy.data.images.remove(img)
    return px.reshape(h, w, -1)[::-1]


def render_views(scene, obj, grid: CameraGrid, values: np.ndarray, out_dir: Path,
                 views: list[int] | None = None, resolution: tuple[int, int] | None = None,
                 samples: int = 1) -> list[str]:
    """Render `views` (default all) of `grid` with EEVEE; `values` (views, res, res, 3)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    views = list(range(grid.views)) if views is None else list(views)
    renderer = ViewRenderer(scene, obj, grid, resolution, samples)
    renderer.open(values.shape[1])
    try:
        return [renderer.render(view, values[view], out / f"input_{part_name(view)}.png")
                for view in views]
    finally:
        renderer.close()
