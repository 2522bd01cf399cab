"""Diffraction around the edges of obstacles: first-order UTD on their wedges.

For a receiver whose direct path crosses or is blocked by closed solids, every convex edge of
those solids that is not a top edge (top edges are the knife edges of
:mod:`labels.radio.over_the_top`) is a candidate: vertical edges (rack ends, goods stacks,
people, imported solids) and lower edges. The diffraction point ``Q`` on the edge follows from
the Keller cone (equal angles to the edge on both legs; for a straight edge, the unfolded
path is a straight line: ``t = (a' rho + a rho') / (rho + rho')``); ``Q`` must lie on the edge,
the transmitter outside the wedge and the receiver in its shadow (``pi + phi' < phi < n pi``:
lit-side diffraction would double-count against the direct field in an incoherent map).
Power, per K-P/Luebbers (:mod:`labels.radio.utd`), both polarisations averaged as on every
whgen path::

    G = G_tx (lambda / 4 pi)^2 (|D_s|^2 + |D_h|^2) / 2 / (s' s (s' + s))

Candidates that cannot add :data:`SIGNIFICANCE` of a receiver's other power are dropped before
the two visibility rays (transmitter to ``Q``, ``Q`` to receiver; both must be clear, as in
Sionna RT), so the cost stays bounded; what they could add is below 0.04 dB.
"""

from __future__ import annotations

import numpy as np

from labels.electromagnetics import wavelength_m
from raytrace import Wedges

from .common import tx_gain, unit
from .parallel import parallel_map
from .utd import grazing_reflection, wedge_coefficients

#: A candidate is traced only if its power can exceed this fraction of the receiver's power
#: from the other mechanisms (dropping all of them changes a cell by at most 0.04 dB).
SIGNIFICANCE = 1e-2

#: The diffraction point is moved this far off the edge, along the exterior bisector, for the
#: visibility rays (clear of the wedge's own faces, metres).
EDGE_CLEARANCE_M = 5e-3

#: (receiver, wedge) pairs evaluated together: bounds memory, and gives threads chunks to share.
PAIR_BATCH = 16384

#: Edges whose direction has at least this vertical component count as vertical.
VERTICAL_EDGE = 0.7


def top_edges(w: Wedges, face_normal_z0, face_normal_zn) -> np.ndarray:
    """(m,) bool: edges of an up-facing face that are not vertical (the knife edges seen in a
    height profile)."""
    up = (face_normal_z0 > 0.5) | (face_normal_zn > 0.5)
    return up & (np.abs(w.direction[:, 2]) < VERTICAL_EDGE)


