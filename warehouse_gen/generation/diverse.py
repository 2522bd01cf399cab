"""Per-base-scene layout draws of the ``layouts`` section (diverse presets).

:func:`draw_layout` turns the dataset configuration into the configuration of one base scene
(its own rack rows, bays, levels, aisle and corridor widths, rack material), the row direction
and the rack block's position. Draws come from the scene's own layout stream
(:func:`warehouse_gen.seeding.layout_rng`), so the draws of goods and obstacles, and every
preset without ``layouts``, are unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warehouse_gen.config import FLOAT_RANGES, INT_RANGES, DatasetConfig
from warehouse_gen.errors import WhgenError
from warehouse_gen.seeding import layout_rng


@dataclass(frozen=True)
class DrawnLayout:
    """One base scene's layout draw.

    Attributes
    ----------
    config : DatasetConfig
        The dataset configuration with the drawn ``racks`` (and, for rows along y, the room's
        x and y swapped: the layout is built in that frame and turned by
        :func:`transpose_scene`).
    orientation : {"x", "y"}
        Direction of the rack rows in the room.
    block_start_m : (2,) float64 or None
        Low (x, y) corner of the rack block in the layout's frame [m]; None: centred.
    """

    config: DatasetConfig
    orientation: str = "x"
    block_start_m: tuple[float, float] | None = None


def draw_layout(config: DatasetConfig, base: int) -> DrawnLayout:
    """The layout of base scene ``base`` (the fixed one when ``config.layouts`` is off)."""
    lay = config.layouts
    if not lay.enabled:
        return DrawnLayout(config)
    rng = layout_rng(config.seed, base)
    for _ in range(lay.tries):
        racks = {}
        for key in INT_RANGES:
            lo_hi = getattr(lay, key)
            if lo_hi:
                racks[key] = int(rng.integers(lo_hi[0], lo_hi[1] + 1))
        for key in FLOAT_RANGES:
            lo_hi = getattr(lay, key)
            if lo_hi:
                racks[key] = round(float(rng.uniform(lo_hi[0], lo_hi[1])), 3)
        if lay.rack_materials:
            racks["material"] = lay.rack_materials[int(rng.integers(len(lay.rack_materials)))]
        orientation = "x"
        if lay.orientations:
            orientation = lay.orientations[int(rng.integers(len(lay.orientations)))]
        u = rng.random(2)  # drawn on every try, used with shift_block
        if config.with_layout(racks, orientation == "y", problems=True):
            continue  # does not fit the room or leaves a lane too narrow: draw again
        cfg = config.with_layout(racks, orientation == "y")
        start = None
        if lay.shift_block:
            r, room = cfg.racks, cfg.room
            free = np.array([room.size_x_m - r.block_x_m, room.size_y_m - r.block_y_m])
            start = tuple(float(v) for v in r.margin_m + u * (free - 2 * r.margin_m))
        return DrawnLayout(cfg, orientation, start)
    raise WhgenError(
        f"base scene {base}: no layout draw fitted the room in layouts.tries={lay.tries} tries; "
        "narrow the ranges of the layouts section"
    )


def transpose_scene(scene):
    """The scene with x and y swapped (a layout built with rows along x -> rows along y)."""
    from warehouse_gen.scene import Scene

    sx, sy, sz = scene.room_size_m
    return Scene(scene.boxes[:, :, [1, 0, 2]], scene.kind, scene.material, (sy, sx, sz))
