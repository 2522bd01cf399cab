"""Tier 2: the procedural warehouse (layout, goods, obstacles, augmentation, OOD)."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse_gen.config import DatasetConfig, resolve_preset
from warehouse_gen.generation import (
    area_mask,
    area_rects_m,
    position_fill,
    sequence_spec,
    slot_fill,
)
from warehouse_gen.geometry import render_depth
from warehouse_gen.scene import CONTACT_GAP_M, KINDS, MATERIALS

from .conftest import tiny_config

#: Fill is the configured sinusoid to float64 rounding.
FILL_TOL = 1e-12
#: Overlap (metres) below which two boxes count as touching, not intersecting.
TOUCH_M = 1e-4


def overlaps(a, b):
    """(len(a), len(b)) bool: boxes intersect with positive volume."""
    lo = np.maximum(a[:, None, 0], b[None, :, 0])
    hi = np.minimum(a[:, None, 1], b[None, :, 1])
    return ((hi - lo) > TOUCH_M).all(axis=-1)


def test_default_warehouse_is_the_papers():
    config = DatasetConfig()
    scene = sequence_spec(config, 0).scene_at(0.0)
    assert scene.room_size_m == (50.0, 50.0, 8.0)
    kinds = {k: int((scene.kind == v).sum()) for k, v in KINDS.items()}
    assert kinds["floor"] == 1 and kinds["wall"] == 4 and kinds["ceiling"] == 1
    assert kinds["rack_upright"] == 8 * 2 * 8 * 4  # rows x halves x (bays + 1) x 4 per line
    assert kinds["rack_beam"] == 8 * 2 * 3 * 4  # rows x halves x beam levels x 4 beams
    assert kinds["person"] == 6 and kinds["agv"] == 3 and kinds["forklift"] == 2
    assert 500 < kinds["goods"] < 8 * 2 * 7 * 4 * 2 * 2
    goods = scene.material[scene.kind == KINDS["goods"]]
    share = {m: (goods == MATERIALS[m]).mean() for m in ("cardboard", "wood", "metal")}
    assert share["cardboard"] > share["wood"] > share["metal"] > 0
    racks = scene.kind == KINDS["rack_upright"]
    assert (scene.material[racks] == MATERIALS["metal"]).all()


def test_default_layout_is_the_documented_dimensions():
    """Rows of 2.2 m back-to-back racks with 3.5 m aisles, centred in y; halves of 7 bays of
    2.7 m either side of the 4 m corridor, centred in x; beams topping levels at 1.5, 3, 4.5 m
    (docs/scene-model.md). Each number comes from the page, not from the code."""
    spec = sequence_spec(DatasetConfig(), 0)
    rows, depth_m, aisle_m, bays, bay_m, corridor_m = 8, 2.2, 3.5, 7, 2.7, 4.0
    margin_y = (50.0 - (rows * depth_m + (rows - 1) * aisle_m)) / 2
    np.testing.assert_allclose(
        spec.layout.row_y0_m, margin_y + np.arange(rows) * (depth_m + aisle_m)
    )
    margin_x = (50.0 - (2 * bays * bay_m + corridor_m)) / 2
    np.testing.assert_allclose(
        spec.layout.half_x0_m, [margin_x, margin_x + bays * bay_m + corridor_m]
    )
    scene = spec.scene_at(0.0)
    beam_tops = np.unique(np.round(scene.boxes[scene.kind == KINDS["rack_beam"], 1, 2], 4))
    np.testing.assert_allclose(beam_tops, [1.5, 3.0, 4.5], atol=1e-5)


def test_racks_are_open_frames():
    """Uprights are thin posts, not blocks: their footprint is a small part of the rack's."""
    scene = sequence_spec(DatasetConfig(), 0).scene_at(0.0)
    ups = scene.boxes[scene.kind == KINDS["rack_upright"]]
    size = ups[:, 1] - ups[:, 0]
    np.testing.assert_allclose(size[:, :2], 0.1, atol=1e-5)  # float32 storage
    np.testing.assert_allclose(size[:, 2], 6.0 - CONTACT_GAP_M, atol=1e-5)


def test_everything_lies_inside_the_room():
    config = tiny_config()
    for base, variant in [(0, 0), (1, 1), (2, 0)]:
        spec = sequence_spec(config, base, variant)
        for frame in range(10):
            s = spec.scene_at(spec.time_s(frame))
            inner = ~np.isin(s.kind, [KINDS[k] for k in ("floor", "wall", "ceiling")])
            b = s.boxes[inner]
            assert (b[:, 0] >= -1e-5).all()
            assert (b[:, 1] <= np.array(s.room_size_m) + 1e-5).all()


def test_slot_fill_follows_the_configured_sinusoid_over_two_periods():
    config = DatasetConfig()
    spec = sequence_spec(config, 0)
    g = config.goods
    t = np.linspace(0.0, 2 * g.period_s, 241)
    fills = np.array([spec.fill(ti)[3, 1, 2, 1, 0] for ti in t])
    phase = spec.phase_rad[3, 1, 2, 1, 0]
    expect = np.clip(g.mean_fill + g.amplitude * np.sin(2 * np.pi * t / g.period_s + phase), 0, 1)
    np.testing.assert_allclose(fills, expect, atol=FILL_TOL)
    np.testing.assert_allclose(fills[:121], fills[120:], atol=FILL_TOL)  # periodic


