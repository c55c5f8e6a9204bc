"""Texture bakes of a Blender object, as plain functions and one job class that the operator,
the command line and the tests all use (background mode has no event loop, so everything
also runs synchronously).

A job validates everything before any work (object, UVs, material, target, output folder),
bakes one map or a PBR set of maps, writes files atomically, and only at the very end
creates image datablocks, so a cancelled or failed bake leaves the scene as it was.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import bpy
import numpy as np

from .. import api
from ..bake import BakeJob, BakeSettings, SlicedJob, packing
from ..bake import outputs as bake_outputs
from ..bake.pool import SharedWorkers, resolve_jobs
from ..blender.images import create_image, load_image
from ..shader_nodes import translate, udim
from ..shader_nodes.errors import BakeInputError
from ..shader_nodes.nodes.bump import DIRECTX_SUFFIX, TANGENT_SUFFIX
from .base import JobOutcome, check_out_folder, refuse_existing, safe_name
from .request import MAX_RESOLUTION, Request, scene_fields
from .scene import (
    AUTO_CAP,
    MEMORY_SHARE,
    available_memory,
    bake_material,
    find_object,
    memory_estimate,
    workers_that_fit,
)

PRINCIPLED = "ShaderNodeBsdfPrincipled"
# Principled inputs a PBR set bakes, with their file-name stems.
PBR_INPUTS = {
    "Base Color": "base_color", "Metallic": "metallic", "Roughness": "roughness",
    "Alpha": "alpha", "Emission Color": "emission_color", "Emission Strength": "emission",
    "Specular IOR Level": "specular", "Transmission Weight": "transmission",
    "Coat Weight": "coat", "Sheen Weight": "sheen", "Subsurface Weight": "subsurface",
    "IOR": "ior", "Anisotropic": "anisotropic", "Thin Wall": "thin_wall",
}
NORMAL_STEM = "normal"  # the Normal input: a tangent-space normal map (Non-Color)
NORMAL_CONVENTIONS = {"opengl": TANGENT_SUFFIX, "directx": DIRECTX_SUFFIX}
HEIGHT_STEM = "height"  # the Displacement node's Height feeding the Material Output
DISPLACEMENT_STEM = "displacement"  # else the output's Displacement vector (world space)

__all__ = ["BakeInputError", "BakeRequest", "JobOutcome", "TextureBakeJob", "pbr_targets"]


@dataclass(kw_only=True)
class BakeRequest(Request):
    """A texture bake: the settings of the panel, the operator and the command line."""

    target: str = "emit"  # "emit", "pbr", or "Node Name:Input Name"
    samples: int = 16     # MC samples per texel
    max_depth: int | None = None
    max_regions: int = 4_000_000  # region evaluations per map before refinement stops
    margin: int = 16
    pack_images: bool = False  # pack the image datablocks into the .blend, not link files
    packing: str | None = None  # a channel packing: preset or "R=MAP,G=MAP,B=MAP[,A=MAP]"
    bits: str = "8"  # 8 | 16 (PNG) | half | float (EXR), or "MAP=BITS,...[,BITS]" per map
    normal_convention: str = "opengl"  # opengl (green up) | directx (green down)
    scheduler: str | None = None  # a Dask scheduler's address: tiles go to its cluster

    def validate(self, flag: str = "", max_resolution: int | None = MAX_RESOLUTION) -> None:
        super().validate(flag, max_resolution)
        if not (isinstance(self.max_regions, int) and self.max_regions > 0):
            raise BakeInputError(f"{flag}max-regions must be a number of region evaluations "
                                 f"> 0, not {self.max_regions!r}")
        if self.normal_convention not in NORMAL_CONVENTIONS:
            raise BakeInputError(f"{flag}normal-convention must be opengl or directx, not "
                                 f"{self.normal_convention!r}")
        map_bits(self.bits, flag)
        if self.packing is not None:
            try:
                packing.parse_packing(self.packing)
            except packing.PackingError as exc:
                raise BakeInputError(str(exc).replace("--pack", f"{flag}pack")) from None

    def bits_of(self, stem: str) -> str:
        """The bit depth of map `stem` (or of the packed map, stem "packed")."""
        per_map, default = map_bits(self.bits)
        return per_map.get(stem, default)


def map_bits(text: str, flag: str = "") -> tuple[dict[str, str], str]:
    """"16" or "normal=16,packed=8,half" as ({map: bits}, default bits); BakeInputError."""
    per_map, default = {}, "8"
    for part in (p.strip() for p in str(text).split(",") if p.strip()):
        name, _, bits = part.rpartition("=")
        if bits not in packing.BITS:
            raise BakeInputError(f"{flag}bits {text!r}: {bits!r} is not one of "
                                 f"{', '.join(packing.BITS)} (8 or 16: PNG, half or float: "
                                 "EXR), for all maps or as MAP=BITS")
        if name:
            per_map[name.strip()] = bits
        else:
            default = bits
    return per_map, default


def request_from_scene(scene: bpy.types.Scene, obj: bpy.types.Object) -> BakeRequest:
    """The panel's settings (scene.affine_bake) as a request for `obj`."""
    s = scene.affine_bake
    return BakeRequest(**scene_fields(scene, obj),
                       target=s.socket if s.target == "socket" else s.target,
                       samples=s.mc_samples, max_depth=s.max_depth or None, margin=s.margin,
                       pack_images=s.pack_images, bits=s.bits,
                       packing=None if s.packing == "none" else s.packing,
                       normal_convention=s.normal_convention)


