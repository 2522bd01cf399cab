"""Tier 1, the multipath mechanisms against analytic and published answers.

Each test names its reference; tolerances are stated here, once.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import erfc

from labels.electromagnetics import slab_coefficients, unpolarised_power, wavelength_m
from labels.materials import MATERIALS
from labels.radio.knife_edges import (
    guarded_multi_edge_field,
    multi_edge_field,
    single_edge_field,
)
from labels.radio.photon_map import PhotonMap
from labels.radio.surfaces import slab_table
from labels.radio.utd import grazing_reflection, transition_function, wedge_coefficient

from .references import luebbers_by_hand

#: UTD total field against the exact Sommerfeld half-plane, outside the transition regions.
HALF_PLANE_DB = 0.5
#: Knife-edge chain against closed forms (grazing orthant probabilities, J(nu)).
CLOSED_FORM_DB = 0.01
#: The chain's complex field against the closed forms' (phase included): |A - F(nu)| for one
#: edge, |A - 1/(N+1)| for N equally spaced edges at grazing.
ONE_EDGE_FIELD_ABS = 1e-6
#: Knife-edge chain against ITU-R P.526-15 section 4.3 (two edges, principal-edge method with
#: the Tc correction) and section 4.4 (Epstein-Peterson with the C_N correction, large nu).
P526_TWO_EDGES_DB = 1.0
P526_LARGE_NU_DB = 0.1
#: Slack of the energy bookkeeping (reflected + scattered + transmitted <= incident), as a
#: fraction of the incident power.
ENERGY_SLACK_REL = 1e-6
#: The rays' tabulated slab coefficients against the exact P.2040 formulas: absolute |R|^2 and
#: |T|^2, and |T|^2 in dB where it is above 1e-12.
SLAB_TABLE_ABS = 1e-5
SLAB_TABLE_DB = 0.01
#: Kouyoumjian-Pathak's transition function against its 8-digit table (absolute).
TRANSITION_TABLE_ABS = 1e-7
#: Luebbers' lossy-wedge coefficients against the formula written in the test (absolute, m^0.5).
LUEBBERS_ABS = 2e-6
#: (D_s + D_h) / 2 of a half-plane against P.526's knife-edge J(nu) (Kirchhoff screen).
KIRCHHOFF_SCREEN_DB = 0.05
#: A concave knife-edge profile against the same integral at 512 nodes per edge (20.3905 dB).
CONVERGED_DB = 0.01
#: Lambertian directions drawn per test; their mean cos(theta) against 2/3 (about 5 standard
#: errors, sqrt(1/18 / n)), and the Kolmogorov-Smirnov distance of cos^2(theta) and of the
#: azimuth from the uniform law (the 0.1 % critical value is 1.95 / sqrt(n) = 0.0087; a
#: uniform hemisphere instead of the cosine lobe gives sup |sqrt(x) - x| = 0.25 for cos^2).
LAMBERT_DRAWS = 50_000
LAMBERT_MEAN_COS_ABS = 5e-3
LAMBERT_KS = 0.0087
#: Uniform points per photon patch against the mean (equal areas; 400 000 points).
PATCH_COUNT_REL = 0.05
#: The radiance table against the photons summed by hand (the same float64 sums).
RADIANCE_REL = 1e-12

F_HZ = 3.5e9
LAM = wavelength_m(F_HZ)


# --- UTD -----------------------------------------------------------------------------------
def sommerfeld_half_plane(k_rho, phi, phi_i, soft):
    """Exact total field of a plane wave ``exp(j k rho cos(phi - phi_i))`` on a PEC half-plane
    along phi = 0 (Sommerfeld): ``f(phi - phi_i) -+ f(phi + phi_i)``, ``f(psi) = e^{j k rho cos
    psi} Fr(sqrt(2 k rho) cos(psi / 2))``, ``Fr(a) = erfc(-a e^{j pi/4}) / 2``."""

    def f(psi):
        a = np.sqrt(2 * k_rho) * np.cos(psi / 2)
        return np.exp(1j * k_rho * np.cos(psi)) * 0.5 * erfc(-a * np.exp(1j * np.pi / 4))

    return f(phi - phi_i) - f(phi + phi_i) if soft else f(phi - phi_i) + f(phi + phi_i)


@pytest.mark.parametrize("soft", [True, False])
@pytest.mark.parametrize("k_rho", [2 * np.pi, 10 * np.pi])
def test_utd_half_plane_equals_the_exact_solution(k_rho, soft):
    """GO plus the UTD diffracted field (n = 2, plane wave, L = rho) reproduces Sommerfeld's
    exact half-plane field at every angle away from the transition regions."""
    phi_i = np.radians(60.0)
    r = -1.0 if soft else 1.0
    for phi_deg in (10, 30, 100, 150, 200, 260, 300, 330):
        phi = np.radians(phi_deg)
        d = wedge_coefficient(phi, phi_i, 2.0, 1.0, k_rho, np.pi / 2, r, r)
        go = np.exp(1j * k_rho * np.cos(phi - phi_i)) * (phi < np.pi + phi_i)
        go += r * np.exp(1j * k_rho * np.cos(phi + phi_i)) * (phi < np.pi - phi_i)
        total = go + d * np.exp(-1j * k_rho) / np.sqrt(k_rho)  # field at rho, k = 1
        exact = sommerfeld_half_plane(k_rho, phi, phi_i, soft)
        assert abs(20 * np.log10(abs(total) / abs(exact))) < HALF_PLANE_DB, phi_deg


def test_transition_function_reference_values():
    """K-P's F(x) at tabulated points (independent table, 8 digits)."""
    table = {0.3: 0.57171324 + 0.27299155j, 1.0: 0.80952548 + 0.23219939j,
             4.0: 0.96578828 + 0.10728867j, 100.0: 0.99992507 + 0.00499813j}  # fmt: skip
    for x, ref in table.items():
        assert abs(transition_function(x) - ref) < TRANSITION_TABLE_ABS


