"""Diffraction over the obstacle tops between transmitter and receiver: several knife edges.

The profile (:mod:`labels.radio.profile`) from the transmitter to a receiver is reduced to its
taut string, the upper convex hull from transmitter to receiver: each vertex is a knife edge,
and a flat top on the string gives both its front and back edge (at grazing each counts). The field over
them is the exact Fresnel-Kirchhoff multiple knife-edge integral
(:func:`labels.radio.knife_edges.guarded_multi_edge_field`: the most obstructive edge alone on
the rare paths outside the chain's reach) in the frame of the transmitter-receiver chord, so one obstacle gives ITU-R P.526's ``J(nu)`` and several in a row their joint loss
(not Bullington's single equivalent edge). Above :data:`MAX_EDGES` edges the ones bending the
string least are dropped. A profile with no vertex above the chord has no over-the-top path.
Paths whose main edge alone cannot bring :data:`SIGNIFICANCE` of a receiver's other power are
skipped (more edges only lower the field).
"""

from __future__ import annotations

import numba
import numpy as np

from labels.electromagnetics import free_space_path_gain, wavelength_m

from .common import tx_gain, unit
from .knife_edges import guarded_multi_edge_field, single_edge_field
from .parallel import parallel_map
from .profile import sample_profiles
from .sampling import JIT_OPTIONS

#: Most knife edges per path (each costs one 32 x 32 real exponential kernel per path).
MAX_EDGES = 6

#: A path is evaluated only if its main edge alone can bring this fraction of the receiver's
#: power from the other mechanisms (dropping it changes the cell by at most 0.04 dB).
SIGNIFICANCE = 1e-2

#: A flat top narrower than this many height-map cells is one knife edge (the map cannot tell an
#: upright, a sheet or a thin wall from a top a cell or two wide); wider tops (a rack row is
#: about six cells at 128 px) are their front and back edges.
MIN_TOP_CELLS = 2.0

#: Receivers whose profiles are sampled together (bounds memory at threads x BLOCK x samples;
#: a block's profiles are sampled for its longest path, so the block size is part of the map).
BLOCK = 2048


@numba.njit(**JIT_OPTIONS)
def _inside_run(zs, b, k):
    """Sample ``b`` (1..k) and both its neighbours are at one height (``zs`` holds the
    transmitter at 0 and the receiver at k + 1)."""
    if b <= 1 or b >= k:
        return False
    tol = 1e-9 * (1.0 + abs(zs[b]))
    return abs(zs[b - 1] - zs[b]) <= tol and abs(zs[b + 1] - zs[b]) <= tol


@numba.njit(**JIT_OPTIONS)
def taut_string(dist, height, z_tx, z_rx, length, max_edges, min_run_m, out_index):
    """Knife edges of each profile: the interior vertices of the upper convex hull of
    ``(0, z_tx), (dist_i, height_i), (length, z_rx)``, points on the hull's segments included
    but only at the two ends of a flat run (a flat top is its front and back edge, each on the
    string, not a row of screens); a run shorter than ``min_run_m`` (the height map cannot
    tell an upright or a sheet from a one-cell-wide top) is one edge at its middle; at most
    ``max_edges`` edges (those bending the string least dropped). Writes sample indices to
    ``out_index`` (padded with -1) and returns the number of edges per path."""
    n_paths, k = dist.shape
    count = np.zeros(n_paths, dtype=np.int64)
    hull = np.empty(k + 2, dtype=np.int64)
    xs = np.empty(k + 2)
    zs = np.empty(k + 2)
    for p in range(n_paths):
        xs[0], zs[0] = 0.0, z_tx
        for i in range(k):
            xs[i + 1], zs[i + 1] = dist[p, i], height[p, i]
        xs[k + 1], zs[k + 1] = length[p], z_rx[p]
        top = 0
        for i in range(k + 2):
            while top >= 2:
                a, b = hull[top - 2], hull[top - 1]
                cross = (zs[b] - zs[a]) * (xs[i] - xs[a]) - (zs[i] - zs[a]) * (xs[b] - xs[a])
                tol = 1e-9 * (abs(xs[i] - xs[a]) + 1.0)
                if cross < -tol:  # b strictly below the chord a -> i
                    top -= 1
                elif cross <= tol and _inside_run(zs, b, k):
                    top -= 1  # b on the chord, inside a flat run of samples: not an edge
                else:
                    break
            hull[top] = i
            top += 1
        j = 1
        while j < top - 2:  # narrow flat runs on the string: one edge at the middle
            b, c = hull[j], hull[j + 1]
            flat = abs(zs[c] - zs[b]) <= 1e-9 * (1.0 + abs(zs[b]))
            if flat and xs[c] - xs[b] < min_run_m:
                for i in range(b + 1, c):
                    if abs(zs[i] - zs[b]) > 1e-9 * (1.0 + abs(zs[b])):
                        flat = False
                        break
            if flat and xs[c] - xs[b] < min_run_m:
                hull[j] = (b + c) // 2
                for jj in range(j + 1, top - 1):
                    hull[jj] = hull[jj + 1]
                top -= 1
            else:
                j += 1
        m = top - 2  # interior vertices
        while m > max_edges:  # drop the vertex least above its neighbours' chord
            best, best_j = 1e300, 1
            for j in range(1, top - 1):
                a, b, c = hull[j - 1], hull[j], hull[j + 1]
                chord = zs[a] + (zs[c] - zs[a]) * (xs[b] - xs[a]) / (xs[c] - xs[a])
                if zs[b] - chord < best:
                    best, best_j = zs[b] - chord, j
            for j in range(best_j, top - 1):
                hull[j] = hull[j + 1]
            top -= 1
            m -= 1
        for j in range(max_edges):
            out_index[p, j] = hull[j + 1] - 1 if j < m else -1
        count[p] = m
    return count


