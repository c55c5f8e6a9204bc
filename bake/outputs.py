"""Output files of a bake, written atomically.

For a bake named NAME in OUT_DIR:

* texture (NAME.exr): float32 R, G, B (value, margin filled), A = coverage;
* png (NAME.png): 8- or 16-bit RGB (a 1-channel map as grey RGB); sRGB-encoded
  for colour maps, linear for data maps;
* bounds (NAME.bounds.exr): float32 lo.R lo.G lo.B hi.R hi.G hi.B (lo.Y, hi.Y
  for 1 channel), rounded outward to float32, NaN off faces;
* error_plot (NAME.error.png): per-texel certified error with a legend;
* preview (NAME.preview.png): the PNG texture downsampled to <= 256 px;
* stats (NAME.stats.json): see docs/baking.md.

The bounds live in a sibling file because Blender reads an EXR with extra
channel names (lo.R ...) as a multilayer image, and the texture must load as a
plain image. Every file is written to a temporary name in the same folder and
renamed when all are complete, so no half-written file ever has a final name.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
from pathlib import Path

import numpy as np

from ..shader_nodes.udim import tokenized
from . import pngio
from .pngio import ROWS_PER_BLOCK

SUFFIXES = {
    "texture": ".exr",
    "png": ".png",
    "bounds": ".bounds.exr",
    "error_plot": ".error.png",
    "preview": ".preview.png",
    "stats": ".stats.json",
}
PREVIEW_SIZE = 256


def output_paths(out_dir: str | os.PathLike, name: str) -> dict[str, Path]:
    """Absolute final paths of every output, by key."""
    base = Path(out_dir).expanduser().resolve()
    return {key: base / f"{name}{suffix}" for key, suffix in SUFFIXES.items()}


def refuse_existing(paths: dict[str, Path], overwrite: bool) -> None:
    """Raise FileExistsError naming the first output that exists (unless overwrite)."""
    if overwrite:
        return
    for path in paths.values():
        if path.exists():
            raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")


def _temp_path(path: Path) -> Path:
    """A hidden temporary name in the same folder, keeping the extension."""
    return path.with_name(f".{path.stem}.tmp{os.getpid()}{path.suffix}")


# EXR ------------------------------------------------------------------------------
def outward_float32(x: np.ndarray, toward: float) -> np.ndarray:
    """A float32 copy of ``x`` rounded toward ``toward`` (-inf: down, +inf: up), NaN kept.

    Rounds in place, a block of rows at a time, so the only full-size array is the result.
    """
    out = np.empty(x.shape, np.float32)
    step = np.float32(toward)
    for r0 in range(0, x.shape[0], ROWS_PER_BLOCK):  # a loop over row blocks
        src, dst = x[r0:r0 + ROWS_PER_BLOCK], out[r0:r0 + ROWS_PER_BLOCK]
        dst[...] = src
        with np.errstate(invalid="ignore"):
            wrong = dst > src if toward < 0 else dst < src
        dst[wrong] = np.nextafter(dst[wrong], step)
    return out


def channel_names(channels: int) -> list[str]:
    return ["R", "G", "B"] if channels == 3 else ["Y"] if channels == 1 else \
        [f"C{i}" for i in range(channels)]


def write_exr(path: Path, planes: dict[str, np.ndarray]) -> None:
    """Write (H, W) planes (row 0 = bottom) as a ZIP-compressed scanline EXR: float16
    planes as half, the rest as float32."""
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    data = {k: np.ascontiguousarray(v[::-1], dtype=np.float16 if v.dtype == np.float16
                                    else np.float32) for k, v in planes.items()}
    OpenEXR.File(header, data).write(str(path))


def read_exr(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Channel name -> (H, W) float32 array, row 0 = bottom (inverse of write_exr)."""
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        return {k: np.array(c.pixels[::-1]) for k, c in f.channels().items()}


def texture_planes(value: np.ndarray, coverage: np.ndarray,
                   half: bool = False) -> dict[str, np.ndarray]:
    """R, G, B (a 1-channel map is repeated as grey) and A = coverage; float16 planes
    (a half EXR) when `half`."""
    rgb = value if value.shape[2] == 3 else np.repeat(value[..., :1], 3, axis=2)
    planes = {c: rgb[..., i] for i, c in enumerate("RGB")}
    planes["A"] = coverage
    if half:
        planes = {c: p.astype(np.float16) for c, p in planes.items()}
    return planes


