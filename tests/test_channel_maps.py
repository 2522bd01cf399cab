"""Channel maps (delays, arrival angles, K-factor) on tiny scenes, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from labels.electromagnetics import (
    SPEED_OF_LIGHT_M_S,
    fresnel_reflection,
    slab_coefficients,
    unpolarised_power,
)
from labels.geometry import LabelScene, Plane, receiver_points
from labels.materials import MATERIALS
from labels.radio import RadioConfig, Transmitter, label_radio
from labels.radio.channel import CHANNEL_FIELDS, K_FACTOR_RANGE_DB, ChannelSums
from raytrace import GridSpec
from warehouse_gen.geometry import boxes_to_mesh

#: A single line-of-sight path: toa = d / c.
TOA_S = 0.1e-9
#: Direct path + floor image: RMS delay spread and K-factor against the two-path closed form.
TWO_RAY_REL = 0.02
#: A wall reflection arrives from its image source (image method and Monte-Carlo rays).
AZIMUTH_DEG = 1.0
#: A path diffracted by one edge (or over a row of tops): delay of its geometric path.
EDGE_DELAY_S = 0.1e-9
#: Monte-Carlo floor reflection (1 m cells, per-cell estimate): mean delay of the image path.
MC_DELAY_S = 0.3e-9
#: Diffusely scattered power off a Lambertian floor: mean delay and RMS spread against the
#: surface integral (2 m photon patches blur where on a patch a path turned).
DIFFUSE_REL = 0.03

C = SPEED_OF_LIGHT_M_S
F_HZ = 3.5e9
NAMES = {0: "concrete", 1: "metal"}
OFF = dict(direct=False, image_order=0, sbr_rays=0, diffraction=False, local_mean_m=0.0)


def floor_scene(extent=30.0, boxes=(), materials=(), planes=None):
    """A 2 m concrete floor slab under z = 0 and optional extra boxes; no walls."""
    slab = [[[-extent, -extent, -2.0], [extent, extent, 0.0]]]
    mesh = boxes_to_mesh(np.array(slab + [list(b) for b in boxes], float), [0, *materials])
    bounds = ((-extent, -extent, 0.0), (extent, extent, 20.0))
    return LabelScene(mesh, NAMES, bounds, planes or (Plane(2, 0.0, "concrete"),))


def at(channel_map, grid):
    return {k: v.ravel().astype(np.float64) for k, v in channel_map.items()}, receiver_points(
        grid, 1.5
    )


def test_every_field_is_documented_and_a_disabled_map_is_empty():
    grid = GridSpec(2.0, 0.0, 1.0, nx=2, ny=1)
    scene = floor_scene()
    tx = Transmitter((0.0, 0.0, 3.0))
    m = label_radio(scene, tx, grid, RadioConfig(**{**OFF, "direct": True}))
    assert set(m.channel) == set(CHANNEL_FIELDS)
    assert all(v.shape == grid.shape and v.dtype == np.float32 for v in m.channel.values())
    off = label_radio(scene, tx, grid, RadioConfig(**{**OFF, "direct": True}, channel=False))
    assert off.channel == {}
    np.testing.assert_array_equal(off.path_gain_db, m.path_gain_db)


def test_a_single_line_of_sight_path():
    """Direct path only: toa = mean delay = d / c, no spread, arrival from the transmitter."""
    scene = floor_scene()
    tx = Transmitter((1.0, -2.0, 4.0))
    grid = GridSpec(3.0, 1.0, 2.0, nx=5, ny=3)
    m = label_radio(scene, tx, grid, RadioConfig(**{**OFF, "direct": True}))
    ch, rx = at(m.channel, grid)
    v = np.asarray(tx.position_m) - rx
    d = np.linalg.norm(v, axis=1)
    np.testing.assert_allclose(ch["toa_s"], d / C, atol=TOA_S)
    np.testing.assert_allclose(ch["mean_delay_s"], d / C, atol=TOA_S)
    assert np.all(ch["delay_spread_s"] < 1e-3 * TOA_S)
    np.testing.assert_allclose(ch["aoa_azimuth_deg"], np.degrees(np.arctan2(v[:, 1], v[:, 0])),
                               atol=1e-3)  # fmt: skip
    np.testing.assert_allclose(ch["aoa_elevation_deg"], np.degrees(np.arcsin(v[:, 2] / d)),
                               atol=1e-3)  # fmt: skip
    assert np.all(ch["angular_spread_deg"] < 0.05)
    assert np.all(ch["k_factor_db"] == K_FACTOR_RANGE_DB[1])  # nothing but the one path


def test_two_rays_over_the_floor_give_the_closed_form_delay_spread_and_k_factor():
    """Direct path and floor image (S = 0): two paths of powers P1, P2 and delays t1 < t2 have
    RMS spread (t2 - t1) sqrt(P1 P2) / (P1 + P2) = dt sqrt(K) / (1 + K) with K = P1 / P2
    (ITU-R P.1407-6 s. 2.2 for two paths), K = d2^2 / (|R|^2 d1^2)."""
    scene = floor_scene()
    tx = Transmitter((0.0, 0.0, 5.0))
    grid = GridSpec(5.0, -0.5, 1.0, nx=16, ny=1)
    cfg = RadioConfig(**{**OFF, "direct": True, "image_order": 1}, scattering_coefficient=0.0)
    m = label_radio(scene, tx, grid, cfg)
    ch, rx = at(m.channel, grid)
    horiz = np.hypot(rx[:, 0], rx[:, 1])
    d1 = np.hypot(horiz, 5.0 - 1.5)
    d2 = np.hypot(horiz, 5.0 + 1.5)
    r_te, r_tm = fresnel_reflection(MATERIALS["concrete"].relative_permittivity(F_HZ), 6.5 / d2)
    k = d2**2 / (unpolarised_power(r_te, r_tm) * d1**2)
    dt = (d2 - d1) / C
    spread = dt * np.sqrt(k) / (1 + k)
    np.testing.assert_allclose(ch["delay_spread_s"], spread, rtol=TWO_RAY_REL)
    np.testing.assert_allclose(10 ** (ch["k_factor_db"] / 10), k, rtol=TWO_RAY_REL)
    np.testing.assert_allclose(ch["toa_s"], d1 / C, atol=TOA_S)
    np.testing.assert_allclose(ch["mean_delay_s"], (k * d1 + d2) / (k + 1) / C, rtol=1e-4)


def wall_scene(plane: bool):
    """A 0.3 m concrete wall at x = 5, nothing else: a room plane for the image method, or
    only a box for the Monte-Carlo rays."""
    wall = [[[5.0, -20.0, -10.0], [5.3, 20.0, 10.0]]]
    mesh = boxes_to_mesh(np.array(wall), [0])
    if plane:
        return LabelScene(mesh, NAMES, ((-20, -20, -10), (5, 20, 10)), (Plane(0, 5.0, "concrete"),))
    return LabelScene(mesh, NAMES)


@pytest.mark.parametrize("plane", [True, False], ids=["image", "monte-carlo"])
def test_a_wall_reflection_arrives_from_its_image_source(plane):
    """Transmitter 3 m before the wall: the reflection arrives at every receiver from the
    mirrored transmitter (x = 7), its delay the unfolded path."""
    tx = Transmitter((2.0, 0.0, 1.5))
    grid = GridSpec(0.0, 2.0, 0.5, nx=4, ny=4)
    if plane:
        cfg = RadioConfig(**{**OFF, "image_order": 1}, scattering_coefficient=0.0)
        m = label_radio(wall_scene(True), tx, grid, cfg)
    else:
        cfg = RadioConfig(**{**OFF, "sbr_rays": 2_000_000}, scattering_coefficient=0.0,
                          max_depth=1)  # fmt: skip
        m = label_radio(wall_scene(False), tx, grid, cfg, rng=np.random.default_rng(0))
    ch, rx = at(m.channel, grid)
    v = np.array([2 * 5.0 - 2.0, 0.0, 1.5]) - rx  # the wall's face is x = 5: image at 8
    expect = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    assert np.all(np.abs(ch["aoa_azimuth_deg"] - expect) < AZIMUTH_DEG)
    tol = TOA_S if plane else MC_DELAY_S
    np.testing.assert_allclose(ch["mean_delay_s"], np.linalg.norm(v, axis=1) / C, atol=tol)


def test_the_monte_carlo_floor_reflection_has_the_image_paths_delay_and_elevation():
    """Forward rays off the floor (S = 0), scored in the receiver slab: mean delay of the image
    path and arrival from below at the image's elevation."""
    scene = floor_scene()
    tx = Transmitter((0.0, 0.0, 5.0))
    grid = GridSpec(5.0, -0.5, 1.0, nx=10, ny=1)
    cfg = RadioConfig(**{**OFF, "sbr_rays": 2_000_000}, scattering_coefficient=0.0, max_depth=1)
    m = label_radio(scene, tx, grid, cfg, rng=np.random.default_rng(0))
    ch, rx = at(m.channel, grid)
    image = np.array([0.0, 0.0, -5.0])
    v = image - rx
    d2 = np.linalg.norm(v, axis=1)
    np.testing.assert_allclose(ch["mean_delay_s"], d2 / C, atol=MC_DELAY_S)
    el = np.degrees(np.arcsin(v[:, 2] / d2))
    assert np.all(np.abs(ch["aoa_elevation_deg"] - el) < AZIMUTH_DEG)