def test_luebbers_lossy_concrete_corner_equals_the_formula_by_hand():
    """Luebbers' lossy 90-degree wedge (concrete at 3.5 GHz, phi' = 45 deg, L = 2.5 m, both
    sides of the shadow boundary and deep in the shadow): labels.radio.utd against the
    formula written in this test (:func:`luebbers_by_hand`) and against the values it gave
    when first written (0.059320 - 0.053561j, 0.086160 - 0.083848j at 250 deg)."""
    eta = MATERIALS["concrete"].relative_permittivity(F_HZ)
    k = 2 * np.pi / LAM
    first = {250: (0.059320 - 0.053561j, 0.086160 - 0.083848j),
             265: (0.017775 - 0.016210j, 0.035942 - 0.036769j)}  # fmt: skip
    for phi_deg in (200, 230, 250, 265):
        phi, phi_i = np.radians(phi_deg), np.radians(45.0)
        r0s, r0h = grazing_reflection(eta, phi_i)
        rns, rnh = grazing_reflection(eta, 1.5 * np.pi - phi)
        ds = wedge_coefficient(phi, phi_i, 1.5, k, 2.5, np.pi / 2, r0s, rns)
        dh = wedge_coefficient(phi, phi_i, 1.5, k, 2.5, np.pi / 2, r0h, rnh)
        ds_ref, dh_ref = luebbers_by_hand(phi, phi_i, 1.5, k, 2.5, eta)
        assert abs(ds - ds_ref) < LUEBBERS_ABS and abs(dh - dh_ref) < LUEBBERS_ABS, phi_deg
        if phi_deg in first:
            assert abs(ds - first[phi_deg][0]) < LUEBBERS_ABS, phi_deg
            assert abs(dh - first[phi_deg][1]) < LUEBBERS_ABS, phi_deg


def test_point_source_half_plane_mean_of_soft_and_hard_is_the_knife_edge():
    """For a point source over a screen, (D_s + D_h) / 2 with the spherical spreading factor
    gives ITU-R P.526's knife-edge J(nu) (the Kirchhoff screen is the mean of the two)."""
    for d1, d2, h in ((10.0, 20.0, 0.3), (10.0, 20.0, 1.0), (5.0, 5.0, 0.5)):
        s1, s2 = np.hypot(d1, h), np.hypot(d2, h)
        phi_i = np.pi / 2 - np.arctan2(h, d1)  # face 0 pointing down the screen
        phi = 3 * np.pi / 2 + np.arctan2(h, d2)
        k = 2 * np.pi / LAM
        dist = s1 * s2 / (s1 + s2)
        d = [wedge_coefficient(phi, phi_i, 2.0, k, dist, np.pi / 2, r, r) for r in (-1, 1)]
        field = 0.5 * (d[0] + d[1]) * np.sqrt(s1 / (s2 * (s1 + s2))) * (s1 + s2) / s1
        nu = h * np.sqrt(2 * (d1 + d2) / (LAM * d1 * d2))
        assert abs(20 * np.log10(abs(field) / abs(single_edge_field(nu)))) < KIRCHHOFF_SCREEN_DB


