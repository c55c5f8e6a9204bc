"""Converter nodes other than Math: Map Range, Clamp, Separate/Combine XYZ and Color,
RGB to BW, Wavelength and Blackbody, as Cycles computes them (kernel/svm/map_range.h,
clamp.h, sepcomb_*.h, convert.h, wavelength.h, blackbody.h, scene/shader_nodes.cpp).

Colour-space constants follow Cycles with Blender's default OCIO config: scene linear
is Linear Rec.709 and XYZ comes from the aces_interchange role, so ``xyz_to_rgb`` is the
config's XYZ(D65) -> Rec.709 matrix (confirmed against a Wavelength bake to 5e-7),
``rgb_to_y`` derived as Cycles derives it (`_cycles_rgb_to_y`), and Cycles treats the
scene space as Rec.709, so the
blackbody fit is used as is (confirmed against a Blackbody bake).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import UnsupportedOptionError
from ..registry import node
from .colorspace import const_like, hsl_to_rgb, hsv_to_rgb, rgb_to_hsl, rgb_to_hsv

# -- Cycles' tables (intern/cycles/kernel/tables.h, kernel/svm/math_util.h) ----------------

BLACKBODY_EDGES = (800.0, 965.0, 1167.0, 1449.0, 1902.0, 3315.0, 6365.0, 12000.0)
"""Temperatures (K) where svm_math_blackbody_color_rec709 switches fitted piece."""
BLACKBODY_BELOW = tuple(float(np.float32(v)) for v in (
    5.413294490189271, -0.20319390035873933, -0.0822535242887164))
BLACKBODY_ABOVE = tuple(float(np.float32(v)) for v in (
    0.8262954810464208, 0.9945080501520986, 1.566307710274283))
BLACKBODY_R = np.array([
    [1.61919106e+03, -2.05010916e-03, 5.02995757e+00],
    [2.48845471e+03, -1.11330907e-03, 3.22621544e+00],
    [3.34143193e+03, -4.86551192e-04, 1.76486769e+00],
    [4.09461742e+03, -1.27446582e-04, 7.25731635e-01],
    [4.67028036e+03, 2.91258199e-05, 1.26703442e-01],
    [4.59509185e+03, 2.87495649e-05, 1.50345020e-01],
    [3.78717450e+03, 9.35907826e-06, 3.99075871e-01]], dtype=np.float32).astype(np.float64)
BLACKBODY_G = np.array([
    [-4.88999748e+02, 6.04330754e-04, -7.55807526e-02],
    [-7.55994277e+02, 3.16730098e-04, 4.78306139e-01],
    [-1.02363977e+03, 1.20223470e-04, 9.36662319e-01],
    [-1.26571316e+03, 4.87340896e-06, 1.27054498e+00],
    [-1.42529332e+03, -4.01150431e-05, 1.43972784e+00],
    [-1.17554822e+03, -2.16378048e-05, 1.30408023e+00],
    [-5.00799571e+02, -4.59832026e-06, 1.09098763e+00]], dtype=np.float32).astype(np.float64)
BLACKBODY_B = np.array([
    [5.96945309e-11, -4.85742887e-08, -9.70622247e-05, -4.07936148e-03],
    [2.40430366e-11, 5.55021075e-08, -1.98503712e-04, 2.89312858e-02],
    [-1.40949732e-11, 1.89878968e-07, -3.56632824e-04, 9.10767778e-02],
    [-3.61460868e-11, 2.84822009e-07, -4.93211319e-04, 1.56723440e-01],
    [-1.97075738e-11, 1.75359352e-07, -2.50542825e-04, -2.22783266e-02],
    [-1.61997957e-13, -1.64216008e-08, 3.86216271e-04, -7.38077418e-01],
    [6.72650283e-13, -2.73078809e-08, 4.24098264e-04, -7.52335691e-01]],
    dtype=np.float32).astype(np.float64)

CIE_COLOR_MATCH = np.array([
    0.0014, 0.0000, 0.0065, 0.0022, 0.0001, 0.0105, 0.0042, 0.0001, 0.0201,
    0.0076, 0.0002, 0.0362, 0.0143, 0.0004, 0.0679, 0.0232, 0.0006, 0.1102,
    0.0435, 0.0012, 0.2074, 0.0776, 0.0022, 0.3713, 0.1344, 0.0040, 0.6456,
    0.2148, 0.0073, 1.0391, 0.2839, 0.0116, 1.3856, 0.3285, 0.0168, 1.6230,
    0.3483, 0.0230, 1.7471, 0.3481, 0.0298, 1.7826, 0.3362, 0.0380, 1.7721,
    0.3187, 0.0480, 1.7441, 0.2908, 0.0600, 1.6692, 0.2511, 0.0739, 1.5281,
    0.1954, 0.0910, 1.2876, 0.1421, 0.1126, 1.0419, 0.0956, 0.1390, 0.8130,
    0.0580, 0.1693, 0.6162, 0.0320, 0.2080, 0.4652, 0.0147, 0.2586, 0.3533,
    0.0049, 0.3230, 0.2720, 0.0024, 0.4073, 0.2123, 0.0093, 0.5030, 0.1582,
    0.0291, 0.6082, 0.1117, 0.0633, 0.7100, 0.0782, 0.1096, 0.7932, 0.0573,
    0.1655, 0.8620, 0.0422, 0.2257, 0.9149, 0.0298, 0.2904, 0.9540, 0.0203,
    0.3597, 0.9803, 0.0134, 0.4334, 0.9950, 0.0087, 0.5121, 1.0000, 0.0057,
    0.5945, 0.9950, 0.0039, 0.6784, 0.9786, 0.0027, 0.7621, 0.9520, 0.0021,
    0.8425, 0.9154, 0.0018, 0.9163, 0.8700, 0.0017, 0.9786, 0.8163, 0.0014,
    1.0263, 0.7570, 0.0011, 1.0567, 0.6949, 0.0010, 1.0622, 0.6310, 0.0008,
    1.0456, 0.5668, 0.0006, 1.0026, 0.5030, 0.0003, 0.9384, 0.4412, 0.0002,
    0.8544, 0.3810, 0.0002, 0.7514, 0.3210, 0.0001, 0.6424, 0.2650, 0.0000,
    0.5419, 0.2170, 0.0000, 0.4479, 0.1750, 0.0000, 0.3608, 0.1382, 0.0000,
    0.2835, 0.1070, 0.0000, 0.2187, 0.0816, 0.0000, 0.1649, 0.0610, 0.0000,
    0.1212, 0.0446, 0.0000, 0.0874, 0.0320, 0.0000, 0.0636, 0.0232, 0.0000,
    0.0468, 0.0170, 0.0000, 0.0329, 0.0119, 0.0000, 0.0227, 0.0082, 0.0000,
    0.0158, 0.0057, 0.0000, 0.0114, 0.0041, 0.0000, 0.0081, 0.0029, 0.0000,
    0.0058, 0.0021, 0.0000, 0.0041, 0.0015, 0.0000, 0.0029, 0.0010, 0.0000,
    0.0020, 0.0007, 0.0000, 0.0014, 0.0005, 0.0000, 0.0010, 0.0004, 0.0000,
    0.0007, 0.0002, 0.0000, 0.0005, 0.0002, 0.0000, 0.0003, 0.0001, 0.0000,
    0.0002, 0.0001, 0.0000, 0.0002, 0.0001, 0.0000, 0.0001, 0.0000, 0.0000,
    0.0001, 0.0000, 0.0000, 0.0001, 0.0000, 0.0000, 0.0000, 0.0000, 0.0000,
], dtype=np.float32).astype(np.float64).reshape(81, 3)
"""CIE 1931 colour matching (x̄, ȳ, z̄) every 5 nm from 380 nm to 780 nm."""

# -- colour-space matrices ---------------------------------------------------------------

XYZ_TO_RGB = np.array([[3.2409699, -1.5373832, -0.4986108],
                       [-0.9692436, 1.8759675, 0.0415551],
                       [0.0556301, -0.2039770, 1.0569715]])
"""Blender's config: CIE XYZ (D65) -> Linear Rec.709 (Cycles' film xyz_to_r/g/b)."""



def _xy_to_xyz(xy: tuple[float, float]) -> np.ndarray:
    return np.array([xy[0] / xy[1], 1.0, (1.0 - xy[0] - xy[1]) / xy[1]])


def _ocio_aces_ap0_to_xyz_d65() -> np.ndarray:
    """OCIO's builtin UTILITY - ACES-AP0_to_CIE-XYZ-D65_BFD in double: the AP0 primaries'
    RGB -> XYZ matrix, Bradford-adapted from the ACES white to D65."""
    white, d65 = (0.32168, 0.33767), (0.3127, 0.3290)
    prim = np.stack([_xy_to_xyz(p) for p in ((0.7347, 0.2653), (0.0, 1.0), (0.0001, -0.077))],
                    axis=1)
    to_xyz = prim * np.linalg.solve(prim, _xy_to_xyz(white))
    bradford = np.array([[0.8951, 0.2664, -0.1614], [-0.7502, 1.7135, 0.0367],
                         [0.0389, -0.0685, 1.0296]])
    scale = (bradford @ _xy_to_xyz(d65)) / (bradford @ _xy_to_xyz(white))
    return np.linalg.inv(bradford) @ np.diag(scale) @ bradford @ to_xyz


CYCLES_AP0_TO_XYZ_D65 = np.array([[0.938280, -0.004451, 0.016628],
                                  [0.337369, 0.729522, -0.066890],
                                  [0.001174, -0.003711, 1.091595]])
"""Cycles' 6-digit copy of that builtin (scene/shader.cpp init_xyz_transforms)."""


