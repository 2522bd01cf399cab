"""Small, pure propagation formulas, each citing the equation it implements.

Angles are given by their cosines against the surface normal (``cos_theta`` in [0, 1]).
Coefficients are for field amplitudes unless the name says ``power``.
"""

from __future__ import annotations

import numpy as np

#: Speed of light in vacuum [m/s].
SPEED_OF_LIGHT_M_S = 299_792_458.0


def wavelength_m(frequency_hz: float) -> float:
    return SPEED_OF_LIGHT_M_S / frequency_hz


def free_space_path_gain(distance_m, frequency_hz: float) -> np.ndarray:
    """Friis free-space path gain ``(lambda / (4 pi d))**2`` (isotropic antennas)."""
    d = np.asarray(distance_m, dtype=np.float64)
    return (wavelength_m(frequency_hz) / (4.0 * np.pi * d)) ** 2


def free_space_path_loss_db(distance_m, frequency_hz: float) -> np.ndarray:
    """FSPL = 20 log10(d) + 20 log10(f) - 147.55 dB (Friis, ITU-R P.525-4 eq. (4))."""
    d = np.asarray(distance_m, dtype=np.float64)
    return (
        20 * np.log10(d)
        + 20 * np.log10(frequency_hz)
        + 20 * np.log10(4 * np.pi / SPEED_OF_LIGHT_M_S)
    )


def _cos_t(eta, cos_theta):
    """``sqrt(eta - sin^2 theta)`` with the branch of non-positive imaginary part (decaying)."""
    s2 = 1.0 - np.asarray(cos_theta, dtype=np.float64) ** 2
    root = np.sqrt(np.asarray(eta, dtype=np.complex128) - s2)
    return np.where(root.imag > 0, -root, root)


def fresnel_reflection(eta, cos_theta):
    """Reflection coefficients of an air/medium interface (half-space).

    ITU-R P.2040-3, Fresnel coefficients of a planar air/medium interface (TE: E perpendicular
    to the plane of incidence; TM: E in it), the ``R'`` of its slab formulas (43)-(44):
    ``R_TE = (cos t - sqrt(eta - sin^2 t)) / (cos t + sqrt(eta - sin^2 t))``,
    ``R_TM = (eta cos t - sqrt(eta - sin^2 t)) / (eta cos t + sqrt(eta - sin^2 t))``.

    Returns
    -------
    r_te, r_tm : complex arrays
    """
    c = np.asarray(cos_theta, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.complex128)
    root = _cos_t(eta, c)
    r_te = (c - root) / (c + root)
    r_tm = (eta * c - root) / (eta * c + root)
    return r_te, r_tm


def slab_coefficients(eta, thickness_m, cos_theta, frequency_hz: float):
    """Reflection and transmission of a single homogeneous slab in air.

    ITU-R P.2040-3 eqs. (43a)/(43b) with (44):
    ``R = R' (1 - e^{-j2q}) / (1 - R'^2 e^{-j2q})``, ``T = (1 - R'^2) e^{-jq} / (1 - R'^2 e^{-j2q})``,
    ``q = (2 pi d / lambda) sqrt(eta - sin^2 theta)``, where ``R'`` is the interface coefficient
    of :func:`fresnel_reflection` for each polarisation (multiple internal reflections included).

    Returns
    -------
    (r_te, r_tm), (t_te, t_tm) : complex arrays
    """
    c = np.asarray(cos_theta, dtype=np.float64)
    eta = np.asarray(eta, dtype=np.complex128)
    q = 2.0 * np.pi * np.asarray(thickness_m) / wavelength_m(frequency_hz) * _cos_t(eta, c)
    # exp(-j q) with Im(q) <= 0 decays; clip the exponent so metal-thick slabs give 0, not NaN.
    e1 = np.exp(np.clip((-1j * q).real, -700, None) + 1j * (-1j * q).imag)
    e2 = e1 * e1
    out_r, out_t = [], []
    for r in fresnel_reflection(eta, c):
        den = 1.0 - r * r * e2
        out_r.append(r * (1.0 - e2) / den)
        out_t.append((1.0 - r * r) * e1 / den)
    return tuple(out_r), tuple(out_t)


def unpolarised_power(te, tm) -> np.ndarray:
    """Power coefficient for an unpolarised (or unknown) field: ``(|te|^2 + |tm|^2) / 2``."""
    return 0.5 * (np.abs(te) ** 2 + np.abs(tm) ** 2)


def knife_edge_loss_db(nu) -> np.ndarray:
    """Single knife-edge diffraction loss, ITU-R P.526-15 eq. (31):
    ``J(nu) = 6.9 + 20 log10(sqrt((nu - 0.1)^2 + 1) + nu - 0.1)`` for ``nu > -0.78``, else 0."""
    nu = np.asarray(nu, dtype=np.float64)
    x = np.where(nu > -0.78, nu, 0.0)  # keep the log's argument positive where J is unused
    j = 6.9 + 20.0 * np.log10(np.sqrt((x - 0.1) ** 2 + 1.0) + x - 0.1)
    return np.where(nu > -0.78, j, 0.0)


def fresnel_kirchhoff_nu(height_m, d1_m, d2_m, frequency_hz: float):
    """Diffraction parameter ``nu = h sqrt(2 (d1 + d2) / (lambda d1 d2))``, ITU-R P.526-15 eq. (26)."""
    lam = wavelength_m(frequency_hz)
    d1 = np.maximum(np.asarray(d1_m, dtype=np.float64), 1e-9)
    d2 = np.maximum(np.asarray(d2_m, dtype=np.float64), 1e-9)
    return np.asarray(height_m) * np.sqrt(2.0 * (d1 + d2) / (lam * d1 * d2))
