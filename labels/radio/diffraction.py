"""Knife-edge diffraction over obstacle tops: the Bullington equivalent edge.

The obstacle profile between transmitter and receiver is read from the scene's height map (the
top of the highest surface below the ceiling at each cell centre), so rack and goods tops are
the edges. All obstacles of a path are replaced by one knife edge where the steepest line from
the transmitter over the profile meets the steepest line from the receiver (the Bullington
construction of ITU-R P.526-15 section 4.5 / P.1812); its loss is ``J(nu)`` of P.526-15 eq. (31).
For a clear path the edge is the profile point of largest ``nu`` (sub-path clearance loss).
Only over-the-top diffraction is modelled, not around vertical edges; a single equivalent edge
underestimates the loss of several well separated obstacles (Deygout would overestimate it).
"""

from __future__ import annotations

import numpy as np

from labels.electromagnetics import knife_edge_loss_db, wavelength_m
from raytrace import GridSpec
from raytrace.crossings import SELF_HIT_OFFSET_M

#: Profile samples per cell length along the path (rack rows are ~6 cells wide at 128 px).
SAMPLES_PER_CELL = 1.5
#: Receivers processed per vectorised block (bounds memory at block x samples doubles).
BLOCK = 1024


#: Largest side of the height-map grid (cells).
MAX_PROFILE_CELLS = 2048


