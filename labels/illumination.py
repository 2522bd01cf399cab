"""Illuminance on a horizontal work plane from point lights, with shadows.

Direct light: ``E = I(theta) cos(theta) / d^2`` [lux] per light (inverse-square law, ``theta``
the angle from the plane's upward normal, which for a horizontal plane is also the angle from
the light's nadir), zero where the segment from the point to the light is blocked (shadow rays
through :mod:`raytrace`), summed over lights. Optional: one diffuse bounce off the room's planes
(walls, ceiling, floor) treated as Lambertian patches of a given reflectance.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from raytrace import GridSpec

from .errors import LabelInputError, Validated, position_problem
from .geometry import LabelScene, receiver_points

DISTRIBUTIONS = ("isotropic", "cosine")
#: Most patches along each side of a face in the diffuse bounce (256^2 per face).
MAX_BOUNCE_PATCHES = 256
#: Lambertian reflectance of the room's faces for the diffuse bounce (a concrete floor, light
#: walls, a white ceiling).
DEFAULT_REFLECTANCE = {"floor": 0.2, "walls": 0.5, "ceiling": 0.7}


@dataclass(frozen=True)
class Light(Validated):
    """A point light: ``intensity_cd`` [cd] towards the nadir; ``cosine`` distributions fall off
    as ``cos`` of the angle from the nadir and emit nothing upwards."""

    position_m: tuple[float, float, float]
    intensity_cd: float = 5000.0
    distribution: str = "cosine"

    def _normalise(self):
        object.__setattr__(self, "position_m", tuple(float(v) for v in self.position_m))

    def _problems(self):
        if (problem := position_problem(self.position_m, 3, "three finite numbers")) is not None:
            yield problem
        if not (isinstance(self.intensity_cd, (int, float)) and self.intensity_cd > 0):
            yield "intensity_cd", f"must be > 0, got {self.intensity_cd!r}"
        if self.distribution not in DISTRIBUTIONS:
            yield (
                "distribution",
                f"must be one of {', '.join(DISTRIBUTIONS)}, got {self.distribution!r}",
            )

    def intensity(self, directions) -> np.ndarray:
        """Luminous intensity [cd] towards unit ``directions`` (n, 3) leaving the light."""
        d = np.asarray(directions, dtype=np.float64)
        if self.distribution == "isotropic":
            return np.full(len(d), self.intensity_cd)
        return self.intensity_cd * np.clip(-d[:, 2], 0.0, None)  # cos from the nadir


@dataclass(frozen=True)
class IlluminationConfig(Validated):
    """Work-plane height, the diffuse bounce and the normalisation range.

    ``bounce`` adds one diffuse reflection off the room's planes, each split into up to
    ``bounce_patches`` x ``bounce_patches`` Lambertian patches with reflectance from
    ``reflectance`` (floor, walls, ceiling).
    """

    work_plane_height_m: float = 0.85
    bounce: bool = False
    bounce_patches: int = 16
    reflectance: dict = field(default_factory=lambda: dict(DEFAULT_REFLECTANCE))
    lux_max: float = 150.0

    def _problems(self):
        for name in ("work_plane_height_m", "lux_max"):
            if not getattr(self, name) > 0:
                yield name, f"must be > 0, got {getattr(self, name)!r}"
        if not 1 <= self.bounce_patches <= MAX_BOUNCE_PATCHES:
            yield (
                "bounce_patches",
                (f"must be in 1..{MAX_BOUNCE_PATCHES}, got {self.bounce_patches!r}"),
            )
        for k, v in self.reflectance.items():
            if k not in DEFAULT_REFLECTANCE:
                yield f"reflectance.{k}", f"unknown face (known: {', '.join(DEFAULT_REFLECTANCE)})"
            elif not 0 <= v <= 1:
                yield f"reflectance.{k}", f"must be in [0, 1], got {v!r}"


@dataclass(frozen=True, eq=False)
class IlluminationMap:
    """``illuminance_lux`` (ny, nx) float32 (NaN where not valid), ``valid`` bool, ``normalised``
    float32 ``clip(E / lux_max, 0, 1)`` (0 where not valid), and the settings."""

    grid: GridSpec
    illuminance_lux: np.ndarray
    valid: np.ndarray
    normalised: np.ndarray
    lux_max: float
    settings: dict


def direct_illuminance(scene: LabelScene, lights, points, normal_up=True) -> np.ndarray:
    """(n,) lux on horizontal, upward-facing surfaces at ``points`` (n, 3): inverse-square law
    with shadow rays."""
    p = np.asarray(points, dtype=np.float64)
    total = np.zeros(len(p))
    for light in lights:
        src = np.asarray(light.position_m)
        v = p - src  # light -> point
        d2 = np.einsum("ij,ij->i", v, v)
        d = np.sqrt(d2)
        u = v / np.maximum(d, 1e-12)[:, None]
        cos_inc = np.clip(-u[:, 2], 0.0, None)  # angle to the upward normal
        e = light.intensity(u) * cos_inc / np.maximum(d2, 1e-12)
        lit = e > 0
        if lit.any():
            blocked = scene.caster.occluded(np.broadcast_to(src, p[lit].shape), p[lit])
            e[np.flatnonzero(lit)[blocked]] = 0.0
        total += e
    return total


def _patches(scene: LabelScene, n: int, reflectance: dict):
    """Patch centres, unit inward normals, areas and reflectances of the room's six faces."""
    lo, hi = (np.asarray(b, dtype=np.float64) for b in scene.bounds_m)
    centres, normals, areas, rho = [], [], [], []
    for plane in scene.planes:
        a = plane.axis
        others = [i for i in range(3) if i != a]
        u = (np.arange(n) + 0.5) / n
        g0 = lo[others[0]] + u * (hi[others[0]] - lo[others[0]])
        g1 = lo[others[1]] + u * (hi[others[1]] - lo[others[1]])
        G0, G1 = np.meshgrid(g0, g1, indexing="ij")
        c = np.zeros((n * n, 3))
        c[:, a] = plane.position_m
        c[:, others[0]] = G0.ravel()
        c[:, others[1]] = G1.ravel()
        inward = np.zeros(3)
        inward[a] = 1.0 if np.isclose(plane.position_m, lo[a]) else -1.0
        kind = "floor" if (a == 2 and inward[a] > 0) else "ceiling" if a == 2 else "walls"
        centres.append(c)
        normals.append(np.tile(inward, (n * n, 1)))
        areas.append(
            np.full(n * n, (hi[others[0]] - lo[others[0]]) * (hi[others[1]] - lo[others[1]]) / n**2)
        )
        rho.append(np.full(n * n, reflectance.get(kind, 0.0)))
    return (
        np.concatenate(centres),
        np.concatenate(normals),
        np.concatenate(areas),
        np.concatenate(rho),
    )