def test_diffuse_floor_delays_match_the_surface_integral():
    """Concrete floor scattering all it reflects (S = 1: no specular path): the power-weighted
    mean delay and RMS spread of (r_i + r_s) / c over the floor, weighted by the Lambertian
    integrand of test_multipath_scenes, on a 5 cm grid."""
    scene = floor_scene()
    tx = Transmitter((0.0, 0.0, 5.0))
    grid = GridSpec(2.0, -1.0, 2.0, nx=3, ny=1)
    cfg = RadioConfig(**{**OFF, "sbr_rays": 1_000_000}, scattering_coefficient=1.0, max_depth=1)
    m = label_radio(scene, tx, grid, cfg, rng=np.random.default_rng(0))
    ch, rx_points = at(m.channel, grid)
    eta = MATERIALS["concrete"].relative_permittivity(F_HZ)
    step = 0.05
    g = np.arange(-30 + step / 2, 30, step)
    x, y = np.meshgrid(g, g, indexing="ij")
    ri = np.sqrt(x**2 + y**2 + 25.0)
    (r_te, r_tm), _ = slab_coefficients(eta, 2.0, 5.0 / ri, F_HZ)
    lit = unpolarised_power(r_te, r_tm) * (5.0 / ri) / ri**2
    for j, rx in enumerate(rx_points):
        rs = np.sqrt((x - rx[0]) ** 2 + (y - rx[1]) ** 2 + 1.5**2)
        w = lit * (1.5 / rs) / rs**2
        tau = (ri + rs) / C
        mean = (w * tau).sum() / w.sum()
        spread = np.sqrt((w * tau**2).sum() / w.sum() - mean**2)
        assert abs(ch["mean_delay_s"][j] / mean - 1) < DIFFUSE_REL
        assert abs(ch["delay_spread_s"][j] / spread - 1) < DIFFUSE_REL
        assert ch["k_factor_db"][j] == K_FACTOR_RANGE_DB[0]  # no deterministic component
        straight = np.linalg.norm(rx - np.asarray(tx.position_m))
        assert ch["toa_s"][j] * C >= straight - 1e-6  # never before the straight line


