"""Cycles' multiple-scattering energy compensation for GGX (Multiscatter GGX).

Cycles scales single-scatter GGX by 1 + Fms (1 − E)/E (`microfacet_ggx_preserve_energy`,
closure/bsdf_microfacet.h); E and Ē are tables recomputed here by quadrature (ggx_E.npy,
ggx_Eavg.npy; regenerate with `python -m affine_bake.lightfield.ggx_energy`) and read as
Cycles reads them, enclosed in AA by `lut.enclose`. The derivation: docs/lightfield.md,
"Multiscatter GGX energy compensation".
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from . import lut

E_SIZE = 32
E_FILE = Path(__file__).with_name("ggx_E.npy")
EAVG_FILE = Path(__file__).with_name("ggx_Eavg.npy")
SING_ALPHA2 = 5e-7  # below this Cycles treats the lobe as a mirror (albedo 1)
E_NODES, EAVG_NODES, EAVG_MU = 512, 256, 64  # quadrature of build_tables (≲ 1e-5)


def vndf_normals(alpha: float, mu: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(H, wi, weights): GGX visible normals of the view wi = (sin, 0, μ) at the nodes of
    an n × n product quadrature of the VNDF's unit disk (Heitz 2018): midpoints in the
    angle and in v with r = 1 − (1 − v)² ... written as 1 − r² = (1 − v)², so the
    hemisphere's sqrt(1 − r²) edge is smooth in v (weights 2(1 − v)/n², summing to 1)."""
    v, u2 = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n)
    v = v.ravel()
    r, phi = np.sqrt(1.0 - (1.0 - v) ** 2), 2.0 * np.pi * u2.ravel()
    weights = 2.0 * (1.0 - v) / n
    weights = weights / weights.sum()
    h, wi = disk_to_visible_normals(alpha, mu, r * np.cos(phi), r * np.sin(phi))
    return h, wi, weights


def disk_to_visible_normals(alpha: float, mu: float, tx: np.ndarray,
                            ty: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(H, wi): Heitz's (2018) warp of unit-disk points (tx, ty) to GGX visible normals of
    the view wi = (sin, 0, μ); every table generator shares it, whatever its quadrature."""
    wi = np.array([np.sqrt(max(1.0 - mu * mu, 0.0)), 0.0, mu])
    w = np.array([alpha * wi[0], alpha * wi[1], wi[2]])
    w /= np.linalg.norm(w)
    lensq = w[0] ** 2 + w[1] ** 2
    t1 = (np.array([-w[1], w[0], 0.0]) / np.sqrt(lensq) if lensq > 1e-7
          else np.array([1.0, 0.0, 0.0]))
    t2 = np.cross(w, t1)
    ty = (1.0 - 0.5 * (1.0 + w[2])) * np.sqrt(np.maximum(1.0 - tx * tx, 0.0)) \
        + 0.5 * (1.0 + w[2]) * ty
    hz = np.sqrt(np.maximum(1.0 - tx * tx - ty * ty, 0.0))
    h = tx[:, None] * t1 + ty[:, None] * t2 + hz[:, None] * w
    h = np.stack([alpha * h[:, 0], alpha * h[:, 1], np.maximum(h[:, 2], 0.0)], axis=1)
    h /= np.linalg.norm(h, axis=1, keepdims=True)
    return h, wi


def _lambda(alpha2: float, c: np.ndarray) -> np.ndarray:
    c2 = np.maximum(c * c, 1e-300)
    return 0.5 * (np.sqrt(1.0 + alpha2 * np.maximum(1.0 / c2 - 1.0, 0.0)) - 1.0)


def node_E(rough: float, mu: float, n: int = E_NODES) -> float:
    """E at one (roughness, μ): the mean VNDF-sampled reflection weight with F = 1."""
    alpha = rough * rough
    if alpha * alpha <= SING_ALPHA2:
        return 1.0
    h, wi, w = vndf_normals(alpha, mu, n)
    cos_hi = h @ wi
    wo_z = 2.0 * cos_hi * h[:, 2] - wi[2]
    a2 = alpha * alpha
    li = _lambda(a2, np.array(mu))
    weight = (1.0 + li) / (1.0 + li + _lambda(a2, np.maximum(wo_z, 1e-300)))
    return float(np.sum(w * np.where(wo_z > 0.0, weight, 0.0)))


def build_tables(n: int = E_NODES, n_avg: int = EAVG_NODES,
                 n_mu: int = EAVG_MU) -> tuple[np.ndarray, np.ndarray]:
    """(ggx_E [μ, roughness] 32 × 32, ggx_Eavg [roughness] 32), float32, saturated."""
    nodes = np.clip(np.arange(E_SIZE) / (E_SIZE - 1), 1e-4, 1.0)
    E = np.array([[node_E(r, m, n) for r in nodes] for m in nodes])
    x, w = np.polynomial.legendre.leggauss(n_mu)
    mus, ws = 0.5 * (x + 1.0), 0.5 * w
    eavg = np.array([np.sum(ws * 2.0 * mus * np.array([node_E(r, m, n_avg) for m in mus]))
                     for r in nodes])
    return (np.clip(E, 0, 1).astype(np.float32), np.clip(eavg, 0, 1).astype(np.float32))


@functools.lru_cache(maxsize=1)
def tables() -> tuple[np.ndarray, np.ndarray]:
    """The stored (E, Ē) tables as float64."""
    return np.load(E_FILE).astype(np.float64), np.load(EAVG_FILE).astype(np.float64)


def energy(ar: Any, rough: Any, mu: Any) -> tuple[Any, Any]:
    """(E(roughness, μ), Ē(roughness)) as Cycles reads them, in arithmetic `ar`."""
    E, Eavg = tables()
    return lut.enclose(ar, E, [rough, mu]), lut.enclose(ar, Eavg, [rough])


def compensation(ar: Any, rough: Any, mu: Any, fss: tuple) -> tuple[tuple, Any]:
    """(per channel the factor 1 + Fms · (1 − E)/E Cycles applies to the single-scatter
    lobe, Fms from the lobe's average Fresnel `fss`; and E). The closure's weight carries
    factor · E (Cycles' `darkening`), which is what its layering albedo sees."""
    E, Eavg = energy(ar, rough, mu)
    missing = (1.0 - E) / E
    out = []
    for f in fss:
        fms = f * Eavg / (1.0 - f * (1.0 - Eavg))
        out.append(1.0 + fms * missing)
    return tuple(out), E


def fresnel_dielectric_fss(ar: Any, eta: Any) -> Any:
    """Cycles' `fresnel_dielectric_Fss`: the Kulla–Conty fit of the average real Fresnel."""
    above = (eta - 1.0) / (4.08567 + 1.00071 * eta)
    below = 0.997118 + eta * (0.1014 - eta * (0.965241 + eta * 0.130607))
    return ar.select(ar.lt(eta, 1.0), below, above)


def main() -> None:
    """Recompute and store the tables (≈ 4 min on one core)."""
    E, eavg = build_tables()
    np.save(E_FILE, E)
    np.save(EAVG_FILE, eavg)
    print(f"wrote {E_FILE.name} {E.shape}, {EAVG_FILE.name} {eavg.shape}")


if __name__ == "__main__":
    main()
