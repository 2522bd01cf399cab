"""Compiled sampling helpers of the Monte-Carlo part: Lambertian directions, the spherical
Fibonacci set, the photon-map patch a hit falls on (called per ray from
:mod:`labels.radio.kernels`)."""

from __future__ import annotations

import math

import numba

#: numba options of every compiled radio loop: cached on disk, the GIL released (threads run
#: Monte-Carlo chunks), numpy's error model (a division by zero gives inf, as in numpy).
JIT_OPTIONS = {"cache": True, "nogil": True, "error_model": "numpy"}

_jit = numba.njit(**JIT_OPTIONS)


@_jit
def patch_side(tri, u, v, back, splits, base):
    """Photon-map patch side of barycentric ``(u, v)`` on ``tri`` (see PhotonMap.patch_side)."""
    g = splits[tri]
    uf = min(max(u, 0.0), 1.0) * g
    vf = min(max(v, 0.0), 1.0) * g
    i = min(int(uf), g - 1)
    j = min(int(vf), g - 1)
    upper = (uf - i) + (vf - j) > 1.0 and i + j < g - 1
    i = min(i, g - 1 - j)
    if upper:
        local = g * (g + 1) // 2 + (j * (g - 1) - (j * (j - 1)) // 2) + i
    else:
        local = j * g - (j * (j - 1)) // 2 + i
    return 2 * (base[tri] + local) + (1 if back else 0)


@_jit
def lambertian(sx, sy, sz, u1, u2):
    """Malley's method about the unit normal ``s``: density ``cos(theta) / pi``."""
    if abs(sx) < 0.9:
        hx, hy, hz = 1.0, 0.0, 0.0
    else:
        hx, hy, hz = 0.0, 1.0, 0.0
    t1x = hy * sz - hz * sy  # t1 = normalize(h x s), t2 = s x t1
    t1y = hz * sx - hx * sz
    t1z = hx * sy - hy * sx
    norm = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x /= norm
    t1y /= norm
    t1z /= norm
    t2x = sy * t1z - sz * t1y
    t2y = sz * t1x - sx * t1z
    t2z = sx * t1y - sy * t1x
    r = math.sqrt(u1)
    phi = 2.0 * math.pi * u2
    a = r * math.cos(phi)
    b = r * math.sin(phi)
    c = math.sqrt(max(1.0 - u1, 0.0))
    return a * t1x + b * t2x + c * sx, a * t1y + b * t2y + c * sy, a * t1z + b * t2z + c * sz


@_jit
def fibonacci_directions(shift_z, shift_phi, k, golden, out):
    """``k`` directions per point into ``out`` (n * k, 3): the spherical Fibonacci set
    ``z = 1 - 2 (i + a) / k``, ``phi = 2 pi ((i + a) golden + b)`` shifted by the point's
    ``a = shift_z``, ``b = shift_phi``."""
    for p in range(len(shift_z)):
        for j in range(k):
            i = j + shift_z[p]
            z = 1.0 - 2.0 * i / k
            r = math.sqrt(max(0.0, 1.0 - z * z))
            phi = 2.0 * math.pi * (i * golden + shift_phi[p])
            row = p * k + j
            out[row, 0] = r * math.cos(phi)
            out[row, 1] = r * math.sin(phi)
            out[row, 2] = z
    return out
