"""Tier 1-2: the steady-state heat solver and the temperature label against analytic
answers.

Tolerances:
- SLAB_RTOL: 1-D conduction between two fixed temperatures, linear profile (relative to dT):
  the finite-volume scheme holds a piecewise-linear profile exactly, so this is round-off; the
  same for the composite slab and the convective wall.
- RADIAL_RTOL: point source in a disc, T_b + Q/(2 pi k) ln(R/r): largest error relative to the
  temperature rise 3 cells from the source, for r from 3 cells off the source to 3 cells from
  the rim (the rim is a staircase of fixed cells on the square grid).
- BALANCE_RTOL: discrete energy balance (source power = heat leaving through the walls).
- REFINE_TOL_K: change of the solution when the cell size is halved (max over the coarse
  cell centres, kelvin).
- SAME_RTOL: two routes to one solve (floating cells against the same cells held fixed; a sheet
  against a box filling the same cells): round-off.
- LABEL_FLUX_RTOL: the heat leaving a label's walls, from its float32 map, against its sources'
  power (relative).
- LABEL_ATOL_K: a label's float32 map against the solver's float64 one (kelvin; float32 holds
  about 4e-6 K at 60 C).
"""

from __future__ import annotations

import numpy as np
import pytest

from labels import HeatSource, LabelInputError, LabelScene, ThermalConfig, label_temperature
from labels.thermal import (  # the solver's own unit tests
    Boundary,
    EnclosedSource,
    solve_steady_heat,
)
from raytrace import GridSpec, TriangleMesh

from .conftest import LIGHT_HEAT_NAMES as NAMES
from .conftest import light_heat_room as room

SLAB_RTOL = 1e-9
RADIAL_RTOL = 0.02
BALANCE_RTOL = 1e-9
REFINE_TOL_K = 0.5
SAME_RTOL = 1e-12
LABEL_FLUX_RTOL = 1e-4
LABEL_ATOL_K = 1e-3


def walls(kind="fixed", value=0.0, **sides):
    b = dict.fromkeys(("x0", "x1", "y0", "y1"), Boundary(kind, value))
    b.update(sides)
    return b


def test_1d_slab_between_two_fixed_temperatures_is_linear():
    nx, ny, h = 50, 4, 0.2
    k = np.full((ny, nx), 2.0)
    b = walls("insulated", x0=Boundary("fixed", 10.0), x1=Boundary("fixed", 30.0))
    T = solve_steady_heat(k, np.zeros((ny, nx)), h, b)
    x = (np.arange(nx) + 0.5) * h
    expect = 10.0 + 20.0 * x / (nx * h)
    np.testing.assert_allclose(T, np.broadcast_to(expect, T.shape), atol=SLAB_RTOL * 20.0)


def slab_1d(k_row, h, left, right):
    """Temperatures of a 1-D slab (4 rows of ``k_row``, insulated top and bottom)."""
    k = np.tile(np.asarray(k_row, float), (4, 1))
    return solve_steady_heat(k, np.zeros_like(k), h, walls("insulated", x0=left, x1=right))


def test_two_conductivities_in_series_carry_the_series_resistance_flux():
    """k1 over 4 m then k2 over 6 m between 0 and 100 C: q = dT / (L1/k1 + L2/k2), linear in
    each layer (the harmonic-mean face between them is that series resistance exactly)."""
    h, k1, k2 = 0.25, 0.5, 3.0
    x = (np.arange(40) + 0.5) * h
    T = slab_1d(np.where(x < 4.0, k1, k2), h, Boundary("fixed", 0.0), Boundary("fixed", 100.0))
    flux = 100.0 / (4.0 / k1 + 6.0 / k2)  # W/m^2, Fourier's law through two layers
    expect = np.where(x < 4.0, flux * x / k1, flux * 4.0 / k1 + flux * (x - 4.0) / k2)
    np.testing.assert_allclose(T, np.broadcast_to(expect, T.shape), atol=SLAB_RTOL * 100.0)


def test_a_convective_wall_adds_the_film_resistance_one_over_h():
    """Fixed 40 C at x = 0, a film h = 3 W/(m^2 K) to 10 C air at x = 10 m: q = dT / (L/k +
    1/h), the profile linear (cells of 0.5 m, so a film conductance that forgets the face
    length is off by 2x)."""
    h_cell, k, h_film = 0.5, 2.0, 3.0
    x = (np.arange(20) + 0.5) * h_cell
    T = slab_1d(
        np.full(20, k), h_cell, Boundary("fixed", 40.0), Boundary("convective", 10.0, h_film)
    )
    flux = 30.0 / (10.0 / k + 1.0 / h_film)  # W/m^2, conduction and film in series
    np.testing.assert_allclose(
        T, np.broadcast_to(40.0 - flux * x / k, T.shape), atol=SLAB_RTOL * 30
    )