def patch_irradiance(scene, lights, centres, normals) -> np.ndarray:
    """(m,) lux on patches with the given unit normals (inverse-square law, shadow rays)."""
    total = np.zeros(len(centres))
    # Lift the sample point off its plane so the plane's own solid does not shadow it.
    p = centres + 1e-3 * normals
    for light in lights:
        v = p - np.asarray(light.position_m)
        d2 = np.einsum("ij,ij->i", v, v)
        u = v / np.sqrt(np.maximum(d2, 1e-24))[:, None]
        cos_inc = np.clip(-np.einsum("ij,ij->i", u, normals), 0.0, None)
        e = light.intensity(u) * cos_inc / np.maximum(d2, 1e-12)
        lit = e > 0
        if lit.any():
            blocked = scene.caster.occluded(np.broadcast_to(light.position_m, p[lit].shape), p[lit])
            e[np.flatnonzero(lit)[blocked]] = 0.0
        total += e
    return total


def bounce_illuminance(scene, lights, points, config: IlluminationConfig) -> np.ndarray:
    """(n,) lux of one diffuse bounce: each patch of exitance ``rho E`` is a Lambertian source of
    radiance ``rho E / pi``; ``dE = L cos(t_s) cos(t_p) A / r^2`` with visibility."""
    centres, normals, areas, rho = _patches(scene, config.bounce_patches, config.reflectance)
    radiance = rho * patch_irradiance(scene, lights, centres, normals) / np.pi
    keep = radiance > 0
    centres, normals, areas, radiance = centres[keep], normals[keep], areas[keep], radiance[keep]
    p = np.asarray(points, dtype=np.float64)
    total = np.zeros(len(p))
    src = centres + 1e-3 * normals
    for j in range(len(src)):
        v = p - src[j]
        d2 = np.einsum("ij,ij->i", v, v)
        u = v / np.sqrt(np.maximum(d2, 1e-24))[:, None]
        cos_s = np.clip(np.einsum("ij,j->i", u, normals[j]), 0.0, None)
        cos_p = np.clip(-u[:, 2], 0.0, None)  # arriving from above the upward-facing plane
        e = radiance[j] * cos_s * cos_p * areas[j] / np.maximum(d2, 1e-12)
        lit = e > 0
        if lit.any():
            blocked = scene.caster.occluded(np.broadcast_to(src[j], p[lit].shape), p[lit])
            e[np.flatnonzero(lit)[blocked]] = 0.0
        total += e
    return total


def check_lights(scene: LabelScene, lights) -> None:
    """Refuse (:class:`LabelInputError`) no lights, and a light outside the room or inside an
    obstacle, naming it."""
    if not lights:
        raise LabelInputError("at least one light is needed")
    pos = np.array([light.position_m for light in lights])
    outside = ~scene.inside_bounds(pos)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        raise LabelInputError(f"light {i} at {pos[i].tolist()} m is outside the room")
    inside = scene.inside_solid(pos)
    if inside.any():
        i = int(np.flatnonzero(inside)[0])
        raise LabelInputError(f"light {i} at {pos[i].tolist()} m is inside an obstacle")


def label_illumination(
    scene: LabelScene, lights, grid: GridSpec, config: IlluminationConfig | None = None
):
    """Illuminance map of ``scene`` on ``grid`` at the work-plane height (stages: check ->
    receivers -> direct light with shadows -> optional bounce -> normalise)."""
    config = config or IlluminationConfig()
    lights = [lights] if isinstance(lights, Light) else list(lights)
    check_lights(scene, lights)
    if config.bounce and not scene.planes:
        raise LabelInputError("the diffuse bounce needs the room's planes (LabelScene.planes)")
    rx = receiver_points(grid, config.work_plane_height_m)
    valid = ~scene.inside_solid(rx) & scene.inside_bounds(rx)
    e = direct_illuminance(scene, lights, rx)
    if config.bounce:
        e = e + bounce_illuminance(scene, lights, rx, config)
    lux = np.where(valid, e, np.nan).reshape(grid.shape).astype(np.float32)
    norm = np.where(valid, np.clip(e / config.lux_max, 0.0, 1.0), 0.0).reshape(grid.shape)
    return IlluminationMap(
        grid=grid,
        illuminance_lux=lux,
        valid=valid.reshape(grid.shape),
        normalised=norm.astype(np.float32),
        lux_max=config.lux_max,
        settings={
            "config": dataclasses.asdict(config),
            "lights": [dataclasses.asdict(light) for light in lights],
        },
    )
