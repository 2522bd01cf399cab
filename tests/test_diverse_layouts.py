"""Diverse layouts (the ``layouts`` section): per-scene draws, all distinct, all valid, and
existing presets unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse_gen.config import resolve_preset
from warehouse_gen.errors import ConfigError
from warehouse_gen.generation import sequence_spec
from warehouse_gen.generation.augment import lane_width_needed_m
from warehouse_gen.generation.diverse import draw_layout
from warehouse_gen.generation.layout import base_layout
from warehouse_gen.pipeline.scenes import dataset_attrs
from warehouse_gen.scene import KINDS, MATERIALS

#: config_sha256 of presets as whgen stored them before the layouts section existed (a8645a4).
BEFORE = {
    "mapvit-stage1": "94e03ec024aec2f24d1fb6de0ed1519ed493a0fc59a59e11401c3331392205aa",
    "mapvit-stage2": "a6a4e0b6117cb5c4f550c5bc3065f4bc25a9430389427e5159fe14d83e15b54b",
    "mapvit-ood": "aaa02084c42b855d779c320d956f5819fa2fff08493dc27b55e901119adf14f3",
    "quickstart": "2d7bce4b8fdb75b0b262903942dd8c1c035e1c193ab7637106475a56a8c97dff",
}


@pytest.mark.parametrize("name", sorted(BEFORE))
def test_existing_presets_keep_their_stored_configuration(name):
    cfg = resolve_preset(name)
    assert not cfg.layouts.enabled and "layouts" not in cfg.to_dict()
    assert dataset_attrs(cfg, name)["config_sha256"] == BEFORE[name]
    assert draw_layout(cfg, 0).config is cfg  # nothing drawn


def _signature(d):
    r = d.config.racks
    return (r.rows, r.bays, r.levels, r.aisle_width_m, r.corridor_width_m, r.material,
            d.orientation, d.block_start_m)  # fmt: skip


def _check_valid(d):
    """Every rack footprint inside the room's margins, no two overlapping, every aisle and
    the corridor wide enough for the widest obstacle (in the layout's own frame)."""
    cfg = d.config
    r, room = cfg.racks, cfg.room
    layout = base_layout(cfg, d.block_start_m)
    foot = layout.bay_footprints().reshape(-1, 2, 2)
    assert (foot[:, 0] >= r.margin_m - 1e-9).all()
    assert (foot[:, 1, 0] <= room.size_x_m - r.margin_m + 1e-9).all()
    assert (foot[:, 1, 1] <= room.size_y_m - r.margin_m + 1e-9).all()
    lo, hi = foot[:, 0], foot[:, 1]
    overlap = ((lo[:, None] < hi[None] - 1e-9) & (lo[None] < hi[:, None] - 1e-9)).all(-1)
    assert overlap.sum() == len(foot)  # each footprint overlaps itself only
    need = lane_width_needed_m(cfg)
    gaps = np.diff(layout.row_y0_m) - r.depth_m
    assert (gaps >= need).all() and r.aisle_width_m >= need
    corridor = layout.half_x0_m[1] - (layout.half_x0_m[0] + r.bays * r.bay_width_m)
    assert corridor >= need and corridor == pytest.approx(r.corridor_width_m)
    assert r.height_m <= room.height_m


def test_a_hundred_diverse_base_scenes_share_no_layout_and_all_are_valid():
    cfg = resolve_preset("mapvit-stage2-diverse", ["sequences.scenes=100"])
    drawn = [draw_layout(cfg, b) for b in range(100)]
    assert len({_signature(d) for d in drawn}) == 100
    lay = cfg.layouts
    for d in drawn:
        r = d.config.racks
        for key in ("rows", "bays", "levels", "aisle_width_m", "corridor_width_m"):
            lo, hi = getattr(lay, key)
            assert lo <= getattr(r, key) <= hi, key
        assert r.material in lay.rack_materials and d.orientation in lay.orientations
        _check_valid(d)
    # the draws cover the ranges: both directions and materials, several row counts
    assert {d.orientation for d in drawn} == {"x", "y"}
    assert len({d.config.racks.rows for d in drawn}) >= 5
    # deterministic per (seed, base scene)
    assert _signature(draw_layout(cfg, 7)) == _signature(drawn[7])


def test_rows_along_y_turn_the_whole_scene():
    cfg = resolve_preset("mapvit-stage2-diverse", ["sequences.scenes=40"])
    base = next(b for b in range(40) if draw_layout(cfg, b).orientation == "y")
    spec = sequence_spec(cfg, base)
    scene = spec.scene_at(spec.time_s(0))
    assert scene.room_size_m == (50.0, 50.0, 8.0)
    racks = np.isin(scene.kind, [KINDS["rack_upright"], KINDS["rack_beam"]])
    beams = scene.boxes[scene.kind == KINDS["rack_beam"]]
    ext = beams[:, 1] - beams[:, 0]
    assert (ext[:, 1] > ext[:, 0]).all()  # beams run along y: rows along y
    assert set(scene.material[racks]) == {MATERIALS[spec.config.racks.material]}
    inside = (scene.boxes[racks, 0, :2] >= 0).all() and (scene.boxes[racks, 1, :2] <= 50).all()
    assert inside


def test_layout_ranges_are_validated_with_their_key():
    with pytest.raises(ConfigError, match=r"layouts.rows: must be \[lo, hi\]"):
        resolve_preset("mapvit-stage2-diverse", ["layouts.rows=[5, 3]"])
    with pytest.raises(ConfigError, match=r"layouts.orientations\[0\]: must be one of x, y"):
        resolve_preset("mapvit-stage2-diverse", ["layouts.orientations=[z]"])
    with pytest.raises(ConfigError, match="smallest draw does not fit"):
        resolve_preset("mapvit-stage2-diverse", ["layouts.rows=[12, 14]"])
    with pytest.raises(ConfigError, match="cannot be combined with ood"):
        resolve_preset("mapvit-stage2-diverse", ["ood.remove_racks_in=[area1]"])