# --- knife edges -------------------------------------------------------------------------
def test_one_knife_edge_is_j_of_nu():
    """ITU-R P.526-15 section 4.1: the exact single-edge field, J(0) = 6.02 dB, and the complex
    field itself, F(nu) = (1 + j)/2 int_nu^inf exp(-j pi t^2 / 2) dt (its phase too)."""
    for d1, d2, h in ((10, 20, 0.3), (5, 5, 0.5), (30, 30, -0.4), (10, 10, 0.0), (3, 4, 1.0)):
        nu = h * np.sqrt(2 * (d1 + d2) / (LAM * d1 * d2))
        a = multi_edge_field([[d1, d2]], [[h]], LAM)[0]
        assert abs(20 * np.log10(abs(a) / abs(single_edge_field(nu)))) < CLOSED_FORM_DB
        assert abs(a - single_edge_field(nu)) < ONE_EDGE_FIELD_ABS, (d1, d2, h)


@pytest.mark.parametrize("n_edges", [2, 3, 6])
def test_equally_spaced_edges_at_grazing_give_one_over_n_plus_one(n_edges):
    """Vogler's multiple knife edges, all at grazing and equally spaced: A = 1/(N+1), a real
    number (so the chain's overall phase is checked too)."""
    a = multi_edge_field([[5.0] * (n_edges + 1)], [[0.0] * n_edges], LAM)[0]
    assert abs(20 * np.log10(abs(a) * (n_edges + 1))) < CLOSED_FORM_DB
    assert abs(a - 1.0 / (n_edges + 1)) < ONE_EDGE_FIELD_ABS


def test_two_and_three_unequal_edges_at_grazing_match_the_orthant_closed_forms():
    """Grazing edges: A is the orthant probability of the bridge covariance M^-1:
    1/4 + asin(rho)/(2 pi) for two, 1/8 + sum asin(rho_ij)/(4 pi) for three."""
    for r in ([5.0, 1.0, 20.0], [10.0, 2.5, 2.5, 15.0]):
        n = len(r) - 1
        m = np.diag([1 / r[i] + 1 / r[i + 1] for i in range(n)])
        for i in range(n - 1):
            m[i, i + 1] = m[i + 1, i] = -1 / r[i + 1]
        cov = np.linalg.inv(m)
        corr = cov / np.sqrt(np.outer(np.diag(cov), np.diag(cov)))
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
        closed = 0.5**n + sum(np.arcsin(corr[i, j]) for i, j in pairs) / (2 ** (n - 1) * np.pi)
        a = multi_edge_field([r], [[0.0] * n], LAM)[0]
        assert abs(20 * np.log10(abs(a) / closed)) < CLOSED_FORM_DB


def test_a_chain_outside_its_reach_falls_back_to_its_main_edge():
    """Two rack tops metres above the line millimetres from the transmitter (a drawn
    transmitter beside a rack gave this path; the chain overflowed to NaN there): the guarded
    field is finite and is P.526's single edge of the largest nu; paths the chain handles keep
    its value exactly."""
    r, h = np.array([[1e-3, 1e-3, 4.1876]]), np.array([[2.371, 3.8737]])
    with np.errstate(over="ignore", invalid="ignore"):
        assert not np.isfinite(multi_edge_field(r, h, LAM)[0])
    d1 = np.cumsum(r[0])[:-1]
    nu = h[0] * np.sqrt(2 * r.sum() / (LAM * d1 * (r.sum() - d1)))
    guarded = guarded_multi_edge_field(r, h, LAM)[0]
    assert guarded == single_edge_field(nu.max()) and abs(guarded) ** 2 < 1e-6
    ok_r, ok_h = [[20, 5, 20], [10, 1, 9]], [[1.0, 0.5], [0.3, 0.3]]
    np.testing.assert_array_equal(guarded_multi_edge_field(ok_r, ok_h, LAM),
                                  multi_edge_field(ok_r, ok_h, LAM))  # fmt: skip


