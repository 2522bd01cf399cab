"""A slow, pure-numpy reference caster with the same interface as :class:`EmbreeCaster`.

It exists to check the Embree engine: tests run both on the same random scenes and compare.
Cost is ``O(rays x triangles)``; use it for small scenes only.
"""

from __future__ import annotations

import numpy as np

from .crossings import SELF_HIT_OFFSET_M, Crossings, check_segments, pair_hit_parts
from .hits import NO_HIT, Hits, assemble_hits
from .mesh import TriangleMesh
from .rays import check_rays

#: Barycentric tolerance of the edge test. Inclusive (>= -eps) so that a ray through an edge
#: shared by two triangles hits one of them, like Embree's watertight test.
_BARY_EPS = 1e-12

#: Determinant below which a ray is treated as parallel to a triangle's plane.
_PARALLEL_EPS = 1e-15


#: Hits on one solid closer than this along a ray are one crossing of a shared edge.
_DUPLICATE_T = 1e-9


def _drop_edge_duplicates(ray, t, tri, solid):
    """A ray through an edge shared by two triangles of one solid hits both (the inclusive test):
    keep one hit per (ray, solid, distance), as Embree's watertight test does (open sheets,
    ``solid == -1``, count as one surface: Embree steps past hits closer than that too)."""
    order = np.lexsort((t, solid[tri], ray))
    ray, t, tri = ray[order], t[order], tri[order]
    dup = np.zeros(len(ray), dtype=bool)
    dup[1:] = (
        (ray[1:] == ray[:-1]) & (solid[tri][1:] == solid[tri][:-1]) & (np.diff(t) < _DUPLICATE_T)
    )
    return ray[~dup], tri[~dup]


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

    #: The local frame of :meth:`intersect_local` is the world frame (no float32 shift needed).
    local_origin_m = np.zeros(3)

    def intersect_local(self, origins32, directions32, tfar32=None, barycentric=False):
        """First hits in float32 like :meth:`EmbreeCaster.intersect_local` (computed in float64)."""
        o = np.asarray(origins32, dtype=np.float64)
        d = np.asarray(directions32, dtype=np.float64)
        tmax = None if tfar32 is None else np.asarray(tfar32, dtype=np.float64)
        hits = self.first_hit(o, d, tmax)
        out = (hits.distance_m.astype(np.float32), hits.triangle)
        if not barycentric:
            return out
        u = np.zeros(len(o), np.float32)
        v = np.zeros(len(o), np.float32)
        hit = hits.hit
        if hit.any():
            tri = hits.triangle[hit]
            p = o[hit] + hits.distance_m[hit, None] * d[hit]
            u[hit], v[hit] = self._barycentric(p, tri)
        return out + (u, v)

    def _barycentric(self, points, tri):
        """Barycentric ``(u, v)`` of ``points`` on triangles ``tri`` (least squares in 3-D)."""
        e1, e2, r = self._e1[tri], self._e2[tri], points - self._v0[tri]
        d11 = np.einsum("ij,ij->i", e1, e1)
        d12 = np.einsum("ij,ij->i", e1, e2)
        d22 = np.einsum("ij,ij->i", e2, e2)
        r1 = np.einsum("ij,ij->i", r, e1)
        r2 = np.einsum("ij,ij->i", r, e2)
        det = d11 * d22 - d12 * d12
        det = np.where(det != 0, det, 1.0)
        return (d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det

    def occluded(self, origins, ends) -> np.ndarray:
        """(n,) bool; see :meth:`EmbreeCaster.occluded`."""
        o, d, length = check_segments(origins, ends)
        out = np.zeros(len(o), dtype=bool)
        for start in range(0, len(o), self._chunk):
            sl = slice(start, start + self._chunk)
            t, _ = self._all_hits(o[sl], d[sl])
            inside = (t > SELF_HIT_OFFSET_M) & (t < length[sl, None] - SELF_HIT_OFFSET_M)
            out[sl] = inside.any(axis=1)
        return out

    def crossings(self, origins, ends, stop_materials=(), max_hits=None) -> Crossings:
        """All intersections in one pass per block of segments; see
        :meth:`EmbreeCaster.crossings`."""
        o, d, length = check_segments(origins, ends)
        n = len(o)
        stop = np.isin(self.mesh.material, np.asarray(list(stop_materials), dtype=np.int16))
        blocked = np.zeros(n, dtype=bool)
        blocked_tri = np.full(n, -1, dtype=np.int64)
        truncated = np.zeros(n, dtype=bool)
        segs, ts, tris = [], [], []
        for start in range(0, n, self._chunk):
            sl = slice(start, start + self._chunk)
            t, _ = self._all_hits(o[sl], d[sl])
            t = np.where((t > 0) & (t < length[sl, None]), t, np.inf)
            if self.mesh.n_triangles:
                entering = np.einsum("tk,rk->rt", self._face_normals, d[sl]) < 0
                entering |= (self.mesh.solid < 0)[None, :]  # an opaque sheet stops either way
                stop_all = np.where(entering & stop[None, :], t, np.inf)
                stop_t = stop_all.min(axis=1)
                blocked[sl] = np.isfinite(stop_t)
                blocked_tri[sl] = np.where(blocked[sl], np.argmin(stop_all, axis=1), -1)
                t = np.where(t < stop_t[:, None], t, np.inf)
            r, tri = np.nonzero(np.isfinite(t))
            r, tri = _drop_edge_duplicates(r, t[r, tri], tri, self.mesh.solid)
            by_t = np.lexsort((t[r, tri], r))  # pair_hits wants each segment's hits in t order
            r, tri = r[by_t], tri[by_t]
            if max_hits is not None:
                rank = np.arange(len(r)) - np.searchsorted(r, r)  # position along its segment
                over = rank >= max_hits
                truncated[np.unique(r[over]) + start] = True
                r, tri = r[~over], tri[~over]
            segs.append(r + start)
            ts.append(t[r, tri])
            tris.append(tri)
        return pair_hit_parts(n, segs, ts, tris, d, length, self.mesh, self._face_normals,
                              blocked, truncated, blocked_tri)  # fmt: skip

    def _all_hits(self, o, d):
        """(rays, triangles) distances of every forward intersection (inf elsewhere)."""
        if not self.mesh.n_triangles:
            return np.full((len(o), 0), np.inf), None
        t, valid = self._mt(o, d)
        return np.where(valid, t, np.inf), valid

    def _mt(self, o, d):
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
        valid = ok & (u >= -_BARY_EPS) & (v >= -_BARY_EPS) & (u + v <= 1 + _BARY_EPS) & (t > 0)
        return t, valid

    def _cast_block(self, o, d, tmax):
        t, valid = self._mt(o, d)
        t = np.where(valid & (t <= tmax[:, None]), t, np.inf)
        idx = np.argmin(t, axis=1).astype(np.int32)
        best = t[np.arange(len(o)), idx]
        idx[~np.isfinite(best)] = NO_HIT
        return best, idx
