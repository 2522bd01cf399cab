"""The scene description: a list of axis-aligned boxes, each with a kind and a material.

This is all whgen stores about geometry: cheap to store and exact to rebuild. Ids are stable
parts of the file format (written into every shard as an attribute table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: What a box is. The integer ids are part of the storage format; never renumber.
KINDS: dict[str, int] = {
    "floor": 0,
    "wall": 1,
    "ceiling": 2,
    "rack_upright": 3,
    "rack_beam": 4,
    "goods": 5,
    "person": 6,
    "agv": 7,
    "forklift": 8,
    "scanned": 9,  # a triangle of an imported mesh that is not floor, wall or ceiling
}

#: Materials, named after ITU-R P.2040-3 Table 3 where listed there (cardboard is not).
#: The integer ids are part of the storage format; never renumber.
MATERIALS: dict[str, int] = {
    "concrete": 0,
    "metal": 1,
    "cardboard": 2,
    "wood": 3,
    "plasterboard": 4,
    "glass": 5,
    "brick": 6,
    "chipboard": 7,
    "plywood": 8,
    "human_body": 9,
    "ceiling_board": 10,
    "marble": 11,
}

#: Gap left between boxes that touch in reality (goods on beams or on the floor, beams against
#: uprights, uprights and vehicles on the floor). Ray casters step 1e-4 m past each hit, so
#: coincident faces of different solids would make entry/exit pairing ambiguous; 1 mm is
#: invisible at any map resolution whgen uses.
CONTACT_GAP_M = 1e-3

KIND_NAMES = {v: k for k, v in KINDS.items()}
MATERIAL_NAMES = {v: k for k, v in MATERIALS.items()}


@dataclass(frozen=True, eq=False)
class SurfaceMesh:
    """Triangles stored as they are (an imported scan or CAD model), not as boxes.

    Attributes
    ----------
    vertices : (nv, 3) float32, metres
    faces : (nt, 3) int32
    material : (nt,) uint8
        Ids from :data:`MATERIALS`.
    kind : (nt,) uint8
        Ids from :data:`KINDS` (``floor``, ``wall``, ``ceiling`` or ``scanned``).
    solid : (nt,) int32
        Id of the closed component a triangle bounds, ``-1`` for open sheets.
    sheet_thickness_m : (nt,) float32, metres
        Slab thickness radio waves see where a sheet is crossed (unused for closed solids).
    """

    vertices: np.ndarray
    faces: np.ndarray
    material: np.ndarray
    kind: np.ndarray
    solid: np.ndarray
    sheet_thickness_m: np.ndarray

    def __post_init__(self):
        v = np.ascontiguousarray(self.vertices, dtype=np.float32)
        f = np.ascontiguousarray(self.faces, dtype=np.int32)
        nt = len(f)
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise ValueError(f"surface vertices {v.shape} / faces {f.shape} must be (n, 3)")
        if not np.isfinite(v).all():
            raise ValueError("surface vertices contain NaN or infinite coordinates")
        if nt and (f.min() < 0 or f.max() >= len(v)):
            raise ValueError(f"surface faces index vertices outside [0, {len(v)})")
        for name, dtype in (
            ("material", np.uint8), ("kind", np.uint8), ("solid", np.int32),
            ("sheet_thickness_m", np.float32),
        ):  # fmt: skip
            a = np.ascontiguousarray(getattr(self, name), dtype=dtype)
            if a.shape != (nt,):
                raise ValueError(f"surface {name} must have shape ({nt},), got {a.shape}")
            object.__setattr__(self, name, a)
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", f)

    @property
    def n_triangles(self) -> int:
        return len(self.faces)


@dataclass(frozen=True, eq=False)
class Scene:
    """One warehouse state at one instant.

    Attributes
    ----------
    boxes : (M, 2, 3) float32, metres
        ``boxes[i, 0]`` is the min corner (x, y, z), ``boxes[i, 1]`` the max corner.
    kind : (M,) uint8
        Ids from :data:`KINDS`.
    material : (M,) uint8
        Ids from :data:`MATERIALS`.
    room_size_m : (3,) float
        Interior size ``(x, y, z)``; the interior is ``[0, sx] x [0, sy] x [0, sz]``.
        Floor, walls and ceiling are boxes *outside* the interior, or part of ``surface``.
    surface : SurfaceMesh, optional
        Triangles of an imported building (``whgen import``), besides the boxes.
    """

    boxes: np.ndarray
    kind: np.ndarray
    material: np.ndarray
    room_size_m: tuple[float, float, float]
    surface: SurfaceMesh | None = None

    def __post_init__(self):
        b = np.ascontiguousarray(self.boxes, dtype=np.float32).reshape(-1, 2, 3)
        k = np.ascontiguousarray(self.kind, dtype=np.uint8)
        m = np.ascontiguousarray(self.material, dtype=np.uint8)
        if k.shape != (len(b),) or m.shape != (len(b),):
            raise ValueError(
                f"kind {k.shape} and material {m.shape} must both have shape ({len(b)},)"
            )
        if not np.isfinite(b).all():
            raise ValueError("scene boxes contain NaN or infinite coordinates")
        if (b[:, 1] < b[:, 0]).any():
            raise ValueError("scene boxes must have max corner >= min corner")
        object.__setattr__(self, "boxes", b)
        object.__setattr__(self, "kind", k)
        object.__setattr__(self, "material", m)
        object.__setattr__(self, "room_size_m", tuple(float(s) for s in self.room_size_m))

    def __len__(self) -> int:
        return len(self.boxes)

    def select(self, mask) -> Scene:
        """The sub-scene of the boxes where ``mask`` is true."""
        mask = np.asarray(mask)
        return Scene(
            self.boxes[mask], self.kind[mask], self.material[mask], self.room_size_m, self.surface
        )

    def without_kinds(self, *names: str) -> Scene:
        """The scene without boxes of the named kinds (e.g. ``"ceiling"``)."""
        drop = np.isin(self.kind, [KINDS[n] for n in names])
        return self.select(~drop)

    def of_kinds(self, *names: str) -> Scene:
        """Only the boxes of the named kinds."""
        return self.select(np.isin(self.kind, [KINDS[n] for n in names]))

    @staticmethod
    def concatenate(parts: list[Scene]) -> Scene:
        """Join scenes of the same room (the surface of the first part is kept)."""
        room = parts[0].room_size_m
        return Scene(
            np.concatenate([p.boxes for p in parts]),
            np.concatenate([p.kind for p in parts]),
            np.concatenate([p.material for p in parts]),
            room,
            parts[0].surface,
        )


def make_boxes(lo, hi) -> np.ndarray:
    """Stack min and max corners, each ``(M, 3)``, into ``(M, 2, 3)`` float32 boxes."""
    lo = np.asarray(lo, dtype=np.float64).reshape(-1, 3)
    hi = np.asarray(hi, dtype=np.float64).reshape(-1, 3)
    return np.stack([lo, hi], axis=1).astype(np.float32)
