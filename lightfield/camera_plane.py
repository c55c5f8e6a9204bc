"""A plane of parallel cameras: the HCI 4D light-field benchmark add-on convention.

`num_x × num_y` cameras sit on the plane through a chosen camera (the centre of the grid),
perpendicular to its view direction, `baseline` apart along the camera's right and up
axes. All share the centre camera's orientation and lens; each is shifted (Blender's
`shift_x`/`shift_y`, lens shift in units of the larger sensor dimension) so that the optical
axes of all views meet the centre camera's axis at `focus_distance` (zero disparity there).

Grid coordinates: (s, t) with s the column in [0, num_x − 1] (left to right) and t the row
in [0, num_y − 1] from the **top** row; view index = t · num_x + s (row-major from the top,
the benchmark's `input_Cam000.png …` order). Continuous (s, t) give the camera position
C(s, t) = centre + (s − (num_x − 1)/2) · baseline · right + ((num_y − 1)/2 − t) · baseline · up,
affine in (s, t), which is what the 4D sampler uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class CameraGrid:
    """Plain data: positions and intrinsics of a camera grid (no bpy)."""

    center: np.ndarray              # (3,) world position of the grid centre
    right: np.ndarray               # (3,) unit: camera +x (world)
    up: np.ndarray                  # (3,) unit: camera +y (world)
    forward: np.ndarray             # (3,) unit: view direction (camera −z)
    num_x: int = 9
    num_y: int = 9
    baseline: float = 0.05          # metres (Blender units) between neighbouring cameras
    focus_distance: float = 1.0     # metres along `forward` to the zero-disparity plane
    lens: float = 50.0              # focal length, mm
    sensor_width: float = 36.0      # mm
    sensor_height: float = 24.0     # mm
    sensor_fit: str = "AUTO"
    resolution_x: int = 512
    resolution_y: int = 512
    clip_start: float = 0.1
    clip_end: float = 100.0
    rotation_euler: tuple = (0.0, 0.0, 0.0)  # centre camera's XYZ Euler (radians)
    name: str = "LFCam"
    extra: dict = field(default_factory=dict)

    # ---------------------------------------------------------------- grid
    @property
    def views(self) -> int:
        return self.num_x * self.num_y

    @property
    def s_range(self) -> tuple[float, float]:
        return 0.0, float(self.num_x - 1)

    @property
    def t_range(self) -> tuple[float, float]:
        return 0.0, float(self.num_y - 1)

    def index(self, s: int, t: int) -> int:
        """View index of column s, row t (row 0 = top): row-major from the top."""
        return int(t) * self.num_x + int(s)

    def grid_coords(self) -> np.ndarray:
        """(views, 2) integer (s, t) of every view, in view-index order."""
        t, s = np.divmod(np.arange(self.views), self.num_x)
        return np.stack([s, t], axis=1).astype(np.float64)

    def offsets(self, s, t) -> tuple[np.ndarray, np.ndarray]:
        """Offsets (dx along right, dy along up) in metres of grid coordinates (s, t)."""
        s = np.asarray(s, dtype=np.float64)
        t = np.asarray(t, dtype=np.float64)
        dx = (s - 0.5 * (self.num_x - 1)) * self.baseline
        dy = (0.5 * (self.num_y - 1) - t) * self.baseline
        return dx, dy

    def position(self, s, t) -> np.ndarray:
        """World positions C(s, t): (..., 3)."""
        dx, dy = self.offsets(s, t)
        return (self.center + dx[..., None] * self.right + dy[..., None] * self.up)

    def positions(self) -> np.ndarray:
        """(views, 3) world positions in view-index order."""
        st = self.grid_coords()
        return self.position(st[:, 0], st[:, 1])

    def affine_position(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """C(s, t) = c0 + ks · s + kt · t: (c0, ks, kt), each (3,)."""
        ks = self.baseline * self.right
        kt = -self.baseline * self.up
        c0 = self.center - 0.5 * (self.num_x - 1) * ks - 0.5 * (self.num_y - 1) * kt
        return c0, ks, kt

    # ---------------------------------------------------------------- intrinsics
    @property
    def sensor_size(self) -> float:
        """The sensor dimension Blender's lens shift and field of view refer to."""
        fit = self.sensor_fit
        if fit == "AUTO":
            return self.sensor_width
        return self.sensor_width if fit == "HORIZONTAL" else self.sensor_height

    def _frame_size(self) -> float:
        """Sensor extent of the larger image dimension, in mm (the shift unit)."""
        fit = self.sensor_fit
        if fit == "AUTO":
            return self.sensor_width
        if fit == "HORIZONTAL":
            return (self.sensor_width if self.resolution_x >= self.resolution_y
                    else self.sensor_width * self.resolution_y / self.resolution_x)
        return (self.sensor_height * self.resolution_x / self.resolution_y
                if self.resolution_x >= self.resolution_y else self.sensor_height)

    def shifts(self, s, t) -> tuple[np.ndarray, np.ndarray]:
        """Blender lens shift (shift_x, shift_y) that puts the centre axis point at
        `focus_distance` on every view's image centre: −lens · offset / (focus · frame)."""
        dx, dy = self.offsets(s, t)
        k = -self.lens / (self.focus_distance * self._frame_size())
        return dx * k, dy * k

    def disparity_px(self, depth: float) -> float:
        """Disparity between neighbouring views, in pixels, of a point at `depth` (metres
        along forward): baseline · f_px · (1/depth − 1/focus)."""
        f_px = self.lens / self._frame_size() * max(self.resolution_x, self.resolution_y)
        return self.baseline * f_px * (1.0 / depth - 1.0 / self.focus_distance)

    def matrix_world(self, s, t) -> np.ndarray:
        """4×4 world matrix of the view at (s, t): centre orientation, shifted origin."""
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2] = self.right, self.up, -self.forward
        m[:3, 3] = self.position(np.asarray(s, float), np.asarray(t, float))
        return m

    @classmethod
    def from_dict(cls, d: dict) -> CameraGrid:
        """The inverse of to_dict (e.g. from a light field's stats.json "grid")."""
        kw = {k: d[k] for k in ("num_x", "num_y", "baseline", "focus_distance", "lens",
                                "sensor_width", "sensor_height", "sensor_fit", "resolution_x",
                                "resolution_y", "clip_start", "clip_end", "name") if k in d}
        vec = {k: np.asarray(d[k], dtype=np.float64) for k in ("center", "right", "up",
                                                               "forward")}
        return cls(**vec, **kw, rotation_euler=tuple(d.get("rotation_euler", (0, 0, 0))))

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in (
            "num_x", "num_y", "baseline", "focus_distance", "lens", "sensor_width",
            "sensor_height", "sensor_fit", "resolution_x", "resolution_y", "clip_start",
            "clip_end", "name")}
        for k in ("center", "right", "up", "forward"):
            out[k] = [float(x) for x in getattr(self, k)]
        out["rotation_euler"] = [float(x) for x in self.rotation_euler]
        return out


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def grid_from_matrix(matrix_world, num_x: int = 9, num_y: int = 9, baseline: float = 0.05,
                     focus_distance: float | None = None, target=None, **intrinsics
                     ) -> CameraGrid:
    """A grid centred on a camera with world matrix `matrix_world` (4×4, scale ignored).
    `focus_distance` defaults to the distance along the view direction to `target` (a
    world point, e.g. the baked object's location), else 1."""
    m = np.asarray(matrix_world, dtype=np.float64)
    right, up, back = _unit(m[:3, 0]), _unit(m[:3, 1]), _unit(m[:3, 2])
    forward = -back
    center = m[:3, 3].copy()
    if focus_distance is None:
        focus_distance = 1.0
        if target is not None:
            d = float(np.dot(np.asarray(target, dtype=np.float64) - center, forward))
            if d > 0:
                focus_distance = d
    return CameraGrid(center=center, right=right, up=up, forward=forward, num_x=int(num_x),
                      num_y=int(num_y), baseline=float(baseline),
                      focus_distance=float(focus_distance), **intrinsics)