def p526_two_edges_db(a, b, c, h1, h2):
    """ITU-R P.526-15 section 4.3 (ii): main edge on the whole path, the second on its
    sub-path, minus Tc = [12 - 20 log10(2 / (1 - alpha/pi))] (q/p)^(2p)."""

    def j(nu):
        return -20 * np.log10(abs(single_edge_field(nu)))

    p = np.sqrt(2 / LAM * (a + b + c) / ((b + c) * a)) * h1
    q = np.sqrt(2 / LAM * (a + b + c) / ((a + b) * c)) * h2
    if q > p:  # the main edge is the second one: mirror the path
        return p526_two_edges_db(c, b, a, h2, h1)
    alpha = np.arctan(np.sqrt(b * (a + b + c) / (a * c)))
    h2_sub = h2 - h1 * c / (b + c)  # edge 2 above the line from edge 1 to the receiver
    l2 = j(np.sqrt(2 / LAM * (b + c) / (b * c)) * h2_sub)
    tc = (12 - 20 * np.log10(2 / (1 - alpha / np.pi))) * (q / p) ** (2 * p) if q > 0 else 0.0
    return j(p) + l2 - tc


@pytest.mark.parametrize(
    "r, h",
    [
        ([14, 2, 14], [0.5, 0.5]),
        ([20, 5, 20], [1.0, 0.5]),
        ([28, 3, 29], [0.1, 0.8]),
        ([10, 1, 9], [0.3, 0.3]),
    ],  # fmt: skip
)
def test_two_edges_in_a_row_match_p526(r, h):
    """Two rack tops in a row: the exact chain within 1 dB of P.526's two-edge method."""
    exact = -20 * np.log10(abs(multi_edge_field([r], [h], LAM)[0]))
    assert abs(exact - p526_two_edges_db(*r, *h)) < P526_TWO_EDGES_DB


def test_three_high_edges_match_p526_epstein_peterson_with_cn():
    """Three edges well above the line (each sub-path loss > 15 dB): P.526 section 4.4's
    Epstein-Peterson sum with the C_N spacing correction is the exact large-nu limit."""
    r, h = np.array([10.0, 10.0, 10.0, 10.0]), np.array([4.0, 6.0, 4.0])
    x = np.concatenate([[0], np.cumsum(r)])
    z = np.concatenate([[0], h, [0]])
    loss = 0.0
    for i in (1, 2, 3):  # each edge against its neighbours on the taut string
        d1, d2 = x[i] - x[i - 1], x[i + 1] - x[i]
        above = z[i] - (z[i - 1] + (z[i + 1] - z[i - 1]) * d1 / (d1 + d2))
        loss += -20 * np.log10(
            abs(single_edge_field(above * np.sqrt(2 * (d1 + d2) / (LAM * d1 * d2))))
        )
    s = r
    pa = s[0] * np.prod(s[1:]) * s.sum()
    pb = s[0] * s[-1] * np.prod(s[:-1] + s[1:])
    loss -= 20 * np.log10(np.sqrt(pa / pb))
    exact = -20 * np.log10(abs(multi_edge_field([r], [h], LAM)[0]))
    assert abs(exact - loss) < P526_LARGE_NU_DB


def test_a_concave_profile_is_evaluated_with_enough_nodes():
    """An edge below its neighbours' chord (r = [10, 2, 3, 10], h = [.5, -.3, .6]): the loss
    the chain gives equals the same integral's converged value (512 Gauss-Legendre nodes per
    edge: 20.3905 dB, unchanged to 1e-8 dB from 128 on), not the 32-node result (a gain of
    21 dB)."""
    r, h = [[10.0, 2.0, 3.0, 10.0]], [[0.5, -0.3, 0.6]]
    converged = -20 * np.log10(abs(multi_edge_field(r, h, LAM, nodes=512)[0]))
    assert abs(converged - 20.3905) < CONVERGED_DB
    loss = -20 * np.log10(abs(multi_edge_field(r, h, LAM)[0]))
    assert abs(loss - converged) < CONVERGED_DB
    assert -20 * np.log10(abs(multi_edge_field(r, h, LAM, nodes=32)[0])) < 0