def chord_frame(dist_m, height_m, z_tx, z_rx, length_m):
    """Edge positions along the transmitter-receiver chord and heights across it (metres)."""
    theta = np.arctan2(z_rx - z_tx, length_m)[:, None]
    along = dist_m * np.cos(theta) + (height_m - z_tx) * np.sin(theta)
    across = -dist_m * np.sin(theta) + (height_m - z_tx) * np.cos(theta)
    return along, across, np.hypot(length_m, z_rx - z_tx)


def over_the_top_gain(heights, pgrid, tx, rx_points, rx_idx, other_gain, frequency_hz,
                      channel=None, threads=1):  # fmt: skip
    """(len(rx_idx),) path gain over the tops to the receivers ``rx_points[rx_idx]``.

    ``channel`` (ChannelSums or None) gets each path along its taut string: the length from
    the transmitter over every edge to the receiver, arriving from the last edge. ``threads``
    (>= 1) evaluates the blocks of receivers in parallel; the result does not depend on it.
    """
    lam = wavelength_m(frequency_hz)
    out = np.zeros(len(rx_idx))
    tx_m = np.asarray(tx.position_m, dtype=np.float64)
    pts = np.asarray(rx_points, dtype=np.float64)[rx_idx]
    order = np.argsort(np.hypot(pts[:, 0] - tx_m[0], pts[:, 1] - tx_m[1]), kind="stable")

    def block(a):
        """The paths of the receivers ``order[a:a + BLOCK]``, one entry per edge count:
        ``[(receivers (k,) int, gain (k,), path_m (k,), towards (k, 3)), ...]`` (path_m and
        towards None without ``channel``)."""
        sel = order[a : a + BLOCK]
        dist, height, length = sample_profiles(heights, pgrid, tx_m, pts[sel])
        z_rx = pts[sel, 2]
        index = np.full((len(sel), MAX_EDGES), -1, dtype=np.int64)
        n_edges = taut_string(dist, height, tx_m[2], z_rx, length, MAX_EDGES,
                              MIN_TOP_CELLS * pgrid.cell_size_m, index)  # fmt: skip
        rows = np.arange(len(sel))[:, None]
        safe = np.maximum(index, 0)
        along, across, total = chord_frame(dist[rows, safe], height[rows, safe], tx_m[2],
                                           z_rx, length)  # fmt: skip
        d_tx, free_dist = unit(pts[sel] - tx_m)
        free = tx_gain(tx, d_tx) * free_space_path_gain(free_dist, frequency_hz)
        has = index >= 0
        with np.errstate(divide="ignore", invalid="ignore"):
            nu = across * np.sqrt(2.0 * total[:, None] / (lam * along * (total[:, None] - along)))
        nu_main = np.where(has, nu, -np.inf).max(axis=1)
        bound = free * np.abs(single_edge_field(np.where(np.isfinite(nu_main), nu_main, 0))) ** 2
        todo = (n_edges > 0) & (bound >= SIGNIFICANCE * other_gain[rx_idx[sel]])
        found = []
        for n in range(1, MAX_EDGES + 1):
            group = np.flatnonzero(todo & (n_edges == n))
            if not len(group):
                continue
            u = along[group, :n]
            spacing = np.diff(np.concatenate([np.zeros((len(group), 1)), u,
                                              total[group, None]], axis=1), axis=1)  # fmt: skip
            field = guarded_multi_edge_field(np.maximum(spacing, 1e-3), across[group, :n], lam)
            gain = free[group] * np.abs(field) ** 2
            path_m = towards = None
            if channel is not None:
                edge_dist = dist[group[:, None], safe[group, :n]]
                edge_z = height[group[:, None], safe[group, :n]]
                path_m, towards = string_geometry(tx_m, pts[sel[group]], length[group],
                                                  edge_dist, edge_z)  # fmt: skip
            found.append((sel[group], gain, path_m, towards))
        return found

    # blocks run on threads (numpy's large loops and the compiled string release the GIL);
    # each receiver is in one block, and the channel sums are taken in block order, so the
    # result does not depend on ``threads``
    for found in parallel_map(block, range(0, len(order), BLOCK), threads):
        for r, gain, path_m, towards in found:
            out[r] = gain
            if channel is not None:
                channel.add_paths(gain, path_m, towards, rx_idx[r])
    return out


def string_geometry(tx_m, rx_m, horizontal_m, edge_dist_m, edge_z_m):
    """Length of the path from ``tx_m`` (3,) over edges at horizontal distances ``edge_dist_m``
    (k, n) and heights ``edge_z_m`` (k, n) to each receiver ``rx_m`` (k, 3) whose horizontal
    distance is ``horizontal_m`` (k,); and the unit direction from the receiver to the last
    edge. Returns ``(length (k,), towards (k, 3))``."""
    frac = edge_dist_m / np.maximum(horizontal_m, 1e-12)[:, None]
    pts = tx_m[None, None, :] + frac[..., None] * (rx_m[:, None, :] - tx_m[None, None, :])
    pts[..., 2] = edge_z_m
    chain = np.concatenate([np.broadcast_to(tx_m, (len(rx_m), 1, 3)), pts, rx_m[:, None]], 1)
    length = np.linalg.norm(np.diff(chain, axis=1), axis=2).sum(axis=1)
    towards, _ = unit(pts[:, -1] - rx_m)
    return length, towards