def pbr_targets(material: bpy.types.Material,
                normal_convention: str = "opengl") -> list[tuple[str, str]]:
    """(map stem, "Node:Input") for every Principled BSDF input that a link drives; the
    normal map in `normal_convention` (opengl: green up, directx: green down)."""
    if material is None or material.node_tree is None:
        raise BakeInputError("PBR baking needs a node material with a Principled BSDF")
    bsdf = _principled(material)
    if bsdf is None:
        raise BakeInputError(f'Material "{material.name}" has no Principled BSDF: use the '
                             '"emit" target or a socket target instead')
    targets = [(stem, f"{bsdf.name}:{name}") for name, stem in PBR_INPUTS.items()
               if name in bsdf.inputs and bsdf.inputs[name].is_linked]
    if bsdf.inputs["Normal"].is_linked:  # a tangent-space normal map, as Blender bakes it
        suffix = NORMAL_CONVENTIONS[normal_convention]
        targets.append((NORMAL_STEM, f"{bsdf.name}:Normal{suffix}"))
    targets += displacement_targets(material)
    if not targets:
        raise BakeInputError(f'No input of Principled BSDF "{bsdf.name}" is linked: '
                             "there is nothing procedural to bake")
    return targets


def displacement_targets(material: bpy.types.Material) -> list[tuple[str, str]]:
    """The Cycles Material Output's linked Displacement as a map: "height" (the linked
    Height of the Displacement node feeding it, what PBR engines displace by) or else
    "displacement" (the offset vector in world space)."""
    out = translate.active_output(material.node_tree)
    socket = out.inputs.get("Displacement") if out is not None else None
    if socket is None or not socket.is_linked:
        return []
    source = socket.links[0].from_node
    if source.bl_idname == "ShaderNodeDisplacement" and source.inputs["Height"].is_linked:
        return [(HEIGHT_STEM, f"{source.name}:Height")]
    return [(DISPLACEMENT_STEM, f"{out.name}:Displacement")]


def _principled(material: bpy.types.Material):
    """The material's first Principled BSDF (the one a PBR set bakes), or None."""
    return next((n for n in material.node_tree.nodes if n.bl_idname == PRINCIPLED), None)


def layered_normal_warnings(material: bpy.types.Material) -> list[str]:
    """Cycles' NORMAL pass averages the normals of all closures, Coat and Sheen included;
    the normal map is the Normal input alone (what PBR engines take, beside their own
    Coat Normal), so where those layers weigh in it differs from Blender's own bake."""
    bsdf = _principled(material)
    if bsdf is None:
        return []
    layers = [name for name in ("Coat Weight", "Sheen Weight") if name in bsdf.inputs
              and (bsdf.inputs[name].is_linked or bsdf.inputs[name].default_value > 0.0)]
    if not layers:
        return []
    return [f'"{material.name}" {bsdf.name}: {" and ".join(layers)} > 0: the normal map is '
            "the Normal input alone; Blender's NORMAL bake would also average in the coat "
            "and sheen normals there"]


