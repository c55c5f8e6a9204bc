"""The error plot: per-texel certified error, colour-mapped, with a legend.

Errors are shown relative to the tolerance on a log scale from 1e-3 to 1 of the
tolerance (viridis-like ramp); texels over the tolerance are red, texels with no
face dark grey. A 3x5 bitmap font draws the legend numbers. Images are RGB
floats in [0, 1] (sRGB-encoded already), row 0 at the bottom.
"""

from __future__ import annotations

import numpy as np

from .pngio import ROWS_PER_BLOCK

_FONT = {  # 3x5 glyphs, rows top to bottom
    "0": ["###", "#.#", "#.#", "#.#", "###"], "1": [".#.", "##.", ".#.", ".#.", "###"],
    "2": ["###", "..#", "###", "#..", "###"], "3": ["###", "..#", ".##", "..#", "###"],
    "4": ["#.#", "#.#", "###", "..#", "..#"], "5": ["###", "#..", "###", "..#", "###"],
    "6": ["###", "#..", "###", "#.#", "###"], "7": ["###", "..#", ".#.", ".#.", ".#."],
    "8": ["###", "#.#", "###", "#.#", "###"], "9": ["###", "#.#", "###", "..#", "###"],
    ".": ["...", "...", "...", "...", ".#."], "-": ["...", "...", "###", "...", "..."],
    "+": ["...", ".#.", "###", ".#.", "..."], ">": ["#..", ".#.", "..#", ".#.", "#.."],
    "/": ["..#", "..#", ".#.", "#..", "#.."], " ": ["...", "...", "...", "...", "..."],
    "A": [".#.", "#.#", "###", "#.#", "#.#"], "C": ["###", "#..", "#..", "#..", "###"],
    "D": ["##.", "#.#", "#.#", "#.#", "##."], "E": ["###", "#..", "##.", "#..", "###"],
    "F": ["###", "#..", "##.", "#..", "#.."], "I": ["###", ".#.", ".#.", ".#.", "###"],
    "L": ["#..", "#..", "#..", "#..", "###"], "M": ["#.#", "###", "###", "#.#", "#.#"],
    "N": ["##.", "#.#", "#.#", "#.#", "#.#"], "O": ["###", "#.#", "#.#", "#.#", "###"],
    "P": ["###", "#.#", "###", "#..", "#.."], "R": ["##.", "#.#", "##.", "#.#", "#.#"],
    "S": ["###", "#..", "###", "..#", "###"], "T": ["###", ".#.", ".#.", ".#.", ".#."],
    "X": ["#.#", "#.#", ".#.", "#.#", "#.#"],
}
_RAMP = np.array([[0.267, 0.005, 0.329], [0.229, 0.322, 0.546], [0.128, 0.567, 0.551],
                  [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]])
OVER = np.array([0.90, 0.10, 0.10])
NO_FACE = np.array([0.15, 0.15, 0.15])
DECADES = 3  # the ramp spans tolerance * 10^-DECADES .. tolerance
BACKGROUND = 1.0


def ramp(t: np.ndarray) -> np.ndarray:
    """t in [0, 1] -> (..., 3) colours along the viridis-like ramp."""
    x = np.clip(t, 0.0, 1.0) * (len(_RAMP) - 1)
    i = np.minimum(x.astype(int), len(_RAMP) - 2)
    f = (x - i)[..., None]
    return _RAMP[i] * (1 - f) + _RAMP[i + 1] * f


def colour_errors(error: np.ndarray, tolerance: float,
                  out: np.ndarray | None = None) -> np.ndarray:
    """(H, W) errors (NaN = no face) -> (H, W, 3) float32 colours (into ``out`` if given),
    a block of rows at a time (an 8192² plot needs no float64 full-size temporaries)."""
    out = np.empty(error.shape + (3,), np.float32) if out is None else out
    for r0 in range(0, error.shape[0], ROWS_PER_BLOCK):  # a loop over row blocks
        out[r0:r0 + ROWS_PER_BLOCK] = _colour_block(error[r0:r0 + ROWS_PER_BLOCK], tolerance)
    return out


