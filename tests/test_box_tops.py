"""The boxes' depth path (:func:`raytrace.boxes_height_below`): tiny analytic scenes, the float64
reference caster on random boxes, and Embree on the default warehouse's frames.

Tolerances: the heights are the boxes' tops, exact (none). Against the float64 reference caster,
its Moller-Trumbore rounding. Against Embree, which rounds the distance in float32 with a refined
reciprocal estimate, two float32 units in the last place of the ray length; the surface met
(which box) must be the same in every cell.
"""

import numpy as np
import pytest

from raytrace import GridSpec, NumpyCaster, boxes_height_below, height_below
from warehouse_gen.config import DatasetConfig, RenderConfig
from warehouse_gen.config.presets import resolve_preset
from warehouse_gen.generation import sequence_spec
from warehouse_gen.geometry import (
    RAY_START_ABOVE_M,
    boxes_to_mesh,
    depth_mesh,
    render_depth,
    render_depth_mesh,
)

#: Float64 reference caster against the exact tops, metres.
REFERENCE_TOL_M = 1e-9
#: Embree's float32 distances against the exact tops: units in the last place of the ray length.
EMBREE_TOL_ULP = 2

GRID = GridSpec(0.0, 0.0, 1.0, 6, 4)  # centres x = 0.5 .. 5.5, y = 0.5 .. 3.5
START_Z_M = 9.0


def heights(*boxes):
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 2, 3)
    return boxes_height_below(b[:, 0], b[:, 1], GRID, START_Z_M)


def test_one_box_covers_the_centres_inside_its_footprint():
    h = heights([[0.8, 1.2, 0.0], [3.1, 2.9, 2.5]])  # centres x 1.5, 2.5; y 1.5, 2.5
    assert np.array_equal(h[1:3, 1:3], np.full((2, 2), 2.5))
    h[1:3, 1:3] = -np.inf
    assert np.all(h == -np.inf)


def test_the_footprint_is_closed_and_a_flat_box_is_not_seen():
    edges = heights([[1.5, 0.5, 0.0], [2.5, 1.5, 1.0]])  # its edges pass through centres
    assert np.array_equal(edges[0:2, 1:3], np.full((2, 2), 1.0)) and (edges == 1.0).sum() == 4
    # on a line of centres, with no width in x (depth in y): Embree never hits such faces
    assert np.all(heights([[1.5, 1.0, 0.0], [1.5, 3.0, 2.0]]) == -np.inf)
    assert np.all(heights([[1.0, 1.5, 0.0], [3.0, 1.5, 2.0]]) == -np.inf)


def test_the_highest_top_wins_and_boxes_above_the_start_are_not_seen():
    h = heights([[0, 0, 0], [6, 4, 1.0]], [[2, 1, 0], [4, 3, 3.0]], [[0, 0, 5], [1, 1, 9.5]])
    assert h[0, 0] == 1.0  # the box reaching above the start is not met from inside
    assert np.array_equal(h[1:3, 2:4], np.full((2, 2), 3.0)) and (h == 1.0).sum() == 20


def test_random_boxes_match_the_float64_reference_caster():
    rng = np.random.default_rng(11)
    grid = GridSpec(0.0, 0.0, 0.25, 40, 32)
    lo = rng.uniform([0, 0, 0], [9, 7, 4], (60, 3)).astype(np.float32)  # as scene boxes are
    hi = lo + rng.uniform([0.1, 0.1, 0.1], [2, 2, 5], (60, 3)).astype(np.float32)
    got = boxes_height_below(lo, hi, grid, START_Z_M)
    mesh = boxes_to_mesh(np.stack([lo, hi], axis=1), np.zeros(60), "all")
    ref = height_below(NumpyCaster(mesh), grid, START_Z_M)  # 0 where no hit
    assert np.isfinite(got).sum() > 200 and np.isinf(got).sum() > 50  # hits and misses
    np.testing.assert_allclose(
        np.where(np.isfinite(got), got, 0.0), ref, rtol=0, atol=REFERENCE_TOL_M
    )


def embree_tolerance_m(start_z_m):
    return EMBREE_TOL_ULP * float(np.spacing(np.float32(start_z_m)))


@pytest.mark.parametrize("resolution", [64, 128])
def test_default_warehouse_frames_meet_the_surfaces_embree_meets(resolution):
    config = DatasetConfig(render=RenderConfig(resolution=resolution))
    grid, h = config.grid_spec(), config.room.height_m
    tol_depth = embree_tolerance_m(h + RAY_START_ABOVE_M) / h
    differing = 0
    for base in (0, 1):
        spec = sequence_spec(config, base)
        for frame in (0, 7, 19):
            scene = spec.scene_at(spec.time_s(frame))
            exact, embree = render_depth(scene, grid), render_depth_mesh(depth_mesh(scene), grid, h)
            assert exact.dtype == embree.dtype == np.float32
            d = np.abs(exact.astype(np.float64) - embree)
            assert d.max() <= tol_depth, (base, frame)
            differing += (d > 0).sum()
            tops = np.unique(scene.without_kinds("ceiling").boxes[:, 1, 2])
            assert np.isin(exact[exact > 0], np.float32(tops / h)).all()  # every value a top
    assert differing > 0  # Embree's rounding shows: the two paths are really compared


def test_a_diverse_layout_meets_the_same_surfaces():
    config = resolve_preset("mapvit-stage2-diverse", ["render.resolution=64"])
    grid, h = config.grid_spec(), config.room.height_m
    spec = sequence_spec(config, 3)
    scene = spec.scene_at(spec.time_s(0))
    d = np.abs(
        render_depth(scene, grid).astype(np.float64) - render_depth_mesh(depth_mesh(scene), grid, h)
    )
    assert d.max() <= embree_tolerance_m(h + RAY_START_ABOVE_M) / h
