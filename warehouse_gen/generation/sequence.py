"""A scenario: the fixed parameters of one sequence and the scene at any time.

``sequence_spec(config, base, variant)`` draws everything that stays fixed over a sequence (the
layout, each slot's phase and box materials, the obstacles, the start time);
``spec.scene_at(t, rng)`` builds the boxes at time ``t``. Draws come only from the generators of
:mod:`warehouse_gen.seeding`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from warehouse_gen.config import DatasetConfig
from warehouse_gen.scene import MATERIALS, Scene
from warehouse_gen.seeding import scene_rng, variant_rng

from .augment import apply_ood, make_variant
from .diverse import draw_layout, transpose_scene
from .goods import goods_scene, slot_fill
from .layout import Layout, base_layout
from .obstacles import Obstacles, draw_obstacles, obstacle_scene


@dataclass(frozen=True, eq=False)
class SequenceSpec:
    """Everything fixed over one sequence.

    Attributes
    ----------
    phase_rad : (rows, 2, bays, levels, sides) float64
        Phase of each slot's fill sinusoid.
    goods_material : (rows, 2, bays, levels, sides, positions) uint8
        Material id of each pallet position's box.
    t0_s : float
        Time of frame 0 (so sequences start at different points of the cycle).
    orientation : {"x", "y"}
        Rack rows along x, or along y (``config`` and ``layout`` are then in the frame with x
        and y swapped, and :meth:`scene_at` turns the scene back).
    """

    config: DatasetConfig
    layout: Layout
    phase_rad: np.ndarray
    goods_material: np.ndarray
    obstacles: Obstacles
    t0_s: float
    orientation: str = "x"

    @cached_property
    def _static(self) -> Scene:
        return Scene.concatenate([self.layout.shell(), self.layout.rack_scene()])

    @cached_property
    def _full_goods(self) -> np.ndarray:
        return self.layout.slot_positions()

    @cached_property
    def _lanes(self):
        return self.layout.lanes()

    def time_s(self, frame: int) -> float:
        return self.t0_s + frame * self.config.sequences.dt_s

    def fill(self, time_s: float, rng: np.random.Generator | None = None) -> np.ndarray:
        """(rows, 2, bays, levels, sides) slot fill in [0, 1] at ``time_s``."""
        g = self.config.goods
        noise = 0.0
        if rng is not None and g.noise_std > 0:
            noise = rng.normal(0.0, g.noise_std, self.phase_rad.shape)
        return slot_fill(g, self.phase_rad, time_s, noise)

    def scene_at(self, time_s: float, rng: np.random.Generator | None = None) -> Scene:
        """The full scene (shell, racks, goods, obstacles) at ``time_s``.

        ``rng`` supplies the per-frame noise; ``None`` gives the noise-free scene.
        """
        room = self.layout.room_size_m
        goods = goods_scene(
            self._full_goods,
            self.layout.present,
            self.fill(time_s, rng),
            self.goods_material,
            self.config.goods,
            room,
        )
        moving = obstacle_scene(
            self.obstacles, self._lanes, self.config.obstacles.clearance_m, time_s, room
        )
        scene = Scene.concatenate([self._static, goods, moving])
        return transpose_scene(scene) if self.orientation == "y" else scene


def draw_base(config: DatasetConfig, rng: np.random.Generator, drawn=None) -> SequenceSpec:
    """A base scene: the configured layout (or the ``drawn`` one, a
    :class:`~.diverse.DrawnLayout`) with fresh goods and obstacles."""
    orientation = "x"
    if drawn is not None:
        config, orientation = drawn.config, drawn.orientation
        layout = base_layout(config, drawn.block_start_m)
    else:
        layout = base_layout(config)
    r, g = config.racks, config.goods
    slot_shape = (r.rows, 2, r.bays, r.levels, r.sides)
    phase = rng.uniform(0.0, 2.0 * np.pi, slot_shape)
    names = list(g.materials)
    share = np.array([max(g.materials[n], 0.0) for n in names])
    ids = np.array([MATERIALS[n] for n in names], dtype=np.uint8)
    mat = ids[rng.choice(len(names), size=slot_shape + (g.positions,), p=share / share.sum())]
    obstacles = draw_obstacles(config.obstacles, layout.lanes(), rng)
    t0 = float(rng.uniform(0.0, g.period_s))
    return SequenceSpec(config, layout, phase, mat, obstacles, t0, orientation)


def sequence_spec(config: DatasetConfig, base: int, variant: int = 0) -> SequenceSpec:
    """The spec of variant ``variant`` of base scene ``base`` (variant 0 is the base itself),
    with the configured out-of-distribution edit applied."""
    drawn = draw_layout(config, base) if config.layouts.enabled else None
    spec = draw_base(config, scene_rng(config.seed, base), drawn)
    if variant:
        spec = make_variant(spec, variant_rng(config.seed, base, variant))
    if config.ood.remove_racks_in:
        spec = apply_ood(spec, config.ood.remove_racks_in)
    return spec
