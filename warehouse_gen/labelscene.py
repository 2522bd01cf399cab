"""From a stored warehouse scene to what the labellers consume (:class:`labels.geometry.LabelScene`)."""

from __future__ import annotations

import numpy as np

from labels.geometry import LabelScene, room_planes

from .meshing import scene_to_mesh
from .scene import KINDS, MATERIAL_NAMES, Scene


def _shell_materials(scene: Scene) -> tuple[str, ...]:
    """Materials of the faces x0, x1, y0, y1, floor, ceiling (from the shell boxes)."""
    sx, sy, sz = scene.room_size_m
    out = []
    centre = scene.boxes.mean(axis=1)
    for axis, lo_side, hi_side in ((0, 0.0, sx), (1, 0.0, sy), (2, 0.0, sz)):
        for side in (lo_side, hi_side):
            kinds = (
                [KINDS["wall"]]
                if axis < 2
                else [KINDS["floor"] if side == 0.0 else KINDS["ceiling"]]
            )
            sel = np.isin(scene.kind, kinds) & (
                (centre[:, axis] < 0) if side == 0.0 else (centre[:, axis] > side)
            )
            mats = scene.material[sel]
            out.append(MATERIAL_NAMES[int(mats[0])] if len(mats) else "concrete")
    return tuple(out)


def label_scene(scene: Scene, backend: str = "embree") -> LabelScene:
    """The scene's boxes as closed triangle solids with material names, and the room interior
    as the image-method box (its six faces are the floor, ceiling and walls)."""
    bounds = ((0.0, 0.0, 0.0), tuple(scene.room_size_m))
    return LabelScene(
        mesh=scene_to_mesh(scene),
        materials=dict(MATERIAL_NAMES),
        bounds_m=bounds,
        planes=room_planes(bounds, _shell_materials(scene)),
        backend=backend,
    )
