"""Straight-down first hits on axis-aligned boxes, exactly, without casting rays.

A ray pointing straight down from height ``start_z`` at a cell centre ``(x, y)`` first meets
the top face of the highest box whose closed footprint ``[x_lo, x_hi] x [y_lo, y_hi]`` contains
``(x, y)`` and whose top is not above ``start_z``: the vertical faces are parallel to the ray
and the bottom face lies behind the top face. So the height map of a set of boxes is a 2-D
"max of tops" over their footprints, which a compiled loop fills in well under a millisecond
for a default 128 px frame (about 2 000 boxes; the cost grows with the cells the footprints
cover), where building an Embree scene of their top faces and casting one ray per cell costs
several milliseconds (the depth frames of ``whgen scenes``).

The heights are the boxes' top coordinates themselves, exact. Embree returns the same surface
on the warehouse's frames (tested), but its distance comes from a hardware reciprocal estimate
refined once (``rcpps`` + Newton in ``rcp()``), up to about 1.5 float32 units in the last place
from the exact distance (tested to 2), and the estimate may differ between CPU makes. The
footprint test compares float64 cell centres with the boxes' float32 edges; Embree sees the
centres rounded to float32 in its local frame, so a box edge within that rounding of a cell
centre that float32 cannot hold exactly can be on the other side for Embree (none in the
generated scenes tested; docs/performance.md).
"""

from __future__ import annotations

import functools

import numpy as np

from .grid import GridSpec


def _max_tops(lower, upper, xc, yc, start_z, out):  # pragma: no cover (compiled)
    """``out[r, c] = max(out[r, c], top)`` over every box whose closed footprint holds the
    centre ``(xc[c], yc[r])`` (``xc``, ``yc`` ascending) and whose top is <= ``start_z``."""
    for b in range(len(lower)):
        top = upper[b, 2]
        # A box with no area in plan gives Embree two degenerate triangles, which it never hits.
        if top > start_z or not (lower[b, 0] < upper[b, 0] and lower[b, 1] < upper[b, 1]):
            continue
        c0 = np.searchsorted(xc, lower[b, 0], side="left")
        c1 = np.searchsorted(xc, upper[b, 0], side="right")
        r0 = np.searchsorted(yc, lower[b, 1], side="left")
        r1 = np.searchsorted(yc, upper[b, 1], side="right")
        for r in range(r0, r1):
            for c in range(c0, c1):
                if top > out[r, c]:
                    out[r, c] = top
    return out


@functools.lru_cache(maxsize=1)
def _compiled():
    """:func:`_max_tops` compiled (numba loads on the first depth map, not on import: importing
    whgen's configuration, and so every command, must not pay for it)."""
    import numba

    return numba.njit(cache=True, nogil=True)(_max_tops)


def boxes_height_below(lower_m, upper_m, grid: GridSpec, start_z_m: float) -> np.ndarray:
    """Height of the first box top straight below ``start_z_m`` at each cell centre.

    Parameters
    ----------
    lower_m, upper_m : (m, 3) float, metres
        Min and max corners of axis-aligned boxes (float32 boxes are widened to float64
        exactly).
    grid : GridSpec
        Cell centres ``x_min + (col + 0.5) * cell``, ``y_min + (row + 0.5) * cell``.
    start_z_m : float, metres
        Where the rays start; boxes whose top is higher are not seen (a ray starting inside a
        box meets none of its up-facing faces).

    Returns
    -------
    (ny, nx) float64, metres
        The highest top over each cell centre; ``-inf`` where no box covers it.
    """
    lower = np.ascontiguousarray(lower_m, dtype=np.float64).reshape(-1, 3)
    upper = np.ascontiguousarray(upper_m, dtype=np.float64).reshape(-1, 3)
    if lower.shape != upper.shape:
        raise ValueError(f"lower_m {lower.shape} and upper_m {upper.shape} differ in shape")
    out = np.full(grid.shape, -np.inf)
    if len(lower):
        _compiled()(lower, upper, grid.x_centers_m, grid.y_centers_m, float(start_z_m), out)
    return out
