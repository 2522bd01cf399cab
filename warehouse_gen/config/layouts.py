"""Diverse layouts: per-base-scene draws of the rack layout (the ``layouts`` section).

With every key at its default the section is off: each base scene has the layout of
``racks`` (centred, rows along x), the datasets of existing presets stay byte-identical (the
section is then left out of the stored configuration) and nothing is drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

from warehouse_gen.scene import MATERIALS

from .base import Config

#: Keys drawn as integers from an inclusive ``[lo, hi]`` range: the rack fields they replace.
INT_RANGES = ("rows", "bays", "levels")
#: Keys drawn uniformly from ``[lo, hi]`` metres.
FLOAT_RANGES = ("aisle_width_m", "corridor_width_m")
#: Row directions: ``x`` (the paper's), ``y`` (the layout turned by 90 degrees).
ORIENTATIONS = ("x", "y")


@dataclass(frozen=True)
class LayoutsConfig(Config):
    """Per-base-scene layout draws; every range is ``[lo, hi]`` (inclusive), ``[]`` keeps the
    fixed value of ``racks``.

    Each base scene draws, from its own generator (stream ``STREAM_LAYOUT`` of
    :mod:`warehouse_gen.seeding`): ``rows``, ``bays`` (per half-row) and ``levels`` as integers;
    ``aisle_width_m`` and ``corridor_width_m`` uniformly; the row direction from
    ``orientations`` (``x``: rows along x, ``y``: along y, the whole layout turned); the rack
    material from ``rack_materials``; with ``shift_block`` the position of the rack block (and
    of its corridor) uniformly between the margins instead of centred. A draw that does not
    fit the room, or leaves a lane narrower than an obstacle needs, is drawn again, up to
    ``tries`` times (then generation fails, naming the scene).
    """

    rows: tuple[int, ...] = ()
    bays: tuple[int, ...] = ()
    levels: tuple[int, ...] = ()
    aisle_width_m: tuple[float, ...] = ()
    corridor_width_m: tuple[float, ...] = ()
    orientations: tuple[str, ...] = ()
    rack_materials: tuple[str, ...] = ()
    shift_block: bool = False
    tries: int = 200

    def _problems(self):
        for key in INT_RANGES + FLOAT_RANGES:
            value = getattr(self, key)
            if not value:
                continue
            if len(value) != 2 or value[0] > value[1]:
                yield (
                    key,
                    f"must be [lo, hi] with lo <= hi (or [] for the fixed value), got {list(value)}",
                )
            elif min(value) < (0 if key == "rows" else 1 if key in INT_RANGES else 1e-9):
                yield key, f"must be positive{' (rows: >= 0)' if key == 'rows' else ''}, got {list(value)}"  # fmt: skip
        for i, o in enumerate(self.orientations):
            if o not in ORIENTATIONS:
                yield f"orientations[{i}]", f"must be one of {', '.join(ORIENTATIONS)}, got {o!r}"
        for i, m in enumerate(self.rack_materials):
            if m not in MATERIALS:
                yield f"rack_materials[{i}]", f"unknown material {m!r} (known: {', '.join(MATERIALS)})"  # fmt: skip
        if not 1 <= self.tries <= 100_000:
            yield "tries", f"must be in [1, 100000], got {self.tries!r}"

    @property
    def enabled(self) -> bool:
        """Whether any layout key is drawn (off: the fixed layout of ``racks``)."""
        return bool(
            any(getattr(self, k) for k in INT_RANGES + FLOAT_RANGES)
            or self.orientations
            or self.rack_materials
            or self.shift_block
        )
