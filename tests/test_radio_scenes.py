"""Tier 2-3: the radio labeller on small scenes and on the default warehouse.

Tolerances:
- METAL_BELOW_DB: a metal box must lower the receivers behind it by at least this much.
- SEED_MEDIAN_TOL_DB, SEED_P95_TOL_DB: median and 95th percentile of the change of the default
  map between two Monte-Carlo seeds over the valid cells without line of sight (issue 12's
  noise target; bench/bench_radio.py measures the same cells: 0.43 / 2.86 dB and 0.42 / 2.73
  dB on two machines whose Embree kernels differ).
- BACKEND_TOL_DB: Embree vs the numpy reference caster on the same label.
- TX_SUM_TOL_DB: two transmitters against the power sum of each alone.
- COMPONENT_SUM_TOL_DB: the path gain against the power sum of its six components (float32
  rounding of the stored maps).
"""

from __future__ import annotations

import numpy as np
import pytest

from labels import LabelScene, Plane, room_planes
from labels.radio import RadioConfig, Transmitter, label_radio
from raytrace import GridSpec
from warehouse_gen.config import DatasetConfig
from warehouse_gen.generation import sequence_spec
from warehouse_gen.geometry import boxes_to_mesh
from warehouse_gen.labelscene import label_scene

METAL_BELOW_DB = 10.0
SEED_MEDIAN_TOL_DB = 0.5
SEED_P95_TOL_DB = 3.0
BACKEND_TOL_DB = 0.05
TX_SUM_TOL_DB = 1e-3
COMPONENT_SUM_TOL_DB = 1e-3
NAMES = {0: "concrete", 1: "metal", 2: "cardboard"}
#: Share of the over-the-top cells whose reach may change when the receiver blocks shrink to 16
#: (the profiles' sampling follows each block's longest path; measured: 5 of 346 cells).
TOPS_BLOCK_CELLS = 0.03


def room_with_box(material_id=None, backend="embree", walls=True):
    """A 20 x 10 x 5 m concrete room (or only its floor); optionally a 1 x 4 x 3 m box at
    x in [8.2, 9.2] (faces off the 2 m test grids' cell centres)."""
    shell = [[[-0.3, -0.3, -0.3], [20.3, 10.3, 0]]]
    if walls:
        shell += [
            [[-0.3, -0.3, 5], [20.3, 10.3, 5.3]],
            [[-0.3, -0.3, 0], [0, 10.3, 5]],
            [[20, -0.3, 0], [20.3, 10.3, 5]],
            [[0, -0.3, 0], [20, 0, 5]],
            [[0, 10, 0], [20, 10.3, 5]],
        ]
    mats = [0] * len(shell)
    if material_id is not None:
        shell.append([[8.2, 3, 0.001], [9.2, 7, 3]])
        mats.append(material_id)
    bounds = ((0.0, 0.0, 0.0), (20.0, 10.0, 5.0))
    planes = room_planes(bounds) if walls else (Plane(2, 0.0, "concrete"),)
    mesh = boxes_to_mesh(np.array(shell, float), mats)
    return LabelScene(mesh, NAMES, bounds, planes, backend)


def test_metal_box_shadows_more_than_cardboard():
    """Floor only (no walls to reflect around the box): the box's material decides."""
    tx = Transmitter((2.0, 5.0, 1.5))
    grid = GridSpec(10.0, 4.5, 0.5, nx=6, ny=2)  # receivers right behind the box
    # the direct path through the box and the diffraction round it decide here; a twentieth of
    # the default forward rays (which mostly leave this open scene upwards) is enough
    cfg = RadioConfig(sbr_rays=100_000)
    free = label_radio(room_with_box(None, walls=False), tx, grid, cfg).rss_dbm
    metal = label_radio(room_with_box(1, walls=False), tx, grid, cfg).rss_dbm
    card = label_radio(room_with_box(2, walls=False), tx, grid, cfg).rss_dbm
    assert (metal < free - METAL_BELOW_DB).all()
    assert (card > metal).all() and (card < free).all()