def test_cells_no_path_joins_to_a_wall_float_and_a_source_there_is_refused():
    """A pocket walled in by k = 0 cells (and a zero-k cell alone) has no determined
    temperature: it gets ``floating_value``, the rest of the map is the map without it; a
    source in it has no steady state."""
    k = np.ones((12, 12))
    k[3:8, 3:8] = 0.0
    k[4:7, 4:7] = 1.0  # a 3 x 3 pocket inside a zero-k ring
    k[10, 1] = 0.0
    q = np.zeros((12, 12))
    q[1, 9] = 5.0
    T = solve_steady_heat(k, q, 0.5, walls("fixed", 20.0), floating_value=-7.0)
    assert (T[4:7, 4:7] == -7.0).all() and (T[3:8, 3] == -7.0).all() and T[10, 1] == -7.0
    solid = np.zeros((12, 12), bool)
    solid[3:8, 3:8] = True
    solid[10, 1] = True
    ref = solve_steady_heat(k, q, 0.5, walls("fixed", 20.0), fixed=solid, fixed_value=-7.0)
    np.testing.assert_allclose(T[~solid], ref[~solid], rtol=SAME_RTOL)
    q[5, 5] = 1.0
    with pytest.raises(EnclosedSource) as err:
        solve_steady_heat(k, q, 0.5, walls("fixed", 20.0))
    assert err.value.cell == (5, 5)
    insulated = solve_steady_heat(np.ones((4, 4)), np.zeros((4, 4)), 0.5, walls("insulated"),
                                  floating_value=3.0)  # fmt: skip
    assert (insulated == 3.0).all()