def test_a_cell_reached_only_round_an_edge_has_the_edge_paths_delay():
    """The metal pillar of test_multipath_scenes: receivers beside its shadow get power only
    round the vertical edge at (4, -1); delay (|tx - Q| + |Q - rx|) / c, arriving from Q."""
    pillar = [[[4.0, -1.0, -10.0], [6.0, 1.0, 10.0]]]
    scene = LabelScene(boxes_to_mesh(np.array(pillar), [1]), NAMES)
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(6.6, -1.6, 0.3, nx=3, ny=1)
    m = label_radio(scene, tx, grid, RadioConfig(image_order=0, sbr_rays=0))
    ch, rx = at(m.channel, grid)
    q = np.array([4.0, -1.0, 1.5])
    length = np.linalg.norm(q - tx.position_m) + np.linalg.norm(q - rx, axis=1)
    np.testing.assert_allclose(ch["toa_s"], length / C, atol=EDGE_DELAY_S)
    np.testing.assert_allclose(ch["mean_delay_s"], length / C, atol=EDGE_DELAY_S)
    v = q - rx
    az = np.degrees(np.arctan2(v[:, 1], v[:, 0]))
    assert np.all(np.abs(ch["aoa_azimuth_deg"] - az) < AZIMUTH_DEG)


def test_over_two_walls_the_delay_is_the_taut_strings():
    """The two metal walls of test_multipath_scenes: the only path runs over their four top
    edges; its delay is the length of the string tx -> edges -> rx."""
    walls = [[[9.95, -5, -1], [10.05, 5, 3.0]], [[15.95, -5, -1], [16.05, 5, 3.0]]]
    scene = LabelScene(boxes_to_mesh(np.array(walls), [1, 1]), NAMES)
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(24.0, -0.0125, 0.025, nx=2, ny=1)
    m = label_radio(scene, tx, grid, RadioConfig(image_order=0, sbr_rays=0))
    ch, rx = at(m.channel, grid)
    for j, p in enumerate(rx):
        xs = np.array([0.0, 9.95, 10.05, 15.95, 16.05, p[0]])
        zs = np.array([1.5, 3.0, 3.0, 3.0, 3.0, 1.5])
        length = np.hypot(np.diff(xs), np.diff(zs)).sum()
        assert abs(ch["toa_s"][j] - length / C) < EDGE_DELAY_S


