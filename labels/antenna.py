"""Antenna power gain patterns (linear, relative to isotropic) as functions of direction."""

from __future__ import annotations

import numpy as np

#: Patterns whgen knows.
PATTERNS = ("isotropic", "dipole", "sector")

#: Maximum directional gain of the 3GPP TR 38.901 antenna element [dBi] (Table 7.3-1).
SECTOR_MAX_GAIN_DBI = 8.0


def antenna_gain(pattern: str, directions, azimuth_deg: float = 0.0, tilt_deg: float = 0.0):
    """Linear power gain towards each unit direction ``(n, 3)`` (departure direction).

    - ``isotropic``: 1.
    - ``dipole``: vertical half-wave dipole, ``1.641 (cos(pi/2 cos t) / sin t)^2`` with ``t`` the
      angle from the z axis (Balanis, eq. 4-84; 2.15 dBi peak).
    - ``sector``: 3GPP TR 38.901 Table 7.3-1 element, 65 deg beamwidths, 30 dB front-back ratio,
      8 dBi peak, boresight at ``azimuth_deg`` (from +x towards +y) and ``tilt_deg`` below the
      horizon.
    """
    d = np.asarray(directions, dtype=np.float64)
    if pattern == "isotropic":
        return np.ones(len(d))
    zenith = np.arccos(np.clip(d[:, 2], -1.0, 1.0))
    if pattern == "dipole":
        s = np.sin(zenith)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = 1.641 * (np.cos(0.5 * np.pi * np.cos(zenith)) / s) ** 2
        return np.where(s > 1e-9, g, 0.0)
    if pattern == "sector":
        az = np.degrees(np.arctan2(d[:, 1], d[:, 0])) - azimuth_deg
        az = (az + 180.0) % 360.0 - 180.0
        theta = np.degrees(zenith)
        a_v = -np.minimum(12.0 * ((theta - 90.0 - tilt_deg) / 65.0) ** 2, 30.0)
        a_h = -np.minimum(12.0 * (az / 65.0) ** 2, 30.0)
        a_db = SECTOR_MAX_GAIN_DBI - np.minimum(-(a_v + a_h), 30.0)
        return 10.0 ** (a_db / 10.0)
    raise ValueError(f"unknown antenna pattern {pattern!r} (known: {', '.join(PATTERNS)})")
