"""Helpers shared by the radio path mechanisms."""

from __future__ import annotations

import numpy as np

from labels.antenna import antenna_gain
from labels.electromagnetics import free_space_path_gain, wavelength_m


def tx_gain(tx, directions) -> np.ndarray:
    """Linear antenna power gain of transmitter ``tx`` towards unit ``directions`` (n, 3)."""
    return antenna_gain(tx.antenna, directions, tx.azimuth_deg, tx.tilt_deg)


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    n = np.sqrt(np.einsum("ij,ij->i", v, v))
    return v / np.where(n > 0, n, 1.0)[:, None], n


def path_gain(tx, departure_dirs, distance_m, frequency_hz):
    """Friis path gain ``G_tx (lambda / 4 pi d)^2`` of a path of (unfolded) length ``distance_m``
    leaving ``tx`` along ``departure_dirs``, and its field ``sqrt(gain) exp(-j k d)``."""
    d = np.maximum(np.asarray(distance_m, dtype=np.float64), 1e-6)
    g = tx_gain(tx, departure_dirs) * free_space_path_gain(d, frequency_hz)
    k = 2 * np.pi / wavelength_m(frequency_hz)
    return g, np.sqrt(g) * np.exp(-1j * k * d)


def line_of_sight_gain(tx, points, frequency_hz):
    """:func:`path_gain` of the straight path to each point.

    Returns gain (n,), field (n,) complex, unit directions (n, 3), distances (n,).
    """
    d, dist = unit(points - np.asarray(tx.position_m))
    g, f = path_gain(tx, d, dist, frequency_hz)
    return g, f, d, dist