def _colour_block(error: np.ndarray, tolerance: float) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.log10(np.maximum(error, 1e-300) / tolerance) / DECADES + 1.0
    out = ramp(np.nan_to_num(t, nan=0.0))
    out[error > tolerance] = OVER
    out[np.isnan(error)] = NO_FACE
    return out


def text_mask(text: str, scale: int = 2) -> np.ndarray:
    """(5s, 4s*len - s) bool mask of the text, top row first; unknown chars blank."""
    cols = []
    for ch in text.upper():
        glyph = np.array([[c == "#" for c in row] for row in _FONT.get(ch, _FONT[" "])])
        cols += [glyph, np.zeros((5, 1), dtype=bool)]
    mask = np.concatenate(cols[:-1], axis=1) if cols else np.zeros((5, 0), bool)
    return np.kron(mask, np.ones((scale, scale), dtype=bool))


def _stamp(img: np.ndarray, mask: np.ndarray, top: int, left: int, colour) -> None:
    """Draw a top-first mask into a top-first image, clipped to the image."""
    h = min(mask.shape[0], img.shape[0] - top)
    w = min(mask.shape[1], img.shape[1] - left)
    if h > 0 and w > 0:
        region = img[top:top + h, left:left + w]
        region[mask[:h, :w]] = colour


def _fmt(x: float) -> str:
    return f"{x:.1E}".replace("E-0", "E-").replace("E+0", "E")


def legend(width: int, tolerance: float, title: str, scale: int = 2) -> np.ndarray:
    """(h, width, 3) legend strip, top row first: title, colour bar, ticks, swatches."""
    line = 7 * scale
    img = np.full((6 * line, width, 3), BACKGROUND)
    _stamp(img, text_mask(title, scale), scale, scale, (0, 0, 0))
    bar_w = max(width - 2 * scale - 16 * scale, 8)
    img[line + scale:2 * line, scale:scale + bar_w] = ramp(np.linspace(0, 1, bar_w))[None]
    for k in range(DECADES + 1):  # tick labels along the bar
        x = scale + int(round(k / DECADES * (bar_w - 1)))
        img[2 * line:2 * line + scale, x] = 0.0
        label = text_mask(_fmt(tolerance * 10.0 ** (k - DECADES)), scale)
        left = min(max(x - label.shape[1] // 2, 0), max(width - label.shape[1], 0))
        _stamp(img, label, 2 * line + 2 * scale, left, (0, 0, 0))
    _swatch(img, 4 * line, scale, OVER, "> TOL", scale)
    _swatch(img, 5 * line, scale, NO_FACE, "NO FACE", scale)
    return img


def _swatch(img, top: int, left: int, colour, text: str, scale: int) -> None:
    img[top:top + 5 * scale, left:left + 5 * scale] = colour
    _stamp(img, text_mask(text, scale), top, left + 7 * scale, (0, 0, 0))


def error_plot(error: np.ndarray, tolerance: float, certified: bool = True,
               min_size: int = 256) -> np.ndarray:
    """(H', W', 3) float32 error image with legend, row 0 at the bottom (like textures).

    Small textures are upscaled by an integer factor (nearest) to ``min_size``; the
    legend strip sits below the body (rows 0..strip-1, bottom first).
    """
    h, w = error.shape
    k = max(1, -(-min_size // max(min(h, w), 1)))
    if k > 1:  # only small textures are upscaled
        error = np.repeat(np.repeat(error, k, axis=0), k, axis=1)
    title = "CERTIFIED ERROR" if certified else "MC SPREAD - NOT CERTIFIED"
    strip = legend(w * k, tolerance, title, scale=2 if w * k < 1024 else 4)
    out = np.empty((strip.shape[0] + h * k, w * k, 3), np.float32)
    out[:strip.shape[0]] = strip[::-1]
    colour_errors(error, tolerance, out[strip.shape[0]:])
    return out