def _cycles_rgb_to_y() -> np.ndarray:
    """Cycles' film rgb_to_y (scene/shader.cpp init_xyz_transforms): xyz_to_rgb =
    aces_to_rgb (the config's ACES2065-1 -> scene linear, float32 as OCIO applies it) ×
    inverse(its 6-digit AP0 -> XYZ), and rgb_to_y the Y row of inverse(xyz_to_rgb).

    The 6-digit copy does not quite invert OCIO's matrix, so these weights are not the
    config's inverse(XYZ_TO_RGB)[1] (blue is 6.5e-6 relative higher; they sum to
    1 + 1e-6). Matches Cycles' bake of pure R, G, B to within 2 float32 ulp."""
    aces_to_rgb = (XYZ_TO_RGB @ _ocio_aces_ap0_to_xyz_d65()).astype(np.float32)
    xyz_to_rgb = aces_to_rgb.astype(np.float64) @ np.linalg.inv(CYCLES_AP0_TO_XYZ_D65)
    return np.linalg.inv(xyz_to_rgb)[1].astype(np.float32).astype(np.float64)


RGB_TO_Y = _cycles_rgb_to_y()
"""Cycles' film rgb_to_y: luminance weights of scene-linear RGB (RGB to BW and every
colour -> float conversion)."""

