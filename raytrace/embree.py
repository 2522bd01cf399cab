"""Embree-backed ray casting (Intel Embree 4 through the ``embreex`` binding, trimesh's backend)."""

from __future__ import annotations

import numpy as np

from .crossings import (
    MAX_HITS_PER_SEGMENT,
    SELF_HIT_OFFSET_M,
    Crossings,
    check_segments,
    pair_hit_parts,
)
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

    def occluded(self, origins, ends) -> np.ndarray:
        """(n,) bool: whether anything lies strictly between each origin and end point.

        Surfaces within :data:`~raytrace.crossings.SELF_HIT_OFFSET_M` of either end are ignored,
        so segments may start or end on a surface.
        """
        o, d, length = check_segments(origins, ends)
        out = np.zeros(len(o), dtype=bool)
        todo = length > 2 * SELF_HIT_OFFSET_M
        if not self.mesh.n_triangles or not todo.any():
            return out
        start = o[todo] + SELF_HIT_OFFSET_M * d[todo]
        o32, d32, t32 = self.prepare(start, d[todo], length[todo] - 2 * SELF_HIT_OFFSET_M)
        res = self._scene.run(o32, d32, dists=t32, query="OCCLUDED")
        out[todo] = np.asarray(res) != -1
        return out

    def crossings(self, origins, ends, stop_materials=(), max_hits=None) -> Crossings:
        """Every entry into and exit from a closed solid, and every sheet crossing, along each
        segment.

        Casts repeatedly, stepping :data:`~raytrace.crossings.SELF_HIT_OFFSET_M` past each hit.

        Parameters
        ----------
        origins, ends : (n, 3) float, metres
        stop_materials : iterable of int
            Stop following a segment at its first entry into one of these materials (an opaque
            material: nothing behind it matters), or its first hit on an open surface of one;
            the segment is marked ``blocked``.
        max_hits : int, optional
            Stop following a segment after this many surface hits; it is marked ``truncated``
            (for callers that discard such paths anyway).
        """
        o, d, length = check_segments(origins, ends)
        n = len(o)
        stop = np.isin(self.mesh.material, np.asarray(list(stop_materials), dtype=np.int16))
        limit = (
            MAX_HITS_PER_SEGMENT if max_hits is None else min(int(max_hits), MAX_HITS_PER_SEGMENT)
        )
        blocked = np.zeros(n, dtype=bool)
        blocked_tri = np.full(n, -1, dtype=np.int64)
        truncated = np.zeros(n, dtype=bool)
        segs, ts, tris = [], [], []
        # Work in the shifted float32 frame Embree uses; t accumulates in float64.
        o32 = (o - self._offset).astype(_EMBREE_DTYPE)
        d32 = d.astype(_EMBREE_DTYPE)
        t = np.zeros(n)
        active = np.flatnonzero(length > 0) if self.mesh.n_triangles else np.zeros(0, np.int64)
        for i in range(limit + 1):
            if not len(active):
                break
            if i == limit:
                truncated[active] = True
                break
            start = o32[active] + (t[active, None] * d32[active]).astype(_EMBREE_DTYPE)
            far = np.minimum(length[active] - t[active], _EMBREE_TFAR_MAX).astype(_EMBREE_DTYPE)
            res = self.raw_first_hit(start, d32[active], far)
            tri = res["primID"]
            hit = tri != -1
            active, tri = active[hit], tri[hit].astype(np.int64)
            t_hit = t[active] + res["tfar"][hit].astype(np.float64)
            # An opaque solid stops the segment where it enters; an opaque sheet from either side.
            entering_stop = stop[tri] & (
                (np.einsum("ij,ij->i", self._face_normals[tri], d[active]) < 0)
                | (self.mesh.solid[tri] < 0)
            )
            blocked[active[entering_stop]] = True
            blocked_tri[active[entering_stop]] = tri[entering_stop]
            keep = ~entering_stop
            active = active[keep]
            segs.append(active)
            ts.append(t_hit[keep])
            tris.append(tri[keep])
            t[active] = t_hit[keep] + SELF_HIT_OFFSET_M
            active = active[t[active] < length[active]]
        return pair_hit_parts(n, segs, ts, tris, d, length, self.mesh, self._face_normals,
                              blocked, truncated, blocked_tri)  # fmt: skip

    @property
    def local_origin_m(self) -> np.ndarray:
        """(3,) float64, metres: world position of the origin of :meth:`intersect_local`'s frame."""
        return self._offset

    def intersect_local(self, origins32, directions32, tfar32=None, barycentric=False):
        """First hits of rays already in the caster's local float32 frame, for hot loops.

        No checks and no conversions: the caller keeps its rays in the local frame (world
        coordinates minus :attr:`local_origin_m`) as C-contiguous float32 arrays, with unit
        directions, across many casts (a shoot-and-bounce loop).

        Parameters
        ----------
        origins32, directions32 : (n, 3) float32, metres in the local frame / unit vectors
        tfar32 : (n,) float32, metres, optional
            Farthest accepted hit distance (default: unbounded).
        barycentric : bool
            Also return the hit's barycentric coordinates.

        Returns
        -------
        distance_m : (n,) float32
            Distance to the first hit; undefined where ``triangle`` is -1.
        triangle : (n,) int32
            Hit triangle, -1 (:data:`~raytrace.hits.NO_HIT`) for a miss.
        u, v : (n,) float32, only with ``barycentric``
            The hit point is ``(1 - u - v) p0 + u p1 + v p2`` of the triangle's corners.
        """
        n = len(origins32)
        if not self.mesh.n_triangles or not n:
            out = (np.full(n, np.inf, np.float32), np.full(n, -1, np.int32))
            return out + (np.zeros(n, np.float32),) * 2 if barycentric else out
        if tfar32 is None:
            res = self._scene.run(origins32, directions32, output=1)
        else:
            res = self._scene.run(origins32, directions32, dists=tfar32, output=1)
        if barycentric:
            return res["tfar"], res["primID"], res["u"], res["v"]
        return res["tfar"], res["primID"]

    def prepare(self, origins, directions, max_distance_m):
        """Convert checked float64 rays to the float32, shifted arrays Embree consumes."""
        o32 = (origins - self._offset).astype(_EMBREE_DTYPE)
        d32 = directions.astype(_EMBREE_DTYPE)
        t32 = np.minimum(max_distance_m, _EMBREE_TFAR_MAX).astype(_EMBREE_DTYPE)
        return o32, d32, t32

    def raw_first_hit(self, origins32, directions32, tfar32) -> dict:
        """The bare Embree cast (no checks, no conversion); used by benchmarks as the baseline."""
        return self._scene.run(origins32, directions32, dists=tfar32, output=1)