def bound_planes(lo: np.ndarray, hi: np.ndarray) -> dict[str, np.ndarray]:
    """lo.* and hi.* float32 planes, rounded outward; each is a bottom-first view of a
    top-first contiguous array, so write_exr passes it to OpenEXR without another copy."""
    names = channel_names(lo.shape[2])
    planes = {f"lo.{n}": outward_float32(lo[::-1, :, i], -np.inf)[::-1]
              for i, n in enumerate(names)}
    planes.update({f"hi.{n}": outward_float32(hi[::-1, :, i], np.inf)[::-1]
                   for i, n in enumerate(names)})
    return planes


# PNG ------------------------------------------------------------------------------
def png_bytes(value: np.ndarray, srgb: bool, bits: int = 8) -> bytes:
    """PNG of (H, W, C) linear values: sRGB-encoded when ``srgb`` (colour maps).

    Encoded and quantised a block of rows at a time (the same values as whole-array
    encoding), so the only full-size array is the uint8/uint16 image.
    """
    q = np.empty(value.shape, np.uint8 if bits == 8 else np.uint16)
    for r0 in range(0, value.shape[0], ROWS_PER_BLOCK):  # a loop over row blocks
        v = value[r0:r0 + ROWS_PER_BLOCK]
        q[r0:r0 + ROWS_PER_BLOCK] = pngio.quantize(pngio.srgb_encode(v) if srgb else v, bits)
    return pngio.encode_png(q, srgb=srgb)


