"""Tier 1-2: the illumination label against analytic answers.

Tolerances:
- LUX_RTOL: inverse-square law on an empty floor (relative).
- NORM_RTOL: the normalised map against clip(E / lux_max, 0, 1) of the stored float32 map.
- SHADOW_BAND_M: half-width of the band around a shadow's outline left out (the receivers are
  cell centres 5 cm apart).
- BOUNCE_RTOL: one diffuse bounce against the point-to-point form factor summed by hand
  (relative; the code lifts each sample point 1 mm off its face).
- ADD_RTOL: two lamps' map against the sum of each one's (float32 maps).
"""

from __future__ import annotations

import numpy as np
import pytest

from labels import IlluminationConfig, LabelInputError, Light, label_illumination, receiver_points
from raytrace import GridSpec

from .conftest import light_heat_room as room

LUX_RTOL = 0.01
NORM_RTOL = 1e-6
SHADOW_BAND_M = 0.02
BOUNCE_RTOL = 1e-3
ADD_RTOL = 1e-6


def test_one_light_over_an_empty_floor_is_the_inverse_square_law():
    grid = GridSpec(0, 0, 0.5, 40, 40)
    light = Light((10.0, 10.0, 7.0), intensity_cd=3000.0, distribution="isotropic")
    m = label_illumination(room(), light, grid)
    x, y = grid.cell_centers_m()
    dz = 7.0 - 0.85
    d2 = (x - 10) ** 2 + (y - 10) ** 2 + dz**2
    expect = 3000.0 * (dz / np.sqrt(d2)) / d2
    np.testing.assert_allclose(m.illuminance_lux, expect, rtol=LUX_RTOL)
    cos_light = Light((10.0, 10.0, 7.0), intensity_cd=3000.0, distribution="cosine")
    m2 = label_illumination(room(), cos_light, grid)
    np.testing.assert_allclose(m2.illuminance_lux, expect * dz / np.sqrt(d2), rtol=LUX_RTOL)
    # the normalised map is clip(E / lux_max, 0, 1): both sides of lux_max on this floor
    m3 = label_illumination(room(), light, grid, IlluminationConfig(lux_max=40.0))
    assert (m3.illuminance_lux > 40).any() and (m3.illuminance_lux < 40).any()
    np.testing.assert_allclose(
        m3.normalised, np.clip(m3.illuminance_lux / 40.0, 0, 1), rtol=NORM_RTOL
    )


def test_a_box_casts_an_exact_shadow_and_two_lights_add():
    box = [[[9.0, 9.0, 2.0], [11.0, 11.0, 3.0]]]  # a floating 2 x 2 m box under the light
    grid = GridSpec(9.25, 9.25, 0.5, 3, 3)  # work-plane points right under it
    light = Light((10.0, 10.0, 7.0), 3000.0, "isotropic")
    m = label_illumination(room(box, [2]), light, grid)
    assert (m.illuminance_lux == 0).all() and m.valid.all()
    # the shadow's outline is the top face's central projection from the lamp onto the plane:
    # half-width 1 m x (7 - 0.85) / (7 - 3) = 1.5375 m; dark inside, lit outside (2 cm band)
    fine = GridSpec(7.0, 7.0, 0.05, 120, 120)
    e = label_illumination(room(box, [2]), light, fine).illuminance_lux
    x, y = fine.cell_centers_m()
    reach = np.maximum(np.abs(x - 10), np.abs(y - 10))
    assert (e[reach < 1.5375 - SHADOW_BAND_M] == 0).all()
    assert (e[reach > 1.5375 + SHADOW_BAND_M] > 0).all()
    other = Light((2.0, 2.0, 1.0), 3000.0, "isotropic")  # low, sees under the box
    big = GridSpec(0, 0, 1.0, 20, 20)
    a = label_illumination(room(box, [2]), light, big).illuminance_lux
    b = label_illumination(room(box, [2]), other, big).illuminance_lux
    both = label_illumination(room(box, [2]), [light, other], big).illuminance_lux
    np.testing.assert_allclose(both, a + b, rtol=ADD_RTOL)


def test_diffuse_bounce_adds_light_from_walls_and_ceiling():
    grid = GridSpec(0, 0, 2.0, 10, 10)
    light = Light((10.0, 10.0, 7.0), 3000.0, "isotropic")
    direct = label_illumination(room(), light, grid).illuminance_lux
    bounced = label_illumination(
        room(), light, grid, IlluminationConfig(bounce=True, bounce_patches=8)
    )
    extra = bounced.illuminance_lux - direct
    assert (extra > 0).all()
    assert extra.max() < direct.max()
    dark = IlluminationConfig(
        bounce=True, bounce_patches=8, reflectance={"floor": 0, "walls": 0, "ceiling": 0}
    )
    np.testing.assert_allclose(
        label_illumination(room(), light, grid, dark).illuminance_lux, direct
    )


