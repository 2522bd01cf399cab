"""Tier 1-2: radio propagation against analytic answers.

Tolerances (dB unless stated):
"""

from __future__ import annotations

import numpy as np
import pytest

from labels import LabelInputError, LabelScene, Plane
from labels.antenna import antenna_gain
from labels.electromagnetics import (
    free_space_path_loss_db,
    fresnel_reflection,
    knife_edge_loss_db,
    slab_coefficients,
    unpolarised_power,
    wavelength_m,
)
from labels.materials import MATERIALS, MaterialError, get_material
from labels.radio import RadioConfig, Transmitter, label_radio
from raytrace import GridSpec, TriangleMesh
from warehouse_gen.geometry import boxes_to_mesh

FRIIS_TOL_DB = 0.1
TWO_RAY_TOL_DB = 0.5
SLAB_TOL_DB = 0.2  # closed slabs and open sheets of a stated thickness alike
RECIPROCITY_TOL_DB = 0.5
KNIFE_EDGE_TOL_DB = 0.5
F_HZ = 3.5e9

#: Only the mechanism under test.
DIRECT_ONLY = dict(image_order=0, sbr_rays=0, diffraction=False)
NAMES = {0: "concrete", 1: "metal", 2: "cardboard", 3: "wood"}


def empty_mesh():
    return TriangleMesh(np.zeros((0, 3)), np.zeros((0, 3), int), np.zeros(0))


def line_grid(n=60, y=0.0):
    """Receivers at x = 1, 2, ..., n m (cell centres), y = ``y``."""
    return GridSpec(0.5, y - 0.5, 1.0, nx=n, ny=1)


def ref_fspl_db(d_m, f_hz):
    """Friis: 20 log10(4 pi d f / c)."""
    return 20 * np.log10(4 * np.pi * d_m * f_hz / 299_792_458.0)


def ref_slab_power(eps, d_m, f_hz, cos_theta=1.0):
    """P.2040-3 (43)-(44) written out again, both polarisations, unpolarised power."""
    lam = 299_792_458.0 / f_hz
    s2 = 1 - cos_theta**2
    root = np.sqrt(eps - s2 + 0j)
    root = -root if root.imag > 0 else root
    q = 2 * np.pi * d_m / lam * root
    out = []
    for r in (
        (cos_theta - root) / (cos_theta + root),
        (eps * cos_theta - root) / (eps * cos_theta + root),
    ):
        t = (1 - r**2) * np.exp(-1j * q) / (1 - r**2 * np.exp(-2j * q))
        out.append(abs(t) ** 2)
    return 0.5 * (out[0] + out[1])


def test_friis_helper_matches_the_reference_formula():
    assert free_space_path_loss_db(10.0, F_HZ) == pytest.approx(63.33, abs=0.01)
    d = np.linspace(1, 60, 50)
    np.testing.assert_allclose(free_space_path_loss_db(d, F_HZ), ref_fspl_db(d, F_HZ), atol=1e-9)


def test_empty_space_is_friis_from_1_to_60_m():
    scene = LabelScene(empty_mesh(), NAMES)
    tx = Transmitter((0.0, 0.0, 1.5), power_dbm=5.0)
    m = label_radio(scene, tx, line_grid(60), RadioConfig())
    d = np.arange(1, 61, dtype=float)
    np.testing.assert_allclose(m.path_gain_db[0], -ref_fspl_db(d, F_HZ), atol=FRIIS_TOL_DB)
    np.testing.assert_allclose(m.rss_dbm[0], 5.0 - ref_fspl_db(d, F_HZ), atol=FRIIS_TOL_DB)
    assert m.los.all() and m.valid.all()


def floor_scene():
    floor = boxes_to_mesh(np.array([[[-200, -200, -1.0], [200, 200, 0.0]]]), [0])
    bounds = ((-200.0, -200.0, 0.0), (200.0, 200.0, 100.0))
    return LabelScene(floor, NAMES, bounds_m=bounds, planes=(Plane(2, 0.0, "concrete"),))


