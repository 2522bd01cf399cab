"""Channel maps beyond path gain: delays, arrival angles and the Rician K-factor per cell.

Every mechanism adds what its paths carry to running sums per receiver (no per-path storage):
power ``P``, ``P l``, ``P l^2`` (unfolded path length ``l = c tau``, metres), ``P cos(phi)``,
``P sin(phi)`` and ``P theta`` (arrival azimuth ``phi`` from +x towards +y, elevation ``theta`` above the
horizon, of the direction from the receiver towards where the wave comes from), the shortest
path that carries power, and the power of the strongest deterministic specular component (the
direct path or one plane image). From them:

* ``mean_delay_s = sum(P tau) / sum(P)`` and ``delay_spread_s = sqrt(sum(P tau^2) / sum(P) -
  mean^2)``: ITU-R P.1407-6 section 2.2 (the power-weighted mean delay and RMS delay spread,
  over every path, no threshold);
* ``aoa_azimuth_deg = arg(sum(P e^{j phi}))`` (circular mean) and ``aoa_elevation_deg`` (the
  power-weighted mean elevation);
* ``angular_spread_deg = sqrt(-2 ln(|sum(P e^{j phi})| / sum(P)))``: the circular angular
  spread of 3GPP TR 38.901 Annex A.1 (azimuth of arrival), 0 for a single path;
* ``k_factor_db = 10 log10(P_strongest / (sum(P) - P_strongest))``: the Rician K-factor, the
  strongest deterministic component over all the rest;
* ``toa_s``: the delay of the earliest path that carries power.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labels.electromagnetics import SPEED_OF_LIGHT_M_S

#: The datasets of a channel map, their units, and the range they are clipped to.
CHANNEL_FIELDS = {
    "toa_s": "s",
    "mean_delay_s": "s",
    "delay_spread_s": "s",
    "aoa_azimuth_deg": "deg, from +x towards +y, in [-180, 180)",
    "aoa_elevation_deg": "deg above the horizon, in [-90, 90]",
    "angular_spread_deg": "deg (3GPP TR 38.901 A.1 circular spread of the azimuth)",
    "k_factor_db": "dB, clipped to [-40, 40]",
}

#: K-factors beyond these are clipped (no deterministic component: -inf; nothing else: +inf).
K_FACTOR_RANGE_DB = (-40.0, 40.0)

#: A mean resultant length below this counts as fully spread (caps the angular spread at
#: sqrt(-2 ln 1e-6) rad = 301 deg).
MIN_RESULTANT = 1e-6


def arrival_angles(directions):
    """Azimuth (rad, from +x towards +y) and elevation (rad) of unit ``directions`` (n, 3), the
    direction from the receiver towards where each wave comes from."""
    d = np.asarray(directions, dtype=np.float64)
    return np.arctan2(d[:, 1], d[:, 0]), np.arcsin(np.clip(d[:, 2], -1.0, 1.0))


#: The order of the rows of :attr:`ChannelSums.moments` (and of the compiled kernels' sums,
#: labels.radio.kernels.add_moments): lengths in metres, angles in radians.
MOMENTS = ("power", "power_length", "power_length2", "power_cos_az", "power_sin_az",
           "power_elevation")  # fmt: skip


@dataclass(eq=False)
class ChannelSums:
    """Running sums per receiver (``n``), see the module docstring.

    Attributes
    ----------
    moments : (6, n) float64
        Path-gain-weighted sums in the order of :data:`MOMENTS` (unfolded path length
        ``l = c tau`` in metres, so the sums stay well scaled).
    earliest_m : (n,) float64, the shortest path that carries power, metres (inf: none)
    strongest : (n,) float64, the path gain of the strongest deterministic component
    """

    moments: np.ndarray
    earliest_m: np.ndarray
    strongest: np.ndarray

    @classmethod
    def zeros(cls, n: int) -> ChannelSums:
        return cls(np.zeros((len(MOMENTS), n)), np.full(n, np.inf), np.zeros(n))

    def add_paths(self, gain, length_m, directions, idx=None, deterministic=False) -> None:
        """Add one path for each of the receivers ``idx`` (repeats allowed; all if None).

        Parameters
        ----------
        gain : (k,) linear path gain (0: no path, not counted)
        length_m : (k,) unfolded path length, metres
        directions : (k, 3) unit vectors from the receiver towards the arriving wave
        idx : (k,) int receiver indices, or None for all ``n`` in order
        deterministic : a specular component of its own (the direct path, a plane image), a
            candidate for the K-factor's strongest component
        """
        idx = np.arange(self.moments.shape[1]) if idx is None else np.asarray(idx)
        p = np.asarray(gain, dtype=np.float64)
        has = p > 0
        if not has.any():
            return
        idx, p = idx[has], p[has]
        length = np.asarray(length_m, dtype=np.float64)[has]
        az, el = arrival_angles(np.asarray(directions)[has])
        rows = (p, p * length, p * length**2, p * np.cos(az), p * np.sin(az), p * el)
        for r, val in enumerate(rows):
            np.add.at(self.moments[r], idx, val)
        np.minimum.at(self.earliest_m, idx, length)
        if deterministic:
            np.maximum.at(self.strongest, idx, p)

    def add_moments(self, moments, earliest_m=None) -> None:
        """Add Monte-Carlo sums: ``moments`` (6, n) in the order of :data:`MOMENTS` and the
        shortest lengths (n,) found (inf: none)."""
        self.moments += np.asarray(moments, dtype=np.float64)
        if earliest_m is not None:
            np.minimum(self.earliest_m, earliest_m, out=self.earliest_m)

    def at_least(self, length_m) -> None:
        """No path is shorter than the straight line, ``length_m`` (n,): the photon map places
        a diffuse event anywhere on its patch, so its shortest diffuse path can come out up to
        a patch's size early; clamp it."""
        np.maximum(self.earliest_m, length_m, out=self.earliest_m)

    def add(self, other: ChannelSums) -> None:
        """Add the sums of ``other`` (another transmitter of one simulcast channel)."""
        self.moments += other.moments
        np.minimum(self.earliest_m, other.earliest_m, out=self.earliest_m)
        np.maximum(self.strongest, other.strongest, out=self.strongest)

    def maps(self, shape, valid) -> dict:
        """The channel maps (see :data:`CHANNEL_FIELDS`), float32 ``shape``, NaN where not
        ``valid`` or no power arrives (``toa_s`` also where no path of the cell's own arrived)."""
        p, pl, pl2, pc, ps, pe = self.moments
        ok = np.asarray(valid).ravel() & (p > 0)
        safe = np.where(ok, p, 1.0)
        c = SPEED_OF_LIGHT_M_S
        mean_m = pl / safe
        # ITU-R P.1407-6 s. 2.2: sigma^2 = sum(P tau^2) / sum(P) - mean^2 (clamped: rounding)
        spread_m = np.sqrt(np.maximum(pl2 / safe - mean_m**2, 0.0))
        resultant = np.hypot(pc, ps) / safe
        az = np.degrees(np.arctan2(ps, pc))
        az = np.where(az >= 180.0, az - 360.0, az)
        # 3GPP TR 38.901 Annex A.1 circular spread: sqrt(-2 ln |sum P e^{j phi} / sum P|)
        angular = np.degrees(np.sqrt(-2.0 * np.log(np.clip(resultant, MIN_RESULTANT, 1.0))))
        rest = p - self.strongest
        with np.errstate(divide="ignore", invalid="ignore"):
            k = 10 * np.log10(self.strongest / rest)
        k = np.where(self.strongest <= 0, K_FACTOR_RANGE_DB[0], k)
        k = np.where(
            (self.strongest > 0) & (rest <= self.strongest * 1e-12), K_FACTOR_RANGE_DB[1], k
        )
        # a cell whose power came only through the local mean (its neighbours' rays; with very
        # few rays) has no path of its own: no earliest arrival (NaN, not +inf)
        out = {
            "toa_s": np.where(np.isfinite(self.earliest_m), self.earliest_m / c, np.nan),
            "mean_delay_s": mean_m / c,
            "delay_spread_s": spread_m / c,
            "aoa_azimuth_deg": az,
            "aoa_elevation_deg": np.degrees(pe / safe),
            "angular_spread_deg": angular,
            "k_factor_db": np.clip(np.nan_to_num(k, nan=K_FACTOR_RANGE_DB[0]), *K_FACTOR_RANGE_DB),
        }
        return {name: np.where(ok, v, np.nan).reshape(shape).astype(np.float32)
                for name, v in out.items()}  # fmt: skip