def preview(value: np.ndarray, size: int = PREVIEW_SIZE) -> np.ndarray:
    """Box-downsampled copy with its larger side <= size (integer factor)."""
    h, w = value.shape[:2]
    k = max(1, -(-max(h, w) // size))
    hh, ww = h // k * k, w // k * k
    v = value[:hh, :ww]
    return v.reshape(hh // k, k, ww // k, k, -1).mean(axis=(1, 3))


# writing ----------------------------------------------------------------------------
NO_SPACE = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is exceeded",
            errno.EFBIG: "a file-size limit (ulimit -f, or the filesystem's largest file) "
                         "was reached"}


class OutputSpaceError(OSError):
    """The output folder ran out of room (full disk, quota, file-size limit) while writing;
    nothing was written. The message names the folder, the room needed and what to do."""


def _serialise(payload):
    """JSON-able payloads become their text (written as is, and counted for the room)."""
    if isinstance(payload, bytes | str):
        return payload
    if isinstance(payload, dict) and all(isinstance(v, np.ndarray) for v in payload.values()):
        return payload
    return json.dumps(payload, indent=2, sort_keys=True, allow_nan=False)


def payload_bytes(payload) -> int:
    """Bytes a payload takes at most on disk (an EXR counted uncompressed)."""
    if isinstance(payload, bytes):
        return len(payload)
    if isinstance(payload, str):
        return len(payload.encode())
    return sum(4 * v.size for v in payload.values()) + 4096  # float32 + header


def _write_one(path: Path, payload) -> None:
    if isinstance(payload, bytes):
        path.write_bytes(payload)
    elif isinstance(payload, str):
        path.write_text(payload)
    else:
        write_exr(path, payload)


def write_atomic(payloads: dict[Path, object]) -> None:
    """Write every payload to a temporary name, then rename all; clean up on failure.

    A payload is bytes (written as is), a dict of (H, W) arrays (an EXR) or a
    JSON-able object. A full disk, quota or file-size limit raises OutputSpaceError
    with everything removed again, including a folder this call created.
    """
    payloads = {path: _serialise(p) for path, p in payloads.items()}
    temps: dict[Path, Path] = {}
    made: list[Path] = []
    try:
        for path, payload in payloads.items():
            made += _make_folder(path.parent)
            temps[path] = _temp_path(path)
            _write_one(temps[path], payload)
        for path, temp in temps.items():
            os.replace(temp, path)
        made = []  # complete: the folders stay
    except (OSError, RuntimeError) as exc:  # OpenEXR raises RuntimeError("... No space ...")
        if _no_space(exc) is None:
            raise
        _clean_up(temps, made)  # first, so the free space reported is the real one
        folder = next(iter(payloads)).parent
        raise no_space_error(exc, folder, sum(map(payload_bytes, payloads.values()))) \
            from None
    finally:
        _clean_up(temps, made)


def _clean_up(temps: dict[Path, Path], made: list[Path]) -> None:
    """Remove temporary files, then the folders a failed write created (if still empty)."""
    for temp in temps.values():
        with contextlib.suppress(FileNotFoundError):
            temp.unlink()
    for folder in reversed(made):
        with contextlib.suppress(OSError):
            folder.rmdir()


def _make_folder(folder: Path) -> list[Path]:
    """Create ``folder`` and missing parents; the ones created, outermost first."""
    missing = [p for p in (folder, *folder.parents) if not p.exists()][::-1]
    folder.mkdir(parents=True, exist_ok=True)
    return missing


def _no_space(exc: BaseException) -> str | None:
    """Why ``exc`` means no room to write (None: some other error). OpenEXR reports a
    failed write as a RuntimeError with the system's message, so its text is checked too."""
    reason = NO_SPACE.get(getattr(exc, "errno", None))
    if reason is None and ("No space left" in str(exc) or "File too large" in str(exc)):
        reason = NO_SPACE[errno.ENOSPC if "No space" in str(exc) else errno.EFBIG]
    return reason


def no_space_error(exc: BaseException, folder: Path, need: int) -> OutputSpaceError:
    """The one message for a write that ran out of room in ``folder``."""
    probe = next((p for p in (folder, *folder.parents) if p.exists()), folder)
    try:
        free = _human(shutil.disk_usage(probe).free)
    except OSError:
        free = "unknown"
    err = OutputSpaceError(
        f"Cannot write the bake to {folder}: {_no_space(exc)} (the files need up to "
        f"{_human(need)}, {free} free). Free some space or choose another output "
        "folder; nothing was written.")
    err.errno = getattr(exc, "errno", None) or errno.ENOSPC
    return err


def _human(n: float) -> str:
    """A byte count as KiB below 1 MiB, else MiB (the message's units)."""
    return f"{n / 2**10:.0f} KiB" if n < 2**20 else f"{n / 2**20:.1f} MiB"


def json_safe(x):
    """Replace non-finite floats by None, numpy scalars by Python ones (recursively)."""
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [json_safe(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def merge_tile_stats(per_tile: dict[int, dict]) -> dict:
    """One map's stats over its UDIM tiles: the worst certified error and the summed texels
    over the tolerance of all tiles, the largest tile size, every tile's warnings once,
    the files as NAME.<UDIM>.EXT patterns, and each tile's own stats under "udim"."""
    first_tile, first = next(iter(per_tile.items()))
    tiles = list(per_tile.values())
    errors = [t["certified_max_error"] for t in tiles if t.get("certified_max_error") is not None]
    over = [t["pixels_over_tolerance"] for t in tiles if t.get("pixels_over_tolerance") is not None]
    merged = {**first, "udim": {str(n): t for n, t in per_tile.items()},
              "tiles": [int(n) for n in per_tile],
              "files": {k: tokenized(p, first_tile) for k, p in first.get("files", {}).items()},
              "resolution": [max(t["resolution"][0] for t in tiles),
                             max(t["resolution"][1] for t in tiles)],
              "wall_s": sum(t.get("wall_s", 0.0) for t in tiles),
              "warnings": list(dict.fromkeys(w for t in tiles for w in t.get("warnings", [])))}
    for key, values, combine in (("certified_max_error", errors, max),
                                 ("pixels_over_tolerance", over, sum)):
        if key in first:
            merged[key] = combine(values) if values else None
    if "channels" in first:  # a packed map: the worst of each channel over the tiles
        merged["channels"] = {c: _worst_channel([t["channels"][c] for t in tiles])
                              for c in first["channels"]}
    return merged


def _worst_channel(figures: list[dict]) -> dict:
    out = dict(figures[0])
    for key in ("certified_max_error", "max_spread"):
        values = [f[key] for f in figures if f.get(key) is not None]
        if key in out:
            out[key] = max(values) if values else None
    return out
