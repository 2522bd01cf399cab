"""Triangle meshes with a material id per triangle: the only geometry `raytrace` knows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


class MeshError(ValueError):
    """A triangle mesh is malformed (wrong shapes, non-finite vertices, bad indices)."""


@dataclass(frozen=True, eq=False)
class TriangleMesh:
    """An indexed triangle mesh.

    Parameters
    ----------
    vertices : (nv, 3) float32, metres
    faces : (nt, 3) int32
        Vertex indices of each triangle (counter-clockwise seen from outside).
    material : (nt,) int16
        A material id per triangle; its meaning belongs to the caller.
    solid : (nt,) int32, optional
        Id of the closed solid each triangle bounds (all faces of one box share an id), used to
        pair entries and exits in :meth:`~raytrace.embree.EmbreeCaster.crossings`.
        Defaults to ``-1`` (open surfaces: no interior).
    """

    vertices: np.ndarray
    faces: np.ndarray
    material: np.ndarray
    solid: np.ndarray | None = None

    def __post_init__(self):
        v = np.ascontiguousarray(self.vertices, dtype=np.float32)
        f = np.ascontiguousarray(self.faces, dtype=np.int32)
        m = np.ascontiguousarray(self.material, dtype=np.int16)
        if self.solid is None:
            s = np.full(len(f), -1, dtype=np.int32)
        else:
            s = np.ascontiguousarray(self.solid, dtype=np.int32)
        if s.shape != (len(f),):
            raise MeshError(f"solid must have shape ({len(f)},), got {s.shape}")
        if v.ndim != 2 or v.shape[1] != 3:
            raise MeshError(f"vertices must have shape (nv, 3), got {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3:
            raise MeshError(f"faces must have shape (nt, 3), got {f.shape}")
        if m.shape != (f.shape[0],):
            raise MeshError(f"material must have shape ({f.shape[0]},), got {m.shape}")
        if not np.isfinite(v).all():
            raise MeshError("vertices contain NaN or infinite coordinates")
        if f.size and (f.min() < 0 or f.max() >= len(v)):
            raise MeshError(f"faces index vertices outside [0, {len(v)})")
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "material", m)
        object.__setattr__(self, "solid", s)

    @property
    def n_triangles(self) -> int:
        return int(self.faces.shape[0])

    def triangles(self) -> np.ndarray:
        """(nt, 3, 3) float32, metres: the corner coordinates of every triangle."""
        return self.vertices[self.faces]

    def face_normals(self) -> np.ndarray:
        """(nt, 3) float64: unit normals by the right-hand rule on the vertex order."""
        tri = self.triangles().astype(np.float64)
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        norm = np.linalg.norm(n, axis=1, keepdims=True)
        return n / np.where(norm > 0, norm, 1.0)

    @classmethod
    def from_trimesh(cls, mesh, material=None) -> TriangleMesh:
        """Wrap a :class:`trimesh.Trimesh`; ``material`` defaults to
        ``mesh.face_attributes["material"]`` or zeros."""
        if material is None:
            material = mesh.face_attributes.get("material", np.zeros(len(mesh.faces)))
        solid = mesh.face_attributes.get("solid")
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), np.asarray(material), solid)

    def to_trimesh(self):
        """A :class:`trimesh.Trimesh` (unprocessed) with ``face_attributes["material"]``."""
        import trimesh

        return trimesh.Trimesh(
            vertices=self.vertices,
            faces=self.faces,
            face_attributes={"material": self.material, "solid": self.solid},
            process=False,
        )