WAVELENGTH_SCALE = 1.0 / 2.52
"""Cycles' empirical wavelength scale (keeps every component <= 1)."""


# -- Map Range ---------------------------------------------------------------------------

def _clamp_range(ar, x, a, b):
    """Clamp node in Range mode: clamp(x, min, max), with min/max swapped if min > max."""
    swapped = ar.gt(a, b)
    return ar.select(swapped, ar.clamp(x, b, a), ar.clamp(x, a, b))


def _stepped(ar, factor, steps):
    """floor(factor (steps + 1)) / steps, 0 where steps <= 0."""
    stepped = ar.safe_divide(ar.floor(factor * (steps + 1.0)), steps)
    return ar.select(ar.gt(steps, const_like(ar, 0.0, factor)), stepped,
                     const_like(ar, 0.0, factor))


def map_range_float(ar, kind: str, value, fmin, fmax, tmin, tmax, steps, clamp: bool):
    """svm_node_map_range (+ the Clamp node MapRangeNode::expand adds when Clamp is on).

    The result is 0 where From Min == From Max; smooth steps reverse for From Min > From Max.
    """
    zero = const_like(ar, 0.0, value)
    if kind in ("LINEAR", "STEPPED"):
        factor = ar.safe_divide(value - fmin, fmax - fmin)
        if kind == "STEPPED":
            factor = _stepped(ar, factor, steps)
    elif kind in ("SMOOTHSTEP", "SMOOTHERSTEP"):
        step = ar.smoothstep if kind == "SMOOTHSTEP" else ar.smootherstep
        reversed_ = ar.gt(fmin, fmax)
        factor = ar.select(reversed_, 1.0 - step(fmax, fmin, value), step(fmin, fmax, value))
    else:
        raise UnsupportedOptionError(f"map range interpolation {kind!r} is not supported")
    result = ar.select(ar.eq(fmax, fmin), zero, tmin + factor * (tmax - tmin))
    if clamp:
        result = _clamp_range(ar, result, tmin, tmax)
    return result


