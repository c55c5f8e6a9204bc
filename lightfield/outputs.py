"""Light-field output files.

For a light field named NAME in OUT_DIR:

* NAME.exr — multi-part EXR, one part per view named `Cam{index:03d}` (grid index, row-major
  from the top row), channels R, G, B (float32, or half with `half=True`) and A (coverage);
  row 0 of the file is the top of the texture (v = 1).
* NAME.bounds.exr — multi-part, same part names, channels lo.R … hi.B (float32, outward;
  half with `half=True`, also rounded outward).
* NAME_png/texture_Cam000.png … — 8-bit sRGB PNG per view.
* NAME_error.png — the error plot (with bounds): per texel, the widest half-width of its
  bounds over the views, coloured against the tolerance as the texture bake's plot.
* parameters.cfg — the HCI 4D light-field benchmark's [intrinsics] / [extrinsics] / [meta].
* NAME.stats.json — views, view_dependent_fraction, area_samples, regular_samples, …
Camera views rendered with EEVEE are written by `views.render_views` as input_Cam000.png ….
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .camera_plane import CameraGrid


def part_name(view: int) -> str:
    return f"Cam{view:03d}"


def _plane(arr: np.ndarray, view: int, channel: int, dtype) -> np.ndarray:
    """One channel of one view as the file stores it (row 0 at the top), contiguous: a view
    of the planar storage `refine4d` builds (no copy), else a one-view copy."""
    plane = np.flipud(arr[view, ..., min(channel, arr.shape[-1] - 1)])
    return np.ascontiguousarray(plane.astype(dtype, copy=False))


def _finite(plane: np.ndarray) -> np.ndarray:
    return np.nan_to_num(plane, nan=0.0) if np.isnan(plane).any() else plane


def write_exr_views(path: Path, values: np.ndarray, coverage: np.ndarray,
                    half: bool = False) -> None:
    """values (views, res, res, C) row 0 at v = 0 → one part per view. The parts reference
    the storage (OpenEXR writes them chunk by chunk): memory stays that of `values` when
    it is planar storage of the file's type, one alpha plane shared by every part."""
    import OpenEXR

    dt = np.float16 if half else np.float32
    alpha = np.ascontiguousarray(np.flipud(coverage).astype(dt))
    parts = []
    for view in range(values.shape[0]):
        ch = {c: _finite(_plane(values, view, k, dt)) for k, c in enumerate("RGB")}
        ch["A"] = alpha
        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
        parts.append(OpenEXR.Part(header, ch, part_name(view)))
    OpenEXR.File(parts).write(str(path))


def write_exr_bounds(path: Path, lo: np.ndarray, hi: np.ndarray) -> None:
    """lo/hi (views, res, res, C) → one part per view, channels lo.R … hi.B (float32, or
    half when the bounds are float16: `refine4d` rounded them outward)."""
    import OpenEXR

    parts = []
    names = "RGB" if lo.shape[-1] == 3 else "Y"
    dt = np.float16 if lo.dtype == np.float16 else np.float32
    for view in range(lo.shape[0]):
        ch = {}
        for k, n in enumerate(names):
            ch[f"lo.{n}"] = _plane(lo, view, k, dt)
            ch[f"hi.{n}"] = _plane(hi, view, k, dt)
        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
        parts.append(OpenEXR.Part(header, ch, part_name(view)))
    OpenEXR.File(parts).write(str(path))


def read_exr_views(path: Path) -> dict[str, np.ndarray]:
    """{part name: (res, res, 4) RGBA, row 0 at v = 0} (for tests and tools)."""
    import OpenEXR

    out = {}
    with OpenEXR.File(str(path), separate_channels=True) as f:
        for part in f.parts:
            ch = part.channels
            out[part.name()] = np.flipud(np.stack([ch[c].pixels for c in "RGBA"], axis=-1))
    return out


def srgb8(linear: np.ndarray) -> np.ndarray:
    x = np.clip(np.nan_to_num(linear, nan=0.0), 0.0, 1.0)
    s = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return np.round(s * 255.0).astype(np.uint8)


def write_pngs(folder: Path, values: np.ndarray, prefix: str = "texture_") -> list[str]:
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for view in range(values.shape[0]):  # one view in memory at a time
        name = f"{prefix}{part_name(view)}.png"
        Image.fromarray(srgb8(np.flipud(values[view][..., :3]))).save(folder / name)
        names.append(name)
    return names


