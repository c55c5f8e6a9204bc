"""Many objects in one job: a texture bake per entry, one after another, under one progress
bar. Each entry writes into its own subfolder; an entry that fails (bad input, a failed
export) is reported with its reason and the others go on; cancelling removes what the batch
wrote, finished entries included."""

from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import bpy

from ..bake import SlicedJob
from ..bake.pool import SharedWorkers
from ..shader_nodes.errors import BakeInputError
from .base import JobOutcome, safe_name
from .texture import BakeRequest, TextureBakeJob, request_from_scene


@dataclass
class BatchEntry:
    """One object's bake: its request (out_dir its own subfolder) and, optionally, a glTF
    file to export it to."""

    request: BakeRequest
    export_gltf: str | None = None

    @property
    def name(self) -> str:
        return self.request.object_name


@dataclass
class EntryResult:
    name: str
    error: str | None = None
    summary: str = ""
    out_dir: str | None = None
    gltf: str | None = None
    job: TextureBakeJob | None = field(default=None, repr=False)  # once it has run

    @property
    def outcome(self) -> JobOutcome | None:
        return self.job.result() if self.job is not None else None

    def as_dict(self) -> dict:
        return {"object": self.name, "ok": self.error is None, "error": self.error,
                "summary": self.summary, "out": self.out_dir, "gltf": self.gltf}


def entries_for(objects: list[str], template: BakeRequest, out_dir: str,
                export_dir: str | None = None) -> list[BatchEntry]:
    """The same bake for every object in `objects`, each into OUT/<object>/ (and, with
    `export_dir`, to EXPORT/<object>.glb)."""
    return [BatchEntry(dataclasses.replace(template, object_name=name, material=None,
                                           out_dir=str(Path(out_dir) / safe_name(name))),
                       str(Path(export_dir) / f"{safe_name(name)}.glb") if export_dir else None)
            for name in objects]


def baked_objects() -> list[str]:
    """Every mesh object with a material in the open file (`--all`)."""
    return [o.name for o in bpy.data.objects
            if o.type == "MESH" and any(s.material for s in o.material_slots)]


class BatchJob(SlicedJob):
    """The entries' TextureBakeJobs in turn (each made when its turn comes, so one entry's
    bad input is that entry's failure), all on one pool of worker processes; the outcome's
    stats["entries"] lists every entry."""

    def __init__(self, entries: list[BatchEntry]) -> None:
        if not entries:
            raise BakeInputError("the batch has no entries: name objects to bake")
        names = [e.name for e in entries]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise BakeInputError(f"the batch bakes {', '.join(twice)} more than once: each "
                                 "object once, please")
        self.entries = entries
        self.results: list[EntryResult] = []
        self._job: TextureBakeJob | None = None
        self.workers = SharedWorkers()
        self._begin()

    def _work(self):
        try:
            return (yield from self._entries())
        finally:
            self.workers.close()

    def _entries(self):
        n = len(self.entries)
        for i, entry in enumerate(self.entries):
            result = EntryResult(entry.name, out_dir=entry.request.out_dir)
            try:
                job = self._job = TextureBakeJob(entry.request, self.workers)
            except BakeInputError as exc:
                result.error = str(exc)
                self.results.append(result)
                continue
            while not job.step(0.0):
                self.progress = (i + job.progress) / n
                self.message = f"{entry.name} ({i + 1}/{n}): {job.message}"
                yield
            self._job = None
            outcome = job.result()
            result.job, result.summary = job, outcome.summary
            result.error = outcome.error
            if result.error is None and entry.export_gltf:
                result.gltf, result.error = _export(job, outcome, entry.export_gltf)
            self.results.append(result)
        return self._outcome_of(self.results)

    @classmethod
    def from_scene(cls, scene, objects: list) -> BatchJob:
        """The panel's settings for every object in `objects`, each into OUTPUT/<object>/."""
        entries = []
        for obj in objects:
            request = request_from_scene(scene, obj)
            if request.out_dir is not None:
                request.out_dir = str(Path(request.out_dir) / safe_name(obj.name))
            entries.append(BatchEntry(request))
        return cls(entries)

    @staticmethod
    def _outcome_of(results: list[EntryResult]) -> JobOutcome:
        """The batch's summary and entries; the first finished entry's figures and images
        beside them (what the panel's preview and apply use)."""
        failed = [r for r in results if r.error]
        summary = (f"Baked {len(results) - len(failed)} of {len(results)} objects"
                   + (f"; failed: {', '.join(f'{r.name} ({r.error})' for r in failed)}"
                      if failed else ""))
        first = next((r.outcome for r in results if r.error is None), None)
        stats = {**(first.stats if first else {}), "entries": [r.as_dict() for r in results]}
        return JobOutcome(summary=summary, stats=stats, images=first.images if first else {})

    def _on_cancel(self) -> None:
        """The entry in hand stops (its files go); finished entries' files and images go."""
        if self._job is not None:
            self._job.cancel()
        for result in self.results:
            if result.job is None:
                continue
            result.job.discard_written()
            if result.gltf:
                Path(result.gltf).unlink(missing_ok=True)
            for image in result.outcome.images.values():
                if image is not None and image.name in bpy.data.images:
                    bpy.data.images.remove(image)


