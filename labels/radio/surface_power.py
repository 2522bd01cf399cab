"""What a surface does with the power of a ray that meets it, compiled with numba (called per
ray from :mod:`labels.radio.kernels`): the unpolarised P.2040-3 slab powers and their split
into specular, diffuse and transmitted shares."""

from __future__ import annotations

import math

import numba

from .sampling import JIT_OPTIONS

_jit = numba.njit(**JIT_OPTIONS)


@_jit
def slab_power_tabulated(tables, m, thickness, cos_theta, wavenumber):
    """Unpolarised slab ``(|R|^2, |T|^2)`` of material ``m``, ITU-R P.2040-3 eqs. (43)-(44) as
    labels.electromagnetics.slab_coefficients: ``R = R'(1 - e^{-j2q}) / (1 - R'^2 e^{-j2q})``,
    ``T = (1 - R'^2) e^{-jq} / (1 - R'^2 e^{-j2q})``, ``q = k d sqrt(eta - sin^2 theta)``.

    The parts that depend on the angle alone (``sqrt(eta - sin^2)``, the interface
    coefficients ``R'_TE``, ``R'_TM``) are interpolated linearly in ``tables[m]`` (n, 3) over
    ``cos(theta)`` in [0, 1] (labels.radio.surfaces.slab_table), and only powers are needed,
    so ``|a / b|^2 = |a|^2 / |b|^2``: one real exponential (and, unless the slab is thick, one
    sine/cosine pair) per call, no complex square root, exponential or division."""
    c = min(max(cos_theta, 0.0), 1.0)
    n = tables.shape[1]
    x = c * (n - 1)
    i = min(int(x), n - 2)
    f = x - i
    root = tables[m, i, 0] + f * (tables[m, i + 1, 0] - tables[m, i, 0])
    qi = max(wavenumber * thickness * root.imag, -350.0)  # metal-thick slabs give 0, not NaN
    e1_pow = math.exp(2.0 * qi)  # |exp(-j q)|^2
    # thick: the echo off the far face changes |R|^2 by under 1e-12, so no phase is needed
    thick = e1_pow < 1e-12
    e2 = 0j
    one_e2_pow = 1.0
    if not thick:
        qr = wavenumber * thickness * root.real
        decay = math.sqrt(e1_pow)
        e1 = complex(decay * math.cos(qr), -decay * math.sin(qr))  # exp(-j q)
        e2 = e1 * e1
        one_e2 = 1.0 - e2
        one_e2_pow = one_e2.real * one_e2.real + one_e2.imag * one_e2.imag
    r_pow = 0.0
    t_pow = 0.0
    for pol in range(1, 3):
        r = tables[m, i, pol] + f * (tables[m, i + 1, pol] - tables[m, i, pol])
        rr = r * r
        one_rr = 1.0 - rr
        one_rr_pow = one_rr.real * one_rr.real + one_rr.imag * one_rr.imag
        r_abs = r.real * r.real + r.imag * r.imag
        if thick:
            r_pow += r_abs
            t_pow += one_rr_pow * e1_pow
        else:
            den = 1.0 - rr * e2
            den_pow = den.real * den.real + den.imag * den.imag
            r_pow += r_abs * one_e2_pow / den_pow
            t_pow += one_rr_pow * e1_pow / den_pow
    return 0.5 * r_pow, 0.5 * t_pow


@_jit
def split_power(r_pow, t_pow, s):
    """What a surface does with the power that meets it, as fractions of it:
    ``(specular, diffuse, transmitted)``.

    Specular reflection ``(1 - S^2) |R|^2`` and diffuse scattering into the Lambertian lobe
    ``S^2 |R|^2`` (the effective-roughness model of Degli-Esposti et al., IEEE TAP 55(1),
    2007, the split Sionna RT uses; ``S`` the material's scattering coefficient), transmission
    ``|T|^2`` with the ray going on straight through (as Sionna RT does). ``|R|^2`` and
    ``|T|^2`` are unpolarised (both polarisations averaged): the P.2040-3 slab of a sheet or a
    solid's chord, or the half-space Fresnel power of an opaque material
    (:func:`labels.radio.kernels.hit_coefficients`). The rest, ``1 - |R|^2 - |T|^2 >= 0``, is
    absorbed.
    """
    s2 = s**2
    return (1.0 - s2) * r_pow, s2 * r_pow, t_pow