def map_range_vector_component(ar, kind: str, value, fmin, fmax, tmin, tmax, steps, clamp):
    """One component of svm_node_vector_map_range (safe division; clamp only for
    Linear and Stepped; smooth steps on the clamped factor)."""
    factor = ar.safe_divide(value - fmin, fmax - fmin)
    if kind == "STEPPED":
        factor = _stepped(ar, factor, steps)
    elif kind == "SMOOTHSTEP":
        # (3 - 2t) t² of t = clamp(factor, 0, 1): the same as smoothstep(0, 1, t), which
        # the arithmetic bounds as one monotone function rather than a product.
        factor = ar.smoothstep(0.0, 1.0, ar.clamp(factor, 0.0, 1.0))
    elif kind == "SMOOTHERSTEP":
        factor = ar.smootherstep(0.0, 1.0, ar.clamp(factor, 0.0, 1.0))
    elif kind != "LINEAR":
        raise UnsupportedOptionError(f"map range interpolation {kind!r} is not supported")
    result = tmin + factor * (tmax - tmin)
    if clamp and kind in ("LINEAR", "STEPPED"):
        result = _clamp_range(ar, result, tmin, tmax)
    return result


@node("ShaderNodeMapRange")
def map_range_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Result (Float) or Vector (Vector) = To Min + factor (To Max - To Min), where the
    factor of Value between From Min and From Max follows the interpolation type."""
    kind = node.props.get("interpolation_type", "LINEAR")
    clamp = bool(node.props.get("clamp", False))
    if node.props.get("data_type", "FLOAT") == "FLOAT_VECTOR":
        names = ("Vector", "From_Min_FLOAT3", "From_Max_FLOAT3", "To_Min_FLOAT3",
                 "To_Max_FLOAT3", "Steps_FLOAT3")
        parts = [inp[n] for n in names]
        vector = tuple(map_range_vector_component(ar, kind, *comp, clamp)
                       for comp in zip(*parts, strict=True))
        zero = const_like(ar, 0.0, vector[0])
        return {"Vector": vector, "Result": zero}
    names = ("Value", "From Min", "From Max", "To Min", "To Max", "Steps")
    result = map_range_float(ar, kind, *(inp[n] for n in names), clamp)
    zero = const_like(ar, 0.0, result)
    return {"Result": result, "Vector": (zero, zero, zero)}


# -- Clamp, Separate / Combine -------------------------------------------------------------

@node("ShaderNodeClamp")
def clamp_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Result = clamp(Value, Min, Max); Range mode swaps Min and Max when Min > Max."""
    value, lo, hi = inp["Value"], inp["Min"], inp["Max"]
    if node.props.get("clamp_type", "MINMAX") == "RANGE":
        return {"Result": _clamp_range(ar, value, lo, hi)}
    return {"Result": ar.clamp(value, lo, hi)}