@pytest.mark.slow
def test_walls_fill_in_the_shadow_of_a_metal_box():
    """In the closed room, reflections off walls and ceiling reach behind the box."""
    tx = Transmitter((2.0, 5.0, 1.5))
    grid = GridSpec(10.0, 4.5, 0.5, nx=6, ny=2)
    open_ = label_radio(room_with_box(1, walls=False), tx, grid, RadioConfig()).rss_dbm
    closed = label_radio(room_with_box(1), tx, grid, RadioConfig()).rss_dbm
    assert np.median(closed - open_) > 3 and (closed >= open_ - 1e-3).all()


def test_two_transmitters_add_in_power():
    scene = room_with_box(2)
    grid = GridSpec(0, 0, 1.0, nx=20, ny=10)
    cfg = RadioConfig(sbr_rays=0)
    a, b = Transmitter((2.0, 2.0, 4.0)), Transmitter((18.0, 8.0, 4.0), power_dbm=10.0)
    both = label_radio(scene, [a, b], grid, cfg).rss_dbm
    ra, rb = (label_radio(scene, t, grid, cfg).rss_dbm for t in (a, b))
    expect = 10 * np.log10(10 ** (ra / 10) + 10 ** (rb / 10))
    ok = np.isfinite(expect)
    np.testing.assert_allclose(both[ok], expect[ok], atol=TX_SUM_TOL_DB)


def test_the_path_gain_is_the_power_sum_of_its_six_components():
    """Every mechanism reaches the total: with paths added in power (the default, not
    ``coherent``) the path gain is ``10 log10 sum 10^(component / 10)`` over direct, images,
    specular, diffuse, over the top and around edges, and each component is a share of it
    that the sum would miss if it were dropped."""
    names = ("direct", "images", "specular", "diffuse", "over_the_top", "around_edges")
    tx = Transmitter((2.0, 5.0, 1.5))
    grid = GridSpec(10.0, 1.0, 1.0, nx=9, ny=8)  # behind and beside the metal box
    m = label_radio(room_with_box(1), tx, grid, RadioConfig(sbr_rays=100_000),
                    rng=np.random.default_rng(0))  # fmt: skip
    v = m.valid
    assert set(m.components_db) == set(names)
    parts = {k: 10.0 ** (m.components_db[k][v].astype(np.float64) / 10.0) for k in names}
    total = sum(parts.values())
    np.testing.assert_allclose(m.path_gain_db[v], 10 * np.log10(total), atol=COMPONENT_SUM_TOL_DB)
    for name, p in parts.items():  # dropping any one would show
        missing = -10 * np.log10(1.0 - p / total)
        assert missing.max() > 10 * COMPONENT_SUM_TOL_DB, name


def test_scattering_coefficient_zero_switches_diffuse_scattering_off():
    """``scattering_coefficient`` 0 overrides every material's S: no path scatters diffusely,
    so the diffuse component is empty (-inf dB) on every valid cell, while with the
    materials' own S it is not."""
    tx = Transmitter((2.0, 5.0, 1.5))
    grid = GridSpec(10.0, 1.0, 2.0, nx=4, ny=4)
    scene = room_with_box(1)
    off = label_radio(scene, tx, grid, RadioConfig(sbr_rays=20_000, scattering_coefficient=0.0))
    on = label_radio(scene, tx, grid, RadioConfig(sbr_rays=20_000))
    assert off.valid.any() and np.isneginf(off.components_db["diffuse"][off.valid]).all()
    assert np.isfinite(on.components_db["diffuse"][on.valid]).all()


def test_embree_and_numpy_backends_give_the_same_label():
    grid = GridSpec(0.3, 0.3, 2.0, nx=9, ny=4)  # no cell centre on a box face
    tx = Transmitter((2.0, 5.0, 1.5))
    cfg = RadioConfig(sbr_rays=0)
    a = label_radio(room_with_box(2, "embree"), tx, grid, cfg)
    b = label_radio(room_with_box(2, "numpy"), tx, grid, cfg)
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_allclose(a.path_gain_db, b.path_gain_db, atol=BACKEND_TOL_DB)