@pytest.mark.parametrize("coherent", [False, True])
def test_floor_only_is_the_two_ray_model(coherent):
    h_tx, h_rx = 6.0, 1.5
    tx = Transmitter((0.0, 0.0, h_tx))
    cfg = RadioConfig(image_order=1, sbr_rays=0, diffraction=False, coherent=coherent)
    m = label_radio(floor_scene(), tx, line_grid(60), cfg)
    x = np.arange(1, 61, dtype=float)
    d1 = np.hypot(x, h_tx - h_rx)
    d2 = np.hypot(x, h_tx + h_rx)
    cos_i = (h_tx + h_rx) / d2
    eta = get_material("concrete").relative_permittivity(F_HZ)
    r_te, r_tm = fresnel_reflection(eta, cos_i)
    lam = wavelength_m(F_HZ)
    k = 2 * np.pi / lam
    if coherent:  # vertical polarisation: TM off the floor
        field = np.exp(-1j * k * d1) / d1 + r_tm * np.exp(-1j * k * d2) / d2
        expect = (lam / (4 * np.pi)) ** 2 * np.abs(field) ** 2
    else:
        expect = (lam / (4 * np.pi)) ** 2 * (1 / d1**2 + unpolarised_power(r_te, r_tm) / d2**2)
    np.testing.assert_allclose(m.path_gain_db[0], 10 * np.log10(expect), atol=TWO_RAY_TOL_DB)


def slab_scene(material_id, thickness_m, x0=5.5):
    wall = boxes_to_mesh(np.array([[[x0, -50, -50], [x0 + thickness_m, 50, 50]]]), [material_id])
    return LabelScene(wall, NAMES)


@pytest.mark.parametrize(("mid", "thickness"), [(0, 0.2), (3, 0.05), (2, 1.0), (0, 0.013)])
def test_one_slab_between_tx_and_rx(mid, thickness):
    tx = Transmitter((0.0, 0.0, 1.5))
    m = label_radio(slab_scene(mid, thickness), tx, line_grid(12), RadioConfig(**DIRECT_ONLY))
    eps = get_material(NAMES[mid]).relative_permittivity(F_HZ)
    t_db = 10 * np.log10(ref_slab_power(eps, thickness, F_HZ))
    x = np.arange(1, 13, dtype=float)
    inside = (x > 5.5) & (x < 5.5 + thickness)
    behind = x > 5.5 + thickness
    expect = -ref_fspl_db(x, F_HZ) + np.where(behind, t_db, 0.0)
    assert (m.valid[0] == ~inside).all()  # receivers inside the slab are invalid, not zero
    ok = ~inside
    np.testing.assert_allclose(m.path_gain_db[0, ok], expect[ok], atol=SLAB_TOL_DB)
    assert np.isnan(m.rss_dbm[0, inside]).all() and (m.rqmap[0, inside] == 0).all()
    assert not m.los[0, behind].any() and m.los[0, x < 5.5].all()


