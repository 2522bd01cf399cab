"""Per-scene draws of the ``draws`` section: transmitter, lamps and heat sources in free space.

:func:`scene_draws` draws, for one sequence (a base scene and variant), what its label sets
place with ``tx: [scene]``, ``lights: scene`` and ``sources: scene``; :func:`draw_rows` turns
the draws into the fixed-shape rows the scene shards store (padded with NaN). Each kind of
draw has its own generator (:func:`warehouse_gen.seeding.draws_rng`), so no other draw of
whgen, and no other kind, changes when one is switched on.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warehouse_gen.config import DatasetConfig
from warehouse_gen.errors import WhgenError
from warehouse_gen.scene import KINDS
from warehouse_gen.seeding import draws_rng

#: Boxes whose floor footprint is not free space (racks and the goods on them; walls are
#: kept out by the clearance from the room's bounds).
BLOCKING_KINDS = (KINDS["rack_upright"], KINDS["rack_beam"], KINDS["goods"])


@dataclass(frozen=True, eq=False)
class SceneDraws:
    """The draws of one sequence (None: that kind is not drawn).

    Attributes
    ----------
    tx_m : (3,) float64 or None
        Transmitter position (x, y, z) [m].
    lamps_m : (L, 3) float64 or None
        Lamp positions [m].
    heat_sources_m : (H, 2) float64 or None
        Heat-source positions (x, y) on the floor [m].
    heat_power_w_per_m : (H,) float64 or None
        Heat-source powers [W per metre of height].
    """

    tx_m: np.ndarray | None = None
    lamps_m: np.ndarray | None = None
    heat_sources_m: np.ndarray | None = None
    heat_power_w_per_m: np.ndarray | None = None


def _footprints(scene, clearance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` (k, 2) [m]: the floor footprints of the racks and pallets of ``scene``,
    grown by ``clearance_m``."""
    boxes = scene.boxes[np.isin(scene.kind, BLOCKING_KINDS)].astype(np.float64)
    return boxes[:, 0, :2] - clearance_m, boxes[:, 1, :2] + clearance_m


def free_space_mask(points_xy, scene, clearance_m: float, footprints=None) -> np.ndarray:
    """(n,) bool: which (x, y) points [m] are free: at least ``clearance_m`` from the walls and
    outside the floor footprint, grown by ``clearance_m``, of every rack and pallet of
    ``scene`` (a :class:`~warehouse_gen.scene.Scene`; ``footprints``: its
    :func:`_footprints`, when already computed)."""
    p = np.atleast_2d(np.asarray(points_xy, np.float64))
    sx, sy, _ = scene.room_size_m
    c = clearance_m
    ok = (p[:, 0] >= c) & (p[:, 0] <= sx - c) & (p[:, 1] >= c) & (p[:, 1] <= sy - c)
    lo, hi = footprints if footprints is not None else _footprints(scene, c)
    if len(lo):
        inside = ((p[:, None, :] > lo[None]) & (p[:, None, :] < hi[None])).all(axis=2)
        ok &= ~inside.any(axis=1)
    return ok


def _free_points(rng, n: int, scene, clearance_m: float, tries: int, where: str) -> np.ndarray:
    """(n, 2) points drawn uniformly in free space, one at a time (rejection sampling)."""
    sx, sy, _ = scene.room_size_m
    out = np.empty((n, 2))
    footprints = _footprints(scene, clearance_m)  # once, not per try
    for i in range(n):
        for _ in range(tries):
            p = rng.uniform((0.0, 0.0), (sx, sy))
            if free_space_mask(p, scene, clearance_m, footprints)[0]:
                out[i] = p
                break
        else:
            raise WhgenError(
                f"{where}: no free floor space found in draws.tries={tries} tries; "
                "lower draws.clearance_m or use a sparser layout"
            )
    return out


def _count(rng, lo_hi) -> int:
    return int(rng.integers(lo_hi[0], lo_hi[1] + 1))


def scene_draws(config: DatasetConfig, spec, base: int, variant: int) -> SceneDraws:
    """The draws of variant ``variant`` of base scene ``base``, whose spec is ``spec`` (a
    :class:`~.sequence.SequenceSpec`: the free space is that of its racks and goods at frame
    0; moving obstacles pass under a drawn transmitter or lamp, which the config keeps above
    them)."""
    d = config.draws
    if not d.enabled:
        return SceneDraws()
    scene = spec.scene_at(spec.time_s(0))
    sz = scene.room_size_m[2]
    where = f"base scene {base} variant {variant}"
    out = {}
    if d.tx.enabled:
        rng = draws_rng(config.seed, base, variant, "tx")
        xy = _free_points(rng, 1, scene, d.clearance_m, d.tries, where)[0]
        z = float(rng.uniform(d.tx.height_m[0], d.tx.height_m[1]))
        out["tx_m"] = np.array([xy[0], xy[1], z])
    if d.lamps.enabled:
        rng = draws_rng(config.seed, base, variant, "lamps")
        xy = _free_points(rng, _count(rng, d.lamps.count), scene, d.clearance_m, d.tries, where)
        out["lamps_m"] = np.column_stack([xy, np.full(len(xy), sz - d.lamps.below_ceiling_m)])
    if d.heat_sources.enabled:
        h = d.heat_sources
        rng = draws_rng(config.seed, base, variant, "heat_sources")
        xy = _free_points(rng, _count(rng, h.count), scene, d.clearance_m, d.tries, where)
        out["heat_sources_m"] = xy
        out["heat_power_w_per_m"] = rng.uniform(h.power_w_per_m[0], h.power_w_per_m[1], len(xy))
    return SceneDraws(**out)


def draw_rows(config: DatasetConfig, draws: SceneDraws) -> dict[str, np.ndarray]:
    """The stored rows of ``draws`` (:func:`warehouse_gen.store.draw_fields` of the config):
    name -> array of the field's trailing shape, lamps and sources padded with NaN rows to the
    count's upper bound."""
    from warehouse_gen.store import draw_fields

    rows = {}
    for name, (_, tail) in draw_fields(config.draws).items():
        value = np.asarray(getattr(draws, name), np.float64)
        row = np.full(tail, np.nan)
        row[: len(value)] = value
        rows[name] = row
    return rows