class TextureBakeJob(SlicedJob):
    """One bake (a map, or every map of a PBR set), driven in time slices or run to the end
    (bake.sliced.SlicedJob: step, run, cancel, result); it drives one BakeJob per map and
    UDIM tile, all on one pool of worker processes (`shared`: a batch's, else its own)."""

    def __init__(self, request: BakeRequest, shared: SharedWorkers | None = None) -> None:
        self.request = request
        self.workers = shared or SharedWorkers()
        self._owns_workers = shared is None
        request.validate(max_resolution=None)  # the memory check bounds the size
        self.obj = find_object(request.object_name)
        self.material = bake_material(self.obj, request.material)
        self.maps = self._map_targets()
        self.packing = self._packing()
        self.samplers = {stem: self._sampler(target) for stem, target in self.maps}
        self.layout = udim.layout(next(iter(self.samplers.values())).data)
        # the UDIM tiles baked one by one, or (None,): one image over [0, 1]^2
        self.tiles: tuple = self.layout.tiles if self.layout.tiled else (None,)
        self._check_memory()
        self._check_out_dir()
        self._job: BakeJob | None = None
        self._results: dict = {}  # (stem, tile) -> finished BakeResult
        self._constants: dict = {}
        self._constant_bounds: dict = {}
        self._packed: dict = {}  # tile -> the packed map's stats once written
        self._begin()

    @classmethod
    def from_scene(cls, scene, obj) -> TextureBakeJob:
        return cls(request_from_scene(scene, obj))

    # validation ------------------------------------------------------------------
    def _map_targets(self) -> list[tuple[str, str]]:
        target = self.request.target
        if target == "pbr":
            return pbr_targets(self.material, self.request.normal_convention)
        stem = "emit" if target == "emit" else target.replace(":", "_").replace(" ", "_")
        return [(stem, target)]

    def _packing(self) -> list[packing.Source] | None:
        """The packing's sources, each checked against what this job can give: a map it
        bakes, an unlinked Principled input (its value), or a preset's default."""
        if self.request.packing is None:
            return None
        sources = packing.parse_packing(self.request.packing)
        known = {stem for stem, _ in self.maps} | set(self._unlinked_inputs())
        for channel, src in zip(packing.CHANNELS, sources, strict=False):
            if src.name is not None and src.name not in known | set(packing.DEFAULTS):
                raise BakeInputError(
                    f"--pack {channel}={src.describe()}: this bake makes no map named "
                    f"{src.name!r} (it makes {', '.join(sorted(known))}); name one of them or "
                    "give a number")
        return sources

    def _unlinked_inputs(self) -> dict[str, packing.MapData]:
        """The unlinked Principled inputs of a PBR set as constant maps (their values)."""
        bsdf = _principled(self.material) if self.request.target == "pbr" else None
        if bsdf is None:
            return {}
        out = {}
        for name, stem in PBR_INPUTS.items():
            sock = bsdf.inputs.get(name)
            if sock is None or sock.is_linked or not hasattr(sock, "default_value"):
                continue
            value = np.atleast_1d(np.asarray(sock.default_value, np.float32))[:3]
            out[stem] = packing.MapData(value, value, value)
        return out

    def _sampler(self, target: str):
        return api.Sampler(self.obj, target=target, material=self.material,
                           uv_map=self.request.uv_map)

    def _check_memory(self) -> None:
        """Refuse, before any work, a bake whose peak memory would not fit (it would swap
        or be killed), with the estimate and the largest size that fits."""
        r = self.request
        channels = max(s.channels for s in self.samplers.values())
        kw = {"samples": r.samples if r.method == "mc" else 0,
              "kept_maps": len(self.maps) - 1 if r.out_dir is None else 0}
        need, have = memory_estimate(r.resolution, channels, **kw), available_memory()
        if need <= MEMORY_SHARE * have:  # as many workers as fit beside the bake itself
            self.jobs = workers_that_fit(resolve_jobs(r.jobs), need, have)
            return
        n = AUTO_CAP if r.resolution == "auto" else int(r.resolution)
        fits = n
        while fits > 8 and memory_estimate(fits, channels, **kw) > MEMORY_SHARE * have:
            fits //= 2
        raise BakeInputError(
            f"A {n}² bake{' (auto, up to the cap)' if r.resolution == 'auto' else ''} needs "
            f"about {need / 2**30:.1f} GiB of memory, but only {have / 2**30:.1f} GiB is "
            f"available: choose a smaller resolution (at most {fits}² fits now), "
            + ("fewer MC samples, " if r.method == "mc" else "")
            + "or close other programs")

    def _check_out_dir(self) -> None:
        out = self.request.out_dir
        if out is None and self.tiles != (None,):
            raise BakeInputError(
                f'The UVs of "{self.obj.name}" span UDIM tiles '
                f"{', '.join(map(str, self.tiles))}: a UDIM bake writes one file per tile, "
                "so choose an output folder (--out)")
        if out is None:
            return
        path = Path(out)
        check_out_folder(path)
        if not self.request.overwrite:
            refuse_existing(p for tile in self.tiles for stem, _ in self.maps for p in
                            bake_outputs.output_paths(path, self._file_stem(stem, tile)).values())
            if self.packing is not None:
                refuse_existing(p for tile in self.tiles for p in
                                self._packed_paths(tile).values())

    def _packed_paths(self, tile: int | None) -> dict[str, Path]:
        preset = self.request.packing.strip().lower()
        name = {"gltf": "gltf_orm", "unreal": "unreal_orm", "hdrp": "hdrp_mask"}.get(
            preset, "packed")
        return packing.packed_paths(self.request.out_dir, self._file_stem(name, tile),
                                    self.request.bits_of("packed"))

    def _file_stem(self, stem: str, tile: int | None = None) -> str:
        """MATERIAL_STEM, with .TILE for a UDIM tile (Blender's NAME.<UDIM>.EXT naming)."""
        base = f"{safe_name(self.material.name)}_{stem}"
        return base if tile is None else f"{base}.{tile}"

    # driving (bake.sliced.SlicedJob calls these) --------------------------------------
    def _work(self):
        try:
            return (yield from self._maps())
        finally:
            if self._owns_workers:
                self.workers.close()

    def _maps(self):
        """A chunk of the map in hand per slice (one BakeJob per map and UDIM tile, tile by
        tile, each tile's packed map once its maps are done); the outcome at the end."""
        baked = [stem for stem, _ in self.maps if not self._constant_map(stem)]
        units = [(stem, tile) for tile in self.tiles for stem in baked]
        for index, (stem, tile) in enumerate(units):
            sampler = self.samplers[stem] if tile is None else self.samplers[stem].for_tile(tile)
            job = self._job = BakeJob(sampler, self._settings(stem, tile), shared=self.workers)
            while not job.step():
                self._show(index, len(units), stem, tile)
                yield
            self._show(index, len(units), stem, tile)
            self._results[(stem, tile)] = _light(job.result())
            self._job = None
            if self.packing is not None and stem == baked[-1]:
                self._write_packed(tile)
        if not units and self.packing is not None:
            for tile in self.tiles:
                self._write_packed(tile)
        return self._finish()

    def _show(self, index: int, count: int, stem: str, tile: int | None) -> None:
        self.progress = (index + self._job.progress) / count
        what = " ".join(([stem] if len(self.maps) > 1 else []) + ([f"tile {tile}"] if tile else []))
        self.message = f"{what}: {self._job.message}" if what else self._job.message

    def _failure(self, exc: Exception) -> JobOutcome | None:
        if isinstance(exc, (BakeInputError, ValueError, OSError)):
            self.discard_written()
            return JobOutcome(error=str(exc))
        return None

    def _on_cancel(self) -> None:
        """No image is created yet: the map in hand stops, and the files of maps already
        finished (a PBR set writes map by map) are removed again."""
        if self._job is not None:
            self._job.cancel()
        self.discard_written()

    def discard_written(self) -> None:
        """Remove the files of the maps this job finished and its packed map (a failed or
        cancelled PBR set, or a cancelled batch, leaves no part of it in the output folder)."""
        for res in self._results.values():
            for path in res.files.values():
                Path(path).unlink(missing_ok=True)
        self._results.clear()
        self._discard_packed()

    def _settings(self, stem: str, tile: int | None = None) -> BakeSettings:
        r = self.request
        bits = r.bits_of(stem)
        return BakeSettings(resolution=self._resolution(stem, tile), tolerance=r.tolerance,
                            method=r.method, png_bits=16 if bits == "16" else 8,
                            half_float=bits == "half",
                            max_depth=r.max_depth, margin=r.margin, out_dir=r.out_dir,
                            overwrite=r.overwrite, name=self._file_stem(stem, tile),
                            samples=r.samples, max_regions=r.max_regions, jobs=self.jobs,
                            scheduler=r.scheduler)

    def _resolution(self, stem: str, tile: int | None):
        """The request's size; an auto-sized packed map takes the size of the first packed
        map of its tile already baked (packed channels need one size)."""
        r = self.request
        if r.resolution != "auto" or self.packing is None:
            return r.resolution
        packed = {src.name for src in self.packing}
        if stem not in packed:
            return r.resolution
        done = [res.stats["resolution"] for (name, t), res in self._results.items()
                if name in packed and t == tile]
        return tuple(done[0]) if done else r.resolution

    def _constant_map(self, stem: str) -> bool:
        """A PBR input whose bound over the whole UV domain is within the tolerance is
        recorded as one value, not a map (model no more than the scene needs)."""
        if self.request.target != "pbr" or self.request.method == "mc":
            return False
        top = np.max([udim.offset(t) for t in self.tiles if t is not None] or [(0, 0)], axis=0)
        lo, hi = self.samplers[stem].bounds(np.zeros((1, 2)), top[None, :] + 1.0,
                                            method=self.request.method)
        if np.isnan(lo).any() or np.any((hi - lo) / 2 > self.request.tolerance):
            return False
        self._constants[stem] = ((lo + hi) / 2).ravel().tolist()
        self._constant_bounds[stem] = (lo.ravel(), hi.ravel())
        return True

    # results ------------------------------------------------------------------------
    def _finish(self) -> JobOutcome:
        stats = self._stats()
        images = {stem: _create_image(self._results[(stem, self.tiles[0])], figures,
                                      self._file_stem(stem))
                  for stem, figures in stats["maps"].items() if "constant" not in figures}
        if self._packed:
            image = load_image(stats["packed"]["files"]["image"])
            image.colorspace_settings.name = "Non-Color"
            images["packed"] = image
        if self.request.pack_images:
            for image in images.values():
                image.pack()
        plot = next((res.files.get("error_plot") for res in self._results.values()), None)
        if plot and self.tiles == (None,):
            images["error_plot"] = load_image(plot)
        return JobOutcome(summary=_summary(stats), stats=stats, images=images)

    def _write_packed(self, tile: int | None) -> None:
        """Pack the tile's finished maps' files (read back) into its packed map and write it
        whole."""
        if self.request.out_dir is None:
            raise BakeInputError("--pack needs an output folder (--out) to write the packed map")
        maps = self._unlinked_inputs()
        for stem, (lo, hi) in self._constant_bounds.items():
            maps[stem] = packing.MapData((lo + hi) / 2, lo, hi)
        for (stem, t), res in self._results.items():
            if t == tile:
                maps[stem] = _map_data(res)
        try:
            packed = packing.pack(self.packing, maps)
        except packing.PackingError as exc:
            raise BakeInputError(str(exc)) from None
        paths = self._packed_paths(tile)
        stats = {"packing": self.request.packing, "object": self.obj.name,
                 "material": self.material.name, "tolerance": self.request.tolerance,
                 "resolution": list(packed.value.shape[1::-1])}
        payloads = packing.packed_payloads(paths, packed, self.request.bits_of("packed"), stats,
                                           certified=self.request.method != "mc")
        bake_outputs.write_atomic(payloads)
        self._packed[tile] = payloads[paths["stats"]]

    def _discard_packed(self) -> None:
        for figures in self._packed.values():
            for path in figures["files"].values():
                Path(path).unlink(missing_ok=True)
        self._packed.clear()

    def _over_tiles(self, per_tile: dict) -> dict:
        """A map's stats (or the packed map's): its only tile's, or merged over its tiles."""
        if self.tiles == (None,):
            return per_tile[None]
        return bake_outputs.merge_tile_stats(per_tile)

    def _stats(self) -> dict:
        targets = dict(self.maps)
        maps = {}
        for stem, _ in self.maps:
            per_tile = {t: r.stats for (s, t), r in self._results.items() if s == stem}
            if per_tile:
                maps[stem] = {**self._over_tiles(per_tile), "target": targets[stem]}
        for stem, value in self._constants.items():
            maps[stem] = {"constant": value, "target": targets[stem]}
        if NORMAL_STEM in maps and "constant" not in maps[NORMAL_STEM]:
            normal = maps[NORMAL_STEM]
            normal["warnings"] = [*normal.get("warnings", []),
                                  *layered_normal_warnings(self.material)]
        packed = {"packed": self._over_tiles(self._packed)} if self._packed else {}
        common = {"object": self.obj.name, "material": self.material.name,
                  "uv_map": self.request.uv_map, **packed}
        if self.tiles != (None,):
            common["udim_tiles"] = list(self.tiles)
        if self.layout.warnings():
            common["warnings"] = self.layout.warnings()
        if self.request.target != "pbr":
            only = next(iter(maps.values()))
            warnings = [*only.get("warnings", []), *common.pop("warnings", [])]
            return {**only, **common, "warnings": warnings, "maps": maps}
        bounded = [m for m in maps.values() if "constant" not in m]
        errors = [m["certified_max_error"] for m in bounded
                  if m.get("certified_max_error") is not None]
        return {
            "target": "pbr", "method": self.request.method, "tolerance": self.request.tolerance,
            "wall_s": time.perf_counter() - self._started, "maps": maps,
            "resolution": bounded[0]["resolution"] if bounded else [0, 0],
            "certified_max_error": max(errors) if errors else None,
            "pixels_over_tolerance": sum(m.get("pixels_over_tolerance") or 0 for m in bounded),
            **common,
        }


