"""``whgen import``: a user's own mesh (a scanned or modelled warehouse) as a one-scene dataset.

Named stages: :func:`load_mesh_file` (PLY, OBJ, GLB; per-face material keys) ->
:func:`orient` (``--up``, ``--scale``) -> :func:`check_mesh` (empty, non-finite, size, face
limit) -> :func:`assign_materials` -> :func:`find_solids` (closed components become solids with
outward normals, the rest open sheets) -> :func:`classify_and_place` (floor, ceiling and walls;
floor at z = 0, x-y from 0) -> :func:`import_mesh` (depth map, shard, manifest).

The result is an ordinary whgen dataset of one sample whose geometry is the mesh itself
(``geometry/surface`` in the shard), so ``whgen label``, ``verify``, ``info``, ``preview`` and
the loader treat it like any other.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from .configbase import Config, ConfigError
from .errors import MeshImportError
from .scene import KINDS, MATERIALS, Scene, SurfaceMesh

#: File types ``whgen import`` reads (by suffix).
FORMATS = {".ply": "ply", ".obj": "obj", ".glb": "glb", ".gltf": "gltf"}
#: Up axes ``--up`` accepts, and the rotation taking each to +z (rows: new x, y, z).
UP_ROTATIONS = {
    "z": ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
    "-z": ((1, 0, 0), (0, -1, 0), (0, 0, -1)),
    "y": ((1, 0, 0), (0, 0, -1), (0, 1, 0)),  # glTF's convention: +y up
    "-y": ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
    "x": ((0, 1, 0), (0, 0, 1), (1, 0, 0)),
    "-x": ((0, 1, 0), (0, 0, -1), (-1, 0, 0)),
}
#: Plausible building sizes after scaling: anything outside is taken as a units mistake.
MIN_SPAN_M, MAX_SPAN_M, MAX_HEIGHT_M = 1.0, 2000.0, 200.0
#: A level (floor or ceiling) is a set of horizontal triangles within ``plane_tolerance_m`` of
#: one height covering at least this fraction of the mesh's x-y bounding rectangle.
LEVEL_COVERAGE = 0.5
#: |n_z| above which a triangle is horizontal, below which (as |n_z|) it is vertical.
HORIZONTAL_COS = 0.99
VERTICAL_COS = 0.01
#: Closed components enclosing less than this are open sheets (double-sided quads and the like).
MIN_SOLID_VOLUME_M3 = 1e-9
#: A closed component whose bounding box holds at least this fraction of the vertices of all
#: other triangles is the building's shell, not an obstacle: its triangles are sheets, so the
#: room's interior is not "inside a solid".
SHELL_CONTAINS_FRACTION = 0.9


@dataclass(frozen=True)
class MaterialEntry(Config):
    """What one material key of the mesh becomes: a whgen material, and optionally the slab
    thickness radio waves see where its surface is a single sheet."""

    material: str = "concrete"
    thickness_m: float | None = None

    def _problems(self):
        if self.material not in MATERIALS:
            yield "material", f"unknown material {self.material!r} (known: {', '.join(MATERIALS)})"
        if self.thickness_m is not None and not 0 < self.thickness_m <= 5:
            yield "thickness_m", f"must be in (0, 5] metres, got {self.thickness_m!r}"


@dataclass(frozen=True)
class ImportConfig(Config):
    """Settings of one import (stored in the dataset as its resolved config).

    ``scale`` multiplies the file's coordinates into metres (0.001 for millimetres); ``up`` is
    the file's up axis; ``materials`` maps the file's per-face material keys (a PLY
    ``material_id`` as a string, an OBJ/GLB material or group name) to whgen materials, and
    faces without a mapping get ``default_material``. ``ceiling_m`` (height above the floor)
    fixes the ceiling; by default the highest level covering half the plan is the ceiling.
    """

    scale: float = 1.0
    up: Literal["x", "y", "z", "-x", "-y", "-z"] = "z"
    materials: dict[str, MaterialEntry] = field(default_factory=dict)
    default_material: str = "concrete"
    resolution: int = 128
    ceiling_m: float | None = None
    max_faces: int = 2_000_000
    plane_tolerance_m: float = 0.05
    seed: int = 0
    depth_dtype: Literal["float16", "float32"] = "float16"

    def _problems(self):
        import math

        if not (math.isfinite(self.scale) and self.scale > 0):
            yield "scale", f"must be a finite number > 0, got {self.scale!r}"
        if self.default_material not in MATERIALS:
            yield (
                "default_material",
                f"unknown material {self.default_material!r} (known: {', '.join(MATERIALS)})",
            )
        if not 1 <= self.resolution <= 4096:
            yield "resolution", f"must be in 1..4096, got {self.resolution!r}"
        if self.ceiling_m is not None and not self.ceiling_m > 0:
            yield "ceiling_m", f"must be > 0 (metres above the floor), got {self.ceiling_m!r}"
        if self.max_faces < 1:
            yield "max_faces", f"must be >= 1, got {self.max_faces!r}"
        if not 0 < self.plane_tolerance_m <= 1:
            yield "plane_tolerance_m", f"must be in (0, 1] metres, got {self.plane_tolerance_m!r}"
        if not 0 <= self.seed < 2**63:
            yield "seed", f"must be in [0, 2**63), got {self.seed!r}"


def read_material_map(path) -> dict[str, MaterialEntry]:
    """A ``--materials`` file (JSON or YAML): ``{"0": "concrete", "1": {"material": "wood",
    "thickness_m": 0.05}}``. Keys are the mesh's material keys; values a material name or a
    mapping with ``material`` and optional ``thickness_m``."""
    from .configbase import from_dict

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError([(str(path), f"cannot read the materials file ({err})")]) from None
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text)
        else:
            import yaml

            data = yaml.safe_load(text)
    except (ValueError, Exception) as err:  # json.JSONDecodeError, yaml.YAMLError
        raise ConfigError([(str(path), f"not valid JSON or YAML ({err})")]) from None
    if not isinstance(data, dict):
        raise ConfigError([(str(path), "must be a mapping of material key -> material")])
    out, problems = {}, []
    for key, value in data.items():
        where = f"{path}: {key}"
        if isinstance(value, str):
            value = {"material": value}
        if not isinstance(value, dict):
            problems.append((where, "must be a material name or {material, thickness_m}"))
            continue
        try:
            out[str(key)] = from_dict(MaterialEntry, value, where)
        except ConfigError as err:
            problems.extend(err.problems)
    if problems:
        raise ConfigError(problems)
    return out


@dataclass(frozen=True, eq=False)
class LoadedMesh:
    """A mesh file as arrays: ``vertices`` (nv, 3) float64 in file units, ``faces`` (nt, 3)
    int64, ``face_key`` (nt,) index into ``keys`` (the file's material keys, ``None`` for
    faces that carry none)."""

    vertices: np.ndarray
    faces: np.ndarray
    face_key: np.ndarray
    keys: tuple
    format: str


def load_mesh_file(path) -> LoadedMesh:
    """Read PLY (face property ``material_id``), OBJ (``usemtl`` groups; keep the .mtl next to
    it for their names) or GLB/glTF (one key per material or mesh)."""
    import trimesh

    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise MeshImportError(
            f"{path}: unsupported mesh format {path.suffix!r} (whgen reads {', '.join(FORMATS)})"
        )
    if not path.is_file():
        raise MeshImportError(f"{path}: no such file")
    try:
        if fmt == "ply":
            mesh = trimesh.load(path, file_type="ply", process=False, force="mesh")
            ids = _ply_face_property(mesh, "material_id")
            v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
            if ids is None:
                return LoadedMesh(v, f, np.zeros(len(f), np.int64), (None,), fmt)
            ids = np.asarray(ids).reshape(len(f), -1)[:, 0].astype(np.int64)
            uniq, inverse = np.unique(ids, return_inverse=True)
            return LoadedMesh(v, f, inverse, tuple(str(int(u)) for u in uniq), fmt)
        scene = trimesh.load(path, file_type=fmt, process=False, force="scene",
                             **({"group_material": True} if fmt == "obj" else {}))  # fmt: skip
    except MeshImportError:
        raise
    except Exception as err:  # trimesh raises many types on malformed files
        raise MeshImportError(f"{path}: cannot read as {fmt.upper()} ({err})") from None
    vs, fs, ks, keys = [], [], [], []
    offset = 0
    for node in scene.graph.nodes_geometry:
        transform, geom_name = scene.graph[node]
        geom = scene.geometry[geom_name]
        if not hasattr(geom, "faces") or len(geom.faces) == 0:
            continue  # point clouds and paths carry no surfaces
        material = getattr(getattr(geom, "visual", None), "material", None)
        key = getattr(material, "name", None) or str(geom_name)
        if key not in keys:
            keys.append(key)
        v = np.asarray(geom.vertices, float)
        v = v @ np.asarray(transform)[:3, :3].T + np.asarray(transform)[:3, 3]
        vs.append(v)
        fs.append(np.asarray(geom.faces, np.int64) + offset)
        ks.append(np.full(len(geom.faces), keys.index(key), np.int64))
        offset += len(v)
    if not fs:
        return LoadedMesh(
            np.zeros((0, 3)), np.zeros((0, 3), np.int64), np.zeros(0, np.int64), (), fmt
        )
    return LoadedMesh(np.concatenate(vs), np.concatenate(fs), np.concatenate(ks), tuple(keys), fmt)


def _ply_face_property(mesh, name):
    """A per-face property of a PLY file as trimesh read it (None if absent)."""
    data = mesh.metadata.get("_ply_raw", {}).get("face", {}).get("data")
    if data is None:
        return None
    names = data.dtype.names if hasattr(data, "dtype") else tuple(data)
    return data[name] if names and name in names else None


def orient(vertices, up: str, scale: float) -> np.ndarray:
    """(nv, 3) float64, metres: ``vertices`` rotated so that ``up`` becomes +z (a proper
    rotation, so winding is kept) and multiplied by ``scale``."""
    rot = np.asarray(UP_ROTATIONS[up], dtype=np.float64)
    return (np.asarray(vertices, dtype=np.float64) @ rot.T) * float(scale)


def check_mesh(path, vertices, faces, max_faces: int) -> None:
    """Refuse empty, non-finite, over-large or implausibly sized meshes, naming the file and
    the likely fix."""
    if len(faces) == 0:
        raise MeshImportError(f"{path}: the mesh has no triangles")
    if len(faces) > max_faces:
        raise MeshImportError(
            f"{path}: {len(faces):,} triangles, more than the limit of {max_faces:,}; "
            "decimate the mesh first or raise --max-faces"
        )
    bad = ~np.isfinite(vertices).all(axis=1)
    if bad.any():
        raise MeshImportError(f"{path}: {int(bad.sum())} vertices are NaN or infinite")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshImportError(f"{path}: faces index vertices that do not exist")
    used = vertices[np.unique(faces)]
    span = used.max(axis=0) - used.min(axis=0)
    plan = float(max(span[0], span[1]))
    hint = "; is --scale right (0.001 for millimetres, 0.01 for centimetres)?"
    if plan > MAX_SPAN_M:
        raise MeshImportError(
            f"{path}: the mesh spans {plan:,.0f} m in plan, too large for a building{hint}"
        )
    if plan < MIN_SPAN_M:
        raise MeshImportError(f"{path}: the mesh spans only {plan:.3g} m in plan{hint}")
    if span[2] > MAX_HEIGHT_M:
        raise MeshImportError(f"{path}: the mesh is {span[2]:,.0f} m tall{hint} Is --up right?")
    if span[2] <= 0:
        raise MeshImportError(f"{path}: the mesh is flat (no height); is --up right?")
    if span[2] > 2 * plan:
        raise MeshImportError(
            f"{path}: the mesh is {span[2]:.3g} m tall but only {plan:.3g} m wide; "
            "is --up right (glTF files are usually --up y)?"
        )


def assign_materials(loaded: LoadedMesh, config: ImportConfig):
    """Per face: whgen material id (uint8) and sheet thickness (float32, metres); and a report
    ``{key: (faces, material)}`` plus the mapping keys the mesh does not use."""
    from labels.materials import DEFAULT_SHEET_THICKNESS_M

    mat_of_key, thick_of_key, report = [], [], {}
    counts = np.bincount(loaded.face_key, minlength=len(loaded.keys))
    for i, key in enumerate(loaded.keys):
        entry = config.materials.get(key) if key is not None else None
        by_name = entry is None and key in MATERIALS  # a group named like a whgen material
        name = entry.material if entry else (key if by_name else config.default_material)
        thick = (
            entry.thickness_m if entry and entry.thickness_m else DEFAULT_SHEET_THICKNESS_M[name]
        )
        mat_of_key.append(MATERIALS[name])
        thick_of_key.append(thick)
        report[key if key is not None else "(none)"] = (
            int(counts[i]),
            name + ("" if entry else " (by name)" if by_name else " (default)"),
        )
    unused = sorted(set(config.materials) - {k for k in loaded.keys if k is not None})
    material = np.asarray(mat_of_key, np.uint8)[loaded.face_key]
    thickness = np.asarray(thick_of_key, np.float32)[loaded.face_key]
    return material, thickness, report, unused


def _group_counts(*keys) -> tuple[np.ndarray, np.ndarray]:
    """For rows keyed by equal-length int64 arrays: the group id of every row (groups in
    sorted key order) and each row's group size. Sorting int keys is far faster than
    ``np.unique(axis=0)``."""
    order = np.lexsort(keys[::-1])
    sk = [k[order] for k in keys]
    start = np.ones(len(order), dtype=bool)
    if len(order):
        start[1:] = np.any([k[1:] != k[:-1] for k in sk], axis=0)
    gid_sorted = np.cumsum(start) - 1
    sizes = np.bincount(gid_sorted)
    gid = np.empty(len(order), dtype=np.int64)
    gid[order] = gid_sorted
    return gid, sizes[gid]


def _edges(f):
    """(3 nt,) first and second vertex of each triangle's edges (0-1, 1-2, 2-0)."""
    e = f[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    return e[:, 0], e[:, 1]


def manifold_components(faces) -> np.ndarray:
    """(nt,) component label of each triangle, joining triangles only across edges that
    exactly two triangles share (two boxes sharing an edge or a face stay apart)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    nt = len(faces)
    p, q = _edges(faces)
    gid, size = _group_counts(np.minimum(p, q), np.maximum(p, q))
    pair = np.flatnonzero(size == 2)
    order = pair[np.argsort(gid[pair], kind="stable")]  # the two uses of each edge, adjacent
    a, b = order[0::2] // 3, order[1::2] // 3
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(nt, nt))
    return connected_components(graph, directed=False)[1]


def _components(f):
    """Components of faces ``f`` (vertex indices) and, per component, whether it is closed
    (every edge used twice within it) and consistently wound (every directed edge once)."""
    nt = len(f)
    comp = manifold_components(f)
    n_comp = int(comp.max()) + 1 if nt else 0
    p, q = _edges(f)
    owner = np.repeat(comp, 3).astype(np.int64)

    def all_faces_of_comp(size, want):
        face_ok = (size == want).reshape(nt, 3).all(axis=1)
        return np.bincount(comp, weights=~face_ok, minlength=n_comp) == 0

    closed = all_faces_of_comp(_group_counts(owner, np.minimum(p, q), np.maximum(p, q))[1], 2)
    consistent = all_faces_of_comp(_group_counts(owner, p, q)[1], 1)
    return comp, closed, consistent


def _shells(v, faces, comp, closed) -> np.ndarray:
    """(n_comp,) bool: closed components enclosing (by bounding box) the rest of the mesh."""
    n_comp = len(closed)
    lo = np.full((n_comp, 3), np.inf)
    hi = np.full((n_comp, 3), -np.inf)
    for k in range(3):
        np.minimum.at(lo, comp, v[faces[:, k]])
        np.maximum.at(hi, comp, v[faces[:, k]])
    total_plan = np.ptp(v[np.unique(faces)][:, :2], axis=0).prod() if len(faces) else 0.0
    shell = np.zeros(n_comp, dtype=bool)
    big = closed & ((hi - lo)[:, :2].prod(axis=1) >= 0.5 * total_plan)  # few candidates
    for c in np.flatnonzero(big):
        others = v[np.unique(faces[comp != c])]
        if not len(others):
            shell[c] = True
            continue
        inside = ((others >= lo[c] - 1e-6) & (others <= hi[c] + 1e-6)).all(axis=1)
        shell[c] = inside.mean() >= SHELL_CONTAINS_FRACTION
    return shell


def find_solids(vertices, faces):
    """Closed components and open sheets.

    Connectivity comes from the file's vertex indices; where that leaves a component open,
    vertices closer than 1 um are merged and it is tried again (triangle soups, formats that
    repeat vertices per face). Triangles join only across edges exactly two of them share. A
    closed component that encloses a volume is a solid: its winding is made consistent and
    outward (signed volume > 0), so that rays know entries from exits. Everything else is an
    open sheet (``solid = -1``), and so is a closed shell around the building (see
    :data:`SHELL_CONTAINS_FRACTION`).

    Returns faces (nt, 3) int64 (re-wound where needed, same vertex indices) and solid (nt,)
    int32.
    """
    import trimesh

    v = np.asarray(vertices, np.float64)
    faces = np.asarray(faces, np.int64)
    f = faces.copy()  # the indices connectivity is judged on
    comp, closed, consistent = _components(f)
    retry = ~closed[comp]
    if retry.any():
        tm = trimesh.Trimesh(v, faces[retry], process=False)
        tm.merge_vertices(digits_vertex=6)
        f[retry] = np.asarray(tm.faces, np.int64) + len(v)  # merged ids, apart from raw ids
        # merged faces share no vertex with the others: only they need new components
        c2, closed2, consistent2 = _components(f[retry])
        keep = np.unique(comp[~retry])
        relabel = np.full(len(closed), -1, np.int64)
        relabel[keep] = np.arange(len(keep))
        comp = np.where(retry, 0, relabel[comp])
        comp[retry] = c2 + len(keep)
        closed = np.concatenate([closed[keep], closed2])
        consistent = np.concatenate([consistent[keep], consistent2])
        merged_v = np.concatenate([v, np.asarray(tm.vertices)])
    else:
        merged_v = v
    n_comp = len(closed)
    out = faces.copy()
    for c in np.flatnonzero(closed & ~consistent):  # rare: fix the winding with trimesh
        sel = np.flatnonzero(comp == c)
        sub = trimesh.Trimesh(merged_v, f[sel], process=False)
        trimesh.repair.fix_winding(sub)
        flipped = ~(np.asarray(sub.faces) == f[sel]).all(axis=1)
        out[sel[flipped]] = out[sel[flipped]][:, ::-1]
    tri = v[out]
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6.0
    volume = np.bincount(comp, weights=signed, minlength=n_comp)
    shell = _shells(v, faces, comp, closed)
    solid_comp = closed & ~shell & (np.abs(volume) >= MIN_SOLID_VOLUME_M3)
    inward = solid_comp[comp] & (volume[comp] < 0)
    out[inward] = out[inward][:, ::-1]
    ids = np.cumsum(solid_comp) - 1
    solid = np.where(solid_comp[comp], ids[comp], -1).astype(np.int32)
    return out, solid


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


def classify_and_place(vertices, faces, solid, config: ImportConfig):
    """Kinds per face (floor, wall, ceiling, scanned) and the placed vertices.

    The floor is the lowest horizontal level covering half the plan (else the lowest vertex),
    preferring triangles that face up (the top of a floor slab, not its underside); it moves to
    z = 0, the plan's lower corner to x = y = 0. The ceiling is ``ceiling_m`` above the floor,
    else the highest such level at least 2 m above the floor, preferring triangles that face
    down (else none). Every
    sheet triangle at or above the ceiling level, and every solid wholly above it, is
    ``ceiling`` (kept for the labels, left out of the depth map). Sheet triangles (``solid == -1``) that are horizontal within
    ``plane_tolerance_m`` of the floor or ceiling, or vertical within it of the plan bounds,
    are ``floor``, ``ceiling`` or ``wall`` and are flattened onto that plane, so that the room's
    planes and the mesh agree; closed solids are never moved.
    """
    tol = config.plane_tolerance_m
    v = np.array(vertices, dtype=np.float64)
    used = np.unique(faces)
    lo, hi = v[used].min(axis=0), v[used].max(axis=0)
    plan_area = float((hi[0] - lo[0]) * (hi[1] - lo[1]))
    horizontal, zc, nz_signed, area = _horizontal(v, faces, tol)
    nz = np.abs(nz_signed)

    def levels(facing):
        return _levels(zc, area, horizontal & (facing * nz_signed > 0), tol, plan_area)

    floors = levels(+1) or levels(-1)
    floor_z = min(floors) if floors else float(lo[2])
    if config.ceiling_m is not None:
        ceil_z, ceiling_found = floor_z + config.ceiling_m, True
    else:
        high = [z for z in levels(-1) if z >= floor_z + 2.0] or [
            z for z in levels(+1) if z >= floor_z + 2.0
        ]
        ceil_z, ceiling_found = (max(high), True) if high else (float(hi[2]), False)
    tri_z = v[faces][:, :, 2]
    kind = np.full(len(faces), KINDS["scanned"], np.uint8)
    sheet = solid < 0
    floor = sheet & horizontal & (np.abs(zc - floor_z) < tol) & bool(floors)
    # A solid is ceiling only as a whole (a ceiling slab), not a wall reaching up to it.
    solid = np.asarray(solid)
    low = tri_z.min(axis=1)
    if (solid >= 0).any():
        solid_low = np.full(int(solid.max()) + 1, np.inf)
        np.minimum.at(solid_low, solid[solid >= 0], low[solid >= 0])
        low = np.where(solid >= 0, solid_low[np.maximum(solid, 0)], low)
    ceiling = ceiling_found & (low >= ceil_z - tol)
    kind[floor] = KINDS["floor"]
    vertical = nz < VERTICAL_COS
    for axis in (0, 1):
        for bound in (lo[axis], hi[axis]):
            near = (np.abs(v[faces][:, :, axis] - bound) < tol).all(axis=1)
            on = sheet & vertical & near & ~ceiling
            kind[on] = KINDS["wall"]
            v[np.unique(faces[on]), axis] = bound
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


@dataclass(frozen=True)
class ImportReport:
    """What an import found, for the user: counts, materials per key, levels, offset."""

    source: str
    faces: int
    dropped_degenerate: int
    solids: int
    sheet_faces: int
    kinds: dict
    materials: dict
    unused_keys: list
    placement: Placement

    def lines(self) -> list[str]:
        p = self.placement
        ceiling = (
            f"at {p.size_m[2]:.2f} m" if p.ceiling_found else "not found (highest vertex used)"
        )
        out = [
            f"{self.source}: {self.faces:,} triangles ({self.dropped_degenerate} degenerate dropped), "
            f"{self.solids} closed solids, {self.sheet_faces:,} triangles in open sheets",
            "room "
            + " x ".join(f"{s:.2f}" for s in p.size_m)
            + " m; whgen origin at "
            + "("
            + ", ".join(f"{o:.3f}" for o in p.offset_m)
            + ") m of the file (after --up/--scale)",
            f"floor {'detected' if p.floor_found else 'not found (lowest vertex used)'}, "
            f"ceiling {ceiling}",
            "triangles by kind: " + ", ".join(f"{k} {n:,}" for k, n in self.kinds.items() if n),
        ]
        for key, (n, name) in self.materials.items():
            out.append(f"  material key {key!r}: {n:,} triangles -> {name}")
        if self.unused_keys:
            out.append("  mapping keys not in the mesh: " + ", ".join(map(repr, self.unused_keys)))
        return out


def build_surface(path, config: ImportConfig, on_stage=None):
    """Every stage up to the placed :class:`Scene`; returns (scene, report, loaded format).
    ``on_stage(text)`` is told as each stage starts (progress on large meshes)."""
    say = on_stage or (lambda text: None)
    say(f"reading {path}")
    loaded = load_mesh_file(path)
    v = orient(loaded.vertices, config.up, config.scale)
    check_mesh(path, v, loaded.faces, config.max_faces)
    tri = v[loaded.faces]
    area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    keep = area2 > 1e-12
    loaded = LoadedMesh(v, loaded.faces[keep], loaded.face_key[keep], loaded.keys, loaded.format)
    if not len(loaded.faces):
        raise MeshImportError(f"{path}: every triangle is degenerate (zero area)")
    material, thickness, mat_report, unused = assign_materials(loaded, config)
    say(f"finding closed solids among {len(loaded.faces):,} triangles")
    faces, solid = find_solids(loaded.vertices, loaded.faces)
    say("finding floor, ceiling and walls")
    kind, placed, placement = classify_and_place(loaded.vertices, faces, solid, config)
    surface = SurfaceMesh(placed, faces, material, kind, solid, thickness)
    scene = Scene(np.zeros((0, 2, 3), np.float32), np.zeros(0, np.uint8), np.zeros(0, np.uint8),
                  placement.size_m, surface)  # fmt: skip
    names = {v: k for k, v in KINDS.items()}
    report = ImportReport(
        source=str(path),
        faces=int(len(faces)),
        dropped_degenerate=int((~keep).sum()),
        solids=int(solid.max(initial=-1)) + 1,
        sheet_faces=int((solid < 0).sum()),
        kinds={names[int(k)]: int((kind == k).sum()) for k in np.unique(kind)},
        materials=mat_report,
        unused_keys=unused,
        placement=placement,
    )
    return scene, report, loaded.format
