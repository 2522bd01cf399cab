"""The Monte-Carlo receiver: a thin slab around the receiver plane, scored by track length.

Each ray carries a power (a fraction of the transmit power). The power density in a volume
``V`` is ``sum_rays P_ray * l / V``, with ``l`` the length of the ray inside ``V`` (the
track-length estimator of particle transport; unbiased for the volume's mean). whgen's volumes
are the grid cells extruded to a slab of thickness ``RX_SLAB_CELLS * cell_size_m`` centred on
the receiver height, less what solids fill of it. A ray crossing the slab at angle ``theta``
from its normal scores ``P h / cos(theta) / (A h) = P / (A cos(theta))``: the receiver-plane
estimator Sionna RT uses, but bounded at grazing incidence, where the plane estimator's
``1 / cos(theta)`` has infinite variance. An isotropic antenna then receives the density
times ``lambda^2 / (4 pi)``.
"""

from __future__ import annotations

import numpy as np

from raytrace import GridSpec

from . import kernels

#: Slab thickness in cell sizes (0.5: 0.2 m at 128 px over 50 m).
RX_SLAB_CELLS = 0.5

#: A ray's track inside the slab is scored in pieces at most this many cells long in plan,
#: each in the cell of its midpoint.
PIECE_CELLS = 0.5

#: Longest segment scored for a ray that leaves the scene (metres): it can cross the slab only
#: inside the grid, so any length beyond the grid's diagonal is as good as infinite.
ESCAPE_LENGTH_M = 1e4


def under_cover(clearance_m, cell_size_m: float) -> np.ndarray:
    """Receivers whose upward clearance (metres, NaN where not valid) is below half the slab:
    part of their slab lies inside what covers them, so their estimate is the mean over its
    free part below (the benchmarks report these cells apart)."""
    return np.nan_to_num(clearance_m, nan=np.inf) < 0.5 * RX_SLAB_CELLS * cell_size_m


class ReceiverSlab:
    """Running sums of the power rays carry through each receiver cell.

    Parameters
    ----------
    grid : GridSpec of the receivers
    height_m : receiver height, metres (world frame)
    local_origin_m : (3,) metres, the world position of the frame the rays are given in
    free_height_m : (ny * nx,) float, metres
        The part of each cell's slab thickness not inside a solid (0 where all of it is).
    channel : bool
        Also keep the channel sums per cell: ``moments`` (ny * nx, 6), the power-weighted
        sums of :func:`labels.radio.kernels.add_moments` (lengths in metres), and the shortest
        unfolded length scored, ``earliest_m``.
    """

    def __init__(self, grid: GridSpec, height_m: float, local_origin_m, free_height_m,
                 channel: bool = False):  # fmt: skip
        self.grid = grid
        self.thickness_m = RX_SLAB_CELLS * grid.cell_size_m
        off = np.asarray(local_origin_m, dtype=np.float64)
        self._z_lo = float(height_m - off[2] - 0.5 * self.thickness_m)
        self._z_hi = float(height_m - off[2] + 0.5 * self.thickness_m)
        self._x0 = float(grid.x_min_m - off[0])
        self._y0 = float(grid.y_min_m - off[1])
        self.free_height_m = np.asarray(free_height_m, dtype=np.float64)
        n = grid.nx * grid.ny
        self.power = np.zeros(n)  # sum of P * track length, per cell
        self.moments = np.zeros((n, 6) if channel else (0, 0))
        self.earliest_m = np.full(n if channel else 0, np.inf)
        self.crossings = 0

    def add(self, origins, directions, distance_m, triangle, weights, path_m, scored) -> None:
        """Score the segments of the rays where ``scored`` from their origin to their hit.

        Parameters
        ----------
        origins, directions : (n, 3) float32 in the local frame / unit
        distance_m : (n,) float32, metres to each ray's hit
        triangle : (n,) int32, the hit triangle; -1: the ray left the scene (scored to
            :data:`ESCAPE_LENGTH_M`)
        weights : (n,) float64, the power each ray carries (fraction of transmit power)
        path_m : (n,) float64, unfolded length from the transmitter to each origin, metres
        scored : (n,) bool
        """
        if len(origins):
            self.crossings += kernels.slab_tally(
                origins, directions, distance_m, triangle, weights, path_m, scored,
                ESCAPE_LENGTH_M, self._z_lo, self._z_hi, self._x0, self._y0,
                self.grid.cell_size_m, self.grid.nx, self.grid.ny, PIECE_CELLS, self.power,
                self.moments, self.earliest_m,
            )  # fmt: skip

    def path_gain(self, wavelength_m: float) -> np.ndarray:  # per cell, no local mean
        """(ny * nx,) float64: power density per unit transmit power times ``lambda^2 / 4 pi``
        (0 where no free volume)."""
        volume = self.grid.cell_size_m**2 * self.free_height_m
        with np.errstate(divide="ignore", invalid="ignore"):
            density = np.where(volume > 0, self.power / volume, 0.0)
        return density * wavelength_m**2 / (4.0 * np.pi)
