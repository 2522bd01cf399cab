"""Ray casting on triangle meshes: Embree engine, numpy reference, and the project's grid.

This package knows triangles and rays only: nothing about warehouses or physics.
"""

from .box_tops import boxes_height_below
from .crossings import PARALLEL_COS, SELF_HIT_OFFSET_M, Crossings
from .edges import Wedges, wedges
from .embree import EmbreeCaster
from .grid import GridSpec
from .heightmap import (
    BOUNDS_TOL_M,
    VERTICAL_NZ,
    down_rays,
    edge_height_map,
    height_below,
    mesh_height_below,
    plan_cells,
    sample_segments,
    vertical_triangles,
)
from .hits import NO_HIT, Hits
from .mesh import MeshError, TriangleMesh
from .rays import RayError, check_rays
from .reference import NumpyCaster
from .solids import BoxSolids

CASTERS = {"embree": EmbreeCaster, "numpy": NumpyCaster}


def make_caster(mesh: TriangleMesh, backend: str = "embree"):
    """Build a caster for ``mesh`` by backend name (``"embree"`` or ``"numpy"``)."""
    try:
        cls = CASTERS[backend]
    except KeyError:
        raise ValueError(
            f"unknown ray backend {backend!r}; choose one of {sorted(CASTERS)}"
        ) from None
    return cls(mesh)


__all__ = [
    "BOUNDS_TOL_M",
    "CASTERS",
    "NO_HIT",
    "PARALLEL_COS",
    "SELF_HIT_OFFSET_M",
    "BoxSolids",
    "Crossings",
    "EmbreeCaster",
    "GridSpec",
    "Hits",
    "MeshError",
    "NumpyCaster",
    "RayError",
    "TriangleMesh",
    "VERTICAL_NZ",
    "Wedges",
    "boxes_height_below",
    "check_rays",
    "down_rays",
    "edge_height_map",
    "height_below",
    "make_caster",
    "mesh_height_below",
    "plan_cells",
    "sample_segments",
    "vertical_triangles",
    "wedges",
]
