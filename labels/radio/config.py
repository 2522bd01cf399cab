"""Radio label settings: transmitters and the propagation model's switches."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from labels.antenna import PATTERNS
from labels.errors import Validated, is_finite_number, position_problem, refusing_renamed


def _finite(obj, names):
    for name in names:
        value = getattr(obj, name)
        if not is_finite_number(value):
            yield name, f"must be a finite number, got {value!r}"


@dataclass(frozen=True)
class Transmitter(Validated):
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

    def _normalise(self):
        object.__setattr__(self, "position_m", tuple(float(v) for v in self.position_m))

    def _problems(self):
        if (problem := position_problem(self.position_m, 3, "three finite numbers")) is not None:
            yield problem
        yield from _finite(self, ("power_dbm", "azimuth_deg", "tilt_deg"))
        if self.antenna not in PATTERNS:
            yield "antenna", f"must be one of {', '.join(PATTERNS)}, got {self.antenna!r}"


#: Largest ``max_depth``: each depth costs about one cast per live ray.
MAX_DEPTH = 10
#: Largest local-mean window (metres): 40 wavelengths at 3.5 GHz is 3.4 m.
MAX_LOCAL_MEAN_M = 10.0
#: Largest ``gather_rays`` (per receiver: 16k receivers x 4096 rays is 64 M gather rays).
MAX_GATHER_RAYS = 4096
#: Largest ``sbr_rays`` (about 8 GB of ray state beyond this).
MAX_SBR_RAYS = 50_000_000


@refusing_renamed
@dataclass(frozen=True)
class RadioConfig(Validated):
    """The propagation model. Every mechanism can be switched off.

    Parameters
    ----------
    frequency_hz : carrier frequency (default 3.5 GHz); must lie in every material's range.
    rx_height_m : receiver (robot antenna) height above the floor (default 1.5 m).
    direct : line-of-sight / direct path with free-space loss (Friis), deterministic.
    transmission : loss through obstacles (P.2040 slab formula) on every path, the ray going
        straight on; off: every obstacle blocks.
    image_order : specular reflections off the large planes (floor, ceiling, walls) up to this
        order by the image method (deterministic, noise-free); higher orders come from SBR.
    max_depth : most surfaces any path meets (reflections, diffuse scattering, each face of a
        solid it crosses, a sheet), as Sionna RT's ``max_depth``: the direct path crosses at
        most ``max_depth`` surfaces, a plane image reflects ``k`` times and crosses the rest.
    sbr_rays : forward rays of the Monte-Carlo part (Sionna RT's ``samples_per_tx``); 0
        disables it.
    gather_rays : directions each receiver gathers diffusely scattered power from.
    scattering_coefficient : one effective-roughness scattering coefficient ``S`` in [0, 1]
        for every material (0: specular only), or None for each material's own
        (``labels.materials``).
    local_mean_m : side of the window (metres) over which the Monte-Carlo power of receivers
        with the same overhead cover is pooled into a local mean (see
        :mod:`labels.radio.local_mean`); 0 keeps per-cell estimates.
    diffraction : edge diffraction into the shadows (see :mod:`labels.radio.diffraction`).
    channel : also compute the channel maps (delays, arrival angles, K-factor per cell; see
        :mod:`labels.radio.channel`) from the same paths, as running sums.
    coherent : add the deterministic specular paths as complex fields (vertical polarisation:
        TM on horizontal surfaces, TE on vertical ones) instead of in power; the Monte-Carlo
        and diffracted parts always add in power.
    rss_floor_dbm, rss_max_dbm : clipping range of ``rqmap``.
    seed : seed of the Monte-Carlo part when no generator is passed.
    """

    frequency_hz: float = 3.5e9
    rx_height_m: float = 1.5
    direct: bool = True
    transmission: bool = True
    image_order: int = 1
    max_depth: int = 5
    sbr_rays: int = 2_000_000
    gather_rays: int = 128
    scattering_coefficient: float | None = None
    local_mean_m: float = 2.0
    diffraction: bool = True
    channel: bool = True
    coherent: bool = False
    rss_floor_dbm: float = -120.0
    rss_max_dbm: float = -40.0
    seed: int = 0

    #: Settings of earlier versions, refused with the one that replaced them (here and as
    #: label-set keys).
    RENAMED: ClassVar[dict[str, str]] = {
        "sbr_depth": "no longer a setting: replaced by max_depth (surfaces a path meets, as "
        "Sionna RT's max_depth; default 5)",
        "max_crossings": "no longer a setting: replaced by max_depth (every path meets at most "
        "max_depth surfaces; crossing a solid meets two)",
    }

    def _problems(self):
        numbers = ("frequency_hz", "rx_height_m", "rss_floor_dbm", "rss_max_dbm", "local_mean_m")
        bad = list(_finite(self, numbers))
        yield from bad
        if not bad:
            if self.frequency_hz <= 0:
                yield "frequency_hz", f"must be > 0, got {self.frequency_hz!r}"
            if self.rx_height_m <= 0:
                yield "rx_height_m", f"must be > 0, got {self.rx_height_m!r}"
            if self.rss_max_dbm <= self.rss_floor_dbm:
                yield "rss_max_dbm", "must be greater than rss_floor_dbm"
            if not 0.0 <= self.local_mean_m <= MAX_LOCAL_MEAN_M:
                yield "local_mean_m", (f"must be in [0, {MAX_LOCAL_MEAN_M}] metres, "
                                       f"got {self.local_mean_m!r}")  # fmt: skip
        for name in ("image_order", "max_depth", "sbr_rays", "gather_rays", "seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                yield name, f"must be an integer >= 0, got {value!r}"
        if isinstance(self.image_order, int) and self.image_order > 4:
            yield (
                "image_order",
                f"must be <= 4 (36 paths at order 2, 726 at 4), got {self.image_order}",
            )
        if isinstance(self.max_depth, int) and self.max_depth > MAX_DEPTH:
            yield "max_depth", f"must be <= {MAX_DEPTH}, got {self.max_depth}"
        if isinstance(self.gather_rays, int) and not 1 <= self.gather_rays <= MAX_GATHER_RAYS:
            yield "gather_rays", f"must be in 1..{MAX_GATHER_RAYS}, got {self.gather_rays}"
        if isinstance(self.sbr_rays, int) and self.sbr_rays > MAX_SBR_RAYS:
            yield "sbr_rays", f"must be <= {MAX_SBR_RAYS:.0e}, got {self.sbr_rays}"
        s = self.scattering_coefficient
        if s is not None and (
            isinstance(s, bool) or not isinstance(s, (int, float)) or not 0.0 <= s <= 1.0
        ):
            yield "scattering_coefficient", f"must be a number in [0, 1] or null, got {s!r}"
        for name in ("direct", "transmission", "diffraction", "channel", "coherent"):
            if not isinstance(getattr(self, name), bool):
                yield name, f"must be true or false, got {getattr(self, name)!r}"
