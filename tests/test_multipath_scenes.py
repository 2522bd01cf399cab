"""Tier 2: the multipath engine on tiny analytic scenes, each against an independent answer."""

from __future__ import annotations

import numpy as np
import pytest

from labels.electromagnetics import slab_coefficients, unpolarised_power, wavelength_m
from labels.geometry import LabelScene, Plane, receiver_points, room_planes
from labels.materials import MATERIALS, opaque_ids, permittivity_table
from labels.radio import RadioConfig, Transmitter, label_radio
from labels.radio.knife_edges import multi_edge_field
from labels.radio.transmission import path_transmission
from raytrace import GridSpec
from warehouse_gen.geometry import boxes_to_mesh

from .references import luebbers_by_hand

#: Diffuse power of a Lambertian floor (gather + photon map) against the surface integral of
#: the effective-roughness Lambertian lobe, S^2 |R|^2 cos(theta_s) / pi (Degli-Esposti 2007).
LAMBERTIAN_DB = 0.5
#: Monte-Carlo specular floor reflection (forward rays, receiver slab) against the image path,
#: (lambda / 4 pi)^2 (1 - S^2) |R|^2 / d_image^2 (Friis over the unfolded path).
SPECULAR_MC_DB = 0.3
#: The least loss of a 0.2 m cardboard wall on the floor-reflected path (measured 1.8-2.3 dB),
#: so that a slab the rays skipped or doubled would show against SPECULAR_MC_DB.
SLAB_SEEN_DB = 1.0
#: Rays through a box against the direct path's transmission, both ITU-R P.2040-3 eqs.
#: (43)-(44): the rays' kernel interpolates the angle-only parts in a table (within 1e-5 of the
#: formula, tests/test_multipath_physics.py), the direct path evaluates them.
SLAB_REL = 1e-4
#: UTD around a pillar and knife edges over walls, each against the formula applied by hand.
DIFFRACTION_DB = 0.1
KNIFE_WALLS_DB = 0.5
#: Slack of the loops' power bookkeeping, as a fraction of the incident power.
ENERGY_SLACK_REL = 1e-6
#: Reciprocity of the whole map with diffuse scattering on (the default estimators, local mean
#: included: the Monte-Carlo power varies little over its 2 m window): swapping the ends of
#: every path leaves its gain unchanged (Lorentz reciprocity). The diffuse part alone, over
#: the same four pairs: measured 0.10-0.25 dB for three pairs of seeds (per-cell estimates:
#: 0.4-0.9 dB of noise); weighting the photons by 4 cos^2 of their incidence, a mild
#: non-reciprocal lobe, gives 0.56-0.78 dB.
RECIPROCITY_DB = 1.0
DIFFUSE_RECIPROCITY_DB = 0.5

F_HZ = 3.5e9
LAM = wavelength_m(F_HZ)
NAMES = {0: "concrete", 1: "metal", 2: "cardboard"}
ONLY_MC = dict(direct=False, image_order=0, diffraction=False, local_mean_m=0.0)


def floor_scene(extent=30.0, thickness=2.0, boxes=(), materials=()):
    """A concrete floor slab ``thickness`` deep under z = 0, ``extent`` m in every direction,
    and optional extra boxes. No walls: rays that leave are lost."""
    slab = [[[-extent, -extent, -thickness], [extent, extent, 0.0]]]
    mesh = boxes_to_mesh(np.array(slab + [list(b) for b in boxes], float), [0, *materials])
    bounds = ((-extent, -extent, 0.0), (extent, extent, 20.0))
    return LabelScene(mesh, NAMES, bounds, (Plane(2, 0.0, "concrete"),))


