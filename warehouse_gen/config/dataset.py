"""The dataset configuration: every knob of scene generation, rendering and storage.

A preset in ``datasets.yaml`` is a partial :class:`DatasetConfig`; keys it leaves out take the
defaults of its sections (:mod:`warehouse_gen.config.sections`), which describe the paper's
50 x 50 x 8 m warehouse.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from warehouse_gen.store import LABEL_NAME

from .base import Config
from .draws import DrawsConfig
from .labelsets import LabelSetConfig
from .layouts import FLOAT_RANGES, INT_RANGES, LayoutsConfig
from .sections import (
    DEFAULT_AREAS,
    AugmentConfig,
    GoodsConfig,
    ObstaclesConfig,
    OODConfig,
    RackConfig,
    RenderConfig,
    RoomConfig,
    SequenceConfig,
    StorageConfig,
)


@dataclass(frozen=True)
class DatasetConfig(Config):
    """A complete, resolved dataset recipe (what a preset plus overrides turn into)."""

    description: str = ""
    seed: int = 0
    room: RoomConfig = field(default_factory=RoomConfig)
    racks: RackConfig = field(default_factory=RackConfig)
    goods: GoodsConfig = field(default_factory=GoodsConfig)
    obstacles: ObstaclesConfig = field(default_factory=ObstaclesConfig)
    areas: dict[str, tuple[float, float, float, float]] = field(
        default_factory=lambda: dict(DEFAULT_AREAS)
    )
    augment: AugmentConfig = field(default_factory=AugmentConfig)
    ood: OODConfig = field(default_factory=OODConfig)
    layouts: LayoutsConfig = field(default_factory=LayoutsConfig)
    draws: DrawsConfig = field(default_factory=DrawsConfig)
    sequences: SequenceConfig = field(default_factory=SequenceConfig)
    render: RenderConfig = field(default_factory=RenderConfig)
    storage: StorageConfig = field(default_factory=StorageConfig)
    labels: dict[str, LabelSetConfig] = field(default_factory=dict)

    def _problems(self):
        if not 0 <= self.seed < 2**63:
            yield "seed", f"must be in [0, 2**63), got {self.seed!r}"
        for name in self.labels:
            if not LABEL_NAME.match(name):
                yield f"labels.{name}", "label-set names may hold letters, digits, '-' and '_' only"
        yield from self._fit_problems()
        yield from self._layout_problems()
        yield from self._draw_problems()
        for name, (x0, y0, x1, y1) in self.areas.items():
            if not (0 <= x0 < x1 <= 1 and 0 <= y0 < y1 <= 1):
                yield (
                    f"areas.{name}",
                    (
                        f"must be [x0, y0, x1, y1] fractions of the room with 0 <= x0 < x1 <= 1 "
                        f"and 0 <= y0 < y1 <= 1, got {[x0, y0, x1, y1]}"
                    ),
                )
        for i, name in enumerate(self.ood.remove_racks_in):
            if name not in self.areas:
                yield (
                    f"ood.remove_racks_in[{i}]",
                    (f"unknown area {name!r} (defined: {', '.join(self.areas) or 'none'})"),
                )

    def _fit_problems(self):
        room, racks, goods = self.room, self.racks, self.goods
        if racks.rows:
            need_y = racks.block_y_m + 2 * racks.margin_m
            if need_y > room.size_y_m:
                yield (
                    "racks.rows",
                    (
                        f"{racks.rows} rows of {racks.depth_m} m with {racks.aisle_width_m} m aisles "
                        f"and {racks.margin_m} m margins need {need_y:.2f} m, "
                        f"but room.size_y_m is {room.size_y_m}"
                    ),
                )
            need_x = racks.block_x_m + 2 * racks.margin_m
            if need_x > room.size_x_m:
                yield (
                    "racks.bays",
                    (
                        f"2 x {racks.bays} bays of {racks.bay_width_m} m, a {racks.corridor_width_m} m "
                        f"corridor and {racks.margin_m} m margins need {need_x:.2f} m, "
                        f"but room.size_x_m is {room.size_x_m}"
                    ),
                )
            if racks.height_m > room.height_m:
                yield (
                    "racks.levels",
                    (
                        f"{racks.levels} levels of {racks.level_height_m} m ({racks.height_m:.2f} m) "
                        f"exceed room.height_m ({room.height_m})"
                    ),
                )
        inner_width = racks.bay_width_m - racks.upright_size_m
        if goods.positions * goods.box_width_m > inner_width + 1e-9:
            yield (
                "goods.box_width_m",
                (
                    f"{goods.positions} positions of {goods.box_width_m} m do not fit a bay's clear "
                    f"width of {inner_width:.3f} m"
                ),
            )
        side_depth = racks.depth_m / racks.sides
        if goods.box_depth_m > side_depth:
            yield (
                "goods.box_depth_m",
                (f"must fit one rack side ({side_depth:.3f} m deep), got {goods.box_depth_m}"),
            )
        clear = racks.level_height_m - racks.beam_height_m
        if goods.max_height_m > clear:
            yield (
                "goods.max_height_m",
                (
                    f"must fit between two beam levels ({clear:.3f} m clear), got {goods.max_height_m}"
                ),
            )
        # Every lane an obstacle may use must be wide enough for it.
        lanes = {"racks.aisle_width_m": racks.aisle_width_m} if racks.rows > 1 else {}
        lanes["racks.corridor_width_m"] = racks.corridor_width_m
        if racks.rows:
            lanes["racks.margin_m"] = racks.margin_m
        for kind_name, kind in self.obstacles.kinds().items():
            if not kind.count:
                continue
            need = kind.width_m + 2 * self.obstacles.clearance_m
            for key, width in lanes.items():
                if width < need:
                    yield (
                        key,
                        (
                            f"{width} m is narrower than a {kind_name} ({kind.width_m} m wide) "
                            f"plus clearance ({self.obstacles.clearance_m} m each side)"
                        ),
                    )
            if kind.height_m > room.height_m:
                yield f"obstacles.{kind_name}", f"height {kind.height_m} m exceeds the room"
            longest = max(room.size_x_m, room.size_y_m)
            if kind.length_m + 2 * self.obstacles.clearance_m > longest:
                yield f"obstacles.{kind_name}", "is longer than the room"

    def _layout_problems(self):
        lay = self.layouts
        if not lay.enabled:
            return
        if "y" in lay.orientations and self.ood.remove_racks_in:
            yield "layouts.orientations", "rows along y cannot be combined with ood.remove_racks_in"
        # the smallest draw must fit, or no draw ever will
        smallest = self.with_layout({k: getattr(lay, k)[0] for k in INT_RANGES + FLOAT_RANGES
                                     if getattr(lay, k)}, problems=True)  # fmt: skip
        for key, message in smallest:
            yield f"layouts ({key})", f"the smallest draw does not fit: {message}"

    def _draw_problems(self):
        """Drawn heights inside the room and above every obstacle (so that no moving obstacle
        ever holds a drawn transmitter or lamp)."""
        d = self.draws
        tallest = max([k.height_m for k in self.obstacles.kinds().values() if k.count] or [0.0])
        below = f"inside the room (height {self.room.height_m} m) and above the tallest obstacle ({tallest} m)"  # fmt: skip
        if d.tx.enabled and not tallest < d.tx.height_m[0] <= d.tx.height_m[1] < self.room.height_m:
            yield "draws.tx.height_m", f"must be {below}, got {list(d.tx.height_m)}"
        lamp_z = self.room.height_m - d.lamps.below_ceiling_m
        if d.lamps.enabled and not tallest < lamp_z < self.room.height_m:
            yield (
                "draws.lamps.below_ceiling_m",
                f"puts lamps at {lamp_z} m: must be {below}, got {d.lamps.below_ceiling_m}",
            )
        free = min(self.room.size_x_m, self.room.size_y_m) - 2 * d.clearance_m
        if d.enabled and free <= 0:
            yield "draws.clearance_m", f"leaves no room between the walls, got {d.clearance_m}"

    def to_dict(self) -> dict:
        """Plain data; unused ``layouts`` and ``draws`` sections are left out (so the stored
        configuration, and every byte of existing presets' datasets, stays what it was before
        they existed)."""
        out = super().to_dict()
        if not self.layouts.enabled:
            out.pop("layouts")
        if not self.draws.enabled:
            out.pop("draws")
        return out

    def with_layout(self, racks: dict, swap_room: bool = False, problems: bool = False):
        """This configuration with ``racks`` fields replaced (and the room's x and y swapped):
        the per-scene configuration of a drawn layout. With ``problems`` the list of
        ``(key, message)`` it has instead (empty when it is valid)."""
        room = self.room
        if swap_room:
            room = dataclasses.replace(room, size_x_m=room.size_y_m, size_y_m=room.size_x_m)
        try:
            new_racks = dataclasses.replace(self.racks, **racks)
            cfg = dataclasses.replace(self, racks=new_racks, room=room,
                                      layouts=LayoutsConfig())  # fmt: skip
        except ValueError as err:
            if not problems:
                raise
            found = getattr(err, "problems", None) or [("racks", str(err))]
            return [tuple(p) if isinstance(p, (tuple, list)) else ("racks", str(p)) for p in found]
        return [] if problems else cfg

    # Derived counts used by the pipeline.
    @property
    def sequences_per_scene(self) -> int:
        return 1 + self.augment.variants

    @property
    def n_sequences(self) -> int:
        return self.sequences.scenes * self.sequences_per_scene

    @property
    def n_test_scenes(self) -> int:
        n = self.sequences.scenes
        k = round(self.sequences.test_fraction * n)
        if self.sequences.test_fraction > 0 and n > 1:
            k = max(k, 1)
        return min(k, n - 1) if n > 1 else 0

    @property
    def n_samples(self) -> int:
        return self.n_sequences * self.sequences.frames

    def grid_spec(self):
        """The :class:`raytrace.GridSpec` of every map of this dataset."""
        from raytrace import GridSpec

        return GridSpec.covering(self.room.size_x_m, self.room.size_y_m, self.render.resolution)
