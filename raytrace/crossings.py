"""Every crossing of finite segments through closed solids and open sheets.

Casters collect the raw hits along each segment (ordered or not); :func:`pair_hits` turns them
into intervals per solid, so the length travelled inside each material is known. A hit on an
open surface (``solid == -1``: a scanned wall or floor that is one sheet of triangles) is a
*sheet crossing*: an interval of zero length whose thickness the caller supplies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Step past a hit before casting again. Embree intersects in float32: at warehouse scale
#: (|x| <= ~100 m) coordinates are resolved to ~8e-6 m, so 1e-4 m is >10 ulp clear of the
#: surface just hit, and far below any real wall, beam or box thickness (millimetres and up).
#: Geometry with *different* solids closer than this (coincident faces) is outside the contract;
#: whgen's scene generator keeps a gap of at least 1 mm.
SELF_HIT_OFFSET_M = 1e-4

#: Cosine above which an exit face is taken as parallel to the entry face (a slab).
PARALLEL_COS = 0.999

#: Upper bound on hits collected per segment (a guard, not a tuning knob).
MAX_HITS_PER_SEGMENT = 512


@dataclass(frozen=True, eq=False)
class Crossings:
    """Intervals of ``n`` segments inside closed solids, and sheet crossings.

    Attributes (``k`` intervals, sorted by segment then entry distance)
    ----------
    segment : (k,) int64
        Which segment each interval belongs to.
    t_in_m, t_out_m : (k,) float64, metres
        Entry and exit distance from the segment's origin (``t_in = 0`` if it starts inside,
        ``t_out = length`` if it ends inside).
    material : (k,) int16
        Material id of the solid (taken from its entry face, else its exit face).
    solid : (k,) int32
    cos_in : (k,) float64
        ``|cos|`` of the angle between the segment and the entry face normal (1 = normal
        incidence); 1 where the segment starts inside.
    parallel : (k,) bool
        True where the exit face is parallel to the entry face (a slab crossing).
    normal_in : (k, 3) float64
        Unit normal of the entry face (0 where the segment starts inside).
    triangle_in : (k,) int64
        Triangle of the entry hit (-1 where the segment starts inside).
    sheet : (k,) bool
        True for a crossing of an open surface (``t_in == t_out``; ``parallel`` is True).
    blocked : (n,) bool
        Per segment: the search stopped at an entry into one of ``stop_materials``; intervals
        after that point are not reported.
    blocked_triangle : (n,) int64
        The triangle where a blocked segment stopped (-1 where not blocked).
    truncated : (n,) bool
        Per segment: the search stopped after ``max_hits`` surface hits.
    n_segments : int
    """

    segment: np.ndarray
    t_in_m: np.ndarray
    t_out_m: np.ndarray
    material: np.ndarray
    solid: np.ndarray
    cos_in: np.ndarray
    parallel: np.ndarray
    normal_in: np.ndarray
    triangle_in: np.ndarray
    sheet: np.ndarray
    blocked: np.ndarray
    truncated: np.ndarray
    n_segments: int
    blocked_triangle: np.ndarray | None = None

    def __post_init__(self):
        if self.blocked_triangle is None:
            object.__setattr__(self, "blocked_triangle", np.full(self.n_segments, -1, np.int64))

    @property
    def length_m(self) -> np.ndarray:
        """(k,) float64: chord length inside the solid."""
        return self.t_out_m - self.t_in_m

    def count(self) -> np.ndarray:
        """(n,) int: intervals per segment."""
        return np.bincount(self.segment, minlength=self.n_segments)

    def clear(self) -> np.ndarray:
        """(n,) bool: segments crossing no solid (and not blocked or truncated)."""
        return (self.count() == 0) & ~self.blocked & ~self.truncated


def check_segments(origins, ends):
    """Validate ``(n, 3)`` start and end points; return origins, unit directions, lengths."""
    from .rays import RayError

    o = np.asarray(origins, dtype=np.float64)
    e = np.asarray(ends, dtype=np.float64)
    if o.ndim != 2 or o.shape[1] != 3 or e.shape != o.shape:
        raise RayError(f"origins and ends must both have shape (n, 3), got {o.shape} and {e.shape}")
    if not (np.isfinite(o).all() and np.isfinite(e).all()):
        raise RayError("segment end points must be finite")
    v = e - o
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    safe = np.where(length > 0, length, 1.0)
    d = v / safe[:, None]
    d[length == 0] = (0.0, 0.0, 1.0)
    return o, d, length


def pair_hits(
    n, seg, t, tri, directions, lengths, face_normals, face_material, face_solid, blocked,
    truncated=None, blocked_triangle=None,
):  # fmt: skip
    """Pair raw hits into per-solid intervals; hits on open surfaces become sheet crossings.

    Parameters
    ----------
    n : int
        Number of segments.
    seg, t, tri : (h,) arrays
        Segment index, distance and triangle of every hit; the hits of each segment in
        increasing ``t`` (segments may interleave).
    directions : (n, 3) unit directions; lengths : (n,) segment lengths.
    face_normals, face_material, face_solid : per-triangle arrays of the mesh.
    blocked, truncated : (n,) bool
    blocked_triangle : (n,) int, optional: where each blocked segment stopped (-1 elsewhere)
    """
    truncated = np.zeros(n, dtype=bool) if truncated is None else np.asarray(truncated, dtype=bool)
    seg = np.asarray(seg, dtype=np.int64)
    tri = np.asarray(tri, dtype=np.int64)
    t = np.asarray(t, dtype=np.float64)
    solid = face_solid[tri] if len(tri) else np.zeros(0, np.int32)
    keep = solid >= 0  # open surfaces have no interior: each hit is a sheet crossing
    sheet_seg, sheet_t, sheet_tri = seg[~keep], t[~keep], tri[~keep]
    seg, t, tri, solid = seg[keep], t[keep], tri[keep], solid[keep]
    normal = face_normals[tri]
    entering = np.einsum("ij,ij->i", normal, directions[seg]) < 0
    # Hits of one segment arrive in increasing t (the casters' contract); a stable sort on one
    # combined (segment, solid) key keeps that order and is much cheaper than a 3-key lexsort.
    key = seg * (int(solid.max(initial=0)) + 1) + solid
    order = np.argsort(key, kind="stable")
    seg, t, tri, solid, entering, normal = (
        a[order] for a in (seg, t, tri, solid, entering, normal)
    )
    group_start = np.ones(len(seg), dtype=bool)
    group_start[1:] = (seg[1:] != seg[:-1]) | (solid[1:] != solid[:-1])
    group_id = np.cumsum(group_start) - 1
    starts = np.flatnonzero(group_start)
    pos = np.arange(len(seg)) - starts[group_id]  # position within its (segment, solid) group
    # A group whose first hit is an exit started inside: shift parity by one.
    lead_exit = ~entering[starts]
    pos = pos + lead_exit[group_id]
    is_in = pos % 2 == 0
    slot = pos // 2
    new = group_start.copy()
    new[1:] |= slot[1:] != slot[:-1]
    interval = np.cumsum(new) - 1  # one id per (segment, solid, slot)
    k = int(interval[-1]) + 1 if len(interval) else 0
    first = np.flatnonzero(new)
    seg_of = seg[first]
    t_in = np.zeros(k)
    t_out = np.asarray(lengths, dtype=np.float64)[seg_of]
    cos_in = np.ones(k)
    n_in = np.zeros((k, 3))
    n_out = np.zeros((k, 3))
    has_in = np.zeros(k, dtype=bool)
    has_out = np.zeros(k, dtype=bool)
    mat = face_material[tri[first]].astype(np.int16)
    tri_in = np.full(k, -1, dtype=np.int64)
    i_in, i_out = interval[is_in], interval[~is_in]
    t_in[i_in] = t[is_in]
    n_in[i_in] = normal[is_in]
    tri_in[i_in] = tri[is_in]
    has_in[i_in] = True
    cos_in[i_in] = np.abs(np.einsum("ij,ij->i", normal[is_in], directions[seg[is_in]]))
    t_out[i_out] = t[~is_in]
    n_out[i_out] = normal[~is_in]
    has_out[i_out] = True
    parallel = has_in & has_out & (np.einsum("ij,ij->i", n_in, n_out) < -PARALLEL_COS)
    # Sheet crossings: zero-length intervals at each open-surface hit.
    s_normal = face_normals[sheet_tri]
    seg_of = np.concatenate([seg_of, sheet_seg])
    t_in = np.concatenate([t_in, sheet_t])
    t_out = np.concatenate([np.maximum(t_out, t_in[:k]), sheet_t])
    mat = np.concatenate([mat, face_material[sheet_tri].astype(np.int16)])
    solid_of = np.concatenate([solid[first], np.full(len(sheet_tri), -1)])
    cos_in = np.concatenate(
        [cos_in, np.abs(np.einsum("ij,ij->i", s_normal, directions[sheet_seg]))]
    )
    parallel = np.concatenate([parallel, np.ones(len(sheet_tri), dtype=bool)])
    n_in = np.concatenate([n_in, s_normal])
    tri_in = np.concatenate([tri_in, sheet_tri])
    sheet = np.concatenate([np.zeros(k, dtype=bool), np.ones(len(sheet_tri), dtype=bool)])
    o = np.lexsort((t_in, seg_of))
    return Crossings(
        segment=seg_of[o].astype(np.int64),
        t_in_m=t_in[o],
        t_out_m=t_out[o],
        material=mat[o],
        solid=solid_of[o].astype(np.int32),
        cos_in=cos_in[o],
        parallel=parallel[o],
        normal_in=n_in[o],
        triangle_in=tri_in[o],
        sheet=sheet[o],
        blocked=np.asarray(blocked, dtype=bool),
        truncated=truncated,
        n_segments=int(n),
        blocked_triangle=None
        if blocked_triangle is None
        else np.asarray(blocked_triangle, dtype=np.int64),
    )


def reflect(directions, normals) -> np.ndarray:
    """Specular reflection ``d - 2 (d . n) n`` of ``(n, 3)`` unit directions off unit normals."""
    d = np.asarray(directions, dtype=np.float64)
    nrm = np.asarray(normals, dtype=np.float64)
    return d - 2.0 * np.einsum("ij,ij->i", d, nrm)[:, None] * nrm


def pair_hit_parts(n, segs, ts, tris, directions, lengths, mesh, face_normals, blocked,
                   truncated=None, blocked_triangle=None):  # fmt: skip
    """:func:`pair_hits` of hits a caster gathered in parts (lists of arrays, one per cast or
    block of segments: ``segs`` int, ``ts`` float64 metres, ``tris`` int), on ``mesh``'s
    materials and solids."""

    def cat(parts, dtype):
        return np.concatenate(parts) if parts else np.zeros(0, dtype)

    return pair_hits(
        n, cat(segs, np.int64), cat(ts, np.float64), cat(tris, np.int64), directions, lengths,
        face_normals, mesh.material, mesh.solid, blocked, truncated, blocked_triangle,
    )  # fmt: skip