def test_point_source_in_a_disc_is_logarithmic():
    n, h, R, k, Q, Tb = 201, 0.1, 9.0, 1.5, 40.0, 20.0
    c = (np.arange(n) - n // 2) * h
    X, Y = np.meshgrid(c, c)
    r = np.hypot(X, Y)
    fixed = r >= R
    q = np.zeros((n, n))
    q[n // 2, n // 2] = Q
    T = solve_steady_heat(np.full((n, n), k), q, h, walls("fixed", Tb), fixed=fixed, fixed_value=Tb)
    ring = (r > 3 * h) & (r < R - 3 * h)
    expect = Tb + Q / (2 * np.pi * k) * np.log(R / r[ring])
    rise = Q / (2 * np.pi * k) * np.log(R / (3 * h))
    assert np.abs(T[ring] - expect).max() < RADIAL_RTOL * rise
    mid = ring & (r > 2.0) & (r < 4.0)  # and pointwise within 2 % in the bulk of the disc
    np.testing.assert_allclose(
        T[mid] - Tb, Q / (2 * np.pi * k) * np.log(R / r[mid]), rtol=RADIAL_RTOL
    )


def test_discrete_energy_balance():
    rng = np.random.default_rng(0)
    ny, nx, h = 30, 40, 0.5
    k = rng.uniform(0.1, 3.0, (ny, nx))
    q = np.zeros((ny, nx))
    q[5, 7], q[20, 30] = 30.0, 12.0
    T = solve_steady_heat(k, q, h, walls("fixed", 15.0))
    out = (
        (2 * k[:, 0] * (T[:, 0] - 15)).sum() + (2 * k[:, -1] * (T[:, -1] - 15)).sum()
        + (2 * k[0, :] * (T[0, :] - 15)).sum() + (2 * k[-1, :] * (T[-1, :] - 15)).sum()
    )  # fmt: skip
    assert out == pytest.approx(q.sum(), rel=BALANCE_RTOL)
    conv = dict.fromkeys(("x0", "x1", "y0", "y1"), Boundary("convective", 15.0, 4.0))
    T2 = solve_steady_heat(k, q, h, conv)
    assert T2.min() > T.min()  # a convective wall is a worse sink than a fixed one


def test_halving_the_cell_size_changes_little():
    def solve(n):
        h = 10.0 / n
        q = np.zeros((n, n))
        q[n // 4, n // 4] = 10.0  # same total power in the same 2.5 x 2.5 m quarter-cell block
        k = np.ones((n, n))
        k[:, n // 2] = 0.0  # an insulating wall ...
        k[: n // 5, n // 2] = 1.0  # ... with a gap
        return solve_steady_heat(k, q, h, walls("fixed", 0.0))

    # Compare block averages on a common 8 x 8 grid, away from the singular source cell (the
    # wall's zero-k cells have no temperature: NaN, left out of the means).
    coarse, fine = solve(40), solve(80)
    cb = np.nanmean(coarse.reshape(8, 5, 8, 5), axis=(1, 3))
    fb = np.nanmean(fine.reshape(8, 10, 8, 10), axis=(1, 3))
    far = np.ones((8, 8), dtype=bool)
    far[1:3, 1:3] = False
    assert np.abs(cb - fb)[far].max() < REFINE_TOL_K


def test_an_insulating_wall_with_one_gap():
    n, h = 60, 0.25
    k = np.ones((n, n))
    k[:, n // 2] = 0.0
    q = np.zeros((n, n))
    q[n // 2, n // 4] = 20.0  # left half
    closed = solve_steady_heat(k, q, h, walls("fixed", 0.0))
    assert np.abs(closed[:, n // 2 + 1 :]).max() < 1e-9  # the far side stays at ambient
    k[n - 6 : n - 3, n // 2] = 1.0  # a 3-cell gap near the top
    open_ = solve_steady_heat(k, q, h, walls("fixed", 0.0))
    right = open_[:, n // 2 + 1 :]
    assert right.max() > 0.05
    r, c = np.unravel_index(np.argmax(right), right.shape)
    assert n - 9 <= r <= n - 1 and c < 4  # the far side is warmest right behind the gap


def test_a_sheet_wall_is_a_one_cell_obstacle_like_a_thin_box():
    """An open sheet (a scanned partition, no thickness) through column 17 of the slice gives
    exactly the map of a closed 0.4 m box filling that column's centres."""
    grid = GridSpec(0, 0, 0.5, 40, 40)
    src = HeatSource((4.0, 10.0), 50.0)
    x = 8.75  # centre of column 17
    box = room([[[x - 0.2, 0.0, 0.001], [x + 0.2, 16.0, 3.0]]], [2])
    v = np.array([[x, 0.0, 0.0], [x, 16.0, 0.0], [x, 16.0, 3.0], [x, 0.0, 3.0]])
    shell = room()
    sheet_mesh = TriangleMesh(
        np.concatenate([shell.mesh.vertices, v]),
        np.concatenate(
            [shell.mesh.faces, np.array([[0, 1, 2], [0, 2, 3]]) + len(shell.mesh.vertices)]
        ),
        np.concatenate([shell.mesh.material, [2, 2]]),
        np.concatenate([shell.mesh.solid, [-1, -1]]),
    )
    sheet = LabelScene(sheet_mesh, NAMES, shell.bounds_m, shell.planes)
    cfg = ThermalConfig(k_obstacle_w_m_k=0.0)
    a, b = label_temperature(box, src, grid, cfg), label_temperature(sheet, src, grid, cfg)
    np.testing.assert_array_equal(a.valid, b.valid)
    assert (~b.valid[:32, 17]).all() and b.valid[32:, 17].all() and b.valid[:, 16].all()
    np.testing.assert_allclose(a.temperature_c, b.temperature_c, rtol=SAME_RTOL)
    # the room's own walls on the bounds are no obstacle in the slice
    assert not sheet.sheet_cells(grid, 1.0)[:, [0, 39]].any()


def test_temperature_label_on_a_scene():
    box = [[[8.0, 0.0, 0.001], [9.0, 16.0, 3.0]]]  # a long goods block: heat must go around it
    grid = GridSpec(0, 0, 0.5, 40, 40)
    src = HeatSource((4.0, 10.0), 50.0)
    m = label_temperature(room(box, [2]), src, grid, ThermalConfig(k_obstacle_w_m_k=0.0))
    assert not m.valid[2, 17] and m.valid[2, 15]
    assert np.isnan(m.temperature_c[~m.valid]).all()
    assert m.temperature_c[20, 8] > m.temperature_c[20, 40 - 9]  # source side warmer
    assert 0 <= m.normalised.min() and m.normalised.max() <= 1
    with pytest.raises(LabelInputError, match="outside the grid"):
        label_temperature(room(), HeatSource((40.0, 1.0)), grid)
    with pytest.raises(LabelInputError, match="no steady state"):
        label_temperature(room(), src, grid, ThermalConfig(boundary="insulated"))


def wall_flux_w_per_m(T, k, g_wall, ambient):
    """Heat leaving through the grid's four edges, ``sum g (T_edge - ambient)`` [W/m]."""
    edges = [(slice(None), 0), (slice(None), -1), (0, slice(None)), (-1, slice(None))]
    return sum((g_wall(k[e]) * (T[e].astype(np.float64) - ambient)).sum() for e in edges)


@pytest.mark.parametrize("boundary", ["fixed", "convective"])
def test_the_label_balances_its_sources_against_the_walls(boundary):
    """The label's sources (W per metre of height, in their cells) all leave through the walls:
    ``sum 2k (T - ambient)`` for fixed walls half a cell out, ``sum 1 / (1/(2k) + 1/(h a))`` for
    a film on faces of length ``a``; at 25 C ambient."""
    grid = GridSpec(0, 0, 0.5, 40, 40)
    cfg = ThermalConfig(ambient_c=25.0, boundary=boundary, h_convective_w_m2_k=4.0)
    sources = [HeatSource((4.0, 10.0), 50.0), HeatSource((15.0, 3.0), 20.0)]
    m = label_temperature(room(), sources, grid, cfg)
    k = np.full(grid.shape, cfg.k_air_w_m_k)
    if boundary == "fixed":
        out = wall_flux_w_per_m(m.temperature_c, k, lambda kk: 2 * kk, 25.0)
    else:
        film = 4.0 * grid.cell_size_m
        out = wall_flux_w_per_m(m.temperature_c, k, lambda kk: 1 / (1 / (2 * kk) + 1 / film), 25.0)
    assert out == pytest.approx(70.0, rel=LABEL_FLUX_RTOL)


def test_goods_conduct_k_obstacle_in_the_label():
    """A goods wall across the room at x = 8-9 m: the label is the solver's map with
    ``k_obstacle`` in the two columns the wall fills and the source in its cell."""
    grid = GridSpec(0, 0, 0.5, 40, 40)
    scene = room([[[8.0, 0.0, 0.001], [9.0, 20.0, 3.0]]], [2])
    cfg = ThermalConfig(k_obstacle_w_m_k=0.2)
    m = label_temperature(scene, HeatSource((4.0, 10.0), 50.0), grid, cfg)
    k = np.full(grid.shape, cfg.k_air_w_m_k)
    k[:, 16:18] = 0.2
    q = np.zeros(grid.shape)
    q[20, 8] = 50.0
    ref = solve_steady_heat(k, q, 0.5, walls("fixed", cfg.ambient_c))
    assert (~m.valid[:, 16:18]).all() and m.valid[:, :16].all() and m.valid[:, 18:].all()
    np.testing.assert_allclose(m.temperature_c[m.valid], ref[m.valid], rtol=0, atol=LABEL_ATOL_K)
    assert ref[20, 30] - cfg.ambient_c > 0.01  # heat crosses the wall: its k shows


def test_a_pocket_walled_in_by_perfect_insulators_stays_at_ambient():
    """Four goods blocks of k = 0 enclose free cells: they stay at the ambient temperature,
    valid; a source inside, or inside a k = 0 block, is refused (no steady state)."""
    ring = [[[6.0, 6.0, 0.001], [14.0, 7.0, 3.0]], [[6.0, 13.0, 0.001], [14.0, 14.0, 3.0]],
            [[6.0, 7.0, 0.001], [7.0, 13.0, 3.0]], [[13.0, 7.0, 0.001], [14.0, 13.0, 3.0]]]  # fmt: skip
    scene = room(ring, [2] * 4)
    grid = GridSpec(0, 0, 0.5, 40, 40)
    cfg = ThermalConfig(k_obstacle_w_m_k=0.0, ambient_c=20.0)
    m = label_temperature(scene, HeatSource((3.0, 3.0), 50.0), grid, cfg)
    inside = m.temperature_c[15:25, 15:25]
    assert m.valid[15:25, 15:25].all() and (inside == 20.0).all()
    assert m.temperature_c[5, 5] > 21.0  # the source's side is heated
    for where in ((10.0, 10.0), (6.5, 10.0)):  # in the pocket; in a block
        with pytest.raises(LabelInputError, match="no steady state"):
            label_temperature(scene, HeatSource(where, 50.0), grid, cfg)
    still = label_temperature(room(), [], grid, ThermalConfig(boundary="insulated"))
    assert (still.temperature_c == 20.0).all()
