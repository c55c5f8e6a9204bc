"""The Principled BSDF's specular-layer albedo, as Cycles estimates it for layering.

Cycles attenuates the diffuse base by `1 − max_c albedo_c`, the albedo read from a 16³
table (`ggx_gen_schlick_ior_s`) that is recomputed here by quadrature
(principled_ior_s.npy); `lookup` is its trilinear read in any arithmetic. The table and
the enclosure: docs/lightfield.md, "Principled specular-layer albedo".
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from . import lut
from .ggx_energy import disk_to_visible_normals

SIZE = 16
TABLE_FILE = Path(__file__).with_name("principled_ior_s.npy")


def _fresnel_real(c: np.ndarray, eta: float) -> np.ndarray:
    c = np.abs(c)
    g2 = eta * eta - 1.0 + c * c
    g = np.sqrt(np.maximum(g2, 0.0))
    a = (g - c) / (g + c)
    b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return np.where(g2 > 0, 0.5 * a * a * (1.0 + b * b), 1.0)


def _ior_from_f0(f0: float) -> float:
    r = np.sqrt(f0)
    return float((1.0 + r) / (1.0 - r))


def node_value(rough: float, mu: float, eta: float, n: int = 128) -> float:
    """S at one (roughness, cos, η): midpoint quadrature of the VNDF (Heitz 2018)."""
    alpha = rough * rough
    u1, u2 = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    r, phi = np.sqrt(u1.ravel()), 2.0 * np.pi * u2.ravel()
    h, wi = disk_to_visible_normals(alpha, mu, r * np.cos(phi), r * np.sin(phi))
    cos_hi = h @ wi
    wo_z = 2.0 * cos_hi * h[:, 2] - wi[2]
    f0 = ((eta - 1.0) / (eta + 1.0)) ** 2
    s = np.clip((_fresnel_real(cos_hi, eta) - f0) / (1.0 - f0), 0.0, 1.0)
    return float(np.mean(np.where(wo_z > 0.0, s, 0.0)))


def build_table(n: int = 128) -> np.ndarray:
    """The (z, cos, roughness) = (16, 16, 16) table, as Cycles lays it out."""
    out = np.empty((SIZE, SIZE, SIZE), dtype=np.float64)
    for k in range(SIZE):
        eta = _ior_from_f0(np.clip(k / (SIZE - 1), 1e-4, 0.99) ** 4)
        for y in range(SIZE):
            mu = float(np.clip(y / (SIZE - 1), 1e-4, 1.0))
            for x in range(SIZE):
                rough = float(np.clip(x / (SIZE - 1), 1e-4, 1.0))
                out[k, y, x] = node_value(rough, mu, eta, n)
    return np.clip(out, 0.0, 1.0).astype(np.float32)


@functools.lru_cache(maxsize=1)
def ior_s_table() -> np.ndarray:
    """(16, 16, 16) float64, indexed [z, cos, roughness]."""
    return np.load(TABLE_FILE).astype(np.float64)


def read_points(rough, mu, z) -> np.ndarray:
    """Cycles' lookup_table_read_3D at points (arrays broadcast)."""
    return lut.read(ior_s_table(), [rough, mu, z])


def lookup(ar, rough, mu, z):
    """S(rough, mu, z) in arithmetic `ar` (point values, or a rigorous enclosure)."""
    return lut.enclose(ar, ior_s_table(), [rough, mu, z])
