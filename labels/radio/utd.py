"""Wedge diffraction coefficients: the uniform theory of diffraction (UTD).

Kouyoumjian and Pathak, "A uniform geometrical theory of diffraction for an edge in a perfectly
conducting surface", Proc. IEEE 62(11), 1974, eqs. (25)-(30), with the reflection coefficients
of the two faces multiplying the reflection-boundary terms for lossy wedges (Luebbers, IEEE
TAP 32(1), 1984; ITU-R P.526-15 section 6). Angles are measured in the plane perpendicular to
the edge from face 0 through the exterior to face n at ``n pi``; ``phi_i`` is the incident
direction's (towards the source), ``phi`` the observer's; ``beta0`` the angle between the
incident ray and the edge.
"""

from __future__ import annotations

import numpy as np
from scipy.special import wofz


def transition_function(x) -> np.ndarray:
    """``F(x) = 2 j sqrt(x) e^{jx} int_{sqrt x}^inf e^{-j t^2} dt`` (K-P eq. 26), by the
    Faddeeva function: ``j sqrt(pi x) e^{-j pi/4} w(sqrt(x) e^{j 3pi/4})`` (stable for all x >= 0;
    F(0) = 0, F -> 1 for large x)."""
    x = np.asarray(x, dtype=np.float64)
    root = np.sqrt(np.maximum(x, 0.0))
    return (
        1j * np.sqrt(np.pi) * root * np.exp(-1j * np.pi / 4) * wofz(root * np.exp(3j * np.pi / 4))
    )


def _a(beta, n, sign):
    """``a^+-(beta) = 2 cos^2((2 n pi N^+- - beta) / 2)``, ``N^+-`` the integer nearest to
    ``(beta +- pi) / (2 n pi)`` (K-P eq. 27)."""
    big_n = np.round((beta + sign * np.pi) / (2 * n * np.pi))
    return 2.0 * np.cos((2 * n * np.pi * big_n - beta) / 2) ** 2


def _cot_f(arg_sign, beta, n, kl):
    """``cot((pi +- beta) / 2n) F(kL a^+-(beta))``, with its finite limit on the boundary where
    the cotangent diverges: ``n [sqrt(2 pi kL) sgn(eps) - 2 kL eps e^{j pi/4}] e^{j pi/4}`` with
    ``eps = pi +- beta - 2 n pi N^+-`` (K-P eq. 29 and the text after it)."""
    s = 1.0 if arg_sign > 0 else -1.0
    angle = (np.pi + s * beta) / (2 * n)
    big_n = np.round((beta + s * np.pi) / (2 * n * np.pi))
    eps = np.pi + s * beta - 2 * n * np.pi * big_n
    a = _a(beta, n, s)
    near = np.abs(eps) < 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        regular = transition_function(kl * a) / np.tan(np.where(near, 1.0, angle))
    limit = n * (np.sqrt(2 * np.pi * kl) * np.sign(eps) - 2 * kl * eps * np.exp(1j * np.pi / 4))
    limit = limit * np.exp(1j * np.pi / 4)
    return np.where(near, limit, regular)


def wedge_coefficient(phi, phi_i, n, wavenumber, distance_param_m, beta0, r0, rn):
    """UTD diffraction coefficient of a wedge of exterior angle ``n pi``, m^(1/2).

    ``D = -e^{-j pi/4} / (2 n sqrt(2 pi k) sin beta0) [cot((pi+b-)/2n) F(kL a+(b-))
    + cot((pi-b-)/2n) F(kL a-(b-)) + R0 cot((pi-b+)/2n) F(kL a-(b+)) + Rn cot((pi+b+)/2n)
    F(kL a+(b+))]``, ``b-+ = phi -+ phi_i``. A perfect conductor has ``R0 = Rn = -1`` for the
    soft (E along the edge) and ``+1`` for the hard coefficient (K-P's ``D_s``, ``D_h``).

    Parameters
    ----------
    phi, phi_i : radians in [0, n pi]
    n : exterior angle / pi (2: a half-plane, 1.5: a right-angled corner)
    wavenumber : 2 pi / lambda, rad/m
    distance_param_m : ``L``; for a point source ``s s' sin^2(beta0) / (s + s')``
    beta0 : radians
    r0, rn : complex reflection coefficients of face 0 (at the grazing angle ``phi_i``) and
        face n (at ``n pi - phi``)
    """
    (d,) = wedge_coefficients(phi, phi_i, n, wavenumber, distance_param_m, beta0, [(r0, rn)])
    return d


def wedge_coefficients(phi, phi_i, n, wavenumber, distance_param_m, beta0, reflections):
    """:func:`wedge_coefficient` for several pairs ``(r0, rn)`` of face reflection coefficients
    (the soft and hard ones, say) on the same geometry: the four transition-function terms,
    which do not depend on them, are evaluated once. Returns a list, one ``D`` per pair."""
    kl = wavenumber * np.asarray(distance_param_m, dtype=np.float64)
    bm = np.asarray(phi) - np.asarray(phi_i)
    bp = np.asarray(phi) + np.asarray(phi_i)
    pref = -np.exp(-1j * np.pi / 4) / (2 * n * np.sqrt(2 * np.pi * wavenumber) * np.sin(beta0))
    incident = _cot_f(+1, bm, n, kl) + _cot_f(-1, bm, n, kl)
    face_0, face_n = _cot_f(-1, bp, n, kl), _cot_f(+1, bp, n, kl)
    return [pref * (incident + r0 * face_0 + rn * face_n) for r0, rn in reflections]


def grazing_reflection(eta, grazing_rad):
    """Fresnel coefficients ``(R_perp, R_par)`` at a grazing angle (ITU-R P.526-15 section 6):
    ``R = (sin P - sqrt(eta - cos^2 P)) / (sin P + ...)``, ``(eta sin P - ...) / (eta sin P + ...)``."""
    s = np.sin(np.asarray(grazing_rad, dtype=np.float64))
    c2 = np.cos(np.asarray(grazing_rad, dtype=np.float64)) ** 2
    eta = np.asarray(eta, dtype=np.complex128)
    root = np.sqrt(eta - c2)
    root = np.where(root.imag > 0, -root, root)  # the decaying branch, as labels.electromagnetics
    return (s - root) / (s + root), (eta * s - root) / (eta * s + root)