def test_the_map_is_the_same_on_any_number_of_threads(monkeypatch):
    """Threads share the Monte-Carlo chunks, the plane-image sequences, the over-the-top blocks
    and the edge-diffraction chunks; every array of the map is bit for bit the one traced on
    one thread, even with the blocks and chunks made small enough to split this room."""
    from labels.radio import over_the_top, wedge_diffraction

    scene = room_with_box(1)  # a closed room: images; behind the metal box: diffraction
    tx = Transmitter((2.0, 5.0, 2.5))
    grid = GridSpec(0.0, 0.0, 0.5, nx=40, ny=20)
    cfg = RadioConfig(sbr_rays=20_000)
    # (a block's profiles are sampled for its longest path, so the block size is part of the
    # result; the number of threads is not)
    monkeypatch.setattr(over_the_top, "BLOCK", 16)
    monkeypatch.setattr(wedge_diffraction, "PAIR_BATCH", 16)
    one = label_radio(scene, tx, grid, cfg, threads=1)
    two = label_radio(scene, tx, grid, cfg, threads=2)
    behind = one.valid & ~one.los
    assert behind.sum() > 4 * 16  # several over-the-top blocks and edge chunks
    for name, cells in (("images", one.valid), ("specular", one.valid),
                        ("diffuse", one.valid), ("over_the_top", behind),
                        ("around_edges", behind)):  # fmt: skip
        assert np.isfinite(one.components_db[name][cells]).sum() > 16, name
    np.testing.assert_array_equal(one.path_gain_db, two.path_gain_db)
    for name, v in one.components_db.items():
        np.testing.assert_array_equal(v, two.components_db[name], err_msg=name)
    assert one.channel.keys() == two.channel.keys() and one.channel
    for name, v in one.channel.items():
        np.testing.assert_array_equal(v, two.channel[name], err_msg=name)


def _stage_inputs():
    """The metal-box room's stage inputs: scene, transmitter, grid, config (image order 2:
    30 plane sequences), receivers, permittivities, opaque ids, direct paths, diffraction scene."""
    from labels.geometry import receiver_points
    from labels.radio import diffraction, solver
    from labels.radio.direct import direct_paths
    from labels.radio.surfaces import surface_table

    scene = room_with_box(1)
    tx = Transmitter((2.0, 5.0, 2.5))
    grid = GridSpec(0.0, 0.0, 0.5, nx=40, ny=20)
    cfg = RadioConfig(image_order=2)
    rx = receiver_points(grid, cfg.rx_height_m)
    eta, opaque = solver.check_inputs(scene, [tx], cfg)
    surfaces = surface_table(scene, cfg.frequency_hz)
    prep = diffraction.prepare(scene, grid, np.concatenate([rx, [tx.position_m]]), surfaces)
    direct = direct_paths(scene, tx, rx, cfg, eta, opaque)
    return scene, tx, grid, cfg, rx, eta, opaque, direct, prep


