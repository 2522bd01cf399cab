"""Per-scene draws of the transmitter, lamps and heat sources (the ``draws`` section).

With every key at its default the section is off: nothing is drawn, scene shards hold no
``draws/`` group, and the section is left out of the stored configuration (so the datasets of
existing presets stay byte-identical). Label sets use the draws with ``tx: [scene]`` (radio),
``lights: scene`` (light) and ``sources: scene`` (heat); see docs/scene-model.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from warehouse_gen.seeding import DRAW_KINDS

from .base import Config

#: Most lamps or heat sources one scene may draw (the stored arrays are padded to the count's
#: upper bound with NaN rows).
MAX_COUNT = 32


def _range_problems(obj, key: str, integer: bool, minimum: float):
    """``[lo, hi]`` (or ``[]``: off) with ``minimum <= lo <= hi``."""
    value = getattr(obj, key)
    if not value:
        return
    if len(value) != 2 or value[0] > value[1]:
        yield key, f"must be [lo, hi] with lo <= hi (or [] for off), got {list(value)}"
    elif (value[0] < minimum or value[1] > MAX_COUNT) if integer else value[0] <= minimum:
        bound = f"in [{minimum}, {MAX_COUNT}]" if integer else f"> {minimum}"
        yield key, f"must be {bound}, got {list(value)}"


@dataclass(frozen=True)
class TxDrawsConfig(Config):
    """The transmitter of each scene: ``height_m`` ``[lo, hi]`` (uniform) above the floor, at
    an (x, y) drawn uniformly in free space; ``[]``: no transmitter is drawn."""

    height_m: tuple[float, ...] = ()

    def _problems(self):
        yield from _range_problems(self, "height_m", False, 0.0)

    @property
    def enabled(self) -> bool:
        return bool(self.height_m)


@dataclass(frozen=True)
class LampDrawsConfig(Config):
    """The lamps of each scene: ``count`` ``[lo, hi]`` lamps (an integer, inclusive), each at
    an (x, y) drawn uniformly in free space, ``below_ceiling_m`` under the ceiling."""

    count: tuple[int, ...] = ()
    below_ceiling_m: float = 0.5

    def _problems(self):
        yield from _range_problems(self, "count", True, 1)
        if not self.below_ceiling_m >= 0:
            yield "below_ceiling_m", f"must be >= 0, got {self.below_ceiling_m!r}"

    @property
    def enabled(self) -> bool:
        return bool(self.count)


@dataclass(frozen=True)
class HeatDrawsConfig(Config):
    """The heat sources of each scene: ``count`` ``[lo, hi]`` sources on the floor, each at an
    (x, y) drawn uniformly in free space with a power ``power_w_per_m`` ``[lo, hi]`` (uniform,
    W per metre of height, as :class:`labels.HeatSource`)."""

    count: tuple[int, ...] = ()
    power_w_per_m: tuple[float, ...] = (20.0, 100.0)

    def _problems(self):
        yield from _range_problems(self, "count", True, 1)
        if self.enabled and not self.power_w_per_m:
            yield "power_w_per_m", "must be [lo, hi] watts per metre when sources are drawn"
        yield from _range_problems(self, "power_w_per_m", False, 0.0)

    @property
    def enabled(self) -> bool:
        return bool(self.count)


@dataclass(frozen=True)
class DrawsConfig(Config):
    """Per-scene draws (each sequence, i.e. each base scene and variant, draws its own from
    stream ``STREAM_DRAWS`` of :mod:`warehouse_gen.seeding`). "Free space" is the room less
    ``clearance_m`` from every wall and from the floor footprint of every rack and pallet;
    a point is drawn again until it is free, up to ``tries`` times (then generation fails,
    naming the scene)."""

    tx: TxDrawsConfig = field(default_factory=TxDrawsConfig)
    lamps: LampDrawsConfig = field(default_factory=LampDrawsConfig)
    heat_sources: HeatDrawsConfig = field(default_factory=HeatDrawsConfig)
    clearance_m: float = 0.5
    tries: int = 10_000

    def _problems(self):
        if not 0 <= self.clearance_m <= 10:
            yield "clearance_m", f"must be in [0, 10] metres, got {self.clearance_m!r}"
        if not 1 <= self.tries <= 1_000_000:
            yield "tries", f"must be in [1, 1000000], got {self.tries!r}"

    @property
    def enabled(self) -> bool:
        """Whether anything is drawn (off: no ``draws/`` in the scene shards)."""
        return self.tx.enabled or self.lamps.enabled or self.heat_sources.enabled

    def kinds(self) -> tuple[str, ...]:
        """The kinds drawn, in the order of :data:`warehouse_gen.seeding.DRAW_KINDS`."""
        return tuple(k for k in DRAW_KINDS if getattr(self, k).enabled)
