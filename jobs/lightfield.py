"""Light-field bakes of a Blender object: one job class that the operator, the
command line (`affine_bake lightfield …`) and the tests share, driven like
jobs.texture.TextureBakeJob by bake.sliced.SlicedJob — `step(budget_s) -> done`,
`progress`, `message`, `cancel()`, `run(progress, cancel)`.

A job validates everything before any work (object, UVs, material, camera, grid, output
folder and existing outputs), then refines the 4D light field (lightfield.refine4d),
builds the regular views × texels array, renders the EEVEE views, and writes every file
into a hidden staging folder that is moved into place only at the very end: a cancelled or
failed job leaves the output folder (and the scene) as it was.

Files (lightfield.outputs): NAME.exr (multi-part, part Cam000 … per view), NAME.bounds.exr,
NAME_error.png, NAME_png/texture_Cam000.png …, input_Cam000.png … (EEVEE renders of the views),
parameters.cfg (HCI benchmark) and NAME.stats.json. `views=False` (--texture-only) skips
the renders, `texture=False` (--views-only) the textures; both write parameters.cfg and
the stats.
"""

from __future__ import annotations

import math
import os
import shutil
import time
import warnings
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from ..bake import SlicedJob
from ..bake.pool import WorkerPool, resolve_jobs
from ..lightfield.sampler4d import shared_pairs
from ..shader_nodes.errors import BakeInputError, UnsupportedVersionError
from .base import JobOutcome, check_out_folder, refuse_existing
from .request import Request, scene_fields

AUTO_CAP, AUTO_FLOOR = 256, 16   # auto resolution: texture size per view in [16, 256]
MAX_CAMS = 64                    # per grid axis
VIEWS_PER_PROCESS = 4            # views of the regular array handed out per process at once
SHARED_VIEW_TEXELS = 4 << 20     # a regular array this big starts workers (≈ 1 s in one)
LIGHTING_NOTE = ("direct light with the object's shadows on itself (hard, every light a point "
                 "or a direction); no indirect light, no other object's shadows")

__all__ = ["BakeInputError", "JobOutcome", "LightFieldJob", "LightFieldRequest", "parse_grid"]


@dataclass(kw_only=True)
class LightFieldRequest(Request):
    """A light field: the settings of the panel, the operator and the command line. The
    resolution is the texture size per view; method mc samples the texel centres."""

    out_dir: str
    tolerance: float = 1e-3
    grid: tuple[int, int] = (9, 9)      # (num_x, num_y)
    baseline: float = 0.05              # metres between neighbouring cameras
    focus: float | None = None          # zero-disparity distance; None: the object's
    camera: str | None = None           # centre camera; None: the scene camera
    views: bool = True                  # render the EEVEE views (input_Cam000.png …)
    texture: bool = True                # write the per-view textures (EXR, bounds, PNGs)
    name: str = "lightfield"
    half: bool = False                  # float16 texture EXR
    max_area_samples: int | None = None
    render_samples: int = 1             # EEVEE samples per view render


def parse_grid(text: str) -> tuple[int, int]:
    """ "9x9" (or "9") → (9, 9); BakeInputError naming the value otherwise."""
    parts = text.lower().replace("×", "x").split("x")
    try:
        nums = [int(p) for p in parts]
    except ValueError:
        nums = []
    if len(nums) == 1:
        nums *= 2
    if len(nums) != 2:
        raise BakeInputError(f"grid must be like 9x9 (columns x rows), not {text!r}")
    return nums[0], nums[1]


def request_from_scene(scene, obj) -> LightFieldRequest:
    """The panel's light-field settings (scene.affine_bake.lf_*) as a request for `obj`."""
    s = scene.affine_bake
    if not s.lf_output_dir:
        raise BakeInputError("Choose an output folder for the light field")
    return LightFieldRequest(
        **scene_fields(scene, obj, prefix="lf_"), grid=(s.lf_grid_x, s.lf_grid_y),
        baseline=s.lf_baseline, focus=None if s.lf_auto_focus else s.lf_focus,
        camera=s.lf_camera.name if s.lf_camera else None, views=s.lf_render_views)