@node("ShaderNodeSeparateXYZ")
def separate_xyz_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """X, Y, Z = the vector's components."""
    x, y, z = inp["Vector"]
    return {"X": x, "Y": y, "Z": z}


@node("ShaderNodeCombineXYZ")
def combine_xyz_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Vector = (X, Y, Z)."""
    return {"Vector": (inp["X"], inp["Y"], inp["Z"])}


_SEPARATE = {"RGB": lambda ar, c: tuple(c), "HSV": rgb_to_hsv, "HSL": rgb_to_hsl}
_COMBINE = {"RGB": lambda ar, c: tuple(c), "HSV": hsv_to_rgb, "HSL": hsl_to_rgb}


def _mode(table: dict, mode: str):
    try:
        return table[mode]
    except KeyError:
        raise UnsupportedOptionError(f"colour mode {mode!r} is not supported") from None


@node("ShaderNodeSeparateColor")
def separate_color_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Red, Green, Blue = the colour's channels in the chosen model (RGB, HSV or HSL)."""
    a, b, c = _mode(_SEPARATE, node.props.get("mode", "RGB"))(ar, inp["Color"])
    return {"Red": a, "Green": b, "Blue": c}


@node("ShaderNodeCombineColor")
def combine_color_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Color = the RGB colour of (Red, Green, Blue) read in the chosen model."""
    rgb = (inp["Red"], inp["Green"], inp["Blue"])
    return {"Color": _mode(_COMBINE, node.props.get("mode", "RGB"))(ar, rgb)}


@node("ShaderNodeRGBToBW")
def rgb_to_bw_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Val = linear_rgb_to_gray(Color) = dot(Color, rgb_to_y)."""
    r, g, b = inp["Color"]
    return {"Val": r * float(RGB_TO_Y[0]) + g * float(RGB_TO_Y[1]) + b * float(RGB_TO_Y[2])}


# -- Wavelength ----------------------------------------------------------------------------

