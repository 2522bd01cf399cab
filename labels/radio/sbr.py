"""Shoot-and-bounce rays for reflections off objects (racks, goods, people), Monte-Carlo.

Rays leave the transmitter on a randomly rotated Fibonacci lattice, each carrying the solid
angle ``4 pi / N``, and reflect specularly at every hit (Fresnel power coefficient of the hit
material; transmission is not followed). Each crossing of the receiver plane adds
``P_ray / (|cos theta| A)`` of flux to its cell (the estimator Sionna RT uses), times
``lambda^2 / 4 pi``. Only paths the deterministic mechanisms do not already carry are counted:
those with at least one reflection off a non-plane surface, or with more plane reflections
than ``image_order``.
"""

from __future__ import annotations

import numpy as np

from labels.electromagnetics import fresnel_reflection, unpolarised_power, wavelength_m
from raytrace import GridSpec
from raytrace.crossings import SELF_HIT_OFFSET_M, reflect

from .common import tx_gain

#: Rays whose power fraction falls below this are dropped (-100 dB of their start weight).
MIN_WEIGHT = 1e-10


def fibonacci_sphere(n: int) -> np.ndarray:
    """(n, 3) nearly uniform unit vectors (spherical Fibonacci lattice)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random 3 x 3 rotation (QR of a Gaussian matrix, sign-fixed)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def sbr_gain(scene, tx, grid: GridSpec, config, eta_table, rng) -> np.ndarray:
    """(ny * nx,) linear path gain of the object-reflection paths at the receiver plane."""
    n = config.sbr_rays
    out = np.zeros(grid.nx * grid.ny)
    if n == 0 or config.sbr_depth == 0:
        return out
    caster = scene.caster
    plane_tri = scene.plane_triangle
    d = fibonacci_sphere(n) @ random_rotation(rng).T
    o = np.broadcast_to(np.asarray(tx.position_m, dtype=np.float64), d.shape).copy()
    w = tx_gain(tx, d) / n  # fraction of transmit power per ray, antenna included
    plane_bounces = np.zeros(n, dtype=np.int64)
    object_bounce = np.zeros(n, dtype=bool)
    lam = wavelength_m(config.frequency_hz)
    scale = lam**2 / (4.0 * np.pi * grid.cell_size_m**2)
    h = config.rx_height_m
    for bounce in range(config.sbr_depth + 1):
        hits = caster.first_hit(o, d)
        if bounce > 0:
            count = object_bounce | (plane_bounces > config.image_order)
            dz = d[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                t_c = (h - o[:, 2]) / dz
            cross = count & (np.abs(dz) > 1e-12) & (t_c > 0) & (t_c < hits.distance_m)
            if cross.any():
                p = o[cross] + t_c[cross, None] * d[cross]
                col = np.floor((p[:, 0] - grid.x_min_m) / grid.cell_size_m).astype(np.int64)
                row = np.floor((p[:, 1] - grid.y_min_m) / grid.cell_size_m).astype(np.int64)
                ok = (col >= 0) & (col < grid.nx) & (row >= 0) & (row < grid.ny)
                contrib = w[cross] * scale / np.abs(dz[cross])
                out += np.bincount(
                    row[ok] * grid.nx + col[ok], weights=contrib[ok], minlength=out.size
                )
        if bounce == config.sbr_depth:
            break
        keep = hits.hit
        tri = hits.triangle[keep]
        normal = hits.normal[keep]
        d_k = d[keep]
        cos_t = np.abs(np.einsum("ij,ij->i", d_k, normal))
        r_te, r_tm = fresnel_reflection(np.asarray(eta_table)[hits.material[keep]], cos_t)
        w_k = w[keep] * unpolarised_power(r_te, r_tm)
        on_plane = plane_tri[tri]
        new_d = reflect(d_k, normal)
        p_hit = o[keep] + hits.distance_m[keep, None] * d_k
        o = p_hit + SELF_HIT_OFFSET_M * new_d
        d = new_d
        w = w_k
        plane_bounces = plane_bounces[keep] + on_plane
        object_bounce = object_bounce[keep] | ~on_plane
        alive = w > MIN_WEIGHT / n
        o, d, w = o[alive], d[alive], w[alive]
        plane_bounces, object_bounce = plane_bounces[alive], object_bounce[alive]
        if not len(w):
            break
    return out