def profile_grid(scene, grid: GridSpec, points) -> GridSpec:
    """The receivers' grid extended by whole cells to cover the room (or the mesh) and
    ``points``, so that every transmitter-receiver profile lies on it and the profile is
    sampled at the same cell centres as the receivers."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if scene.bounds_m is not None:
        lo = np.minimum(np.asarray(scene.bounds_m[0][:2], dtype=np.float64), pts[:, :2].min(0))
        hi = np.maximum(np.asarray(scene.bounds_m[1][:2], dtype=np.float64), pts[:, :2].max(0))
    else:
        v = scene.mesh.vertices[:, :2].astype(np.float64)
        both = np.concatenate([v, pts[:, :2]]) if len(v) else pts[:, :2]
        lo, hi = both.min(0), both.max(0)
    c = grid.cell_size_m
    g_lo = np.array([grid.x_min_m, grid.y_min_m])
    g_hi = g_lo + c * np.array([grid.nx, grid.ny])
    pad_lo = np.maximum(np.ceil((g_lo - lo) / c - 1e-9), 0).astype(int)
    pad_hi = np.maximum(np.ceil((hi - g_hi) / c - 1e-9), 0).astype(int)
    nx, ny = grid.nx + pad_lo[0] + pad_hi[0], grid.ny + pad_lo[1] + pad_hi[1]
    if max(nx, ny) > MAX_PROFILE_CELLS:  # very fine receiver grids: a coarser profile
        cell = float((hi - lo).max()) / MAX_PROFILE_CELLS
        return GridSpec(float(lo[0]), float(lo[1]), cell,
                        int(np.ceil((hi[0] - lo[0]) / cell)), int(np.ceil((hi[1] - lo[1]) / cell)))  # fmt: skip
    x0, y0 = g_lo - c * pad_lo
    return GridSpec(float(x0), float(y0), c, int(nx), int(ny))


def height_map_m(scene, grid: GridSpec) -> np.ndarray:
    """(ny, nx) float64, metres: height of the first surface seen straight down from just
    below the ceiling (the room's top plane) at each cell centre, ignoring the scene's
    ``overhead`` triangles (a scanned ceiling), and the top of vertical open sheets in the
    cells they cross; 0 where nothing is hit."""
    if scene.bounds_m is not None:
        top = float(scene.bounds_m[1][2]) - 10 * SELF_HIT_OFFSET_M
    else:
        top = float(scene.mesh.vertices[:, 2].max()) + 1.0 if scene.mesh.n_triangles else 1.0
    x, y = grid.cell_centers_m()
    o = np.stack([x.ravel(), y.ravel(), np.full(x.size, top)], axis=1)
    d = np.tile([0.0, 0.0, -1.0], (len(o), 1))
    hits = scene.profile_caster.first_hit(o, d)
    h = np.where(hits.hit, top - hits.distance_m, 0.0).reshape(grid.shape)
    # vertical sheets (a scanned partition) are invisible from above but are obstacles
    h = np.maximum(h, np.minimum(scene.vertical_sheet_heights(grid), top))
    return np.maximum(h, 0.0)


def _sample(heights, grid, x, y):
    col = np.floor((x - grid.x_min_m) / grid.cell_size_m).astype(np.int64)
    row = np.floor((y - grid.y_min_m) / grid.cell_size_m).astype(np.int64)
    ok = (col >= 0) & (col < grid.nx) & (row >= 0) & (row < grid.ny)
    return np.where(ok, heights[np.clip(row, 0, grid.ny - 1), np.clip(col, 0, grid.nx - 1)], 0.0)


def diffraction_loss_db(heights, grid: GridSpec, tx_m, rx_m, frequency_hz) -> np.ndarray:
    """(n,) Bullington knife-edge loss [dB] from ``tx_m`` (3,) to every receiver ``rx_m`` (n, 3).

    With ``d`` the distance from the transmitter along the path, ``D`` the path length and
    ``h(d)`` the profile: ``S_t = max (h - z_t) / d``, ``S_r = max (h - z_r) / (D - d)``,
    ``S_tr = (z_r - z_t) / D``. If ``S_t < S_tr`` the path is clear and
    ``nu = max (h - z_los) sqrt(2 D / (lambda d (D - d)))``; otherwise the edge sits at
    ``d_b = (z_r - z_t + S_r D) / (S_t + S_r)``, ``h_b = z_t + S_t d_b`` and ``nu`` is that of
    a knife edge of height ``h_b`` above the line at ``d_b`` (P.526-15 eq. (26)).
    """
    tx = np.asarray(tx_m, dtype=np.float64)
    rx = np.asarray(rx_m, dtype=np.float64)
    lam = wavelength_m(frequency_hz)
    horiz = np.hypot(rx[:, 0] - tx[0], rx[:, 1] - tx[1])
    order = np.argsort(horiz, kind="stable")  # blocks of similar length share a sample count
    loss = np.zeros(len(rx))
    for a in range(0, len(rx), BLOCK):
        sel = order[a : a + BLOCK]
        n_s = int(np.clip(np.ceil(SAMPLES_PER_CELL * horiz[sel].max() / grid.cell_size_m), 8, 4096))
        s = (np.arange(n_s) + 0.5) / n_s
        r = rx[sel]
        dist = np.linalg.norm(r - tx, axis=1)[:, None]  # D
        x = tx[0] + s[None, :] * (r[:, 0:1] - tx[0])
        y = tx[1] + s[None, :] * (r[:, 1:2] - tx[1])
        h = _sample(heights, grid, x, y)
        d = s[None, :] * dist
        dr = dist - d
        zt, zr = tx[2], r[:, 2:3]
        s_t = ((h - zt) / d).max(axis=1, keepdims=True)
        s_r = ((h - zr) / dr).max(axis=1, keepdims=True)
        s_tr = (zr - zt) / dist
        # clear path: the profile point of largest nu
        z_los = zt + s[None, :] * (zr - zt)
        nu_clear = ((h - z_los) * np.sqrt(2.0 * dist / (lam * d * dr))).max(axis=1)
        # obstructed: the Bullington point
        with np.errstate(divide="ignore", invalid="ignore"):
            d_b = (zr - zt + s_r * dist) / (s_t + s_r)
        d_b = np.clip(np.nan_to_num(d_b, nan=0.5 * dist), 1e-6 * dist, (1 - 1e-6) * dist)
        h_b = zt + s_t * d_b
        z_line = zt + (zr - zt) * d_b / dist
        nu_b = ((h_b - z_line) * np.sqrt(2.0 * dist / (lam * d_b * (dist - d_b))))[:, 0]
        nu = np.where((s_t < s_tr)[:, 0], nu_clear, nu_b)
        loss[sel] = knife_edge_loss_db(nu)
    return loss
