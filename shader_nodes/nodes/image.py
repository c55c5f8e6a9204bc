"""Image Texture (Cycles kernel/svm/image.h, kernel/device/cpu/image.h): an image sampled
with Closest / Linear / Cubic (Smart = Cubic in SVM) interpolation and Repeat / Extend /
Clip / Mirror extension, Flat projection.

Point evaluation reproduces Cycles' CPU interpolator tap for tap. Range evaluation uses
a min/max pyramid of the texels: every interpolation is a convex combination of its
taps (bilinear weights and the uniform cubic B-spline are non-negative and sum to 1),
so a region's value lies within the min/max of all taps its texel footprint can reach,
which the pyramid answers per region with 2 × 2 blocks of the right level.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import UnsupportedOptionError
from ..registry import node, props

MISSING = (1.0, 0.0, 1.0, 1.0)  # Cycles' TEX_IMAGE_MISSING_R/G/B/A
_LINEAR_SPACES = ("Linear Rec.709", "Linear", "Linear CIE-XYZ E", "Scene Linear")
# interpolation: (texel-coordinate shift, first tap, last tap); SVM treats Smart as Cubic
_TAPS = {"Closest": (0.0, 0, 0), "Linear": (0.5, 0, 1),
         "Cubic": (0.5, -1, 2), "Smart": (0.5, -1, 2)}
_PAD = 1e-5  # texel-coordinate slack for Cycles' float32 index maths


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Cycles' color_srgb_to_linear (negatives map to 0)."""
    c = np.asarray(c, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        high = np.power(np.maximum(c + 0.055, 0.0) / 1.055, 2.4)
    return np.where(c < 0.04045, np.where(c < 0.0, 0.0, c / 12.92), high)


@props("ShaderNodeTexImage")
def image_props(bl_node: Any) -> dict[str, Any]:
    """The image's texels as Cycles stores them: (H, W, 4) float32, row 0 at v = 0.

    Byte sRGB images keep their encoded values (Cycles interpolates them and converts to
    linear afterwards: `srgb_after`); float buffers are already scene linear in Blender
    (measured: Cycles applies no conversion to them); Non-Color images stay as they are.
    """
    image = getattr(bl_node, "image", None)
    if image is None:
        return {"image": None}
    width, height = (int(s) for s in image.size)
    channels = int(image.channels)
    if width * height * channels == 0:  # the file could not be loaded: Cycles' magenta
        return {"image": image.name, "pixels": None,
                "missing_file": image.filepath_from_user() or image.name}
    flat = np.empty(width * height * channels, dtype=np.float32)
    image.pixels.foreach_get(flat)
    px = flat.reshape(height, width, channels)
    if channels < 4:
        pad = np.ones((height, width, 4), dtype=np.float32)
        pad[..., :channels] = px
        if channels < 3:
            pad[..., 1:3] = px[..., :1]
        px = pad
    space = image.colorspace_settings.name
    is_data = bool(getattr(image.colorspace_settings, "is_data", False)) or space == "Non-Color"
    srgb_after = not image.is_float and not is_data and space == "sRGB"
    if not (image.is_float or is_data or srgb_after or space in _LINEAR_SPACES):
        raise UnsupportedOptionError(f"byte image colour space {space!r} is not supported")
    premultiply = (not image.is_float and not is_data
                   and getattr(image, "alpha_mode", "STRAIGHT") not in ("CHANNEL_PACKED", "NONE"))
    if premultiply:
        px = _premultiply_bytes(px)
    # Cycles divides by alpha after the lookup only where the Alpha output is used; a
    # straight float image too, though 5.0 does not associate it at load (measured)
    alpha_out = bl_node.outputs.get("Alpha") if hasattr(bl_node, "outputs") else None
    unassociate = bool((premultiply or float_alpha_straight(image))
                       and alpha_out is not None and alpha_out.is_linked)
    return {"image": image.name, "pixels": px, "srgb_after": srgb_after,
            "unassociate": unassociate}


def float_alpha_straight(image: Any) -> bool:
    """A float colour image with straight alpha (Blender 5.1+ associates it at load)."""
    settings = image.colorspace_settings
    is_data = bool(getattr(settings, "is_data", False)) or settings.name == "Non-Color"
    return bool(image.is_float and not is_data
                and getattr(image, "alpha_mode", "STRAIGHT") not in ("CHANNEL_PACKED", "NONE",
                                                                       "PREMUL"))


def associate_float_pixels(px: np.ndarray) -> np.ndarray:
    """A float image's texels with colour x alpha, as Cycles 5.1+ loads them (float32)."""
    out = px.copy()
    out[..., :3] = px[..., :3] * px[..., 3:4]
    return out


def _premultiply_bytes(px: np.ndarray) -> np.ndarray:
    """Cycles' load-time alpha association of byte images, in integer byte arithmetic."""
    b = np.rint(px * 255.0).astype(np.int64)
    b[..., :3] = (b[..., :3] * b[..., 3:4]) // 255
    return (b / 255.0).astype(np.float32)


# --------------------------------------------------------------------------- taps
def _wrap(i: np.ndarray, n: int, extension: str) -> tuple[np.ndarray, np.ndarray]:
    """(index into the image, tap is inside) for integer tap indices, as Cycles wraps them."""
    if extension == "REPEAT":
        return np.mod(i, n), np.ones(i.shape, bool)
    if extension == "EXTEND":
        return np.clip(i, 0, n - 1), np.ones(i.shape, bool)
    if extension == "MIRROR":
        m = np.mod(i, 2 * n)
        return np.where(m >= n, 2 * n - 1 - m, m), np.ones(i.shape, bool)
    if extension == "CLIP":
        inside = (i >= 0) & (i < n)
        return np.clip(i, 0, n - 1), inside
    raise UnsupportedOptionError(f"image extension {extension!r} is not supported")


def _bspline(t: np.ndarray) -> list[np.ndarray]:
    """Cycles' uniform cubic B-spline weights of the four taps."""
    return [(((-1.0 / 6.0) * t + 0.5) * t - 0.5) * t + 1.0 / 6.0,
            ((0.5 * t - 1.0) * t) * t + 2.0 / 3.0,
            ((-0.5 * t + 0.5) * t + 0.5) * t + 1.0 / 6.0,
            (1.0 / 6.0) * t * t * t]


def _axis_taps(x: np.ndarray, n: int, interpolation: str, extension: str):
    """Per tap along one axis: (index, inside, weight) lists."""
    shift, first, last = _TAPS[interpolation]
    s = (x.astype(np.float32) * np.float32(n) - np.float32(shift)).astype(np.float64)
    base = np.floor(s)
    t = s - base
    if interpolation == "Closest":
        weights = [np.ones_like(t)]
    elif interpolation == "Linear":
        weights = [1.0 - t, t]
    else:
        weights = _bspline(t)
    base = base.astype(np.int64)
    taps = []
    for k, w in zip(range(first, last + 1), weights, strict=True):
        idx, inside = _wrap(base + k, n, extension)
        taps.append((idx, inside, w))
    return taps


def sample_points(pixels: np.ndarray, u: np.ndarray, v: np.ndarray, interpolation: str,
                  extension: str) -> np.ndarray:
    """Cycles' 2D image lookup at (u, v): (N, 4) float64."""
    height, width = pixels.shape[:2]
    out = np.zeros((u.shape[0], 4))
    xt = _axis_taps(u, width, interpolation, extension)
    yt = _axis_taps(v, height, interpolation, extension)
    for yi, yin, wy in yt:
        for xi, xin, wx in xt:
            texel = pixels[yi, xi].astype(np.float64)
            out += np.where((xin & yin)[:, None], texel, 0.0) * (wx * wy)[:, None]
    return out


# --------------------------------------------------------------------------- pyramid
class MinMaxPyramid:
    """Per level L, the min and max of every 2^L × 2^L block of texels (edge blocks clipped)."""

    def __init__(self, pixels: np.ndarray):
        lo = hi = pixels.astype(np.float64)
        self.levels = [(lo, hi)]
        while lo.shape[0] > 1 or lo.shape[1] > 1:
            lo, hi = self._reduce(lo, np.minimum), self._reduce(hi, np.maximum)
            self.levels.append((lo, hi))

    @staticmethod
    def _reduce(a: np.ndarray, op) -> np.ndarray:
        if a.shape[0] % 2:
            a = np.concatenate([a, a[-1:]], axis=0)
        if a.shape[1] % 2:
            a = np.concatenate([a, a[:, -1:]], axis=1)
        return op(op(a[0::2, 0::2], a[1::2, 0::2]), op(a[0::2, 1::2], a[1::2, 1::2]))

    def query(self, x0, x1, y0, y1) -> tuple[np.ndarray, np.ndarray]:
        """Per-channel (min, max) over texel rectangles [x0, x1] × [y0, y1] (inclusive)."""
        extent = np.maximum(x1 - x0, y1 - y0) + 1
        level = np.minimum(np.ceil(np.log2(np.maximum(extent, 1))).astype(np.int64),
                           len(self.levels) - 1)
        lo = np.zeros((x0.shape[0], 4))
        hi = np.zeros((x0.shape[0], 4))
        for lv in np.unique(level):
            sel = level == lv
            a, b = self.levels[lv]
            bx = [np.minimum(c[sel] >> lv, a.shape[1] - 1) for c in (x0, x1)]
            by = [np.minimum(c[sel] >> lv, a.shape[0] - 1) for c in (y0, y1)]
            blo = np.minimum(np.minimum(a[by[0], bx[0]], a[by[0], bx[1]]),
                             np.minimum(a[by[1], bx[0]], a[by[1], bx[1]]))
            bhi = np.maximum(np.maximum(b[by[0], bx[0]], b[by[0], bx[1]]),
                             np.maximum(b[by[1], bx[0]], b[by[1], bx[1]]))
            lo[sel], hi[sel] = blo, bhi
        return lo, hi


def _axis_intervals(a: np.ndarray, b: np.ndarray, n: int, extension: str):
    """Texel index intervals reached by taps a..b after wrapping.

    Returns ([(start, end, valid), ...] up to two intervals, reaches_outside) where
    reaches_outside marks Clip taps that read transparent black.
    """
    full = b - a + 1 >= n
    zeros = np.zeros(a.shape, np.int64)
    none = np.zeros(a.shape, bool)
    if extension == "EXTEND":
        return [(np.clip(a, 0, n - 1), np.clip(b, 0, n - 1), ~none)], none
    if extension == "CLIP":
        valid = (b >= 0) & (a <= n - 1)
        return [(np.clip(a, 0, n - 1), np.clip(b, 0, n - 1), valid)], (a < 0) | (b > n - 1)
    if extension == "REPEAT":
        sa, sb = np.mod(a, n), np.mod(b, n)
        split = (sa > sb) & ~full
        first = (np.where(full, 0, sa), np.where(full | split, n - 1, sb), ~none)
        return [first, (zeros, sb, split)], none
    ya = np.mod(a, 2 * n)
    yb = ya + (b - a)
    ends = [np.where(y % (2 * n) >= n, 2 * n - 1 - y % (2 * n), y % (2 * n)) for y in (ya, yb)]
    lo, hi = np.minimum(*ends), np.maximum(*ends)
    hi = np.where((ya <= n - 1) & (yb >= n), n - 1, hi)
    lo = np.where((ya <= 2 * n - 1) & (yb >= 2 * n), 0, lo)
    return [(np.where(full, 0, lo), np.where(full, n - 1, hi), ~none)], none


def _footprint(lo: np.ndarray, hi: np.ndarray, n: int, interpolation: str):
    """Unwrapped tap index range [a, b] reached by coordinates in [lo, hi]."""
    shift, first, last = _TAPS[interpolation]
    with np.errstate(invalid="ignore"):
        s_lo = lo * n - shift - _PAD * (1.0 + np.abs(lo * n))
        s_hi = hi * n - shift + _PAD * (1.0 + np.abs(hi * n))
    finite = np.isfinite(s_lo) & np.isfinite(s_hi) & (s_hi - s_lo < 4.0 * n)
    a = np.where(finite, np.floor(np.where(finite, s_lo, 0.0)), 0).astype(np.int64) + first
    b = np.where(finite, np.floor(np.where(finite, s_hi, 0.0)), 4 * n).astype(np.int64) + last
    return a, b


def sample_bounds(pyramid: MinMaxPyramid, shape, u_lo, u_hi, v_lo, v_hi, interpolation: str,
                  extension: str) -> tuple[np.ndarray, np.ndarray]:
    """Per-channel (lo, hi) of the lookup over each (u, v) box: (N, 4) each."""
    height, width = shape
    xs, x_out = _axis_intervals(*_footprint(u_lo, u_hi, width, interpolation), width, extension)
    ys, y_out = _axis_intervals(*_footprint(v_lo, v_hi, height, interpolation), height, extension)
    lo = np.full((u_lo.shape[0], 4), np.inf)
    hi = np.full((u_lo.shape[0], 4), -np.inf)
    for y0, y1, yv in ys:
        for x0, x1, xv in xs:
            ok = xv & yv
            qlo, qhi = pyramid.query(x0, x1, y0, y1)
            lo = np.where(ok[:, None], np.minimum(lo, qlo), lo)
            hi = np.where(ok[:, None], np.maximum(hi, qhi), hi)
    outside = (x_out | y_out)[:, None]
    lo = np.where(outside, np.minimum(lo, 0.0), lo)
    hi = np.where(outside, np.maximum(hi, 0.0), hi)
    slack = 1e-6 * np.maximum(np.abs(lo), np.abs(hi)) + 1e-7  # float32 weights sum to ~1
    return lo - slack, hi + slack


_PYRAMIDS: dict[tuple[int, bool], tuple[np.ndarray, MinMaxPyramid]] = {}


def _pyramid(pixels: np.ndarray, straight: bool = False) -> MinMaxPyramid:
    """The (cached) pyramid of an image's texels, or of its straight (unassociated) colours."""
    key = (id(pixels), straight)
    cached = _PYRAMIDS.get(key)
    if cached is None or cached[0] is not pixels:
        cached = (pixels, MinMaxPyramid(_straight(pixels) if straight else pixels))
        _PYRAMIDS[key] = cached
    return cached[1]


def _finish(rgba: np.ndarray, srgb_after: bool, unassociate: bool = False) -> np.ndarray:
    """Cycles' post-lookup steps: divide by alpha (when the Alpha output is used), sRGB."""
    rgba = rgba.copy()
    if unassociate:
        a = rgba[:, 3:4]
        divide = (a != 1.0) & (a != 0.0)
        with np.errstate(all="ignore"):
            rgba[:, :3] = np.where(divide, rgba[:, :3] / a, rgba[:, :3])
    if srgb_after:
        rgba[:, :3] = srgb_to_linear(rgba[:, :3])
    return rgba


def _straight(pixels: np.ndarray) -> np.ndarray:
    """Texels divided by their alpha (where it is neither 0 nor 1), for unassociated bounds."""
    a = pixels[..., 3:4].astype(np.float64)
    out = pixels.astype(np.float64)
    with np.errstate(all="ignore"):
        out[..., :3] = np.where((a != 0) & (a != 1), out[..., :3] / a, out[..., :3])
    return out


@node("ShaderNodeTexImage")
def image_texture(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Color, Alpha = the image looked up at the Vector's (x, y)."""
    p = node.props
    if p.get("projection", "FLAT") != "FLAT":
        raise UnsupportedOptionError(f"image projection {p['projection']!r} is not supported "
                                     "(only Flat)")
    u, v = inp["Vector"][0], inp["Vector"][1]
    n = ar.bounds(u)[0].shape[0]
    if p.get("pixels") is None:
        return {"Color": tuple(ar.const(c, n) for c in MISSING[:3]), "Alpha": ar.const(1.0, n)}
    pixels = p["pixels"]
    interpolation, extension = p.get("interpolation", "Linear"), p.get("extension", "REPEAT")
    if interpolation not in _TAPS:
        raise UnsupportedOptionError(f"image interpolation {interpolation!r} is not supported")
    u_lo, u_hi = ar.bounds(u)
    v_lo, v_hi = ar.bounds(v)
    if ar.name == "point":
        rgba = sample_points(pixels, u_lo, v_lo, interpolation, extension)
        rgba = _finish(rgba, p["srgb_after"], p.get("unassociate", False))
        return {"Color": tuple(ar.const(rgba[:, c], n) for c in range(3)),
                "Alpha": ar.const(rgba[:, 3], n)}
    box = (u_lo, u_hi, v_lo, v_hi, interpolation, extension)
    lo, hi = sample_bounds(_pyramid(pixels), pixels.shape[:2], *box)
    if p.get("unassociate", False):
        # an unassociated lookup is a weighted mean of straight texel colours (weights
        # w_i a_i), or the premultiplied lookup where alpha comes out 0 or 1
        slo, shi = sample_bounds(_pyramid(pixels, straight=True), pixels.shape[:2], *box)
        lo[:, :3], hi[:, :3] = np.minimum(lo[:, :3], slo[:, :3]), np.maximum(hi[:, :3], shi[:, :3])
    lo, hi = _finish(lo, p["srgb_after"]), _finish(hi, p["srgb_after"])
    return {"Color": tuple(ar.from_range(lo[:, c], hi[:, c]) for c in range(3)),
            "Alpha": ar.from_range(lo[:, 3], hi[:, 3])}
