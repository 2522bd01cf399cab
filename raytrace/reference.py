"""A slow, pure-numpy reference caster with the same interface as :class:`EmbreeCaster`.

It exists to check the Embree engine: tests run both on the same random scenes and compare.
Cost is ``O(rays x triangles)``; use it for small scenes only.
"""

from __future__ import annotations

import numpy as np

from .hits import NO_HIT, Hits, assemble_hits
from .mesh import TriangleMesh
from .rays import check_rays

#: Barycentric tolerance of the edge test. Inclusive (>= -eps) so that a ray through an edge
#: shared by two triangles hits one of them, like Embree's watertight test.
_BARY_EPS = 1e-12

#: Determinant below which a ray is treated as parallel to a triangle's plane.
_PARALLEL_EPS = 1e-15


class NumpyCaster:
    """First-hit queries by the Moller-Trumbore test over all triangles, in float64.

    Parameters
    ----------
    mesh : TriangleMesh
    chunk_rays : int
        Rays processed per vectorised block (bounds memory at ``chunk_rays * nt`` floats).
    """

    backend = "numpy"

    def __init__(self, mesh: TriangleMesh, chunk_rays: int = 256):
        self.mesh = mesh
        tri = mesh.triangles().astype(np.float64)
        self._v0 = tri[:, 0]
        self._e1 = tri[:, 1] - tri[:, 0]
        self._e2 = tri[:, 2] - tri[:, 0]
        self._face_normals = mesh.face_normals()
        self._chunk = int(chunk_rays)

    def first_hit(self, origins, directions, max_distance_m=None) -> Hits:
        """Nearest intersection of each ray; see :meth:`EmbreeCaster.first_hit`."""
        o, d, tmax = check_rays(origins, directions, max_distance_m)
        n = len(o)
        best_t = np.full(n, np.inf)
        best_id = np.full(n, NO_HIT, dtype=np.int32)
        if self.mesh.n_triangles:
            for start in range(0, n, self._chunk):
                sl = slice(start, start + self._chunk)
                t, idx = self._cast_block(o[sl], d[sl], tmax[sl])
                best_t[sl], best_id[sl] = t, idx
        return assemble_hits(best_t, best_id, self._face_normals, self.mesh.material)

    def _cast_block(self, o, d, tmax):
        # Moller & Trumbore (1997), "Fast, minimum storage ray-triangle intersection".
        p = np.cross(d[:, None, :], self._e2[None, :, :])
        det = np.einsum("tk,rtk->rt", self._e1, p)
        ok = np.abs(det) > _PARALLEL_EPS
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o[:, None, :] - self._v0[None, :, :]
        u = np.einsum("rtk,rtk->rt", s, p) * inv
        q = np.cross(s, self._e1[None, :, :])
        v = np.einsum("rk,rtk->rt", d, q) * inv
        t = np.einsum("tk,rtk->rt", self._e2, q) * inv
        valid = (
            ok
            & (u >= -_BARY_EPS)
            & (v >= -_BARY_EPS)
            & (u + v <= 1 + _BARY_EPS)
            & (t > 0)
            & (t <= tmax[:, None])
        )
        t = np.where(valid, t, np.inf)
        idx = np.argmin(t, axis=1).astype(np.int32)
        best = t[np.arange(len(o)), idx]
        idx[~np.isfinite(best)] = NO_HIT
        return best, idx
