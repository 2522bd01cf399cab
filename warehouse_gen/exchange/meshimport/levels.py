"""Floor, ceiling and walls of an imported mesh, and its placement in whgen's frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warehouse_gen.errors import MeshImportError
from warehouse_gen.scene import KINDS

from .config import ImportConfig

#: A level (floor or ceiling) is a set of horizontal triangles within ``plane_tolerance_m`` of
#: one height covering at least this fraction of the mesh's x-y bounding rectangle.
LEVEL_COVERAGE = 0.5
#: |n_z| above which a triangle is horizontal, below which (as |n_z|) it is vertical.
HORIZONTAL_COS = 0.99
VERTICAL_COS = 0.01
#: A level lower than this above the floor is no ceiling (a table, a mezzanine, a rack top).
MIN_CEILING_HEIGHT_M = 2.0


@dataclass(frozen=True)
class Placement:
    """Where the mesh went: whgen coordinates = metres after ``--up``/``--scale`` minus
    ``offset_m``; the room is ``[0, size_m]``; ``floor_found`` / ``ceiling_found`` say whether a
    level was detected (else the lowest / highest vertex)."""

    offset_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    floor_found: bool
    ceiling_found: bool


def _weighted_median(values, weights) -> float:
    order = np.argsort(values, kind="stable")
    cum = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(cum, 0.5 * cum[-1])])


def _horizontal(v, faces, tolerance):
    """Per triangle: horizontal (flat within ``tolerance``), mean z, signed n_z, area."""
    tri = v[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(n, axis=1)
    nz = n[:, 2] / np.maximum(2 * area, 1e-300)
    flat = (np.abs(nz) > HORIZONTAL_COS) & (np.ptp(tri[:, :, 2], axis=1) < tolerance)
    return flat, tri[:, :, 2].mean(axis=1), nz, area


def _levels(z, area, candidates, tolerance, plan_area) -> list[float]:
    """Heights of the levels (``candidates`` within ``tolerance`` of one height) covering at
    least LEVEL_COVERAGE of the plan."""
    if not candidates.any():
        return []
    bins = np.floor(z[candidates] / tolerance).astype(np.int64)
    ub, inv = np.unique(bins, return_inverse=True)
    cover = np.bincount(inv, weights=area[candidates])
    # a level may straddle two bins: join each bin with its upper neighbour
    joined = cover + np.where(np.diff(ub, append=ub[-1] + 2) == 1, np.roll(cover, -1), 0)
    levels = []
    for i in np.flatnonzero(joined >= LEVEL_COVERAGE * plan_area):
        in_level = candidates.copy()
        in_level[candidates] = (bins >= ub[i]) & (bins <= ub[i] + 1)
        levels.append(_weighted_median(z[in_level], area[in_level]))
    return levels


def _room_shell_solids(kind, tri, solid, lo, hi, floor_z, tol) -> None:
    """Mark closed solids wholly outside the room interior ``[lo, hi]`` (whgen's floor slab
    and wall boxes) as ``floor`` (below the floor) or ``wall`` (beside the plan), in place."""
    inside = solid >= 0
    if not inside.any():
        return
    n = int(solid.max()) + 1
    smin = np.full((n, 3), np.inf)
    smax = np.full((n, 3), -np.inf)
    np.minimum.at(smin, solid[inside], tri[inside].min(axis=1))
    np.maximum.at(smax, solid[inside], tri[inside].max(axis=1))
    # Wholly on the far side of a bound and reaching beyond it: a thin box standing on the
    # floor (flat goods, a pallet) stays an obstacle.
    below = (smax[:, 2] <= floor_z + tol) & (smin[:, 2] < floor_z - tol)
    beside = (
        ((smax[:, 0] <= lo[0] + tol) & (smin[:, 0] < lo[0] - tol))
        | ((smin[:, 0] >= hi[0] - tol) & (smax[:, 0] > hi[0] + tol))
        | ((smax[:, 1] <= lo[1] + tol) & (smin[:, 1] < lo[1] - tol))
        | ((smin[:, 1] >= hi[1] - tol) & (smax[:, 1] > hi[1] + tol))
    )  # fmt: skip
    ids = np.maximum(solid, 0)
    kind[inside & below[ids]] = KINDS["floor"]
    kind[inside & ~below[ids] & beside[ids]] = KINDS["wall"]


def classify_and_place(vertices, faces, solid, config: ImportConfig, room=None):
    """Kinds per face (floor, wall, ceiling, scanned) and the placed vertices.

    ``room`` = ``(lo, hi)`` (metres after ``--up``/``--scale``) is the known room interior of
    one of whgen's own exports: its floor, ceiling and plan bounds are taken as they are (no
    detection), and closed solids wholly outside it are the room's floor, ceiling or walls,
    not obstacles. Otherwise:

    The floor is the lowest horizontal level covering half the plan (else the lowest vertex),
    preferring triangles that face up (the top of a floor slab, not its underside); it moves to
    z = 0, the plan's lower corner to x = y = 0. The ceiling is ``ceiling_m`` above the floor,
    else the highest such level at least 2 m above the floor, preferring triangles that face
    down (else none). Every sheet triangle at or above the ceiling level, and every solid
    wholly above it, is ``ceiling`` (kept for the labels, left out of the depth map). Sheet
    triangles (``solid == -1``) that are horizontal within ``plane_tolerance_m`` of the floor
    or ceiling, or vertical within it of the plan bounds, are ``floor``, ``ceiling`` or
    ``wall`` and are flattened onto that plane, so that the room's planes and the mesh agree;
    closed solids are never moved.
    """
    tol = config.plane_tolerance_m
    v = np.array(vertices, dtype=np.float64)
    used = np.unique(faces)
    if room is not None:
        lo, hi = (np.asarray(c, dtype=np.float64) for c in room)
    else:
        lo, hi = v[used].min(axis=0), v[used].max(axis=0)
    plan_area = float((hi[0] - lo[0]) * (hi[1] - lo[1]))
    horizontal, zc, nz_signed, area = _horizontal(v, faces, tol)
    nz = np.abs(nz_signed)

    def levels(facing):
        return _levels(zc, area, horizontal & (facing * nz_signed > 0), tol, plan_area)

    floors = [float(lo[2])] if room is not None else (levels(+1) or levels(-1))
    floor_z = min(floors) if floors else float(lo[2])
    if config.ceiling_m is not None:
        ceil_z, ceiling_found = floor_z + config.ceiling_m, True
    elif room is not None:
        ceil_z, ceiling_found = float(hi[2]), True
    else:
        high = [z for z in levels(-1) if z >= floor_z + MIN_CEILING_HEIGHT_M] or [
            z for z in levels(+1) if z >= floor_z + MIN_CEILING_HEIGHT_M
        ]
        ceil_z, ceiling_found = (max(high), True) if high else (float(hi[2]), False)
    tri = v[faces]  # before any flattening: the tests below read the mesh as given
    kind = np.full(len(faces), KINDS["scanned"], np.uint8)
    solid = np.asarray(solid)
    sheet = solid < 0
    floor = sheet & horizontal & (np.abs(zc - floor_z) < tol) & bool(floors)
    # A solid is ceiling only as a whole (a ceiling slab), not a wall reaching up to it.
    low = tri[:, :, 2].min(axis=1)
    if (solid >= 0).any():
        solid_low = np.full(int(solid.max()) + 1, np.inf)
        np.minimum.at(solid_low, solid[solid >= 0], low[solid >= 0])
        low = np.where(solid >= 0, solid_low[np.maximum(solid, 0)], low)
    ceiling = ceiling_found & (low >= ceil_z - tol)
    kind[floor] = KINDS["floor"]
    vertical = nz < VERTICAL_COS
    for axis in (0, 1):
        for bound in (lo[axis], hi[axis]):
            near = (np.abs(tri[:, :, axis] - bound) < tol).all(axis=1)
            on = sheet & vertical & near & ~ceiling
            kind[on] = KINDS["wall"]
            v[np.unique(faces[on]), axis] = bound
    if room is not None:
        _room_shell_solids(kind, tri, solid, lo, hi, floor_z, tol)
    kind[ceiling] = KINDS["ceiling"]
    v[np.unique(faces[floor]), 2] = floor_z
    flat_ceiling = sheet & ceiling & horizontal & (np.abs(zc - ceil_z) < tol)
    v[np.unique(faces[flat_ceiling]), 2] = ceil_z
    offset = np.array([lo[0], lo[1], floor_z])
    size = (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(ceil_z - floor_z))
    if size[2] <= 0:
        raise MeshImportError(
            f"the ceiling ({ceil_z:.3g} m) is not above the floor ({floor_z:.3g} m); check --ceiling-m"
        )
    placement = Placement(tuple(float(x) for x in offset), size, bool(floors), ceiling_found)
    return kind, v - offset, placement