def candidate_pairs(cross, blocking_solid, wedge_start, wedge_count, rx_nlos):
    """(receiver, wedge) pairs: every wedge of every solid on each NLOS receiver's direct path.

    ``cross`` are the direct path's crossings, ``blocking_solid`` (n,) the solid each blocked
    path stopped at (-1: none); ``wedge_start, wedge_count`` index the wedges of each solid
    (CSR). Returns two int64 arrays.
    """
    blocked = np.flatnonzero(blocking_solid >= 0)
    seg = np.concatenate([cross.segment[cross.solid >= 0], blocked])
    sol = np.concatenate([cross.solid[cross.solid >= 0], blocking_solid[blocked]])
    keep = rx_nlos[seg] & (sol >= 0)
    pairs = np.unique(np.stack([seg[keep], sol[keep]], axis=1), axis=0)
    if not len(pairs):
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    counts = wedge_count[pairs[:, 1]]
    rx = np.repeat(pairs[:, 0], counts)
    first = np.repeat(wedge_start[pairs[:, 1]], counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    return rx.astype(np.int64), (first + offset).astype(np.int64)


def wedge_gain(tx, rx_points, rx_idx, wedge_idx, w: Wedges, eta_of_wedge, s_of_wedge,
               frequency_hz):  # fmt: skip
    """Unobstructed UTD path gain of each (receiver, wedge) pair, and its diffraction point.

    Returns ``gain (k,)``, ``q (k, 3)`` (0 gain where the geometry rules the pair out).
    """
    ww = w.take(wedge_idx)
    src = np.broadcast_to(np.asarray(tx.position_m, dtype=np.float64), (len(rx_idx), 3))
    obs = np.asarray(rx_points, dtype=np.float64)[rx_idx]
    e = ww.direction
    a_src = np.einsum("ij,ij->i", src - ww.start_m, e)
    a_obs = np.einsum("ij,ij->i", obs - ww.start_m, e)
    rho_src = np.linalg.norm(src - ww.start_m - a_src[:, None] * e, axis=1)
    rho_obs = np.linalg.norm(obs - ww.start_m - a_obs[:, None] * e, axis=1)
    t_q = (a_src * rho_obs + a_obs * rho_src) / np.maximum(rho_src + rho_obs, 1e-12)
    on_edge = (t_q > 0) & (t_q < ww.length_m)
    q = ww.start_m + t_q[:, None] * e
    phi_i = ww.angle(src)
    phi = ww.angle(obs)
    n = ww.n
    # face 0 is the one the transmitter sees: mirror the angles when it sees face n
    swap = phi_i > n * np.pi / 2
    phi_i = np.where(swap, n * np.pi - phi_i, phi_i)
    phi = np.where(swap, n * np.pi - phi, phi)
    outside = (phi_i > 0) & (phi_i < n * np.pi) & (phi > 0) & (phi < n * np.pi)
    shadow = phi > np.pi + phi_i
    ok = np.flatnonzero(on_edge & outside & shadow & (rho_src > 1e-6) & (rho_obs > 1e-6))
    gain = np.zeros(len(rx_idx))
    half = n * np.pi / 2
    bis = np.cos(half)[:, None] * ww.t0 + np.sin(half)[:, None] * ww.n0
    q_off = q + EDGE_CLEARANCE_M * bis  # off the edge, for the visibility rays
    if not len(ok):
        return gain, q_off
    q, src, obs, n = q[ok], src[ok], obs[ok], n[ok]
    phi_i, phi, rho_src = phi_i[ok], phi[ok], rho_src[ok]
    d_in, s_in = unit(q - src)
    _, s_out = unit(obs - q)
    sin_b0 = np.clip(rho_src / np.maximum(s_in, 1e-12), 1e-6, 1.0)
    lam = wavelength_m(frequency_hz)
    k = 2 * np.pi / lam
    dist_param = s_out * s_in * sin_b0**2 / np.maximum(s_in + s_out, 1e-12)
    eta = eta_of_wedge[wedge_idx[ok]]
    specular = np.sqrt(1.0 - s_of_wedge[wedge_idx[ok]] ** 2)  # effective roughness (Sionna RT)
    r0_s, r0_h = grazing_reflection(eta, phi_i)
    rn_s, rn_h = grazing_reflection(eta, n * np.pi - phi)
    beta0 = np.arcsin(sin_b0)
    d_s, d_h = wedge_coefficients(phi, phi_i, n, k, dist_param, beta0,
                                  [(specular * r0_s, specular * rn_s),
                                   (specular * r0_h, specular * rn_h)])  # fmt: skip
    power_d = 0.5 * (np.abs(d_s) ** 2 + np.abs(d_h) ** 2)
    denom = np.maximum(s_in * s_out * (s_in + s_out), 1e-12)
    g = tx_gain(tx, d_in) * (lam / (4 * np.pi)) ** 2 * power_d / denom
    gain[ok] = np.where(np.isfinite(g), g, 0.0)
    return gain, q_off


def around_edges_gain(scene, tx, rx_points, cross, wedge_index, eta_of_wedge, s_of_wedge,
                      other_gain, frequency_hz, channel=None, threads=1) -> np.ndarray:  # fmt: skip
    """(n,) UTD path gain around obstacle edges at each receiver (0 with line of sight).

    Parameters
    ----------
    cross : raytrace Crossings of the direct paths
    wedge_index : (Wedges, start (ns,), count (ns,)) of the non-top wedges, sorted by solid
    eta_of_wedge, s_of_wedge : (m,) permittivity and scattering coefficient of each wedge
    other_gain : (n,) the receivers' power from the other mechanisms (for the significance cut)
    channel : ChannelSums or None; gets each edge path, ``|tx - Q| + |Q - rx|`` long,
        arriving from its diffraction point ``Q``
    threads : int >= 1, chunks of :data:`PAIR_BATCH` pairs traced in parallel (the result
        does not depend on it)
    """
    w, start, count = wedge_index
    n = len(rx_points)
    out = np.zeros(n)
    nlos = ~cross.clear()
    bt = cross.blocked_triangle
    blocking = np.full(len(bt), -1, dtype=np.int64)
    blocking[bt >= 0] = scene.mesh.solid[bt[bt >= 0]]
    rx_idx, wedge_idx = candidate_pairs(cross, blocking, start, count, nlos)
    if not len(rx_idx):
        return out
    rx_points = np.asarray(rx_points, dtype=np.float64)
    tx_m = np.asarray(tx.position_m, dtype=np.float64)

    def chunk(a):
        """The visible paths among the pairs ``a:a + PAIR_BATCH``: ``(pairs (h,) int, indices
        into rx_idx; gain (h,); q (h, 3) metres, the diffraction points off the edge)``."""
        rx_c, wedge_c = rx_idx[a : a + PAIR_BATCH], wedge_idx[a : a + PAIR_BATCH]
        gain, q = wedge_gain(tx, rx_points, rx_c, wedge_c, w, eta_of_wedge, s_of_wedge,
                             frequency_hz)  # fmt: skip
        sig = np.flatnonzero(gain > SIGNIFICANCE * other_gain[rx_c])
        src = np.broadcast_to(tx_m, (len(sig), 3))
        vis = sig[~scene.caster.occluded(src, q[sig])] if len(sig) else sig
        hit = vis[~scene.caster.occluded(q[vis], rx_points[rx_c[vis]])] if len(vis) else vis
        return a + hit, gain[hit], q[hit]

    # chunks run on threads (Embree's casts and numpy's large loops release the GIL); the
    # per-pair arithmetic is elementwise and the sums run in pair order, so the result does
    # not depend on ``threads``
    found = parallel_map(chunk, range(0, len(rx_idx), PAIR_BATCH), threads)
    hit = np.concatenate([f[0] for f in found])
    gain = np.concatenate([f[1] for f in found])
    q = np.concatenate([f[2] for f in found])
    np.add.at(out, rx_idx[hit], gain)
    if channel is not None and len(hit):
        obs = rx_points[rx_idx[hit]]
        to_q, leg_out = unit(q - obs)
        _, leg_in = unit(q - tx_m)
        channel.add_paths(gain, leg_in + leg_out, to_q, rx_idx[hit])
    return out
