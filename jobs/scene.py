"""What a bake needs from the scene, checked before any work: the object, its material, and
the memory the bake will take."""

from __future__ import annotations

import os

import bpy

from ..shader_nodes.errors import BakeInputError


def why_not_bakeable(obj) -> str | None:
    """None when `obj` can be baked, else the reason in words a user can act on."""
    if obj is None:
        return "Select a mesh object to bake"
    if obj.type != "MESH":
        return f'"{obj.name}" is a {obj.type.lower()}, not a mesh: select a mesh object'
    if not obj.data.uv_layers:
        return f'Mesh "{obj.name}" has no UV map: unwrap it first (UV > Unwrap)'
    if not any(slot.material for slot in obj.material_slots):
        return f'Object "{obj.name}" has no material: add one with procedural nodes'
    return None


# Peak memory of a bake above Blender's own, per texel, as measured by bench/bench_memory.py
# (2048²..8192², docs/stability.md "Memory"): rasterising holds the float64 sums and
# value, lo, hi (and their outward-widened copies) per channel besides the summed-area
# layers, coverage and masks: measured 110 B/texel for 1 channel, 248 for 3 (2048²-8192²).
BYTES_PER_TEXEL = 48
BYTES_PER_TEXEL_CHANNEL = 72
BYTES_PER_MC_SAMPLE_CHANNEL = 3 * 8  # MC keeps every sample (chunks, joined, NaN-masked)
BYTES_KEPT_PER_TEXEL_CHANNEL = 3 * 8  # a finished map held for its image (no out folder)
MEMORY_SHARE = 0.95  # refuse a bake whose estimate exceeds this share of the free memory
# (the estimate is itself ~6-9 % over the measured peaks, so this leaves ~10 % spare)
AUTO_CAP = 4096  # BakeSettings.auto_cap: the size an "auto" bake may reach
# Peak resident memory of one bake worker process (bake.pool): the interpreter, numpy and
# the core (40 MiB) plus the sampler's chunked region evaluations; measured 271-307 MiB on
# 32²-256² bakes of screen and wood, 362 MiB on wood 128² (docs/data/jobs.json).
WORKER_BYTES = 400 << 20


def memory_estimate(resolution: int | str, channels: int, samples: int = 0,
                    kept_maps: int = 0, workers: int = 0) -> int:
    """Bytes a bake at `resolution` needs at its peak (auto: the cap), above Blender's own.

    `samples` per texel for method mc; `kept_maps` finished maps of a PBR set held in memory
    until the set is done (only without an output folder: otherwise they are on disk);
    `workers` processes refining tiles (bake.pool), each up to WORKER_BYTES.
    """
    n = AUTO_CAP if resolution == "auto" else int(resolution)
    per_texel = (BYTES_PER_TEXEL + channels * (BYTES_PER_TEXEL_CHANNEL
                 + samples * BYTES_PER_MC_SAMPLE_CHANNEL + kept_maps
                 * BYTES_KEPT_PER_TEXEL_CHANNEL))
    return n * n * per_texel + workers * WORKER_BYTES


def workers_that_fit(jobs: int, need: int, have: int) -> int:
    """The most of `jobs` worker processes (at least 1: in this process) that fit beside a
    bake needing `need` bytes in `have` bytes of free memory."""
    if jobs <= 1:
        return jobs
    room = int(MEMORY_SHARE * have) - need
    return max(1, min(jobs, room // WORKER_BYTES))


def available_memory() -> int:
    """Bytes that can be allocated without swapping: Linux's MemAvailable (free memory plus
    reclaimable cache), else the physical memory."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8 << 30


def find_object(name: str) -> bpy.types.Object:
    obj = bpy.data.objects.get(name)
    if obj is None:
        meshes = ", ".join(o.name for o in bpy.data.objects if o.type == "MESH") or "none"
        raise BakeInputError(f'No object named "{name}" (meshes in this file: {meshes})')
    return obj


def bake_material(obj: bpy.types.Object, name: str | None = None) -> bpy.types.Material:
    """The material to bake on `obj`: `name` from its slots, else the active one (or the first
    slot's); BakeInputError saying why `obj` cannot be baked, or naming its slots."""
    reason = why_not_bakeable(obj)
    if reason:
        raise BakeInputError(reason)
    if name is None:
        return obj.active_material or next(s.material for s in obj.material_slots if s.material)
    return slot_material(obj, name)


def slot_material(obj, name: str):
    """The material called `name` in `obj`'s slots; BakeInputError naming the slots' otherwise."""
    slots = [s.material for s in obj.material_slots if s.material]
    found = next((m for m in slots if m.name == name), None)
    if found is None:
        raise BakeInputError(f'Object "{obj.name}" has no material "{name}" in its slots: '
                             "pick one of " + ", ".join(m.name for m in slots))
    return found