def _sums_equal(a, b):
    for name in ("moments", "earliest_m", "strongest"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_threaded_stages_keep_every_float64_sum_and_chunks_lose_nothing(monkeypatch):
    """Below the float32 map: the plane images' gain and field, both diffraction gains and the
    channel sums they add to are the same float64 numbers on one and two threads, with the
    over-the-top blocks and edge chunks small enough that one receiver's edge pairs span
    several chunks; and the edge chunks' size changes nothing (the per-pair arithmetic is
    elementwise, the sums run in pair order)."""
    from labels.radio import diffraction, over_the_top, wedge_diffraction
    from labels.radio.channel import ChannelSums
    from labels.radio.images import image_paths

    scene, tx, grid, cfg, rx, eta, opaque, direct, prep = _stage_inputs()
    n = len(rx)
    runs = {}
    for threads in (1, 2):
        sums = ChannelSums.zeros(n)
        runs[threads] = image_paths(scene, tx, rx, cfg, eta, opaque, sums, threads), sums
    (g1, f1), s1 = runs[1]
    (g2, f2), s2 = runs[2]
    assert (g1 > 0).sum() > 100
    np.testing.assert_array_equal(g1, g2)
    np.testing.assert_array_equal(f1, f2)
    _sums_equal(s1, s2)

    other = direct.gain + g1

    def diffract(threads):
        sums = ChannelSums.zeros(n)
        tops, edges = diffraction.diffraction_gain(prep, scene, tx, rx, direct.crossings, other,
                                                   cfg.frequency_hz, sums, threads)  # fmt: skip
        return tops, edges, sums

    tops_default, edges_default, _ = diffract(2)
    monkeypatch.setattr(over_the_top, "BLOCK", 16)
    monkeypatch.setattr(wedge_diffraction, "PAIR_BATCH", 4)
    tops1, edges1, d1 = diffract(1)
    tops2, edges2, d2 = diffract(2)
    assert (tops1 > 0).sum() > 3 * 16 and (edges1 > 0).sum() > 3 * 4
    np.testing.assert_array_equal(tops1, tops2)
    np.testing.assert_array_equal(edges1, edges2)
    _sums_equal(d1, d2)
    # edges: the same numbers in chunks of 4 pairs as in one chunk
    np.testing.assert_array_equal(edges1, edges_default)
    # tops: a block's profiles are sampled for its longest path, so blocks of 16 move a few
    # cells' edges; a block lost would take its dozen or more reached cells with it
    reached, reached_default = tops1 > 0, tops_default > 0
    assert (reached != reached_default).sum() <= TOPS_BLOCK_CELLS * reached_default.sum()


def test_parallel_map_returns_results_in_item_order():
    """Items finish in a random order on the threads; the results come back in item order."""
    import time

    from labels.radio.parallel import parallel_map

    delays = np.random.default_rng(3).uniform(0, 0.01, 24)

    def work(i):
        time.sleep(delays[i])
        return i

    for threads in (1, 2, 4):
        assert parallel_map(work, range(24), threads) == list(range(24))


@pytest.fixture(scope="module")
def warehouse():
    config = DatasetConfig()
    spec = sequence_spec(config, 0)
    return label_scene(spec.scene_at(spec.time_s(0))), config.grid_spec()


@pytest.mark.slow
def test_no_reachable_cell_is_left_at_zero_power(warehouse):
    scene, grid = warehouse
    m = label_radio(scene, Transmitter((1.0, 1.0, 7.5)), grid)
    assert m.valid.mean() > 0.9
    assert np.isfinite(m.rss_dbm[m.valid]).all()
    assert np.isnan(m.rss_dbm[~m.valid]).all()
    # and each mechanism contributes somewhere
    for name in ("direct", "images", "specular", "diffuse", "over_the_top", "around_edges"):
        assert np.isfinite(m.components_db[name][m.valid]).any(), name
    assert 0 <= m.rqmap.min() and m.rqmap.max() <= 1
    # without diffraction, shadowed cells do go dark: the mechanism is what fills them
    off = label_radio(
        scene, Transmitter((1.0, 1.0, 7.5)), grid, RadioConfig(diffraction=False, sbr_rays=0)
    )
    assert np.isneginf(off.rss_dbm[off.valid]).mean() > 0.2


@pytest.mark.slow
def test_monte_carlo_part_converges_between_seeds(warehouse):
    scene, grid = warehouse
    tx = Transmitter((1.0, 1.0, 7.5))
    a = label_radio(scene, tx, grid, RadioConfig(seed=1))
    b = label_radio(scene, tx, grid, RadioConfig(seed=2))
    nlos = a.valid & ~a.los  # in line of sight the deterministic direct path dominates
    change = np.abs(a.rss_dbm[nlos] - b.rss_dbm[nlos])
    assert nlos.mean() > 0.5 and np.isfinite(change).all()
    assert np.median(change) < SEED_MEDIAN_TOL_DB
    assert np.percentile(change, 95) < SEED_P95_TOL_DB
    # the deterministic part does not depend on the seed at all
    c = label_radio(scene, tx, grid, RadioConfig(seed=1, sbr_rays=0))
    d = label_radio(scene, tx, grid, RadioConfig(seed=2, sbr_rays=0))
    np.testing.assert_array_equal(c.rss_dbm, d.rss_dbm)


def test_signal_is_strongest_near_the_transmitter(warehouse):
    scene, grid = warehouse
    # the corner against the far corner holds at any resolution: a quarter of the default cells
    grid = GridSpec(grid.x_min_m, grid.y_min_m, 2 * grid.cell_size_m, grid.nx // 2, grid.ny // 2)
    m = label_radio(scene, Transmitter((1.0, 1.0, 7.5)), grid, RadioConfig(sbr_rays=0))
    q = grid.ny // 4
    corner = np.nanmedian(m.rss_dbm[:q, :q])
    far = np.nanmedian(m.rss_dbm[-q:, -q:])
    assert corner > far + 20