def test_lambertian_floor_matches_the_surface_integral():
    """Transmitter 5 m and receivers 3 m over a rough concrete floor (S = 0.5): the diffuse
    power is (lambda/4 pi)^2 S^2 int |R(theta_i)|^2 cos(theta_i) cos(theta_s) /
    (pi r_i^2 r_s^2) dA (effective roughness, Lambertian lobe), integrated here on a 5 cm
    grid of the floor."""
    scene = floor_scene()
    tx = Transmitter((0.0, 0.0, 5.0))
    grid = GridSpec(2.0, -1.0, 1.0, nx=6, ny=2)  # receivers 2.5 .. 7.5 m out
    cfg = RadioConfig(**ONLY_MC, rx_height_m=3.0, scattering_coefficient=0.5, max_depth=1,
                      sbr_rays=1_000_000)  # fmt: skip
    m = label_radio(scene, tx, grid, cfg, rng=np.random.default_rng(0))
    eta = MATERIALS["concrete"].relative_permittivity(F_HZ)
    step = 0.05
    g = np.arange(-30 + step / 2, 30, step)
    x, y = np.meshgrid(g, g, indexing="ij")
    ri = np.sqrt(x**2 + y**2 + 25.0)
    cos_i = 5.0 / ri
    (r_te, r_tm), _ = slab_coefficients(eta, 2.0, cos_i, F_HZ)  # the 2 m slab under the floor
    lit = unpolarised_power(r_te, r_tm) * cos_i / ri**2
    for rx in receiver_points(grid, 3.0):
        rs = np.sqrt((x - rx[0]) ** 2 + (y - rx[1]) ** 2 + 9.0)
        integrand = lit * (3.0 / rs) / (np.pi * rs**2)
        expect = (LAM / (4 * np.pi)) ** 2 * 0.25 * integrand.sum() * step**2
        got = 10 ** (m.components_db["diffuse"].ravel()[grid_index(grid, rx)] / 10)
        assert abs(10 * np.log10(got / expect)) < LAMBERTIAN_DB, rx