def _wavelength_segments() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The wavelength colour (before the clamp at 0) as linear pieces in lambda.

    Returns (edges (K+1,), left values (K, 3), right values (K, 3)): on
    [edges[k], edges[k+1]) the colour runs linearly from left[k] to right[k]. Cycles'
    index is int((lambda - 380) / 5) (truncation), so the first piece starts at 375 nm
    (extrapolating the first table step) and everything outside [375, 780) is 0.
    """
    rgb = CIE_COLOR_MATCH @ XYZ_TO_RGB.T * WAVELENGTH_SCALE  # (81, 3)
    first_left = 2.0 * rgb[0] - rgb[1]
    edges = np.concatenate([[-np.inf, 375.0], 380.0 + 5.0 * np.arange(1, 81), [np.inf]])
    left = np.concatenate([[np.zeros(3), first_left], rgb[1:80], [np.zeros(3)]])
    right = np.concatenate([[np.zeros(3)], rgb[1:81], [np.zeros(3)]])
    return edges, left, right


WAVELENGTH_EDGES, WAVELENGTH_LEFT, WAVELENGTH_RIGHT = _wavelength_segments()


def wavelength_points(lam: np.ndarray) -> np.ndarray:
    """svm_node_wavelength in float32 for points: (N,) nm -> (N, 3) scene-linear RGB."""
    lam32 = np.asarray(lam, dtype=np.float32)
    ii = (lam32 - np.float32(380.0)) * np.float32(0.2)
    with np.errstate(invalid="ignore"):
        i = np.trunc(ii)
    ok = (i >= 0) & (i < 80)
    k = np.where(ok, i, 0).astype(np.int64)
    t = (ii - i.astype(np.float32)).astype(np.float64)[:, None]
    a, b = CIE_COLOR_MATCH[k], CIE_COLOR_MATCH[k + 1]
    xyz = np.where(ok[:, None], (1.0 - t) * a + t * b, 0.0)
    return np.maximum(xyz @ XYZ_TO_RGB.T * WAVELENGTH_SCALE, 0.0)


def piecewise_linear_bound(lo: np.ndarray, hi: np.ndarray, edges: np.ndarray,
                           left: np.ndarray, right: np.ndarray, slope: np.ndarray):
    """Range of f(x) - slope x over x in [lo, hi] for a piecewise-linear f (jumps allowed).

    f is linear on [edges[k], edges[k+1]) from left[k] to right[k]; infinite edges mean
    constant pieces. The extremes of a piecewise-linear function lie at the ends of the
    pieces clipped to [lo, hi], so this is exact. Vectorised over (N regions, K pieces).
    Returns (min, max), each (N,).
    """
    a, b = edges[:-1][None, :], edges[1:][None, :]
    xl = np.maximum(lo[:, None], a)
    xr = np.minimum(hi[:, None], b)
    hit = xl <= xr
    width = np.where(np.isfinite(b - a), b - a, 1.0)
    flat = ~np.isfinite(b - a)
    gain = np.where(flat, 0.0, (right - left)[None, :] / width)
    base_x = np.where(np.isfinite(a), a, 0.0)
    with np.errstate(invalid="ignore"):
        fl = left[None, :] + gain * (xl - base_x) - slope[:, None] * xl
        fr = left[None, :] + gain * (xr - base_x) - slope[:, None] * xr
    fmin = np.where(hit, np.minimum(fl, fr), np.inf).min(axis=1)
    fmax = np.where(hit, np.maximum(fl, fr), -np.inf).max(axis=1)
    return fmin, fmax


def piecewise_linear_eval(x: np.ndarray, edges: np.ndarray, left: np.ndarray,
                          right: np.ndarray) -> np.ndarray:
    """f(x) for the piecewise-linear f of `piecewise_linear_bound` (x finite), (N,)."""
    k = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, left.size - 1)
    a, b = edges[k], edges[k + 1]
    finite = np.isfinite(a) & np.isfinite(b)
    w = np.where(finite, b - a, 1.0)
    t = np.where(finite, (x - np.where(finite, a, 0.0)) / w, 0.0)
    return left[k] + t * (right[k] - left[k])


def piecewise_linear_form(ar, x, edges: np.ndarray, left: np.ndarray, right: np.ndarray):
    """f(x) for a piecewise-linear f as a form correlated with x: the secant slope over
    each region's range plus the exact range of the remainder f(x) - slope x (rigorous
    for any slope). Input ends are widened by 2^-20 relative to cover float32 inputs."""
    lo, hi = ar.bounds(x)
    finite = np.isfinite(lo) & np.isfinite(hi)
    lo = np.maximum(lo - np.abs(lo) * 2.0**-20, -1e30)
    hi = np.minimum(hi + np.abs(hi) * 2.0**-20, 1e30)
    width = hi - lo
    wide = finite & (width > 0)
    safe_w = np.where(wide, width, 1.0)
    secant = (piecewise_linear_eval(hi, edges, left, right)
              - piecewise_linear_eval(lo, edges, left, right)) / safe_w
    slope = np.where(wide, secant, 0.0)
    rmin, rmax = piecewise_linear_bound(lo, hi, edges, left, right, slope)
    scale = float(np.max(np.abs(left)) + np.max(np.abs(right)))
    slack = 1e-6 * scale + 2.0**-21 * (np.abs(rmin) + np.abs(rmax))
    c0 = 0.5 * (rmin + rmax)
    radius = 0.5 * (rmax - rmin) + slack
    return ar.linear(c0, [(slope, x)], radius)


@node("ShaderNodeWavelength")
def wavelength_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Color = max(xyz_to_rgb(CIE colour matching at Wavelength) / 2.52, 0)."""
    lam = inp["Wavelength"]
    if ar.name == "point":
        rgb = wavelength_points(lam)
        return {"Color": tuple(rgb[:, c] for c in range(3))}
    color = tuple(
        ar.max(piecewise_linear_form(ar, lam, WAVELENGTH_EDGES, WAVELENGTH_LEFT[:, c],
                                      WAVELENGTH_RIGHT[:, c]), 0.0)
        for c in range(3))
    return {"Color": color}