def sheet_scene(material_id, thickness_m, x0=5.5, flip=False):
    """One open sheet (two triangles, no interior) at x = x0 with a stated slab thickness."""
    v = np.array([[x0, -50, -50], [x0, 50, -50], [x0, 50, 50], [x0, -50, 50]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    mesh = TriangleMesh(v, f[:, ::-1] if flip else f, [material_id] * 2)  # solid = -1
    return LabelScene(mesh, NAMES, sheet_thickness_m=np.full(2, thickness_m))


@pytest.mark.parametrize(
    ("mid", "thickness", "flip"), [(0, 0.2, False), (3, 0.04, True), (2, 0.5, False)]
)
def test_one_sheet_is_one_slab(mid, thickness, flip):
    """A single-sheet wall (a scan's wall) transmits like the P.2040 slab of its stated thickness,
    whichever way its triangles face."""
    tx = Transmitter((0.0, 0.0, 1.5))
    m = label_radio(
        sheet_scene(mid, thickness, flip=flip), tx, line_grid(12), RadioConfig(**DIRECT_ONLY)
    )
    eps = get_material(NAMES[mid]).relative_permittivity(F_HZ)
    x = np.arange(1, 13, dtype=float)
    expect = -ref_fspl_db(x, F_HZ) + np.where(
        x > 5.5, 10 * np.log10(ref_slab_power(eps, thickness, F_HZ)), 0.0
    )
    assert m.valid.all()  # a sheet has no inside
    np.testing.assert_allclose(m.path_gain_db[0], expect, atol=SLAB_TOL_DB)
    assert not m.los[0, x > 5.5].any() and m.los[0, x < 5.5].all()


def test_oblique_sheet_matches_the_closed_slab():
    """At 40 degrees a 0.2 m concrete sheet and a 0.2 m concrete box give the same loss."""
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(9.5, 10 * np.tan(np.radians(40)) - 0.5, 1.0, nx=1, ny=1)
    a = label_radio(sheet_scene(0, 0.2), tx, grid, RadioConfig(**DIRECT_ONLY))
    b = label_radio(slab_scene(0, 0.2), tx, grid, RadioConfig(**DIRECT_ONLY))
    assert a.path_gain_db[0, 0] == pytest.approx(b.path_gain_db[0, 0], abs=0.01)


def test_a_metal_sheet_blocks_from_both_sides():
    tx = Transmitter((0.0, 0.0, 1.5))
    for flip in (False, True):
        m = label_radio(
            sheet_scene(1, 0.002, flip=flip), tx, line_grid(12), RadioConfig(**DIRECT_ONLY)
        )
        x = np.arange(1, 13)
        assert np.isneginf(m.path_gain_db[0, x > 5.5]).all()
        assert np.isfinite(m.path_gain_db[0, x < 5.5]).all()


def test_oblique_slab_uses_the_slab_thickness():
    """A 0.2 m concrete wall crossed at 40 degrees: loss of P.2040 at cos(40 deg), thickness 0.2 m."""
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(9.5, 10 * np.tan(np.radians(40)) - 0.5, 1.0, nx=1, ny=1)
    m = label_radio(slab_scene(0, 0.2), tx, grid, RadioConfig(**DIRECT_ONLY))  # wall at x = 5.5
    x, y = 10.0, grid.y_centers_m[0]
    d = np.hypot(x, y)
    cos_i = x / d
    eps = get_material("concrete").relative_permittivity(F_HZ)
    expect = -ref_fspl_db(d, F_HZ) + 10 * np.log10(ref_slab_power(eps, 0.2, F_HZ, cos_i))
    assert m.path_gain_db[0, 0] == pytest.approx(expect, abs=SLAB_TOL_DB)


def test_slab_formula_against_fabry_perot_for_a_lossless_slab():
    """|T|^2 = 1 / (1 + F sin^2(k n d)), F = ((n^2 - 1) / (2 n))^2 at normal incidence."""
    n = 2.0
    lam = wavelength_m(F_HZ)
    d = np.linspace(0.001, 0.2, 40)
    _, (t_te, t_tm) = slab_coefficients(n**2, d, np.ones_like(d), F_HZ)
    fp = 1 / (1 + ((n**2 - 1) / (2 * n)) ** 2 * np.sin(2 * np.pi * n * d / lam) ** 2)
    np.testing.assert_allclose(np.abs(t_te) ** 2, fp, rtol=1e-9)
    np.testing.assert_allclose(np.abs(t_tm) ** 2, fp, rtol=1e-9)


def test_metal_blocks_the_direct_path_completely():
    tx = Transmitter((0.0, 0.0, 1.5))
    m = label_radio(slab_scene(1, 0.002), tx, line_grid(12), RadioConfig(**DIRECT_ONLY))
    x = np.arange(1, 13)
    assert np.isneginf(m.path_gain_db[0, x > 5.5]).all()
    assert np.isfinite(m.path_gain_db[0, x < 5.5]).all()


def test_reciprocity():
    """Swapping transmitter and receiver changes the deterministic path gain by < 0.5 dB."""
    boxes = np.array(
        [
            [[-1, -1, -1], [21, 11, 0]],  # floor
            [[6, 2, 0], [7, 8, 3]],  # cardboard block
            [[12, 0, 0], [12.5, 5, 4]],  # metal screen
            [[-1, -1, 5], [21, 11, 6]],  # ceiling
        ]
    )
    mesh = boxes_to_mesh(boxes, [0, 2, 1, 0])
    bounds = ((-1.0, -1.0, 0.0), (21.0, 11.0, 5.0))
    planes = (Plane(2, 0.0, "concrete"), Plane(2, 5.0, "concrete"))
    scene = LabelScene(mesh, NAMES, bounds_m=bounds, planes=planes)
    cfg = RadioConfig(sbr_rays=0, image_order=2, rx_height_m=1.5)
    a, b = (2.5, 4.5), (17.5, 3.5)

    def one(src, dst):
        grid = GridSpec(dst[0] - 0.5, dst[1] - 0.5, 1.0, 1, 1)
        return label_radio(scene, Transmitter((src[0], src[1], 1.5)), grid, cfg).path_gain_db[0, 0]

    forward, backward = one(a, b), one(b, a)
    assert np.isfinite(forward)
    assert abs(forward - backward) < RECIPROCITY_TOL_DB


def test_knife_edge_over_a_thin_screen():
    """A 4 m high metal screen halfway between TX and RX (both 1.5 m): loss J(nu) of P.526."""
    screen = boxes_to_mesh(np.array([[[9.95, -50, 0], [10.05, 50, 4.0]]]), [1])
    scene = LabelScene(screen, NAMES)
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(19.5, -0.5, 0.1, nx=10, ny=10)  # a fine grid so the edge is sampled finely
    cfg = RadioConfig(image_order=0, sbr_rays=0, diffraction=True)
    m = label_radio(scene, tx, grid, cfg)
    x = grid.x_centers_m[0] + 0.0
    y = grid.y_centers_m[0]
    d = np.hypot(x, y)
    lam = wavelength_m(F_HZ)
    d1 = d2 = d / 2
    nu = 2.5 * np.sqrt(2 * (d1 + d2) / (lam * d1 * d2))
    expect = -ref_fspl_db(d, F_HZ) - (6.9 + 20 * np.log10(np.sqrt((nu - 0.1) ** 2 + 1) + nu - 0.1))
    assert m.path_gain_db[0, 0] == pytest.approx(expect, abs=KNIFE_EDGE_TOL_DB)
    assert not m.los.any()


def test_knife_edge_over_a_single_sheet_screen():
    """The same 4 m metal screen as one open sheet (no thickness, invisible from above): the
    diffraction profile still sees it, so the loss is the same J(nu), not free space."""
    v = np.array([[10.0, -50, 0], [10.0, 50, 0], [10.0, 50, 4.0], [10.0, -50, 4.0]])
    sheet = TriangleMesh(v, np.array([[0, 1, 2], [0, 2, 3]]), [1, 1])
    box = boxes_to_mesh(np.array([[[9.95, -50, 0], [10.05, 50, 4.0]]]), [1])
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(19.5, -0.5, 0.1, nx=10, ny=10)
    cfg = RadioConfig(image_order=0, sbr_rays=0, diffraction=True)
    a = label_radio(LabelScene(sheet, NAMES), tx, grid, cfg)
    b = label_radio(LabelScene(box, NAMES), tx, grid, cfg)
    np.testing.assert_allclose(a.path_gain_db, b.path_gain_db, atol=KNIFE_EDGE_TOL_DB)
    assert not a.los.any()


def test_knife_edge_loss_values():
    assert knife_edge_loss_db(0.0) == pytest.approx(6.0, abs=0.05)  # half the field
    assert knife_edge_loss_db(-0.8) == 0.0
    assert knife_edge_loss_db(-0.78 + 1e-9) == pytest.approx(0.0, abs=0.05)
    assert knife_edge_loss_db(2.4) == pytest.approx(20.54, abs=0.01)


def test_antenna_patterns():
    z = np.linspace(-1, 1, 2001)
    phi = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    Z, P = np.meshgrid(z, phi)
    r = np.sqrt(1 - Z**2)
    dirs = np.stack([r * np.cos(P), r * np.sin(P), Z], -1).reshape(-1, 3)
    for pattern in ("isotropic", "dipole"):
        mean = antenna_gain(pattern, dirs).mean()  # uniform in z and phi = uniform on the sphere
        assert mean == pytest.approx(1.0, rel=0.01)
    horizon = np.array([[1.0, 0, 0]])
    assert 10 * np.log10(antenna_gain("dipole", horizon)[0]) == pytest.approx(2.15, abs=0.01)
    assert antenna_gain("dipole", np.array([[0, 0, 1.0]]))[0] == 0.0
    assert 10 * np.log10(antenna_gain("sector", horizon)[0]) == pytest.approx(8.0)
    assert 10 * np.log10(antenna_gain("sector", -horizon)[0]) == pytest.approx(-22.0)
    assert antenna_gain("sector", np.array([[0, 1.0, 0]]), azimuth_deg=90)[0] == pytest.approx(
        10**0.8
    )


def test_materials_table_and_validity():
    concrete = get_material("concrete").relative_permittivity(3.5e9)
    assert concrete.real == pytest.approx(5.24) and -concrete.imag == pytest.approx(
        17.98 * 0.123 / 3.5, rel=0.01
    )
    assert set(MATERIALS) >= {"concrete", "brick", "wood", "glass", "metal", "cardboard"}
    with pytest.raises(MaterialError, match="outside the valid range"):
        get_material("brick").check_frequency(60e9)
    with pytest.raises(MaterialError, match="unknown material"):
        get_material("unobtainium")


def test_bad_inputs_are_named():
    box = boxes_to_mesh(np.array([[[4, -1, 0], [6, 1, 3]]]), [2])
    bounds = ((-10.0, -10.0, 0.0), (10.0, 10.0, 5.0))
    scene = LabelScene(box, NAMES, bounds_m=bounds)
    grid = line_grid(5)
    with pytest.raises(LabelInputError, match="inside an obstacle"):
        label_radio(scene, Transmitter((5.0, 0.0, 1.0)), grid)
    with pytest.raises(LabelInputError, match="outside the room"):
        label_radio(scene, Transmitter((50.0, 0.0, 1.0)), grid)
    with pytest.raises(MaterialError, match="frequency_hz 2e\\+11"):
        label_radio(scene, Transmitter((0.0, 0.0, 1.0)), grid, RadioConfig(frequency_hz=200e9))
    with pytest.raises(LabelInputError, match="no material name"):
        label_radio(LabelScene(box, {0: "concrete"}), Transmitter((0.0, 0.0, 1.0)), grid)
    from labels import LabelConfigError

    with pytest.raises(LabelConfigError, match="antenna"):
        Transmitter((0, 0, 1), antenna="yagi")
    with pytest.raises(LabelConfigError, match="position_m"):
        Transmitter((0, 0))
    with pytest.raises(LabelConfigError, match="frequency_hz"):
        RadioConfig(frequency_hz=-1.0)


@pytest.mark.parametrize("old", ["sbr_depth", "max_crossings"])
def test_settings_of_earlier_versions_are_refused_with_the_new_name(old):
    """``RadioConfig(sbr_depth=...)`` (and ``dataclasses.replace``) names ``max_depth``, as the
    label-set key does, instead of a bare unknown-keyword TypeError."""
    import dataclasses

    from labels import LabelConfigError

    with pytest.raises(
        LabelConfigError, match=f"{old}: no longer a setting: replaced by max_depth"
    ):
        RadioConfig(**{old: 3})
    with pytest.raises(LabelConfigError, match="replaced by max_depth"):
        dataclasses.replace(RadioConfig(), **{old: 3})
    with pytest.raises(TypeError, match="unexpected keyword argument 'bogus'"):
        RadioConfig(bogus=1)
