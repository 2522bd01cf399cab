"""Height maps of triangle meshes on a grid: straight-down casts, and the tops of vertical
triangles (which a downward ray never sees).

Both the scene's depth maps and the radio model's obstacle profile are built from these.
"""

from __future__ import annotations

import functools

import numpy as np

from .grid import GridSpec
from .mesh import TriangleMesh

#: Triangles with |n_z| below this are vertical: no downward ray can hit them.
VERTICAL_NZ = 0.05

#: Vertices within this of a plane (a room's bounding face) lie on it up to the float32
#: rounding of mesh vertices (metres).
BOUNDS_TOL_M = 1e-3


def down_rays(grid: GridSpec, start_z_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Origins ``(ny * nx, 3)`` at cell centres (row-major, row 0 at y_min) and ``-z`` directions."""
    x, y = grid.cell_centers_m()
    origins = np.stack([x.ravel(), y.ravel(), np.full(x.size, start_z_m)], axis=1)
    directions = np.zeros_like(origins)
    directions[:, 2] = -1.0
    return origins, directions


def height_below(caster, grid: GridSpec, start_z_m: float) -> np.ndarray:
    """(ny, nx) float64, metres: height of the first surface straight below ``start_z_m`` at
    each cell centre (0 where a ray hits nothing), cast with ``caster`` (an Embree or numpy
    caster of :mod:`raytrace`)."""
    origins, directions = down_rays(grid, start_z_m)
    hits = caster.first_hit(origins, directions)
    return np.where(hits.hit, start_z_m - hits.distance_m, 0.0).reshape(grid.shape)


def vertical_triangles(mesh: TriangleMesh) -> np.ndarray:
    """(nt,) bool: triangles whose normal is horizontal within :data:`VERTICAL_NZ`."""
    n = mesh.face_normals()
    return np.abs(n[:, 2]) < VERTICAL_NZ


def edge_height_map(triangles, grid: GridSpec, bounds_m=None) -> np.ndarray:
    """(ny, nx) float64, metres: the highest point of the ``(n, 3, 3)`` triangles' edges in
    each cell (-inf where none), edges sampled at a quarter cell; with ``bounds_m`` only points
    strictly inside its x-y rectangle count. For a vertical triangle the highest point over a
    vertical line lies on its boundary, so this is its top height in every cell it crosses."""
    out = np.full(grid.shape, -np.inf)
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    if not len(tri):
        return out
    p = sample_segments(tri.reshape(-1, 3), tri[:, [1, 2, 0]].reshape(-1, 3), grid)
    cells, p = plan_cells(p, grid, bounds_m)
    np.maximum.at(out.ravel(), cells, p[:, 2])
    return out


def sample_segments(a, b, grid: GridSpec) -> np.ndarray:
    """(m, 3) points along the segments ``a[i] -> b[i]`` ((n, 3) each), at most a quarter cell
    apart in x-y, ends included (nudged 1e-9 of the way in, so that an end on a cell border
    belongs to the cell the segment reaches into)."""
    steps = np.ceil(np.linalg.norm((b - a)[:, :2], axis=1) / (grid.cell_size_m / 4)).astype(int) + 1
    seg = np.repeat(np.arange(len(a)), steps)
    t = (np.arange(steps.sum()) - np.repeat(np.cumsum(steps) - steps, steps)) / np.repeat(
        np.maximum(steps - 1, 1), steps
    )
    t = np.clip(t, 1e-9, 1 - 1e-9)
    return a[seg] + t[:, None] * (b - a)[seg]


def plan_cells(points, grid: GridSpec, bounds_m=None):
    """Flat cell index (row-major) of the ``(m, 3)`` points on the grid, and those points;
    points off the grid, or not more than :data:`BOUNDS_TOL_M` inside the x-y rectangle of
    ``bounds_m``, are dropped (a room's own walls lie on its bounds up to float32 rounding of
    their vertices, and must not count as interior sheets)."""
    if bounds_m is not None:
        lo, hi = (np.asarray(v, dtype=np.float64)[:2] for v in bounds_m)
        inside = (points[:, :2] > lo + BOUNDS_TOL_M) & (points[:, :2] < hi - BOUNDS_TOL_M)
        points = points[inside.all(axis=1)]
    col = np.floor((points[:, 0] - grid.x_min_m) / grid.cell_size_m).astype(np.int64)
    row = np.floor((points[:, 1] - grid.y_min_m) / grid.cell_size_m).astype(np.int64)
    ok = (col >= 0) & (col < grid.nx) & (row >= 0) & (row < grid.ny)
    return row[ok] * grid.nx + col[ok], points[ok]


@functools.lru_cache(maxsize=8)
def _down_origins(grid: GridSpec, start_z_m: float) -> np.ndarray:
    origins = down_rays(grid, start_z_m)[0]
    origins.flags.writeable = False
    return origins


def mesh_height_below(mesh: TriangleMesh, grid: GridSpec, start_z_m: float) -> np.ndarray:
    """``height_below(EmbreeCaster(mesh), grid, start_z_m)``, bit for bit, without embreex's
    per-element copies: the mesh goes to Embree in one copy and the rays are cast in a compiled
    loop (:mod:`raytrace.embree_direct`); falls back to :class:`~raytrace.embree.EmbreeCaster`
    where Embree cannot be called directly.

    Returns
    -------
    (ny, nx) float64, metres
        Height of the first surface straight below ``start_z_m`` at each cell centre (0 where
        a ray hits nothing).
    """
    from . import embree_direct

    if not embree_direct.available():
        from .embree import EmbreeCaster

        return height_below(EmbreeCaster(mesh), grid, start_z_m)
    origins = _down_origins(grid, float(start_z_m))
    if not mesh.n_triangles:
        return np.zeros(grid.shape)
    offset, vertices32 = embree_direct.mesh_local_frame(mesh)
    scene = embree_direct.DirectEmbreeScene(vertices32, mesh.faces)
    o32 = (origins - offset).astype(np.float32)
    far = np.full(len(o32), embree_direct.TFAR_MAX, dtype=np.float32)
    distance, triangle = scene.intersect(o32, _DOWN32, far)
    return np.where(triangle != -1, start_z_m - distance.astype(np.float64), 0.0).reshape(
        grid.shape
    )


_DOWN32 = np.array([[0.0, 0.0, -1.0]], dtype=np.float32)