def grid_from_scene(scene, camera=None, target=None, num_x: int = 9, num_y: int = 9,
                    baseline: float = 0.05, focus_distance: float | None = None
                    ) -> CameraGrid:
    """The grid through `camera` (default the scene camera), focused at `target`'s
    distance (an object, or a world point; default: focus 1 m) — reads only the camera's
    matrix, lens, sensor and the render resolution (duck-typed bpy)."""
    cam = camera or scene.camera
    if cam is None:
        raise ValueError("the scene has no camera; add one or pass camera=")
    if target is not None and hasattr(target, "matrix_world"):
        target = np.asarray(target.matrix_world.translation, dtype=np.float64)
    data = cam.data
    if getattr(data, "type", "PERSP") != "PERSP":
        raise ValueError(f"camera {cam.name!r} is {data.type}; a light field needs a "
                         "perspective camera")
    r = scene.render
    intr = dict(lens=float(data.lens), sensor_width=float(data.sensor_width),
                sensor_height=float(data.sensor_height), sensor_fit=str(data.sensor_fit),
                resolution_x=int(r.resolution_x * r.resolution_percentage / 100),
                resolution_y=int(r.resolution_y * r.resolution_percentage / 100),
                clip_start=float(data.clip_start), clip_end=float(data.clip_end),
                rotation_euler=tuple(float(x) for x in cam.matrix_world.to_euler("XYZ")),
                name=cam.name)
    mw = np.array([list(row) for row in cam.matrix_world], dtype=np.float64)
    return grid_from_matrix(mw, num_x, num_y, baseline, focus_distance, target, **intr)
