"""What every Blender-side job shares besides its driver (bake.sliced.SlicedJob): the one
outcome type, and the checks and names before any work (`check_out_folder`,
`refuse_existing`, `safe_name`)."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from ..bake.outputs import json_safe
from ..shader_nodes.errors import BakeInputError


@dataclass
class JobOutcome:
    """How a job ended: an error message (`bad_input`: one the user must fix), or its summary
    line, figures, files (a light field's {kind: path}) and images (a texture bake's image
    datablocks by map stem)."""

    error: str | None = None
    summary: str = ""
    stats: dict = field(default_factory=dict)
    bad_input: bool = False
    files: dict = field(default_factory=dict)
    images: dict = field(default_factory=dict)

    @property
    def stats_json(self) -> str:
        return json.dumps(json_safe(self.stats))

    @property
    def error_plot_image(self):
        return self.images.get("error_plot")

    def preview_inputs(self) -> tuple[dict, dict]:
        """(images, constants) keyed as preview.make_preview_material wants: "emit" for an
        emission bake, else the Principled input name."""
        from ..blender.preview import inputs_from_stats

        return inputs_from_stats(self.stats, lambda stem, _: self.images.get(stem))


def check_out_folder(path: Path) -> None:
    """BakeInputError unless `path` is (or can be made as) a writable folder."""
    if path.exists() and not path.is_dir():
        raise BakeInputError(f"Output folder {path} is a file: choose a folder")
    probe = path if path.exists() else next((p for p in path.parents if p.exists()), None)
    if probe is None or not os.access(probe, os.W_OK):
        raise BakeInputError(f"Output folder {path} is not writable: choose another one")


def refuse_existing(paths: Iterable[Path]) -> None:
    """BakeInputError naming the first of `paths` that exists (the job was not told to
    overwrite)."""
    existing = next((p for p in paths if p.exists()), None)
    if existing is not None:
        raise BakeInputError(f"{existing} already exists: choose another output folder or "
                             "allow overwriting (--overwrite)")


def safe_name(name: str, fallback: str = "material") -> str:
    """A file-name stem from a datablock name: no path separators or dots that climb."""
    keep = "".join(c if c.isalnum() or c in "-_" else "_" for c in name)
    return keep.strip("_") or fallback