# --- interactions ------------------------------------------------------------------------
def test_energy_is_never_created_at_an_interaction():
    """For random materials, thicknesses, angles and scattering coefficients: specular +
    diffuse + transmitted <= incident, for the slab powers the rays use (compiled, angle parts
    tabulated) split as the loops split them (``surface_power.split_power``, the effective-roughness
    model: the split moves reflected power between specular and diffuse and creates none);
    the P.2040 formulas the direct path evaluates obey the same bound. (That the loops carry
    on exactly what the split keeps: tests/test_multipath_scenes.py.)"""
    from labels.radio import surface_power

    rng = np.random.default_rng(0)
    names = [n for n in MATERIALS if MATERIALS[n].f_max_ghz >= 3.5]
    eta = np.array([MATERIALS[rng.choice(names)].relative_permittivity(F_HZ) for _ in range(4000)])
    thickness = rng.uniform(1e-3, 3.0, 4000)
    cos = rng.uniform(0, 1, 4000)
    s = rng.uniform(0, 1, 4000)
    (r_te, r_tm), (t_te, t_tm) = slab_coefficients(eta, thickness, cos, F_HZ)
    r_exact, t_exact = unpolarised_power(r_te, r_tm), unpolarised_power(t_te, t_tm)
    assert (r_exact + t_exact <= 1 + ENERGY_SLACK_REL).all()
    k = 2 * np.pi / LAM
    compiled = np.array([surface_power.slab_power_tabulated(slab_table(e)[None], 0, t, c, k)
                         for e, t, c in zip(eta[:500], thickness, cos)])  # fmt: skip
    split = np.array([surface_power.split_power(r, t, x) for (r, t), x in zip(compiled, s)])
    assert (split >= 0).all() and (split.sum(axis=1) <= 1 + ENERGY_SLACK_REL).all()
    np.testing.assert_allclose(split[:, 0] + split[:, 1], compiled[:, 0], rtol=1e-14)
    np.testing.assert_array_equal(split[:, 2], compiled[:, 1])
    np.testing.assert_allclose(split[:, 1], s[:500] ** 2 * compiled[:, 0], rtol=1e-14)


@pytest.mark.parametrize("name", ["cardboard", "wood", "concrete", "human_body", "glass"])
def test_the_compiled_slab_is_p2040(name):
    """The slab coefficients the rays use (compiled, angle parts tabulated) equal P.2040-3 eqs.
    (43)-(44) as the direct path computes them, thin slabs and Fabry-Perot resonances
    included."""
    from labels.radio import surface_power

    eta = MATERIALS[name].relative_permittivity(F_HZ)
    table = slab_table(eta)[None]
    rng = np.random.default_rng(1)
    cos = rng.uniform(0.0, 1, 2000)
    d = np.concatenate([rng.uniform(1e-4, 0.02, 1000), rng.uniform(0.02, 3.0, 1000)])
    (r_te, r_tm), (t_te, t_tm) = slab_coefficients(eta, d, cos, F_HZ)
    k = 2 * np.pi / LAM
    got = np.array([surface_power.slab_power_tabulated(table, 0, t, c, k) for c, t in zip(cos, d)])
    r_exact, t_exact = unpolarised_power(r_te, r_tm), unpolarised_power(t_te, t_tm)
    assert np.abs(got[:, 0] - r_exact).max() < SLAB_TABLE_ABS
    assert np.abs(got[:, 1] - t_exact).max() < SLAB_TABLE_ABS
    seen = t_exact > 1e-12
    assert np.abs(10 * np.log10(got[seen, 1] / t_exact[seen])).max() < SLAB_TABLE_DB