def parameters_cfg(grid: CameraGrid, meta: dict | None = None) -> str:
    """The HCI benchmark's parameters.cfg text (baseline in mm, focus distance in m, the
    centre camera's position and XYZ rotation; disparity range from `meta`)."""
    meta = dict(meta or {})
    rx, ry, rz = (float(x) + 0.0 for x in grid.rotation_euler)  # + 0.0: no "-0"
    cx, cy, cz = (float(x) + 0.0 for x in grid.center)
    lines = [
        "[intrinsics]",
        f"focal_length_mm = {grid.lens:g}",
        f"image_resolution_x_px = {grid.resolution_x}",
        f"image_resolution_y_px = {grid.resolution_y}",
        f"sensor_size_mm = {grid.sensor_size:g}",
        f"fstop = {meta.pop('fstop', 100)}",
        "",
        "[extrinsics]",
        f"num_cams_x = {grid.num_x}",
        f"num_cams_y = {grid.num_y}",
        f"baseline_mm = {grid.baseline * 1000.0:g}",
        f"focus_distance_m = {grid.focus_distance:g}",
        f"center_cam_x_m = {cx:g}",
        f"center_cam_y_m = {cy:g}",
        f"center_cam_z_m = {cz:g}",
        f"center_cam_rx_rad = {rx:g}",
        f"center_cam_ry_rad = {ry:g}",
        f"center_cam_rz_rad = {rz:g}",
        "",
        "[meta]",
    ]
    defaults = {"disp_min": meta.pop("disp_min", -1.5), "disp_max": meta.pop("disp_max", 1.5),
                "frustum_disp_min": -2.0, "frustum_disp_max": 2.0, "depth_map_scale": 100.0,
                "scene": "affine_bake", "category": "light_field", "authors": "Affine Bake",
                "version": "v0"}
    defaults.update(meta)
    lines += [f"{k} = {v}" for k, v in defaults.items()]
    return "\n".join(lines) + "\n"


def disparity_range(grid: CameraGrid, depths: np.ndarray) -> tuple[float, float]:
    d = np.asarray(depths, dtype=np.float64)
    d = d[np.isfinite(d) & (d > 0)]
    if len(d) == 0:
        return -1.5, 1.5
    disp = [grid.disparity_px(float(x)) for x in (d.min(), d.max())]
    return math.floor(min(disp) * 100) / 100, math.ceil(max(disp) * 100) / 100


def output_paths(out_dir: Path, name: str, grid: CameraGrid | None = None,
                 texture: bool = True, views: bool = False, bounds: bool = True
                 ) -> dict[str, Path]:
    """Every path a light field named `name` writes into `out_dir`: {kind: path}; the
    EEVEE views (with `views` and a grid) as "view:Cam000" …, and their sweep
    ("sweep", an animated GIF)."""
    out = Path(out_dir)
    files = {"parameters": out / "parameters.cfg", "stats": out / f"{name}.stats.json"}
    if texture:
        files.update({"texture": out / f"{name}.exr", "png": out / f"{name}_png"})
        if bounds:
            files["bounds"] = out / f"{name}.bounds.exr"
            files["error_plot"] = out / f"{name}_error.png"
    if views and grid is not None:
        files.update({f"view:{part_name(v)}": out / f"input_{part_name(v)}.png"
                      for v in range(grid.views)})
        files["sweep"] = out / f"{name}_sweep.gif"
    return files


def write_light_field(out_dir: Path, name: str, grid: CameraGrid, lf, stats: dict,
                      half: bool = False, depths=None, texture: bool = True,
                      extra_files: dict | None = None, listed_dir: Path | None = None,
                      error_png: bytes | None = None) -> dict[str, str]:
    """All files but the EEVEE renders; returns {kind: path}. Without `texture` only
    parameters.cfg and the stats; without bounds (`lf.lo is None`: point sampling) no
    bounds EXR. `error_png` is the error plot's PNG (the job draws it: NAME_error.png).
    `extra_files` ({kind: path}, e.g. the views) are listed in the stats, and the files as
    in `listed_dir` when given (a job writes to a staging folder first)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = output_paths(out, name, texture=texture, bounds=lf.lo is not None)
    if texture:
        write_exr_views(files["texture"], lf.values, lf.coverage, half)
        if lf.lo is not None:
            write_exr_bounds(files["bounds"], lf.lo, lf.hi)
        write_pngs(files["png"], lf.values)
    if error_png is not None and "error_plot" in files:
        files["error_plot"].write_bytes(error_png)
    else:
        files.pop("error_plot", None)
    meta = {}
    if depths is not None:
        meta["disp_min"], meta["disp_max"] = disparity_range(grid, depths)
    files["parameters"].write_text(parameters_cfg(grid, meta))
    full = dict(stats)
    listed = {k: str(Path(listed_dir) / v.name if listed_dir else v) for k, v in files.items()}
    listed.update({k: str(v) for k, v in (extra_files or {}).items()})
    full.update({"views": grid.views, "grid": grid.to_dict(), "files": listed})
    for key in ("view_dependent_fraction", "area_samples", "regular_samples"):
        full.setdefault(key, None)
    files["stats"].write_text(json.dumps(full, indent=2, default=float))
    return {k: str(v) for k, v in files.items()}