class LightFieldJob(SlicedJob):
    """One light-field bake, driven in time slices or run to the end
    (bake.sliced.SlicedJob: step, run, cancel, result)."""

    RUN_SLICE_S = 0.25
    CANCELLED_TEXT = "light-field bake cancelled"

    def __init__(self, request: LightFieldRequest, scene=None) -> None:
        import bpy

        self.request = r = request
        self.scene = scene or bpy.context.scene
        self._check_request()
        from .scene import available_memory, bake_material, find_object, workers_that_fit

        self.obj = find_object(r.object_name)
        self.material = bake_material(self.obj, r.material)
        self.camera = self._camera()
        self.grid = self._grid()
        self.warnings: list[str] = []
        self.sampler = self._sampler()
        self.out_dir = Path(r.out_dir).resolve()
        self._check_out_dir()
        self.jobs = workers_that_fit(resolve_jobs(r.jobs), 0, available_memory())
        self._pool: WorkerPool | None = None
        self.worker_pids: list[int] = []  # every worker process this job started
        self._begin()

    @classmethod
    def from_scene(cls, scene, obj) -> LightFieldJob:
        return cls(request_from_scene(scene, obj), scene)

    # validation ------------------------------------------------------------------
    def _check_request(self) -> None:
        r = self.request
        r.validate()
        nx, ny = (int(n) for n in r.grid)
        if not (1 <= nx <= MAX_CAMS and 1 <= ny <= MAX_CAMS):
            raise BakeInputError(f"grid {nx}x{ny}: each side must be 1..{MAX_CAMS} cameras")
        if not (math.isfinite(r.baseline) and r.baseline > 0):
            raise BakeInputError(f"baseline must be > 0 (metres), not {r.baseline}")
        if r.focus is not None and not (math.isfinite(r.focus) and r.focus > 0):
            raise BakeInputError(f"focus distance must be > 0 (metres), not {r.focus}")
        if not (r.views or r.texture):
            raise BakeInputError("nothing to write: views-only and texture-only exclude "
                                 "each other")
        if not r.name or _lf_safe_name(r.name) != r.name:
            raise BakeInputError(f"name {r.name!r} must be letters, digits, - and _ only")

    def _camera(self):
        import bpy

        name = self.request.camera
        if name is None:
            cam = self.scene.camera
            if cam is None:
                raise BakeInputError("The scene has no camera: add one (the centre of the "
                                     "grid) or name one with --camera")
        else:
            cam = bpy.data.objects.get(name)
            if cam is None or cam.type != "CAMERA":
                found = ", ".join(o.name for o in bpy.data.objects if o.type == "CAMERA")
                what = "is not a camera" if cam is not None else "does not exist"
                raise BakeInputError(f'Camera "{name}" {what} (cameras in this file: '
                                     f"{found or 'none'})")
        if cam.data.type != "PERSP":
            raise BakeInputError(f'Camera "{cam.name}" is {cam.data.type.lower()}: a light '
                                 "field needs a perspective camera")
        return cam

    def _grid(self):
        from ..lightfield.camera_plane import grid_from_scene

        r = self.request
        grid = grid_from_scene(self.scene, camera=self.camera, target=self.obj,
                               num_x=int(r.grid[0]), num_y=int(r.grid[1]),
                               baseline=float(r.baseline), focus_distance=r.focus)
        return grid

    def _sampler(self):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            sampler = light_field_sampler(
                self.obj, self.scene, grid=self.grid, material=self.material,
                uv_map=self.request.uv_map)
        self.warnings = list(dict.fromkeys(str(w.message) for w in caught
                                           if w.category.__name__ == "LightFieldWarning"))
        if sampler.domain.triangles == 0:
            raise BakeInputError(f'Object "{self.obj.name}" has no faces with material '
                                 f'"{self.material.name}"')
        return sampler

    def _check_out_dir(self) -> None:
        check_out_folder(self.out_dir)
        if not self.request.overwrite:
            refuse_existing(self.final_paths().values())

    def final_paths(self, root: Path | None = None) -> dict[str, Path]:
        from ..lightfield.outputs import output_paths

        r = self.request
        return output_paths(root or self.out_dir, r.name, self.grid, texture=r.texture,
                            views=r.views, bounds=r.method != "mc")

    def _failure(self, exc: Exception) -> JobOutcome:
        """Bad input is the user's to fix; any other failure is reported as it is (the
        work's `finally` has removed the staging folder and restored the scene)."""
        if isinstance(exc, BakeInputError):
            return JobOutcome(error=str(exc), bad_input=True)
        return JobOutcome(error=f"{type(exc).__name__}: {exc}")

    # the work, as a generator of slices (bake.sliced.SlicedJob drives it) ----------------
    def _stage(self, steps, a: float, b: float, label: str):
        while True:
            try:
                frac = next(steps)
            except StopIteration as done:
                return done.value
            self.progress = a + (b - a) * float(frac)
            self.message = f"{label} {frac:.0%}"
            yield

    def _pairs(self):
        """The refinement's box evaluation: its chunks shared by this process and `jobs` − 1
        worker processes (started by the first batch of several chunks) when `jobs` > 1,
        else None (here alone)."""
        if self.jobs < 2:
            return None

        def call(chunks: list) -> list:
            return self._workers().call("pairs", chunks,
                                        here=lambda chunk: self.sampler.evaluate_chunk(*chunk))

        return partial(shared_pairs, self.sampler, call)

    def _workers(self) -> WorkerPool:
        """The `jobs` − 1 worker processes (started on first use)."""
        if self._pool is None:
            self._pool = WorkerPool(self.sampler.worker_parts(), self.jobs - 1)
            self.worker_pids += self._pool.pids
        return self._pool

    def _views(self, res: int):
        """The regular array's views shared by this process and the workers (a few views
        per call, so few are held at once) when the refinement had workers or the views
        are many texels, else None (here alone)."""
        if self.jobs < 2 or (self._pool is None and self.grid.views * res * res
                             < SHARED_VIEW_TEXELS):
            return None
        pool = self._workers()

        def shared(texels, views: list[int]):
            pool.setup("lightfield.refine4d:view_texels", texels.leaves, texels.res,
                       texels.dtype)
            window = VIEWS_PER_PROCESS * (pool.size + 1)
            for a in range(0, len(views), window):
                yield from pool.call("state", [(v,) for v in views[a:a + window]],
                                     here=lambda request: texels.view(*request))

        return shared

    def _close_pool(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def _work(self):
        try:
            return (yield from self._light_field())
        finally:
            self._close_pool()

    def _light_field(self):
        from ..lightfield import refine4d

        r, s = self.request, self.sampler
        dt = refine4d.storage_dtype(r.half)  # half: float16 views in memory and file
        tex_end = 0.8 if r.views else 0.95
        auto = None
        if r.method == "mc":
            res = int(r.resolution)
            leaves = None
            lf = yield from self._stage(refine4d.sample_regular_steps(s, res, dt), 0.0, tex_end,
                                        "sampling views")
        else:
            kw = dict(tolerance=r.tolerance, method=r.method,
                      max_area_samples=r.max_area_samples, evaluate=self._pairs())
            if r.resolution == "auto":
                first = int(AUTO_CAP)
                leaves = yield from self._stage(refine4d.refine_steps(s, first, **kw),
                                                0.0, 0.35, "refining (auto resolution)")
                res = refine4d.auto_resolution(leaves, AUTO_CAP, AUTO_FLOOR)
                auto = {"rule": "coarsest power of two whose texels nest in resolved leaves",
                        "cap": AUTO_CAP, "floor": AUTO_FLOOR, "chosen": res,
                        "first_pass_area_samples": leaves.stats["area_samples"]}
                if res != first:
                    leaves = yield from self._stage(refine4d.refine_steps(s, res, **kw),
                                                    0.35, 0.6, f"refining at {res}²")
            else:
                res = int(r.resolution)
                leaves = yield from self._stage(refine4d.refine_steps(s, res, **kw),
                                                0.0, 0.6, "refining")
            lf = yield from self._stage(refine4d.regular_steps(leaves, s, res, dt,
                                                               shared=self._views(res)),
                                        0.6, tex_end, "building views")
            self._close_pool()
        staging = self._staging_dir()
        committed = False
        renderer = None
        try:
            staging.mkdir(parents=True)
            final = self.final_paths()
            extra = {}
            if r.views:
                from ..blender.lightfield_views import ViewRenderer
                from ..lightfield.outputs import part_name

                renderer = ViewRenderer(self.scene, self.obj, self.grid,
                                        samples=r.render_samples)
                renderer.open(res)
                for view in range(self.grid.views):
                    self.message = f"rendering view {view + 1}/{self.grid.views} (EEVEE)"
                    yield
                    name = f"input_{part_name(view)}.png"
                    renderer.render(view, lf.values[view], staging / name)
                    extra[f"view:{part_name(view)}"] = final[f"view:{part_name(view)}"]
                    self.progress = tex_end + (0.97 - tex_end) * (view + 1) / self.grid.views
                renderer.close()
                renderer = None
                self.message = "writing the sweep"
                yield
                self._write_sweep(staging)
                extra["sweep"] = final["sweep"]
            self.message = "writing files"
            yield
            widths = refine4d.bound_halfwidths(lf, r.tolerance)
            stats = self._stats(leaves, lf, res, auto, widths)
            files = self._write(staging, lf, stats, extra, final, widths[0])
            self._commit(staging, final)
            committed = True
        finally:
            if renderer is not None:
                renderer.close()
            if not committed:
                shutil.rmtree(staging, ignore_errors=True)
        stats["files"] = files
        return JobOutcome(summary=_summary(stats), stats=stats, files=files)

    def _write_sweep(self, staging: Path) -> None:
        """The rendered views in a serpentine sweep across the grid, as an animated GIF."""
        from ..blender.lightfield_views import read_render
        from ..lightfield.outputs import part_name
        from ..lightfield.sweep import sweep_order, write_gif

        g = self.grid
        frames = (read_render(staging / f"input_{part_name(v)}.png")
                  for v in sweep_order(g.num_x, g.num_y))
        write_gif(frames, staging / f"{self.request.name}_sweep.gif")

    def _stats(self, leaves, lf, res: int, auto, widths: tuple) -> dict:
        from ..lightfield import refine4d

        r, g, s = self.request, self.grid, self.sampler
        regular = refine4d.regular_evaluations(g, lf.coverage)
        base = dict(leaves.stats) if leaves is not None else {
            "resolution": res, "leaves": 0, "levels": 0, "area_samples": 0,
            "view_dependent_fraction": None, "certified_max_error": None,
            "tolerance": r.tolerance}
        point_bounds = lf.point_samples if lf.lo is not None else 0  # one per sample
        adaptive = base["area_samples"] + lf.point_samples + point_bounds
        if auto:
            adaptive += auto["first_pass_area_samples"] if auto["chosen"] != AUTO_CAP else 0
        if lf.lo is not None:  # what the views deliver, not what the leaves reached
            _, over, largest = widths
            base.update({"leaf_max_error": base["certified_max_error"],
                         "certified_max_error": largest, "texel_views": regular,
                         "texel_views_over_tolerance": over})
        base.update({
            "object": self.obj.name, "material": self.material.name, "uv_map": r.uv_map,
            "method": r.method, "jobs": self.jobs,
            "tolerance": r.tolerance, "resolution": [res, res], "camera": self.camera.name,
            "num_cams": [g.num_x, g.num_y], "baseline": g.baseline,
            "focus_distance": g.focus_distance, "views": g.views, "grid": g.to_dict(),
            "point_samples": int(lf.point_samples), "point_bounds": int(point_bounds),
            "regular_samples": regular,
            "adaptive_evaluations": int(adaptive),
            "savings": float(regular / adaptive) if adaptive else None,
            "lighting": LIGHTING_NOTE, "lights": [light.name for light in s.lighting.lights],
            "warnings": self.warnings, "auto": auto,
            "wall_s": time.perf_counter() - self._started,
        })
        return base

    def _write(self, staging: Path, lf, stats: dict, extra: dict, final: dict,
               worst) -> dict:
        from ..bake.errorplot import error_plot
        from ..bake.outputs import png_bytes
        from ..lightfield.outputs import write_light_field

        r = self.request
        plot = None
        if lf.lo is not None and r.texture:
            plot = png_bytes(error_plot(worst, r.tolerance), srgb=False)
        written = write_light_field(staging, r.name, self.grid, lf, stats, half=r.half,
                                    depths=self.sampler.depths(), texture=r.texture,
                                    extra_files=extra, listed_dir=self.out_dir,
                                    error_png=plot)
        return {k: str(final[k]) for k in written} | {k: str(v) for k, v in extra.items()}

    def _staging_dir(self) -> Path:
        tag = f".{self.request.name}.lf-tmp{os.getpid()}"
        if self.out_dir.exists():
            return self.out_dir / tag
        return self.out_dir.parent / f".{self.out_dir.name}{tag}"

    def _commit(self, staging: Path, final: dict) -> None:
        """Move every staged file into the output folder (a new folder: one rename)."""
        if not self.out_dir.exists():
            self.out_dir.parent.mkdir(parents=True, exist_ok=True)
            os.replace(staging, self.out_dir)
            return
        for path in final.values():
            src = staging / path.name
            if not src.exists():
                continue
            if src.is_dir() and path.exists():
                shutil.rmtree(path)
            os.replace(src, path)
        shutil.rmtree(staging, ignore_errors=True)


def _summary(stats: dict) -> str:
    nx, ny = stats["num_cams"]
    res = stats["resolution"][0]
    err = stats.get("certified_max_error")
    err_text = f"certified max error {err:.2e}" if err is not None else "no certified bound"
    vd = stats.get("view_dependent_fraction")
    vd_text = f", view-dependent {vd:.2f}" if vd is not None else ""
    save = stats.get("savings")
    save_text = f", {save:.1f}x fewer evaluations than regular" if save else ""
    over = stats.get("texel_views_over_tolerance")
    over_text = (f"; {over} of {stats['texel_views']} texel-views over the tolerance "
                 "(see the error plot)" if over else "")
    return (f"Light field {nx}x{ny} views, {res}x{res} ({stats['method']}) in "
            f"{stats['wall_s']:.1f} s: {err_text}{vd_text}{save_text}{over_text}")


def _lf_safe_name(name: str) -> str:
    from .base import safe_name

    return safe_name(name, fallback="lightfield")


def light_field_sampler(obj, scene=None, grid=None, lighting=None, material=None,
                        uv_map: str | None = None, target: str = "emit", **grid_kw):
    """A LightFieldSampler of a bpy mesh object: its material's Surface, the scene's lights
    and world, and a grid through the scene camera focused at the object (unless given)."""
    import bpy

    from ..blender.lighting import lighting_from_scene
    from ..lightfield import shading
    from ..lightfield.camera_plane import grid_from_scene
    from ..lightfield.sampler4d import LightFieldSampler
    from ..shader_nodes import translate

    scene = scene or bpy.context.scene
    shading.ensure_registered()
    material = translate.resolve_material(obj, material)
    graph = translate.translate(material, target)
    gaps = shading.version_gaps(graph, bpy.app.version)
    if gaps:
        raise UnsupportedVersionError(f"material {material.name!r} uses node(s) the light "
                                      "field cannot shade as this Blender does: "
                                      + "; ".join(gaps))
    data = translate.extract_mesh(obj, material, uv_map)
    if grid is None:
        grid = grid_from_scene(scene, target=obj, **grid_kw)
    return LightFieldSampler(graph, data, grid, lighting or lighting_from_scene(scene))
