"""The boxes' depth path (:func:`raytrace.boxes_height_below`): tiny analytic scenes, the float64
reference caster on random boxes, and Embree on the default warehouse's frames.

Tolerances: the heights are the boxes' tops, exact (none). Against the float64 reference caster,
its Moller-Trumbore rounding. Against Embree, which rounds the distance in float32 with a refined
reciprocal estimate, two float32 units in the last place of the ray length; the surface met
(which box) must be the same in every cell.
"""

import numpy as np
import pytest

from raytrace import GridSpec, NumpyCaster, boxes_height_below, height_below, mesh_height_below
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


def embree_heights(*boxes):
    """The same boxes' heights through Embree (their top faces; 0 where no hit)."""
    b = np.asarray(boxes, dtype=np.float32).reshape(-1, 2, 3)
    return mesh_height_below(boxes_to_mesh(b, np.zeros(len(b)), "up"), GRID, START_Z_M)


def test_the_footprint_is_closed_and_a_flat_box_is_not_seen():
    """Edges through cell centres (exact in float32 here) count, as for Embree; a box with no
    width or depth in plan is not seen, as Embree never hits such faces."""
    cases = {"edges on centres": [[1.5, 0.5, 0.0], [2.5, 1.5, 1.0]],
             "no width in x": [[1.5, 1.0, 0.0], [1.5, 3.0, 2.0]],
             "no depth in y": [[1.0, 1.5, 0.0], [3.0, 1.5, 2.0]]}  # fmt: skip
    edges = heights(cases["edges on centres"])
    assert np.array_equal(edges[0:2, 1:3], np.full((2, 2), 1.0)) and (edges == 1.0).sum() == 4
    assert np.all(heights(cases["no width in x"]) == -np.inf)
    assert np.all(heights(cases["no depth in y"]) == -np.inf)
    for name, box in cases.items():
        assert np.array_equal(np.maximum(heights(box), 0.0), embree_heights(box)), name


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
    raised = 0.0
    for base in (0, 1):
        spec = sequence_spec(config, base)
        for frame in (0, 7, 19):
            scene = spec.scene_at(spec.time_s(frame))
            exact, embree = render_depth(scene, grid), render_depth_mesh(depth_mesh(scene), grid, h)
            assert exact.dtype == embree.dtype == np.float32
            d = np.abs(exact.astype(np.float64) - embree)
            assert d.max() <= tol_depth, (base, frame)
            assert np.array_equal(exact > 0, embree > 0), (base, frame)  # the same coverage
            raised += (exact > 0).mean()
            tops = np.unique(scene.without_kinds("ceiling").boxes[:, 1, 2])
            assert np.isin(exact[exact > 0], np.float32(tops / h)).all()  # every value a top
    assert raised / 6 > 0.1  # racks and goods, not only the floor: a real comparison


def test_a_diverse_layout_meets_the_same_surfaces():
    config = resolve_preset("mapvit-stage2-diverse", ["render.resolution=64"])
    grid, h = config.grid_spec(), config.room.height_m
    spec = sequence_spec(config, 3)
    scene = spec.scene_at(spec.time_s(0))
    d = np.abs(
        render_depth(scene, grid).astype(np.float64) - render_depth_mesh(depth_mesh(scene), grid, h)
    )
    assert d.max() <= embree_tolerance_m(h + RAY_START_ABOVE_M) / h


def test_boxes_and_an_imported_surface_meet_the_highest_first(tmp_path):
    """A scene with boxes and an imported surface (the example scan): the drawn boxes and the
    cast surface give the first hit of one Embree cast of both (their joined depth mesh)."""
    import dataclasses

    from warehouse_gen.exchange import ImportConfig, build_surface
    from warehouse_gen.exchange.examplescan import example_scan, write_ply
    from warehouse_gen.geometry.depth import vertical_sheet_heights
    from warehouse_gen.scene import KINDS, MATERIALS

    scan, _, _ = build_surface(write_ply(tmp_path / "scan.ply", *example_scan()), ImportConfig())
    boxes = np.array([[[1.0, 1.0, 0.0], [2.5, 2.0, 1.7]], [[3.0, 1.0, 0.0], [5.0, 1.6, 2.9]]],
                     np.float32)  # fmt: skip
    scene = dataclasses.replace(scan, boxes=boxes, kind=np.full(2, KINDS["goods"], np.uint8),
                                material=np.full(2, MATERIALS["wood"], np.uint8))  # fmt: skip
    h = scene.room_size_m[2]
    grid = GridSpec.covering(scene.room_size_m[0], scene.room_size_m[1], 48)
    got = render_depth(scene, grid)
    # one cast of both, and the scan's partition (a vertical sheet) drawn at its top as before
    sheets = np.clip(vertical_sheet_heights(scene.surface, grid) / h, 0.0, 1.0)
    want = np.maximum(render_depth_mesh(depth_mesh(scene), grid, h), sheets)
    assert (got == np.float32(boxes[0, 1, 2] / h)).sum() > 4  # a box seen
    assert (got > np.float32(3.0 / h)).sum() > 20  # the scan's racks seen
    assert (
        np.abs(got.astype(np.float64) - want).max() <= embree_tolerance_m(h + RAY_START_ABOVE_M) / h
    )