def _light(result):
    """A finished map whose files are written keeps only its stats and paths: its image is
    loaded from the EXR, so the full-size arrays go (a PBR set then needs one map's memory)."""
    if result.files.get("texture"):
        result.value = result.lo = result.hi = result.coverage = result.error = None
        result.leaves = None
    return result


def _map_data(result) -> packing.MapData:
    """A finished map as packing reads it: its texture and bounds EXR read back (the files
    are the certificate)."""
    files = result.files
    tex, bounds = bake_outputs.read_exr(files["texture"]), bake_outputs.read_exr(files["bounds"])
    names = bake_outputs.channel_names(3 if "lo.R" in bounds else 1)
    value = np.stack([tex[c] for c in "RGB"[: len(names)]], axis=-1)
    lo = np.stack([bounds[f"lo.{c}"] for c in names], axis=-1)
    hi = np.stack([bounds[f"hi.{c}"] for c in names], axis=-1)
    return packing.MapData(value, lo, hi, tex["A"])


def _create_image(result, figures: dict, name: str):
    """A map's image: its saved EXR (so the datablock and the file are the same image; all
    tiles of a UDIM map as one tiled image), else the in-memory result's pixels."""
    texture = figures.get("files", {}).get("texture")
    if texture:
        image = load_image(texture)
        if figures.get("colorspace") != "srgb":
            image.colorspace_settings.name = "Non-Color"
        return image
    return create_image(result, name)


def _summary(stats: dict) -> str:
    w, h = stats.get("resolution", (0, 0))
    err = stats.get("certified_max_error")
    err_text = f"certified max error {err:.2e}" if err is not None else "no certified bound"
    over = stats.get("pixels_over_tolerance")
    over_text = f", {over} texels over tolerance" if over else ""
    warn = bake_warnings(stats)
    warn_text = f". Warning: {warn[0]}" + (f" (+{len(warn) - 1} more in stats.json)"
                                           if len(warn) > 1 else "") if warn else ""
    return f"Baked {w}x{h} ({stats.get('method')}) in {stats.get('wall_s', 0):.1f} s: " \
           f"{err_text}{over_text}{warn_text}"


def bake_warnings(stats: dict) -> list[str]:
    """Every warning of a bake's stats, its own and its PBR maps', once each (a one-map
    bake's stats repeat its map's)."""
    maps = stats.get("maps") or {}
    return list(dict.fromkeys([
        *stats.get("warnings", []),
        *(w for m in maps.values() if isinstance(m, dict) for w in m.get("warnings", []))]))


