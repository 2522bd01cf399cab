"""Embree-backed ray casting (Intel Embree 4 through the ``embreex`` binding, trimesh's backend)."""

from __future__ import annotations

import numpy as np

from .hits import Hits, assemble_hits
from .mesh import TriangleMesh
from .rays import check_rays

#: Embree works in float32. Vertices and ray origins are shifted by the mesh's lower corner
#: before the cast so that coordinates stay small; at warehouse scale (tens of metres) the float32
#: spacing is then below 4e-6 m, far below any cell size whgen uses.
_EMBREE_DTYPE = np.float32

#: Embree's "no upper bound" for a ray's tfar (a finite float32: Embree rejects inf on some builds).
_EMBREE_TFAR_MAX = np.float32(1e37)


class EmbreeCaster:
    """First-hit ray queries against one :class:`~raytrace.mesh.TriangleMesh` with Embree.

    The acceleration structure is built once in ``__init__``; queries are vectorised over rays.
    The caster knows nothing about what the triangles represent.

    Parameters
    ----------
    mesh : TriangleMesh
    """

    backend = "embree"

    def __init__(self, mesh: TriangleMesh):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh as EmbreeTriangles

        self.mesh = mesh
        self._face_normals = mesh.face_normals()
        self._offset = (
            mesh.vertices.min(axis=0).astype(np.float64) if len(mesh.vertices) else np.zeros(3)
        )
        self._scene = rtcore_scene.EmbreeScene()
        if mesh.n_triangles:
            EmbreeTriangles(
                scene=self._scene,
                vertices=(mesh.vertices - self._offset).astype(_EMBREE_DTYPE),
                indices=mesh.faces,
            )

    def first_hit(self, origins, directions, max_distance_m=None) -> Hits:
        """Nearest intersection of each ray with the mesh.

        Parameters
        ----------
        origins : (n, 3) float, metres
        directions : (n, 3) float, any non-zero length (normalised here)
        max_distance_m : None, float or (n,) float, metres
            Hits farther than this are ignored.

        Returns
        -------
        Hits
        """
        o, d, tmax = check_rays(origins, directions, max_distance_m)
        if not self.mesh.n_triangles or not len(o):
            return assemble_hits(np.full(len(o), np.inf), np.full(len(o), -1), [], [])
        result = self.raw_first_hit(*self.prepare(o, d, tmax))
        return assemble_hits(
            result["tfar"], result["primID"], self._face_normals, self.mesh.material
        )

    def prepare(self, origins, directions, max_distance_m):
        """Convert checked float64 rays to the float32, shifted arrays Embree consumes."""
        o32 = (origins - self._offset).astype(_EMBREE_DTYPE)
        d32 = directions.astype(_EMBREE_DTYPE)
        t32 = np.minimum(max_distance_m, _EMBREE_TFAR_MAX).astype(_EMBREE_DTYPE)
        return o32, d32, t32

    def raw_first_hit(self, origins32, directions32, tfar32) -> dict:
        """The bare Embree cast (no checks, no conversion); used by benchmarks as the baseline."""
        return self._scene.run(origins32, directions32, dists=tfar32, output=1)