# -- Blackbody -----------------------------------------------------------------------------

def _blackbody_piece(ar, t, i: int):
    """Cycles' rec709 fit on piece i: a/t + b t + c for red and green, a cubic for blue."""
    r, g, b = BLACKBODY_R[i], BLACKBODY_G[i], BLACKBODY_B[i]
    inv = 1.0 / t
    return (inv * r[0] + t * r[1] + r[2],
            inv * g[0] + t * g[1] + g[2],
            ((t * b[0] + b[1]) * t + b[2]) * t + b[3])


def blackbody_rec709(ar, t):
    """svm_math_blackbody_color_rec709(t): constant below 800 K and from 12000 K, seven
    fitted pieces between. Each piece is evaluated on t intersected with its own span
    (only there can it be selected), then the pieces a region touches are joined."""
    color = tuple(const_like(ar, v, t) for v in BLACKBODY_ABOVE)
    for i in range(len(BLACKBODY_EDGES) - 2, -1, -1):
        lo, hi = BLACKBODY_EDGES[i], BLACKBODY_EDGES[i + 1]
        piece = _blackbody_piece(ar, ar.intersect(t, lo, hi), i)
        color = tuple(ar.select(ar.lt(t, hi), p, c) for p, c in zip(piece, color, strict=True))
    below = ar.lt(t, BLACKBODY_EDGES[0])
    return tuple(ar.select(below, const_like(ar, v, t), c)
                 for v, c in zip(BLACKBODY_BELOW, color, strict=True))


CYCLES_XYZ_TO_REC709 = np.array([[3.2404542, -1.5371385, -0.4985314],
                                 [-0.9692660, 1.8760108, 0.0415560],
                                 [0.0556434, -0.2040259, 1.0572252]])
"""Cycles' built-in XYZ -> Rec.709 matrix (scene/shader.cpp), not quite the config's."""

KERNEL_REC709_TO_RGB = XYZ_TO_RGB @ np.linalg.inv(CYCLES_XYZ_TO_REC709)
"""rec709_to_rgb as the Blackbody kernel of Blender 5.1 and 5.2 applies it: near-diagonal (R
+1.59e-4, G -2.3e-5, B -2.40e-4; measured on a linked Temperature in 5.1.2: +1.57e-4,
-2.38e-5, -2.40e-4); a constant Temperature is folded at compile time without it."""


@node("ShaderNodeBlackbody")
def blackbody_node(ar, node, inp: dict[str, Any], ctx) -> dict[str, Any]:
    """Color = max(blackbody fit at Temperature, 0); rec709_to_rgb is the identity except
    in the kernels of Blender 5.1 and 5.2 (``kernel_rec709_to_rgb``, set by the translator for a
    linked Temperature): points follow the kernel, bounds join both in case Cycles folded
    the input to a constant."""
    folded = tuple(ar.max(c, 0.0) for c in blackbody_rec709(ar, inp["Temperature"]))
    if node is None or not node.props.get("kernel_rec709_to_rgb"):
        return {"Color": folded}
    m = KERNEL_REC709_TO_RGB
    kernel = tuple(ar.max(folded[0] * float(m[i, 0]) + folded[1] * float(m[i, 1])
                          + folded[2] * float(m[i, 2]), 0.0) for i in range(3))
    if ar.name == "point":
        return {"Color": kernel}
    joined = []
    for k, f in zip(kernel, folded, strict=True):
        (klo, khi), (flo, fhi) = ar.bounds(k), ar.bounds(f)
        joined.append(ar.from_range(np.minimum(klo, flo), np.maximum(khi, fhi)))
    return {"Color": tuple(joined)}
