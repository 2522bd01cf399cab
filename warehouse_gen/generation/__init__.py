"""Procedural generation: the warehouse of a dataset config as scenes over time.

:mod:`.layout` (shell, racks, lanes) -> :mod:`.goods` (fill levels over time) and
:mod:`.obstacles` (people, AGVs, forklifts on the lanes) -> :mod:`.augment` (variants and the
out-of-distribution edit) -> :mod:`.sequence` (one sequence: a scene at any time).
:mod:`.areas` places the evaluation areas. Every draw comes from :mod:`warehouse_gen.seeding`.
"""

from .areas import area_mask, area_rects_m, rect_touches
from .augment import apply_ood, lane_width_needed_m, make_variant, max_row_shift_m
from .draws import draw_rows, scene_draws
from .goods import goods_scene, position_fill, slot_fill
from .layout import Lane, Layout, base_layout
from .obstacles import Obstacles, draw_obstacles, obstacle_scene
from .sequence import SequenceSpec, sequence_spec

__all__ = [
    "Lane",
    "Layout",
    "Obstacles",
    "SequenceSpec",
    "apply_ood",
    "area_mask",
    "area_rects_m",
    "base_layout",
    "draw_obstacles",
    "draw_rows",
    "goods_scene",
    "lane_width_needed_m",
    "make_variant",
    "max_row_shift_m",
    "obstacle_scene",
    "position_fill",
    "rect_touches",
    "scene_draws",
    "sequence_spec",
    "slot_fill",
]
