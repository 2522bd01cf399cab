"""The result of a first-hit query, shared by every caster."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

#: Triangle id reported for a ray that hits nothing.
NO_HIT = -1


@dataclass(frozen=True, eq=False)
class Hits:
    """First intersections of ``n`` rays.

    Attributes
    ----------
    distance_m : (n,) float64, metres
        Distance along the unit ray direction to the hit; ``inf`` where nothing was hit.
    triangle : (n,) int32
        Index of the hit triangle, :data:`NO_HIT` (-1) for a miss.
    normal : (n, 3) float64
        Unit geometric normal of the hit triangle (vertex order, right-hand rule); 0 for a miss.
        Computed on first access.
    material : (n,) int16
        Material id of the hit triangle; -1 for a miss. Computed on first access.
    """

    distance_m: np.ndarray
    triangle: np.ndarray
    face_normals: np.ndarray = field(repr=False)
    face_material: np.ndarray = field(repr=False)

    @property
    def hit(self) -> np.ndarray:
        """(n,) bool: which rays hit a triangle."""
        return self.triangle != NO_HIT

    @cached_property
    def normal(self) -> np.ndarray:
        out = np.zeros((len(self.triangle), 3))
        hit = self.hit
        if hit.any():
            out[hit] = self.face_normals[self.triangle[hit]]
        return out

    @cached_property
    def material(self) -> np.ndarray:
        out = np.full(len(self.triangle), -1, dtype=np.int16)
        hit = self.hit
        if hit.any():
            out[hit] = self.face_material[self.triangle[hit]]
        return out

    def points(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """(n, 3) float64, metres: hit locations (NaN for misses)."""
        d = np.asarray(directions, dtype=np.float64)
        d = d / np.linalg.norm(d, axis=1, keepdims=True)
        t = np.where(self.hit, self.distance_m, np.nan)
        return np.asarray(origins, dtype=np.float64) + t[:, None] * d


def assemble_hits(distance_m, triangle, face_normals, face_material) -> Hits:
    """Build :class:`Hits` from per-ray distances and triangle ids (-1 = miss)."""
    triangle = np.asarray(triangle, dtype=np.int32)
    distance = np.asarray(distance_m, dtype=np.float64)
    distance[triangle == NO_HIT] = np.inf
    return Hits(distance, triangle, np.asarray(face_normals), np.asarray(face_material))