def test_channel_sums_add_repeated_receivers_and_transmitters():
    """Paths for the same receiver in one call all count; two transmitters' sums add."""
    a = ChannelSums.zeros(2)
    a.add_paths([1.0, 3.0], [3.0, 6.0], [[1, 0, 0], [0, 1, 0]], idx=[0, 0], deterministic=True)
    b = ChannelSums.zeros(2)
    b.add_paths([1.0], [1.5], [[-1, 0, 0]], idx=[1])
    a.add(b)
    maps = a.maps((2,), np.array([True, True]))
    assert maps["mean_delay_s"][0] == pytest.approx((3.0 + 18.0) / 4.0 / C, rel=1e-6)
    assert maps["toa_s"][0] == pytest.approx(3.0 / C, rel=1e-6)
    assert maps["k_factor_db"][0] == pytest.approx(10 * np.log10(3.0), rel=1e-5)
    assert maps["aoa_azimuth_deg"][1] == -180.0  # [-180, 180)
    assert maps["k_factor_db"][1] == K_FACTOR_RANGE_DB[0]


def test_a_cell_with_power_but_no_path_of_its_own_has_no_earliest_arrival():
    """Power that reached a cell only through the local mean (its neighbours' rays) carries
    delay moments but no shortest path: ``toa_s`` is NaN there (not +inf), the rest finite."""
    sums = ChannelSums.zeros(2)
    moments = np.array([[1e-9, 1e-9], [3e-8, 4e-8], [1e-6, 2e-6], [1e-9, 0], [0, 1e-9], [0, 0]])
    sums.add_moments(moments, np.array([30.0, np.inf]))
    maps = sums.maps((1, 2), np.array([True, True]))
    assert maps["toa_s"][0, 0] == pytest.approx(30.0 / SPEED_OF_LIGHT_M_S, rel=1e-6)
    assert np.isnan(maps["toa_s"][0, 1])
    assert np.isfinite(maps["mean_delay_s"]).all() and np.isfinite(maps["delay_spread_s"]).all()
