"""Reference formulas the physics tests share, written from the papers they cite (not from
the code under test)."""

from __future__ import annotations

import numpy as np


def luebbers_by_hand(phi, phi_i, n, k, dist, eta, scale=1.0):
    """Luebbers' lossy-wedge coefficients ``(D_s, D_h)`` at normal incidence (beta0 = pi/2),
    written from the papers, not from labels.radio.utd: Kouyoumjian & Pathak, Proc. IEEE
    62(11), 1974, eqs. (25)-(26) with ``a^+-(b) = 2 cos^2((2 n pi N^+- - b) / 2)`` (``N^+-``
    the integers nearest to ``(b +- pi) / (2 n pi)``) and ``F`` from the Fresnel integrals
    ``C`` and ``S`` (scipy), not the Faddeeva function; the reflection-boundary terms times
    the Fresnel coefficients of face 0 at the grazing angle ``phi_i`` and of face n at ``n pi
    - phi`` (Luebbers, IEEE TAP 32(1), 1984, eq. 5; soft: E along the edge, TE), each times
    ``scale`` (a rough face's specular share, sqrt(1 - S^2))."""
    from scipy.special import fresnel

    def big_f(x):  # 2 j sqrt(x) e^{jx} int_sqrt(x)^inf e^{-j t^2} dt
        z = np.sqrt(2 * x / np.pi)
        s_z, c_z = fresnel(z)
        tail = np.sqrt(np.pi / 2) * ((0.5 - c_z) - 1j * (0.5 - s_z))
        return 2j * np.sqrt(x) * np.exp(1j * x) * tail

    def a(b, sign):
        big_n = np.round((b + sign * np.pi) / (2 * n * np.pi))
        return 2 * np.cos((2 * n * np.pi * big_n - b) / 2) ** 2

    def fresnel_te_tm(psi):
        root = np.sqrt(eta - np.cos(psi) ** 2)
        root = -root if root.imag > 0 else root
        sp = np.sin(psi)
        return (sp - root) / (sp + root), (eta * sp - root) / (eta * sp + root)

    bm, bp = phi - phi_i, phi + phi_i
    cot = lambda x: 1 / np.tan(x)  # noqa: E731
    terms = [cot((np.pi + bm) / (2 * n)) * big_f(k * dist * a(bm, 1)),
             cot((np.pi - bm) / (2 * n)) * big_f(k * dist * a(bm, -1)),
             cot((np.pi - bp) / (2 * n)) * big_f(k * dist * a(bp, -1)),
             cot((np.pi + bp) / (2 * n)) * big_f(k * dist * a(bp, 1))]  # fmt: skip
    pre = -np.exp(-1j * np.pi / 4) / (2 * n * np.sqrt(2 * np.pi * k))
    out = []
    for pol in (0, 1):
        r0, rn = (scale * fresnel_te_tm(a)[pol] for a in (phi_i, n * np.pi - phi))
        out.append(pre * (terms[0] + terms[1] + r0 * terms[2] + rn * terms[3]))
    return out