def test_fill_is_clipped_and_split_in_order():
    config = tiny_config(goods={"mean_fill": 0.8, "amplitude": 0.6, "positions": 2})
    f = slot_fill(config.goods, np.zeros(5), np.linspace(0, 60, 5))
    assert f.min() >= 0 and f.max() <= 1 and f.max() == 1.0
    np.testing.assert_allclose(position_fill(np.array([0.0, 0.25, 0.5, 0.75, 1.0]), 2),
                               [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]])  # fmt: skip


def test_depth_of_a_top_level_pixel_shows_the_fill_period():
    """Over the top storage level of a bay (nothing above it), depth oscillates with period_s."""
    config = tiny_config(
        obstacles={k: {"count": 0} for k in ("people", "agvs", "forklifts")},
        sequences={"scenes": 1, "frames": 1, "test_fraction": 0.0},
        goods={"period_s": 16.0, "positions": 1, "box_width_m": 2.4},
        render={"resolution": 64},
    )
    spec = sequence_spec(config, 0)
    grid = config.grid_spec()
    box = spec.layout.slot_positions()[0, 0, 0, -1, 0, 0]  # row 0, bay 0, top level, side 0
    cx, cy = box[:, 0].mean(), box[:, 1].mean()
    col, row = int(cx / grid.cell_size_m), int(cy / grid.cell_size_m)
    times = np.arange(64) * 1.0
    series = np.array([render_depth(spec.scene_at(t), grid)[row, col] for t in times])
    spectrum = np.abs(np.fft.rfft(series - series.mean()))
    freq = np.fft.rfftfreq(len(times), d=1.0)
    assert freq[np.argmax(spectrum)] == pytest.approx(1 / 16.0)
    top_z = box[0, 2]
    assert series.max() * config.room.height_m > top_z  # goods visible above the top beams


def test_obstacles_move_continuously_and_never_touch_racks_or_goods():
    config = DatasetConfig()
    spec = sequence_spec(config, 1)
    dt = config.sequences.dt_s
    moving = [KINDS[k] for k in ("person", "agv", "forklift")]
    solid = [KINDS[k] for k in ("rack_upright", "rack_beam", "goods", "wall")]
    kinds = config.obstacles.kinds()  # name -> its size and top speed
    drawn = spec.obstacles
    for name, kind in kinds.items():  # each at 70-100 % of its kind's speed
        ratio = drawn.speed_m_s[drawn.kind == KINDS[name]] / kind.speed_m_s
        assert len(ratio) == kind.count and (ratio >= 0.7).all() and (ratio <= 1.0).all()
    prev = None
    fastest = {name: 0.0 for name in kinds}
    for frame in range(60):
        s = spec.scene_at(spec.time_s(frame))
        obs, obs_kind = s.boxes[np.isin(s.kind, moving)], s.kind[np.isin(s.kind, moving)]
        assert not overlaps(obs, s.boxes[np.isin(s.kind, solid)]).any()
        if prev is not None:
            step = np.abs(obs[:, 0] - prev[:, 0]).max(axis=1)
            for name, kind in kinds.items():  # no teleporting: at most its own speed x dt
                mine = step[obs_kind == KINDS[name]]
                assert mine.max() <= kind.speed_m_s * dt + 1e-6, name
                fastest[name] = max(fastest[name], mine.max())
        prev = obs
    assert all(v > 0 for v in fastest.values()), fastest  # every kind moves


def test_variants_are_reproducible_and_realistic():
    config = DatasetConfig(augment=DatasetConfig().augment.__class__(variants=2))
    base = sequence_spec(config, 0, 0).scene_at(10.0)
    v1 = sequence_spec(config, 0, 1).scene_at(10.0)
    again = sequence_spec(config, 0, 1).scene_at(10.0)
    assert np.array_equal(v1.boxes, again.boxes)
    assert not np.array_equal(base.boxes.shape, v1.boxes.shape) or not np.array_equal(
        base.boxes, v1.boxes
    )
    # still a valid warehouse: obstacles clear of racks and goods
    moving = np.isin(v1.kind, [KINDS[k] for k in ("person", "agv", "forklift")])
    solid = np.isin(v1.kind, [KINDS[k] for k in ("rack_upright", "rack_beam", "goods")])
    assert not overlaps(v1.boxes[moving], v1.boxes[solid]).any()
    spec0, spec1 = sequence_spec(config, 0, 0), sequence_spec(config, 0, 1)
    shift = np.abs(spec1.layout.row_y0_m - spec0.layout.row_y0_m)
    assert 0 < shift.max() <= config.augment.shift_racks_m