def _export(job: TextureBakeJob, outcome: JobOutcome, path: str) -> tuple[str | None,
                                                                          str | None]:
    from ..blender.gltf import GltfExportError, export_gltf

    try:
        return str(export_gltf(job.obj, outcome.stats, path)), None
    except GltfExportError as exc:
        return None, f"glTF export: {exc}"


# job files --------------------------------------------------------------------------
# keys of a [defaults] table or a [[bake]] entry, and the request field each sets
_FIELDS = {"material": "material", "target": "target", "resolution": "resolution",
           "tolerance": "tolerance", "method": "method", "samples": "samples",
           "max_depth": "max_depth", "max_regions": "max_regions", "margin": "margin",
           "jobs": "jobs", "uv_map": "uv_map", "overwrite": "overwrite", "pack": "packing",
           "bits": "bits", "normal_convention": "normal_convention"}


def read_job_file(path: str | Path) -> tuple[str | None, list[BatchEntry]]:
    """A TOML job file as (its .blend or None, entries); BakeInputError naming the key.

        blend = "scene.blend"          # optional; relative to the job file
        out = "baked"                  # each entry's files in OUT/<object>/
        [defaults]                     # any entry key but object and export_gltf
        target = "pbr"
        [[bake]]
        object = "Crate"
        export_gltf = "crate.glb"      # optional; relative to the entry's folder
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise BakeInputError(f"job file {path}: {exc}") from None
    unknown = set(data) - {"blend", "out", "defaults", "bake"}
    if unknown:
        raise BakeInputError(f"job file {path}: unknown key(s) {', '.join(sorted(unknown))} "
                             "(blend, out, [defaults], [[bake]])")
    if "out" not in data or not data.get("bake"):
        raise BakeInputError(f"job file {path}: give out = FOLDER and at least one [[bake]] "
                             "entry with an object")
    base = path.resolve().parent
    out = base / data["out"]
    defaults = _fields(data.get("defaults", {}), f"job file {path} [defaults]")
    entries = []
    for i, raw in enumerate(data["bake"], start=1):
        where = f"job file {path} [[bake]] #{i}"
        raw = dict(raw)
        name = raw.pop("object", None)
        if not isinstance(name, str) or not name:
            raise BakeInputError(f"{where}: give object = NAME")
        export = raw.pop("export_gltf", None)
        fields = {**defaults, **_fields(raw, f"{where} ({name})")}
        folder = out / safe_name(name)
        request = BakeRequest(object_name=name, out_dir=str(folder), **fields)
        request.validate(flag=f"{where} ({name}): ")
        entries.append(BatchEntry(request, str(folder / export) if export else None))
    blend = data.get("blend")
    return (str(base / blend) if blend else None), entries


def _fields(table: dict, where: str) -> dict:
    unknown = set(table) - set(_FIELDS)
    if unknown:
        raise BakeInputError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}; known: "
                             f"{', '.join(sorted(_FIELDS))}")
    return {_FIELDS[k]: v for k, v in table.items()}
