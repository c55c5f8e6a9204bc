"""Channel packing: baked maps (or constants) into the channels of one image, their bounds
packed alike, so the certificate reaches the file a game engine reads.

A packing is one source per channel (R, G, B[, A]): a baked map's channel, one minus it
(HDRP's smoothness), or a number. The presets are the layouts engines read: glTF 2.0's
occlusionRoughnessMetallic texture, Unreal's ORM (the same layout) and Unity HDRP's mask
map. Occlusion is 1 unless a map named "occlusion" was baked; HDRP's detail mask is 1
(detail everywhere, as Unity's default white texture).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import outputs, pngio
from .outputs import json_safe

CHANNELS = "RGBA"
PRESETS = {
    "gltf": "R=occlusion,G=roughness,B=metallic",
    "unreal": "R=occlusion,G=roughness,B=metallic",
    "hdrp": "R=metallic,G=occlusion,B=detail_mask,A=1-roughness",
}
# maps a preset may name that a bake never makes: their value when no such map exists
DEFAULTS = {"occlusion": 1.0, "detail_mask": 1.0}
BITS = ("8", "16", "half", "float")
_CHANNEL_SUFFIX = {".r": 0, ".g": 1, ".b": 2, ".x": 0, ".y": 1, ".z": 2}


class PackingError(ValueError):
    """A packing that cannot be made: the message names the channel, map or file."""


@dataclass(frozen=True)
class Source:
    """What one packed channel holds: channel `channel` of map `name` (1 - it when
    `invert`), or the number `constant`."""

    name: str | None = None
    channel: int | None = None
    invert: bool = False
    constant: float | None = None

    def describe(self) -> str:
        if self.constant is not None:
            return f"{self.constant:g}"
        suffix = "" if self.channel is None else "." + "rgb"[self.channel]
        return f"{'1-' if self.invert else ''}{self.name}{suffix}"


@dataclass
class MapData:
    """A baked map as packing reads it: (H, W, C) value, lo, hi and (H, W) coverage; a
    constant map (a PBR input the bake recorded as one value) has (C,) arrays and no
    coverage."""

    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    coverage: np.ndarray | None = None


@dataclass
class Packed:
    """Packed (H, W, K) value and bounds, (H, W) coverage, the sources in channel order."""

    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    coverage: np.ndarray
    sources: list[Source]


def parse_packing(text: str) -> list[Source]:
    """A preset name or "R=MAP,G=MAP,B=MAP[,A=MAP]" (MAP: a map's name, NAME.r/.g/.b for
    one channel of a colour map, 1-NAME, or a number) as one Source per channel."""
    spec = PRESETS.get(text.strip().lower(), text)
    parts = [p.strip() for p in spec.split(",") if p.strip()]
    pairs = [p.split("=", 1) for p in parts]
    if any(len(p) != 2 for p in pairs):
        raise PackingError(f"--pack {text!r}: give a preset ({', '.join(PRESETS)}) or "
                           "R=MAP,G=MAP,B=MAP[,A=MAP] with MAP a baked map's name or a number")
    keys = [k.strip().upper() for k, _ in pairs]
    if keys not in (list("RGB"), list("RGBA")):
        raise PackingError(f"--pack {text!r}: name the channels R, G, B (and A) in that "
                           f"order, each once (got {', '.join(keys)})")
    return [_source(v.strip(), k) for k, (_, v) in zip(keys, pairs, strict=True)]


def _source(text: str, channel: str) -> Source:
    try:
        return Source(constant=float(text))
    except ValueError:
        pass
    invert = text.startswith("1-")
    name = text[2:].strip() if invert else text
    index = None
    for suffix, i in _CHANNEL_SUFFIX.items():
        if name.lower().endswith(suffix):
            name, index = name[: -len(suffix)], i
            break
    if not re.fullmatch(r"[\w@.-]+", name):
        raise PackingError(f"--pack {channel}={text!r}: not a map name or a number")
    return Source(name=name, channel=index, invert=invert)


def pack(sources: list[Source], maps: dict[str, MapData]) -> Packed:
    """Each channel from its source; bounds alike (1 - x swaps and flips them). Every
    baked map must have one size; constants fill the channel."""
    baked = {s.name: maps[s.name] for s in sources if s.name in maps
             and maps[s.name].coverage is not None}
    if not baked:
        raise PackingError(f"--pack {_text(sources)}: no channel comes from a baked map "
                           "(every source is a number or a constant input): nothing to pack")
    sizes = {name: m.value.shape[:2] for name, m in baked.items()}
    if len(set(sizes.values())) > 1:
        listed = ", ".join(f"{n} {w}×{h}" for n, (h, w) in sizes.items())
        raise PackingError(f"--pack: the packed maps differ in size ({listed}); bake them at "
                           "one size (--resolution N instead of auto)")
    shape = next(iter(sizes.values()))
    coverage = np.min(np.stack([m.coverage for m in baked.values()]), axis=0)
    value = np.empty(shape + (len(sources),), np.float32)
    lo, hi = np.empty_like(value), np.empty_like(value)
    for k, s in enumerate(sources):
        value[..., k], lo[..., k], hi[..., k] = _channel(s, maps, shape)
    return Packed(value, lo, hi, coverage.astype(np.float32), list(sources))


def _channel(s: Source, maps: dict[str, MapData], shape: tuple) -> tuple:
    """(value, lo, hi) of one packed channel, each (H, W) float32 (lo/hi rounded out)."""
    if s.constant is not None:
        c = np.full(shape, s.constant, np.float32)
        return c, c, c
    m = maps.get(s.name)
    if m is None:
        if s.name in DEFAULTS:
            c = np.full(shape, DEFAULTS[s.name], np.float32)
            return c, c, c
        names = ", ".join(sorted(maps)) or "none"
        raise PackingError(f"--pack: no map named {s.name!r} was baked (maps: {names}); "
                           "name one of them or give a number")
    channels = m.value.shape[-1]
    if s.channel is None and channels != 1:
        raise PackingError(f"--pack: {s.name!r} has {channels} channels; pick one as "
                           f"{s.name}.r, {s.name}.g or {s.name}.b")
    i = 0 if s.channel is None else s.channel
    if i >= channels:
        raise PackingError(f"--pack: {s.describe()}: {s.name!r} has {channels} channel(s)")
    v, a, b = (np.broadcast_to(x[..., i], shape).astype(np.float64) for x in (m.value, m.lo,
                                                                           m.hi))
    if s.invert:
        v, a, b = 1.0 - v, 1.0 - b, 1.0 - a
    return (v.astype(np.float32), outputs.outward_float32(a, -np.inf),
            outputs.outward_float32(b, np.inf))


def _text(sources: list[Source]) -> str:
    return ",".join(f"{c}={s.describe()}" for c, s in zip(CHANNELS, sources, strict=False))


# stored values and their certificate -----------------------------------------------------
def stored(value: np.ndarray, bits: str) -> np.ndarray:
    """What a file of `bits` holds: uint8/uint16 PNG levels, or half/float EXR values."""
    if bits in ("8", "16"):
        return pngio.quantize(value, int(bits))
    return value.astype(np.float16 if bits == "half" else np.float32)


def channel_errors(packed: Packed, levels: np.ndarray) -> np.ndarray:
    """(H, W, K) certified error of each channel's stored value (`stored`'s levels): its
    distance to the farther bound end (NaN off faces)."""
    s = levels.astype(np.float64)
    if levels.dtype.kind == "u":
        s /= np.iinfo(levels.dtype).max
    with np.errstate(invalid="ignore"):
        err = np.maximum(s - packed.lo, packed.hi - s)
    err[packed.coverage <= 0.0] = np.nan
    return err


def packed_payloads(paths: dict[str, Path], packed: Packed, bits: str, stats: dict,
                    certified: bool = True) -> dict:
    """The files of a packed map: the image (PNG for 8/16 bits, EXR for half/float), the
    bounds EXR (lo.* / hi.* per channel), the per-channel error EXR and the stats. From an
    mc bake (`certified` False) the bounds are sample ranges: the figure is a spread."""
    names = CHANNELS[: packed.value.shape[-1]]
    levels = stored(packed.value, bits)
    err = channel_errors(packed, levels)
    if bits in ("8", "16"):
        image = pngio.encode_png(levels, srgb=False)
    else:
        image = {c: levels[..., k] for k, c in enumerate(names)}
    bounds = {f"lo.{c}": packed.lo[..., k] for k, c in enumerate(names)}
    bounds.update({f"hi.{c}": packed.hi[..., k] for k, c in enumerate(names)})
    errors = {c: err[..., k].astype(np.float32) for k, c in enumerate(names)}
    covered = packed.coverage > 0.0
    channels = {}
    for k, (c, s) in enumerate(zip(names, packed.sources, strict=True)):
        e = err[..., k][covered]
        key = "certified_max_error" if certified else "max_spread"
        channels[c] = {"source": s.describe(), key: float(e.max()) if e.size else None}
    stats = {**stats, "bits": bits, "certified": certified, "channels": channels,
             "files": {k: str(p) for k, p in paths.items()}}
    return {paths["image"]: image, paths["bounds"]: bounds, paths["errors"]: errors,
            paths["stats"]: json_safe(stats)}


def packed_paths(out_dir: str | Path, name: str, bits: str) -> dict[str, Path]:
    base = Path(out_dir).expanduser().resolve()
    ext = ".png" if bits in ("8", "16") else ".exr"
    return {"image": base / f"{name}{ext}", "bounds": base / f"{name}.bounds.exr",
            "errors": base / f"{name}.error.exr", "stats": base / f"{name}.stats.json"}
