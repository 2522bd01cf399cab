"""Radio label settings: transmitters and the propagation model's switches."""

from __future__ import annotations

import math
from dataclasses import dataclass

from labels.antenna import PATTERNS
from labels.errors import LabelConfigError


def _finite(obj, names):
    for name in names:
        value = getattr(obj, name)
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            yield name, f"must be a finite number, got {value!r}"


@dataclass(frozen=True)
class Transmitter:
    """One transmitter.

    Parameters
    ----------
    position_m : (x, y, z) metres
    power_dbm : float
        Transmit power (the paper uses 5 dBm).
    antenna : {"isotropic", "dipole", "sector"}
    azimuth_deg, tilt_deg : boresight of the sector pattern (from +x towards +y; below horizon)
    """

    position_m: tuple[float, float, float]
    power_dbm: float = 5.0
    antenna: str = "isotropic"
    azimuth_deg: float = 0.0
    tilt_deg: float = 0.0

    def __post_init__(self):
        problems = []
        pos = tuple(self.position_m)
        if len(pos) != 3 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
            for v in pos
        ):
            problems.append(
                ("position_m", f"must be three finite numbers, got {self.position_m!r}")
            )
        else:
            object.__setattr__(self, "position_m", tuple(float(v) for v in pos))
        problems += list(_finite(self, ("power_dbm", "azimuth_deg", "tilt_deg")))
        if self.antenna not in PATTERNS:
            problems.append(
                ("antenna", f"must be one of {', '.join(PATTERNS)}, got {self.antenna!r}")
            )
        if problems:
            raise LabelConfigError(problems)


@dataclass(frozen=True)
class RadioConfig:
    """The propagation model. Every mechanism can be switched off.

    Parameters
    ----------
    frequency_hz : carrier frequency (default 3.5 GHz); must lie in every material's range.
    rx_height_m : receiver (robot antenna) height above the floor (default 1.5 m).
    direct : line-of-sight / direct path with free-space loss (Friis).
    transmission : loss through obstacles on every deterministic path (P.2040 slab formula);
        off: any obstacle blocks the path.
    image_order : specular reflections off the large planes (floor, ceiling, walls) up to this
        order, by the image method (deterministic).
    diffraction : knife-edge diffraction (ITU-R P.526, Deygout with up to three edges) over the
        height profile between transmitter and receiver, for receivers without line of sight.
    sbr_rays, sbr_depth : shoot-and-bounce rays for reflections off objects (racks, goods,
        people; mixed with the planes), up to ``sbr_depth`` bounces; ``sbr_rays=0`` disables.
    coherent : add the deterministic paths as complex fields (vertical polarisation: TM on
        horizontal surfaces, TE on vertical ones) instead of in power. SBR is always incoherent.
    max_crossings : deterministic paths crossing more than this many solids are dropped (each
        goods box costs several dB; see the README).
    rss_floor_dbm, rss_max_dbm : clipping range of ``rqmap``.
    seed : rotation of the SBR ray lattice (the Monte-Carlo part's only randomness).
    """

    frequency_hz: float = 3.5e9
    rx_height_m: float = 1.5
    direct: bool = True
    transmission: bool = True
    image_order: int = 1
    diffraction: bool = True
    sbr_rays: int = 100_000
    sbr_depth: int = 2
    coherent: bool = False
    max_crossings: int = 12
    rss_floor_dbm: float = -120.0
    rss_max_dbm: float = -40.0
    seed: int = 0

    def __post_init__(self):
        problems = list(
            _finite(self, ("frequency_hz", "rx_height_m", "rss_floor_dbm", "rss_max_dbm"))
        )
        if not problems:
            if self.frequency_hz <= 0:
                problems.append(("frequency_hz", f"must be > 0, got {self.frequency_hz!r}"))
            if self.rss_max_dbm <= self.rss_floor_dbm:
                problems.append(("rss_max_dbm", "must be greater than rss_floor_dbm"))
        for name in ("image_order", "sbr_rays", "sbr_depth", "max_crossings", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                problems.append((name, f"must be an integer >= 0, got {value!r}"))
        if isinstance(self.image_order, int) and self.image_order > 4:
            problems.append(
                (
                    "image_order",
                    f"must be <= 4 (36 paths at order 2, 726 at 4), got {self.image_order}",
                )
            )
        for name in ("direct", "transmission", "diffraction", "coherent"):
            if not isinstance(getattr(self, name), bool):
                problems.append((name, f"must be true or false, got {getattr(self, name)!r}"))
        if problems:
            raise LabelConfigError(problems)