@pytest.mark.parametrize("normal", [(0.0, 0.6, 0.8), (0.96, 0.0, -0.28)])
def test_lambertian_directions_follow_the_cosine_lobe(normal):
    """The diffuse directions the forward rays take (``sampling.lambertian``, compiled;
    Malley's method) have the cosine lobe's density cos(theta) / pi about the normal: cos^2
    of the angle to the normal is uniform on [0, 1] (Kolmogorov-Smirnov), its mean cos is 2/3,
    and the azimuth about the normal is uniform (both tangent frames of the sampler: normals
    with small and large x)."""
    from scipy.stats import kstest

    from labels.radio.sampling import lambertian

    s = np.array(normal)
    u = np.random.default_rng(2).random((LAMBERT_DRAWS, 2))
    d = np.array([lambertian(*s, a, b) for a, b in u])
    cos = d @ s
    assert np.allclose(np.linalg.norm(d, axis=1), 1) and (cos >= 0).all()
    assert abs(cos.mean() - 2 / 3) < LAMBERT_MEAN_COS_ABS
    assert kstest(cos**2, "uniform").statistic < LAMBERT_KS
    t1 = np.cross(s, [0.0, 0.0, 1.0] if abs(s[2]) < 0.9 else [1.0, 0.0, 0.0])
    t1 /= np.linalg.norm(t1)
    azimuth = np.arctan2(d @ np.cross(s, t1), d @ t1)
    assert kstest((azimuth + np.pi) / (2 * np.pi), "uniform").statistic < LAMBERT_KS


def test_photon_patches_have_equal_areas():
    """Uniform points on a triangle land on its G x G barycentric sub-triangles in equal
    numbers (each patch has area A / G^2)."""
    tri = np.array([[[0.0, 0, 0], [7.0, 0, 0], [1.0, 5.0, 0]]])
    pm = PhotonMap(tri, 1)
    g = int(pm.splits[0])
    rng = np.random.default_rng(3)
    u, v = rng.random(400_000), rng.random(400_000)
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    patch = pm.patch_side(np.zeros(len(u), np.int64), u, v, np.zeros(len(u), bool)) // 2
    counts = np.bincount(patch, minlength=g * g)
    assert len(counts) == g * g and g > 1
    assert np.allclose(counts / counts.mean(), 1, atol=PATCH_COUNT_REL)
    assert np.allclose(pm.patch_area_m2.sum(), 17.5)


def test_radiance_table_is_the_cumulative_radiance_and_ends_deposits():
    """Row k of the table is Phi / (pi A) of the photons that arrived after <= k surfaces
    (Jensen's fixed-patch density estimate), with the channel columns' moments divided alike
    and the shortest length the minimum over those depths; built in place, after which the
    map refuses more photons."""
    tri = np.array([[[0.0, 0, 0], [7.0, 0, 0], [1.0, 5.0, 0]], [[0.0, 0, 1], [1, 0, 1], [0, 1, 1]]])
    pm = PhotonMap(tri, 3, channel=True)
    rng = np.random.default_rng(4)
    pm.photons[..., :3] = rng.random(pm.photons[..., :3].shape)
    pm.photons[..., 3] = np.where(rng.random(pm.photons.shape[:2]) < 0.3, np.inf,
                                  rng.random(pm.photons.shape[:2]) * 50)  # fmt: skip
    photons = pm.photons.copy()
    other = pm.empty_like()
    other.photons[1, 0, :] = (1.0, 2.0, 3.0, 0.5)
    pm.add(other)
    photons[1, 0, :3] += (1.0, 2.0, 3.0)
    photons[1, 0, 3] = min(photons[1, 0, 3], 0.5)
    area = np.pi * np.repeat(pm.patch_area_m2, 2)
    table = pm.radiance_table(1)
    assert table.shape == (2, 2 * pm.n_patches, 4)
    assert np.shares_memory(table, pm.photons)  # in place: no second array of the map's size
    for k in range(2):
        assert np.allclose(table[k, :, :3], photons[: k + 1, :, :3].sum(0) / area[:, None],
                           rtol=RADIANCE_REL)  # fmt: skip
        assert np.array_equal(table[k, :, 3], photons[: k + 1, :, 3].min(0))
    assert pm.radiance(np.array([0, 3]), 2) == pytest.approx(
        photons[:, [0, 3], 0].sum(0) / area[[0, 3]], rel=1e-12
    )
    with pytest.raises(RuntimeError, match="radiance table"):
        pm.deposit(0, np.array([0]), np.array([1.0]))
    with pytest.raises(RuntimeError, match="radiance table"):
        pm.add(other)
    with pytest.raises(RuntimeError, match="radiance table"):
        other.add(pm)