def one_bounce_by_hand(light, points, reflectance, blocked_faces=()):
    """(n,) lux of one bounce off the room's six faces, one patch each (:func:`room`): a face
    of area ``A`` and inward normal ``n`` lit with ``E_s`` is a Lambertian source of radiance
    ``rho E_s / pi`` at its centre, and adds ``L cos(t_s) cos(t_p) A / r^2`` on an upward
    plane (the point-to-point form factor), none from the ``blocked_faces``."""
    faces = {  # name: (centre, inward normal, area m^2, kind)
        "x0": ((0, 10, 4), (1, 0, 0), 160, "walls"), "x1": ((20, 10, 4), (-1, 0, 0), 160, "walls"),
        "y0": ((10, 0, 4), (0, 1, 0), 160, "walls"), "y1": ((10, 20, 4), (0, -1, 0), 160, "walls"),
        "floor": ((10, 10, 0), (0, 0, 1), 400, "floor"),
        "ceiling": ((10, 10, 8), (0, 0, -1), 400, "ceiling"),
    }  # fmt: skip
    total = np.zeros(len(points))
    for name, (c, n, area, kind) in faces.items():
        c, n = np.array(c, float), np.array(n, float)
        to_light = np.asarray(light.position_m) - c
        d = np.linalg.norm(to_light)
        e_s = light.intensity((-to_light / d)[None])[0] * max(n @ to_light / d, 0) / d**2
        if name in blocked_faces:
            continue
        v = points - c
        r = np.linalg.norm(v, axis=1)
        cos_s = np.clip(v @ n / r, 0, None)
        cos_p = np.clip(-v[:, 2] / r, 0, None)
        total += reflectance[kind] * e_s / np.pi * cos_s * cos_p * area / r**2
    return total


RHO = {"floor": 0.3, "walls": 0.5, "ceiling": 0.8}  # all different: a swap shows


@pytest.mark.parametrize("distribution", ["isotropic", "cosine"])
def test_one_bounce_is_the_point_to_point_form_factor(distribution):
    """One patch per face: every factor of ``rho E_s / pi cos cos A / r^2`` (and a cosine lamp
    leaving the ceiling unlit: it emits nothing upwards) shows in the sum."""
    grid = GridSpec(0, 0, 5.0, 4, 4)
    light = Light((6.0, 7.0, 5.0), 3000.0, distribution)
    cfg = IlluminationConfig(bounce=True, bounce_patches=1, reflectance=RHO)
    extra = (label_illumination(room(), light, grid, cfg).illuminance_lux
             - label_illumination(room(), light, grid).illuminance_lux).ravel()  # fmt: skip
    expect = one_bounce_by_hand(light, receiver_points(grid, 0.85), RHO)
    np.testing.assert_allclose(extra, expect, rtol=BOUNCE_RTOL)
    no_ceiling = one_bounce_by_hand(light, receiver_points(grid, 0.85), RHO, ["ceiling"])
    if distribution == "cosine":  # it emits nothing upwards: the code's bounce has no ceiling
        np.testing.assert_allclose(extra, no_ceiling, rtol=BOUNCE_RTOL)
    else:  # the ceiling's share is far above the tolerance: leaving it out would show
        assert (expect - no_ceiling > 100 * BOUNCE_RTOL * expect).all()


def test_a_plate_hides_the_ceiling_from_the_point_below_it():
    """Visibility of the bounce: a plate over the point blocks the ceiling patch's light to it,
    while the lamp (low, beside it) still lights the point, the ceiling and the walls."""
    plate = room([[[9.0, 9.0, 3.0], [11.0, 11.0, 3.2]]], [2])
    grid = GridSpec(9.5, 9.5, 1.0, 1, 1)  # the point (10, 10, 0.85)
    light = Light((3.0, 3.0, 2.0), 3000.0, "isotropic")
    cfg = IlluminationConfig(bounce=True, bounce_patches=1, reflectance=RHO)
    extra = (label_illumination(plate, light, grid, cfg).illuminance_lux
             - label_illumination(plate, light, grid).illuminance_lux).ravel()  # fmt: skip
    p = receiver_points(grid, 0.85)
    hidden = one_bounce_by_hand(light, p, RHO, ["ceiling"])
    np.testing.assert_allclose(extra, hidden, rtol=BOUNCE_RTOL)
    assert one_bounce_by_hand(light, p, RHO)[0] > 1.5 * hidden[0]


def test_light_input_errors():
    with pytest.raises(LabelInputError, match="outside the room"):
        label_illumination(room(), Light((50.0, 1.0, 1.0)), GridSpec(0, 0, 1, 2, 2))
    with pytest.raises(LabelInputError, match="inside an obstacle"):
        label_illumination(
            room([[[4, 4, 0.001], [6, 6, 3]]], [2]), Light((5.0, 5.0, 1.0)), GridSpec(0, 0, 1, 2, 2)
        )