def grid_index(grid, point):
    col = int((point[0] - grid.x_min_m) // grid.cell_size_m)
    row = int((point[1] - grid.y_min_m) // grid.cell_size_m)
    return row * grid.nx + col


#: The deterministic first-order floor reflection alone (the image method's path).
IMAGES_ONLY = dict(direct=False, image_order=1, sbr_rays=0, diffraction=False,
                   scattering_coefficient=0.0)  # fmt: skip


def floor_reflection_db(scene, max_depth, sbr_rays):
    """A transmitter 5 m over the floor, receivers 1.5 m high 5 to 20 m out: the specular
    part the forward rays carry (image_order 0: the floor bounce is theirs to score, S = 0)
    and the image method's floor path, each (2, 15) dB."""
    tx = Transmitter((0.0, 0.0, 5.0))
    grid = GridSpec(5.0, -1.0, 1.0, nx=15, ny=2)
    mc = label_radio(scene, tx, grid, RadioConfig(**{**ONLY_MC, "local_mean_m": 2.0},
                     scattering_coefficient=0.0, max_depth=max_depth, sbr_rays=sbr_rays),
                     rng=np.random.default_rng(0))  # fmt: skip
    images = label_radio(scene, tx, grid, RadioConfig(**IMAGES_ONLY))
    return mc.components_db["specular"], images.components_db["images"]


def test_monte_carlo_floor_reflection_equals_the_image_path():
    """Specular only (S = 0): the floor reflection found by forward rays and scored in the
    receiver slab equals the image method's, 5 to 20 m from the transmitter."""
    mc, images = floor_reflection_db(floor_scene(), max_depth=1, sbr_rays=2_000_000)
    d = mc - images
    assert np.median(np.abs(d)) < SPECULAR_MC_DB and np.abs(d).max() < 3 * SPECULAR_MC_DB


def test_rays_through_a_wall_then_off_the_floor_carry_the_direct_paths_slab():
    """A 0.2 m cardboard wall stands between the transmitter and the receivers: the floor
    reflection that the forward rays carry through it (image_order 0, so the floor bounce is
    theirs to score) equals the image path's, whose transmission through the wall is the
    direct path's P.2040 slab (crossings), 5 to 20 m from the transmitter. (A lossy wall
    works the same but needs more rays: a ray goes through with probability |T|^2 / (|R|^2 +
    |T|^2), 2 % for 0.2 m of concrete, where 1e6 rays leave 0.7 dB of noise, unbiased.)"""
    scene = floor_scene(boxes=[[[2.0, -30.0, 0.001], [2.2, 30.0, 8.0]]], materials=[2])
    mc, images = floor_reflection_db(scene, max_depth=3, sbr_rays=1_000_000)
    _, free = floor_reflection_db(floor_scene(), max_depth=1, sbr_rays=0)
    assert (images - free < -SLAB_SEEN_DB).all()  # the wall's slab is there to be seen
    d = mc - images
    assert np.median(np.abs(d)) < SPECULAR_MC_DB and np.abs(d).max() < 3 * SPECULAR_MC_DB


def test_a_ray_through_a_box_sees_the_direct_paths_slab():
    """The rays' transmission through a closed solid (chord from the box's bounds, P.2040 slab
    in the compiled loop) equals the direct path's (crossings, P.2040 in numpy) for the same
    straight lines at random angles."""
    from labels.radio import sbr

    n = 300
    scene, surf, cfg, o, o32, d, t, tri = _rays_at_a_box(n, seed=4, dz_min=-0.5)
    caster = scene.caster
    enter = (tri >= 0) & (scene.mesh.solid[np.maximum(tri, 0)] == 1)
    hits = sbr.coefficients(caster, surf, cfg, o32, d.astype(np.float32), t, tri,
                            np.zeros(n, np.int64))  # fmt: skip
    # the same straight line, from the origin to just past the box's exit
    end = o[enter] + (t[enter] + hits.chord[enter] + 0.01)[:, None] * d[enter]
    cross = caster.crossings(o[enter], end)
    eta = permittivity_table(NAMES, F_HZ)
    power, _ = path_transmission(cross, eta, F_HZ)
    assert enter.sum() > 200
    np.testing.assert_allclose(hits.transmitted[enter], power, rtol=SLAB_REL)
    assert (hits.reflected[enter] + hits.transmitted[enter] <= 1).all()


def test_a_ray_through_an_open_sheet_sees_the_direct_paths_slab():
    """An open sheet (a scan's wall: two triangles, no inside) is crossed as the P.2040 slab of
    its stated thickness by the rays (compiled loop) as by the direct path (crossings), for
    the same straight lines at random angles and both sides' normals."""
    from labels.radio import sbr
    from labels.radio.surfaces import surface_table
    from raytrace import TriangleMesh

    v = np.array([[1.5, -20, -20], [1.5, 20, -20], [1.5, 20, 20], [1.5, -20, 20]], float)
    mesh = TriangleMesh(v, np.array([[0, 1, 2], [0, 2, 3]]), [0, 0])  # concrete, solid -1
    scene = LabelScene(mesh, NAMES, sheet_thickness_m=np.full(2, 0.2))
    surf, cfg, n = surface_table(scene, F_HZ, None), RadioConfig(), 300
    rng = np.random.default_rng(7)
    o = np.tile([0.0, 0.0, 1.7], (n, 1))
    d = np.column_stack([np.ones(n), rng.uniform(-1.5, 1.5, n), rng.uniform(-1.5, 1.5, n)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    caster = scene.caster
    o32 = (o - caster.local_origin_m).astype(np.float32)
    t, tri = caster.intersect_local(o32, d.astype(np.float32))
    hits = sbr.coefficients(caster, surf, cfg, o32, d.astype(np.float32), t, tri,
                            np.zeros(n, np.int64))  # fmt: skip
    assert (tri >= 0).all()
    cross = caster.crossings(o, o + (t + 0.5)[:, None] * d)
    eta = permittivity_table(NAMES, F_HZ)
    power, _ = path_transmission(cross, eta, F_HZ, sheet_thickness_m=scene.sheet_thickness_table)
    assert np.ptp(np.degrees(np.arccos(d[:, 0]))) > 50  # incidence from 0 to beyond 50 degrees
    np.testing.assert_allclose(hits.transmitted, power, rtol=SLAB_REL)
    assert (hits.reflected + hits.transmitted <= 1).all() and (power < 0.9).all()


def _rays_at_a_box(n, seed, dz_min):
    """A 1.2 x 4 x 2.5 m cardboard box 0.5 m above the floor, and ``n`` rays from (0, 0, 1.7)
    m towards it at random angles (downward slopes to ``dz_min``): the scene, its surface
    table, the default radio config, the rays in world and local frames and their first hits."""
    from labels.radio.surfaces import surface_table

    scene = floor_scene(boxes=[[[1.0, -2.0, 0.5], [2.2, 2.0, 3.0]]], materials=[2])
    rng = np.random.default_rng(seed)
    o = np.tile([0.0, 0.0, 1.7], (n, 1))
    d = np.column_stack([np.ones(n), rng.uniform(-1, 1, n), rng.uniform(dz_min, 0.5, n)])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o32 = (o - scene.caster.local_origin_m).astype(np.float32)
    t, tri = scene.caster.intersect_local(o32, d.astype(np.float32))
    return scene, surface_table(scene, F_HZ, None), RadioConfig(), o, o32, d, t, tri


def _first_hits(n, seed, scattering_coefficient):
    """Rays of :func:`_rays_at_a_box` with weights, at depth 0, their first hits with
    barycentrics, and what they meet there with every material's S set to
    ``scattering_coefficient``: (scene, surface table, config, rays, hits, t, tri, u, v)."""
    from labels.radio import sbr
    from labels.radio.surfaces import surface_table

    scene, _, cfg, o, o32, d, _, _ = _rays_at_a_box(n, seed=seed, dz_min=-0.8)
    surf = surface_table(scene, F_HZ, scattering_coefficient)
    rays = sbr.Rays.empty(n)
    rays.origin[:], rays.direction[:] = o32, d.astype(np.float32)
    rays.weight[:] = np.random.default_rng(seed).uniform(0.1, 1.0, n)
    rays.launch_weight[:], rays.path_m[:] = rays.weight, 0.0
    rays.depth[:], rays.plane_bounces[:], rays.counted[:], rays.diffuse[:] = 0, 0, False, False
    t, tri, u, v = scene.caster.intersect_local(rays.origin, rays.direction, barycentric=True)
    hits = sbr.coefficients(scene.caster, surf, cfg, rays.origin, rays.direction, t, tri,
                            rays.depth, cfg.max_depth)  # fmt: skip
    return scene, surf, cfg, rays, hits, t, tri, u, v


@pytest.mark.parametrize("s", [0.0, 0.3, 1.0])
def test_the_forward_loop_goes_on_with_exactly_the_power_the_surface_keeps(s):
    """Forward rays at a cardboard box over a concrete floor, Russian roulette off: every ray
    that hit goes on with its weight times ``|R|^2 + |T|^2`` (specular + diffuse +
    transmitted: the effective-roughness split moves power between the first two, it creates
    none), and the photon map gets ``weight S^2 |R|^2`` per hit (the diffuse share, whatever
    branch the ray takes), for S = 0, 0.3 and 1."""
    from labels.radio import kernels, sbr
    from labels.radio.photon_map import PhotonMap

    n = 300
    scene, surf, cfg, rays, hits, t, tri, u, v = _first_hits(n, 9, s)
    photons = PhotonMap(scene.mesh.triangles(), cfg.max_depth)
    out = sbr.Rays.empty(n)
    k = kernels.forward_step(
        rays.origin, rays.direction, t, tri, u, v, rays.weight, rays.launch_weight,
        rays.path_m, rays.depth, rays.plane_bounces, rays.counted, rays.diffuse,
        np.random.default_rng(10).random((4, n)), hits.point, hits.side, hits.reflected,
        hits.transmitted, hits.chord, hits.back, surf.material, surf.solid, surf.scattering,
        surf.plane, cfg.image_order, cfg.max_depth, 0.0, 1.0, photons.splits, photons.base,
        photons.photons, out.origin, out.direction, out.weight, out.launch_weight, out.path_m,
        out.depth, out.plane_bounces, out.counted, out.diffuse,
    )  # fmt: skip
    hit = tri >= 0
    kept = hits.reflected[hit] + hits.transmitted[hit]
    assert k == hit.sum() > 250 and (kept <= 1 + ENERGY_SLACK_REL).all()
    np.testing.assert_allclose(out.weight[:k], rays.weight[hit] * kept, rtol=1e-12)
    # each hit's diffuse share on the patch side it hit, at depth 0 (rays that met no surface yet)
    expect = np.zeros(photons.photons.shape[1])
    sides = photons.patch_side(tri[hit], u[hit], v[hit], hits.back[hit])
    np.add.at(expect, sides, s**2 * rays.weight[hit] * hits.reflected[hit])
    np.testing.assert_allclose(photons.photons[0, :, 0], expect, rtol=1e-12, atol=1e-300)
    assert not photons.photons[1:].any() and ((expect > 0).sum() > 10) == (s > 0)
    assert out.diffuse[:k].any() == (s > 0)  # and some rays took the diffuse branch


@pytest.mark.parametrize("s", [0.0, 0.3, 1.0])
def test_the_gather_goes_on_with_the_probability_of_the_power_kept(s):
    """A gather ray that meets a surface goes on (weight unchanged: Russian roulette at every
    surface) exactly when its uniform number is below the power kept without the diffuse
    share, ``(1 - S^2) |R|^2 + |T|^2`` (the diffuse share is what it reads from the photon
    map there): numbers just below that threshold go on, just above it stop."""
    from labels.radio import kernels
    from labels.radio.photon_map import PhotonMap

    n = 300
    scene, surf, cfg, rays, hits, t, tri, u, v = _first_hits(n, 11, s)
    photons = PhotonMap(scene.mesh.triangles(), cfg.max_depth)
    radiance = photons.radiance_table(cfg.max_depth - 1)
    hit = tri >= 0
    threshold = (1 - s**2) * hits.reflected + hits.transmitted
    went_on = []
    for nudge in (-1e-9, 1e-9):
        rand = np.clip(threshold + nudge, 0.0, None)
        out_o, out_d = np.empty((n, 3), np.float32), np.empty((n, 3), np.float32)
        out_w, out_path = np.empty(n), np.empty(n)
        out_owner, out_depth, out_first = (np.empty(n, np.int64) for _ in range(3))
        k = kernels.gather_step(
            rays.origin, rays.direction, t, tri, u, v, rays.weight, np.arange(n), rays.path_m,
            rays.depth, rand, hits.point, hits.side, hits.reflected, hits.transmitted,
            hits.chord, surf.normal, surf.material, surf.solid, surf.scattering, cfg.max_depth,
            photons.splits, photons.base, radiance, np.zeros(n), np.arange(n),
            np.zeros((n, 3)), np.zeros((0, 0)), np.zeros(0), out_o, out_d, out_w, out_owner,
            out_path, out_depth, out_first,
        )  # fmt: skip
        np.testing.assert_array_equal(out_w[:k], rays.weight[out_owner[:k]])
        went_on.append(set(out_owner[:k].tolist()))
    below, above = went_on
    assert below == set(np.flatnonzero(hit & (threshold > 1e-9)).tolist())
    assert above == set() and len(below) > 250


def test_hit_coefficients_skip_rays_at_the_depth_limit_and_only_those():
    """The forward loop asks for the coefficients of rays after fewer than max_depth surfaces,
    the gather for fewer than max_depth - 1 (the others end there): rows at or past the limit
    are left as they were, the others equal those computed without a limit."""
    from labels.radio import kernels, sbr

    n = 200
    scene, surf, cfg, o, o32, d, t, tri = _rays_at_a_box(n, seed=5, dz_min=-0.8)
    caster = scene.caster
    d = d.astype(np.float32)
    depth = np.random.default_rng(6).integers(0, 5, n)
    full = sbr.coefficients(caster, surf, cfg, o32, d, t, tri, depth)
    chord, parallel = sbr.solid_exits(caster, surf, o32, d, t, tri)
    out = [np.full((n, 3), np.nan), np.full((n, 3), np.nan)] + [
        np.full(n, np.nan) for _ in range(3)
    ]
    back = np.zeros(n, bool)
    kernels.hit_coefficients(o32, d, t, tri, depth, 3, chord, parallel,
                             sbr.surface_args(surf, cfg), *out, back)  # fmt: skip
    asked = (tri >= 0) & (depth < 3)
    assert asked.sum() > 50 and ((tri >= 0) & ~asked).sum() > 50
    for got, want in zip(
        out, (full.point, full.side, full.reflected, full.transmitted, full.chord)
    ):
        assert np.isnan(got[~asked]).all()
        np.testing.assert_array_equal(got[asked], want[asked])
    np.testing.assert_array_equal(back[asked], full.back[asked])


def test_exits_of_general_solids_are_cast_only_for_the_rays_the_kernel_reads(monkeypatch):
    """A solid that is not a box has its exit found by a cast. The kernel skips rays at or
    past the depth limit, so their exits are not cast: the other rays get the chords they
    get without a limit, and the coefficients of the asked rows stay the same."""
    from dataclasses import replace

    from labels.radio import sbr

    n = 200
    scene, surf, cfg, o, o32, d, t, tri = _rays_at_a_box(n, seed=5, dz_min=-0.8)
    general = replace(surf, is_box=np.zeros_like(surf.is_box))  # the box as a general solid
    caster, d = scene.caster, d.astype(np.float32)
    depth = np.random.default_rng(6).integers(0, 5, n)
    every, every_parallel = sbr.solid_exits(caster, general, o32, d, t, tri)
    cast = []
    real = caster.intersect_local
    monkeypatch.setattr(
        caster, "intersect_local", lambda o_, d_, *a: cast.append(len(o_)) or real(o_, d_, *a)
    )
    chord, parallel = sbr.solid_exits(caster, general, o32, d, t, tri, depth, 3)
    monkeypatch.undo()
    asked, entering = depth < 3, every >= 0
    assert (entering & asked).sum() > 20 and (entering & ~asked).sum() > 20
    assert cast == [(entering & asked).sum()]
    np.testing.assert_array_equal(chord[asked], every[asked])
    np.testing.assert_array_equal(parallel[asked], every_parallel[asked])
    assert (chord[~asked] == -1).all()
    full = sbr.coefficients(caster, general, cfg, o32, d, t, tri, depth)
    limited = sbr.coefficients(caster, general, cfg, o32, d, t, tri, depth, 3)
    rows = (tri >= 0) & asked
    for field in ("point", "side", "reflected", "transmitted", "chord", "back"):
        np.testing.assert_array_equal(getattr(limited, field)[rows], getattr(full, field)[rows])
    assert (full.chord[rows & entering] > 0).all()  # the cast path was taken


@pytest.mark.parametrize("material", ["metal", "concrete"])
def test_utd_around_a_pillar_is_the_formula_applied_by_hand(material):
    """A 2 x 2 x 20 m pillar (no floor): receivers beside its shadow are reached only round
    its front-south vertical edge (4, -1), whose legs are clear (the other edges' legs cross
    the pillar). The component equals K-P/Luebbers with the material's Fresnel coefficients
    and effective roughness, both written in the test (tests/references.py, from the papers):
    face 0 the front face (normal -x, running +y from the edge), face n the south face,
    n = 1.5. Concrete (S = 0.3, its two faces at different grazing angles) also tells the
    faces apart and needs the roughness factor; metal's R is about -1 on both."""
    index = {name: i for i, name in NAMES.items()}[material]
    pillar = [[[4.0, -1.0, -10.0], [6.0, 1.0, 10.0]]]
    scene = LabelScene(boxes_to_mesh(np.array(pillar), [index]), NAMES)
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(6.6, -1.6, 0.3, nx=3, ny=1)
    m = label_radio(scene, tx, grid, RadioConfig(image_order=0, sbr_rays=0, diffraction=True))
    assert not m.los.any()
    chosen = MATERIALS[material]
    eta = chosen.relative_permittivity(F_HZ)
    k = 2 * np.pi / LAM
    edge, t0, n0 = np.array([4.0, -1.0]), np.array([0.0, 1.0]), np.array([-1.0, 0.0])
    for rx in receiver_points(grid, 1.5):
        v_in, v_out = np.asarray(tx.position_m[:2]) - edge, rx[:2] - edge
        phi_i = np.arctan2(v_in @ n0, v_in @ t0) % (2 * np.pi)
        phi = np.arctan2(v_out @ n0, v_out @ t0) % (2 * np.pi)
        assert np.pi + phi_i < phi < 1.5 * np.pi  # in the edge's shadow region
        s_in, s_out = np.hypot(*v_in), np.hypot(*v_out)
        dist = s_in * s_out / (s_in + s_out)
        spec = np.sqrt(1 - chosen.scattering_coefficient**2)
        d_pol = luebbers_by_hand(phi, phi_i, 1.5, k, dist, eta, scale=spec)
        power = 0.5 * sum(abs(x) ** 2 for x in d_pol)
        expect = (LAM / (4 * np.pi)) ** 2 * power / (s_in * s_out * (s_in + s_out))
        got = 10 ** (m.components_db["around_edges"].ravel()[grid_index(grid, rx)] / 10)
        assert abs(10 * np.log10(got / expect)) < DIFFRACTION_DB


def test_two_walls_in_a_row_lose_what_the_exact_knife_edge_chain_says():
    """Two 3 m metal walls 6 m apart between a transmitter and receivers at 1.5 m: the
    over-the-top power is free space times |A|^2 of the four top edges (each wall's front and
    back), not one Bullington edge (a 4-6 dB lighter loss here). The chain itself is checked
    against ITU-R P.526 in tests/test_multipath_physics.py; this test checks that the labeller
    finds the four edges, their spacings and heights in the scene."""
    walls = [[[9.95, -5, -1], [10.05, 5, 3.0]], [[15.95, -5, -1], [16.05, 5, 3.0]]]
    scene = LabelScene(boxes_to_mesh(np.array(walls), [1, 1]), NAMES)
    tx = Transmitter((0.0, 0.0, 1.5))
    grid = GridSpec(24.0, -0.0125, 0.025, nx=2, ny=1)  # the walls are four cells thick
    cfg = RadioConfig(image_order=0, sbr_rays=0, diffraction=True)
    m = label_radio(scene, tx, grid, cfg)
    for rx in receiver_points(grid, 1.5):
        xs = np.array([9.95, 10.05, 15.95, 16.05])
        spacing = np.diff(np.concatenate([[0.0], xs, [rx[0]]]))
        heights = np.full(4, 1.5)  # tops 1.5 m above the horizontal chord
        a = multi_edge_field([spacing], [heights], LAM)[0]
        expect = 10 * np.log10((LAM / (4 * np.pi * rx[0])) ** 2 * abs(a) ** 2)
        got = m.components_db["over_the_top"].ravel()[grid_index(grid, rx)]
        assert abs(got - expect) < KNIFE_WALLS_DB


@pytest.fixture(scope="module")
def room():
    """A 12 x 8 x 4 m concrete room with a metal cabinet and a cardboard stack."""
    shell = [[[-0.3, -0.3, -0.3], [12.3, 8.3, 0]], [[-0.3, -0.3, 4], [12.3, 8.3, 4.3]],
             [[-0.3, -0.3, 0], [0, 8.3, 4]], [[12, -0.3, 0], [12.3, 8.3, 4]],
             [[0, -0.3, 0], [12, 0, 4]], [[0, 8, 0], [12, 8.3, 4]]]  # fmt: skip
    objects = [[[5.0, 2.0, 0.001], [6.0, 5.0, 2.5]], [[8.0, 5.0, 0.001], [9.2, 6.0, 1.8]]]
    mesh = boxes_to_mesh(np.array(shell + objects, float), [0] * 6 + [1, 2])
    bounds = ((0.0, 0.0, 0.0), (12.0, 8.0, 4.0))
    return LabelScene(mesh, NAMES, bounds, room_planes(bounds))


def test_the_map_is_reciprocal_with_diffuse_scattering_on(room):
    """Swap transmitter and receiver: the path gain (every mechanism, default scattering
    coefficients) agrees within 1 dB in the median over pairs around the metal cabinet, and
    so does its diffuse part on its own (8-12 dB below the total in these pairs, so the total
    cannot show it), within DIFFUSE_RECIPROCITY_DB."""
    grid = GridSpec(0.0, 0.0, 0.5, nx=24, ny=16)
    cfg = RadioConfig(sbr_rays=300_000)
    centres = receiver_points(grid, 1.5)
    a = np.array([1.25, 3.25, 1.5])  # a cell centre
    pairs = [np.array(p) for p in ([7.25, 3.25, 1.5], [7.75, 6.75, 1.5], [10.25, 1.75, 1.5],
                                   [10.75, 4.25, 1.5])]  # fmt: skip
    forward = label_radio(room, Transmitter(tuple(a)), grid, cfg, rng=np.random.default_rng(1))
    diffs, diffuse = [], []
    for b in pairs:
        back = label_radio(room, Transmitter(tuple(b)), grid, cfg, rng=np.random.default_rng(2))
        ia, ib = grid_index(grid, a), grid_index(grid, b)
        assert np.allclose(centres[ia], a) and np.allclose(centres[ib], b)
        diffs.append(forward.path_gain_db.ravel()[ib] - back.path_gain_db.ravel()[ia])
        diffuse.append(forward.components_db["diffuse"].ravel()[ib]
                       - back.components_db["diffuse"].ravel()[ia])  # fmt: skip
    assert np.median(np.abs(diffs)) < RECIPROCITY_DB, diffs
    assert np.median(np.abs(diffuse)) < DIFFUSE_RECIPROCITY_DB, diffuse


def test_max_depth_counts_both_faces_of_a_crossed_solid(room):
    """Depth is surfaces met: with max_depth 1 a ray cannot cross the cardboard stack (two
    faces) and come out, so behind it the Monte-Carlo part sees less than with depth 3."""
    grid = GridSpec(9.5, 5.0, 0.5, nx=2, ny=2)
    tx = Transmitter((8.6, 1.0, 1.0))
    kw = dict(**ONLY_MC, scattering_coefficient=0.0, sbr_rays=200_000)
    shallow = label_radio(room, tx, grid, RadioConfig(max_depth=1, **kw),
                          rng=np.random.default_rng(0))  # fmt: skip
    deep = label_radio(room, tx, grid, RadioConfig(max_depth=3, **kw), rng=np.random.default_rng(0))
    assert (deep.components_db["specular"] > shallow.components_db["specular"]).all()


def test_opaque_materials_reflect_but_never_transmit():
    assert opaque_ids(NAMES, F_HZ) == [1]


def test_local_mean_pools_only_alike_cover_and_stacked_maps_as_single_ones():
    """The local mean is sum(values) / sum(weights) over the (2 r + 1)^2 neighbours with the
    same upward clearance (an aisle with an aisle, not with the cells under goods), and ``k``
    maps pooled at once equal each pooled alone."""
    from labels.radio.local_mean import local_mean, pool_mask

    shape = (6, 7)
    clearance = np.full(shape, np.inf)
    clearance[:, 4:] = 1.0  # cells under cover on the right
    clearance[0, 0] = np.nan  # not a receiver
    values = np.arange(42.0).reshape(shape)
    weights = np.where(np.isnan(clearance), 0.0, 2.0)
    out = local_mean(values.ravel(), weights.ravel(), clearance.ravel(), shape, 1).reshape(shape)
    # cell (2, 2): its 3 x 3 neighbours, all open, each of weight 2
    assert out[2, 2] == pytest.approx(values[1:4, 1:4].sum() / 18)
    # cell (2, 4), under cover: only the covered columns 4-5 of rows 1-3
    assert out[2, 4] == pytest.approx(values[1:4, 4:6].sum() / 12)
    # cell (1, 1): (0, 0) is not a receiver and does not pool
    assert out[1, 1] == pytest.approx((values[0:3, 0:3].sum() - values[0, 0]) / 16)
    assert out[0, 0] == 0.0
    stacked = np.stack([values.ravel(), 3 * values.ravel() + 1])
    mask = pool_mask(clearance.ravel(), shape, 1)
    both = local_mean(stacked, weights.ravel(), clearance.ravel(), shape, 1, mask)
    for row, v in zip(both, stacked):
        assert np.array_equal(row, local_mean(v, weights.ravel(), clearance.ravel(), shape, 1))