def test_a_variant_keeps_its_base_scene_where_its_edits_are_off():
    """With every edit but the obstacles' off, a variant has its base's slot phases, goods
    materials, start time, bays and rows; with the defaults and no phase jitter, its phases are
    the base's reshuffled (the same multiset) and its start time is the base's still."""
    aug = DatasetConfig().augment.__class__
    off = DatasetConfig(augment=aug(variants=2, reshuffle_goods=False, phase_jitter_rad=0.0,
                                    remove_bays_fraction=0.0, shift_racks_m=0.0))  # fmt: skip
    base, variant = sequence_spec(off, 0, 0), sequence_spec(off, 0, 2)
    np.testing.assert_array_equal(variant.phase_rad, base.phase_rad)
    np.testing.assert_array_equal(variant.goods_material, base.goods_material)
    np.testing.assert_array_equal(variant.layout.present, base.layout.present)
    np.testing.assert_array_equal(variant.layout.row_y0_m, base.layout.row_y0_m)
    assert variant.t0_s == base.t0_s
    shuffled = DatasetConfig(augment=aug(variants=1, phase_jitter_rad=0.0))
    base, variant = sequence_spec(shuffled, 3, 0), sequence_spec(shuffled, 3, 1)
    assert not np.array_equal(variant.phase_rad, base.phase_rad)
    np.testing.assert_array_equal(np.sort(variant.phase_rad, None), np.sort(base.phase_rad, None))
    assert variant.t0_s == base.t0_s
    diverse = resolve_preset("mapvit-stage2-diverse", ["augment.variants=1"])
    for b in (0, 1):  # a drawn layout is the base scene's: its variants keep it
        base, variant = sequence_spec(diverse, b, 0), sequence_spec(diverse, b, 1)
        assert variant.config.racks == base.config.racks
        assert (variant.orientation, variant.t0_s) == (base.orientation, base.t0_s)


def test_ood_removes_exactly_the_bays_touching_areas_1_and_4_in_every_variant():
    """Bay footprints from the documented dimensions (bays of 2.7 m from each half's first
    upright line, rows 2.2 m deep): a bay is gone iff it touches area 1 or 4, in the base
    scene and in each variant (whose rows shift)."""
    ood = DatasetConfig().ood.__class__(remove_racks_in=("area1", "area4"))
    config = DatasetConfig(ood=ood, augment=DatasetConfig().augment.__class__(variants=2))
    rects = [area_rects_m(config.areas, 50, 50)[n] for n in ("area1", "area4")]
    for variant in (0, 1, 2):
        spec = sequence_spec(config, 0, variant)
        plain = sequence_spec(DatasetConfig(augment=config.augment), 0, variant)  # no OOD edit
        y0, x0 = spec.layout.row_y0_m[:, None, None], spec.layout.half_x0_m[None, :, None]
        bx0 = x0 + 2.7 * np.arange(7)[None, None, :]
        touches = np.zeros(spec.layout.present.shape, dtype=bool)
        for ax0, ay0, ax1, ay1 in rects:
            touches |= (bx0 <= ax1) & (bx0 + 2.7 >= ax0) & (y0 <= ay1) & (y0 + 2.2 >= ay0)
        np.testing.assert_array_equal(spec.layout.present, plain.layout.present & ~touches)
        assert touches.any() and (plain.layout.present & ~touches).sum() > 80


def test_ood_removes_every_rack_in_areas_1_and_4():
    config = DatasetConfig(ood=DatasetConfig().ood.__class__(remove_racks_in=("area1", "area4")))
    spec = sequence_spec(config, 0)
    scene = spec.scene_at(0.0)
    rects = area_rects_m(config.areas, 50, 50)
    racks = scene.boxes[
        np.isin(scene.kind, [KINDS["rack_upright"], KINDS["rack_beam"], KINDS["goods"]])
    ]
    for name in ("area1", "area4"):
        x0, y0, x1, y1 = rects[name]
        inside = (
            (racks[:, 0, 0] < x1)
            & (racks[:, 1, 0] > x0)
            & (racks[:, 0, 1] < y1)
            & (racks[:, 1, 1] > y0)
        )
        assert not inside.any()
    # and the depth map there is flat floor (obstacles aside)
    normal = sequence_spec(DatasetConfig(), 0).scene_at(0.0)
    assert len(scene) < len(normal)
    mask = area_mask(rects["area1"], config.grid_spec())
    depth = render_depth(scene.without_kinds("person", "agv", "forklift"), config.grid_spec())
    assert depth[mask].max() == 0.0


def test_area_layout_matches_the_paper_text():
    """Areas 1 and 4 next to the (0, 0) corner transmitter, area 5 central, 2 and 3 far."""
    rects = area_rects_m(DatasetConfig().areas, 50, 50)
    centre = {k: np.array([(r[0] + r[2]) / 2, (r[1] + r[3]) / 2]) for k, r in rects.items()}
    dist = {k: np.linalg.norm(c) for k, c in centre.items()}
    assert max(dist["area1"], dist["area4"]) < dist["area5"] < min(dist["area2"], dist["area3"])
    np.testing.assert_allclose(centre["area5"], [25, 25])
