"""Top-down depth (height) maps: what a ray straight down meets first.

``depth = height of the first surface below the ray origin / room height``, in [0, 1]
(0 = floor level), sampled at cell centres of a :class:`raytrace.GridSpec`. The ceiling is not
part of the rendered geometry. A scene's boxes are drawn exactly, without rays
(:func:`raytrace.boxes_height_below`: the highest top over each cell centre); an imported
surface is cast with Embree (:func:`render_depth_mesh`, which works for any triangle mesh), and
the higher of the two is the first hit.

Vertical sheets of an imported mesh (a scanned partition wall: one layer of triangles, no
thickness) are parallel to every ray and would never show; they are drawn at their top height
in every cell they pass through (:func:`vertical_sheet_heights`).
"""

from __future__ import annotations

import numpy as np

from raytrace import (
    GridSpec,
    TriangleMesh,
    boxes_height_below,
    edge_height_map,
    height_below,
    make_caster,
    mesh_height_below,
    vertical_triangles,
)
from warehouse_gen.scene import KINDS, Scene

from .meshing import boxes_to_mesh, join_meshes, surface_to_mesh

#: Rays start this far above the room height, so geometry touching the ceiling plane is seen.
RAY_START_ABOVE_M = 1.0


def height_to_depth(height_m, room_height_m: float) -> np.ndarray:
    """Depth values of heights ``height_m`` [m]: ``height / room height``, clipped to [0, 1]
    (a cell no surface covers, height 0 or -inf, is 0), float32."""
    return np.clip(np.asarray(height_m) / room_height_m, 0.0, 1.0).astype(np.float32)


def render_depth_mesh(
    mesh: TriangleMesh, grid: GridSpec, room_height_m: float, backend: str = "embree"
) -> np.ndarray:
    """Depth map of an arbitrary mesh: ``(ny, nx)`` float32 in [0, 1].

    Cells whose ray hits nothing (or only geometry below z = 0) are 0. ``"embree"`` casts
    through :func:`raytrace.mesh_height_below` (Embree without embreex's copies, bit for bit
    the same map as the :class:`raytrace.EmbreeCaster`).
    """
    start_z = room_height_m + RAY_START_ABOVE_M
    if backend == "embree":
        height = mesh_height_below(mesh, grid, start_z)
    else:
        height = height_below(make_caster(mesh, backend), grid, start_z)
    return height_to_depth(height, room_height_m)


def depth_mesh(scene: Scene) -> TriangleMesh:
    """The triangles a depth map needs: up-facing faces of every box except the ceiling, and
    every triangle of an imported surface except its ceiling (any of them may face up)."""
    boxes = scene.without_kinds("ceiling")
    mesh = boxes_to_mesh(boxes.boxes, boxes.material, faces="up")
    if scene.surface is not None:
        mesh = join_meshes(mesh, _surface_below_ceiling(scene))
    return mesh


def _surface_below_ceiling(scene: Scene) -> TriangleMesh:
    """The triangles of the scene's imported surface except its ceiling."""
    return surface_to_mesh(scene.surface, scene.surface.kind != KINDS["ceiling"])


def vertical_sheet_heights(surface, grid: GridSpec) -> np.ndarray:
    """(ny, nx) float64, metres: the top of the vertical ``scanned`` sheet triangles of
    ``surface`` in each cell they cross (-inf where none); the room's own walls are left out."""
    mesh = surface_to_mesh(surface)
    sel = (surface.solid < 0) & (surface.kind == KINDS["scanned"]) & vertical_triangles(mesh)
    return edge_height_map(mesh.triangles()[sel], grid)


def render_depth(scene: Scene, grid: GridSpec, backend: str = "embree") -> np.ndarray:
    """Depth map of a warehouse scene, ``(ny, nx)`` float32 in [0, 1].

    The boxes' tops are exact; ``backend`` casts the imported surface, if there is one. The
    map is :func:`render_depth_mesh` of :func:`depth_mesh` up to Embree's float32 rounding of
    the distance (up to about 1.5 units in the last place, tests/test_box_tops.py)."""
    room_height = scene.room_size_m[2]
    boxes = scene.without_kinds("ceiling").boxes
    height = boxes_height_below(boxes[:, 0], boxes[:, 1], grid, room_height + RAY_START_ABOVE_M)
    depth = height_to_depth(height, room_height)
    if scene.surface is not None:
        mesh = _surface_below_ceiling(scene)
        # Straight down, the first hit is the highest surface: the max of the two maps.
        depth = np.maximum(depth, render_depth_mesh(mesh, grid, room_height, backend))
        walls = vertical_sheet_heights(scene.surface, grid)
        depth = np.maximum(depth, height_to_depth(walls, room_height))
    return depth
