"""What a job is asked to bake: the fields a texture bake and a light field share, checked by
one `validate()`, and the panel settings they share (`scene_fields`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..aa_core import BAKE_METHODS
from ..shader_nodes.errors import BakeInputError

MIN_RESOLUTION, MAX_RESOLUTION = 8, 16384


@dataclass(kw_only=True)
class Request:
    """The object, material and UV map to bake, how finely, and where to."""

    object_name: str
    material: str | None = None      # None: the active one
    uv_map: str | None = None        # None: the active render UV map
    resolution: int | str = "auto"   # texture size N (N×N), or "auto"
    tolerance: float = 1.0 / 256.0
    method: str = "aa"               # aa, raa, ia (certified) or mc (point samples)
    out_dir: str | None = None
    overwrite: bool = False
    jobs: int = 0                    # worker processes; 0: one per core, 1: this process

    def validate(self, flag: str = "", max_resolution: int | None = MAX_RESOLUTION) -> None:
        """BakeInputError naming the first bad field; `flag` prefixes the field names
        ("--" for the command line, whose flags they are). `max_resolution` None: no upper
        size (a texture job's memory check refuses what does not fit)."""
        method, tolerance, resolution = (f"{flag}{name}" for name in
                                         ("method", "tolerance", "resolution"))
        if self.method not in BAKE_METHODS:
            raise BakeInputError(f"{method} must be one of {', '.join(BAKE_METHODS)}, "
                                 f"not {self.method!r}")
        if not (math.isfinite(self.tolerance) and self.tolerance > 0):
            raise BakeInputError(f"{tolerance} must be > 0, not {self.tolerance}")
        if self.resolution == "auto":
            if self.method == "mc":
                raise BakeInputError(f"{method} mc needs an explicit {resolution} (it has no "
                                     "bound to size by)")
        elif not (isinstance(self.resolution, int) and MIN_RESOLUTION <= self.resolution
                  <= (max_resolution or self.resolution)):
            allowed = (f"outside {MIN_RESOLUTION}..{max_resolution}" if max_resolution
                       else f"not a size of at least {MIN_RESOLUTION}")
            raise BakeInputError(f"{resolution} {self.resolution!r} is {allowed}")
        if not (isinstance(self.jobs, int) and self.jobs >= 0):
            raise BakeInputError(f"{flag}jobs must be a number of processes >= 0 (0: one per "
                                 f"core), not {self.jobs!r}")


def scene_fields(scene, obj, prefix: str = "") -> dict:
    """The Request fields the panel's settings give for `obj` (scene.affine_bake PREFIX +
    auto_resolution, resolution, tolerance, method, output_dir, overwrite; the processes
    `jobs`, shared by every bake); out_dir None
    when no folder is chosen, BakeInputError when it is relative to an unsaved .blend."""
    import bpy

    s = scene.affine_bake

    def get(name):
        return getattr(s, prefix + name)

    folder = get("output_dir")
    if folder.startswith("//") and not bpy.data.filepath:
        raise BakeInputError("The output folder is relative to the .blend file, which is not "
                             "saved: save the file or choose an absolute output folder")
    return dict(object_name=obj.name,
                material=obj.active_material.name if obj.active_material else None,
                resolution="auto" if get("auto_resolution") else get("resolution"),
                tolerance=get("tolerance"), method=get("method"),
                out_dir=bpy.path.abspath(folder) if folder else None,
                overwrite=get("overwrite"), jobs=s.jobs)
