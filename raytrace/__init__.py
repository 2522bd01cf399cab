"""Ray casting on triangle meshes: Embree engine, numpy reference, and the project's grid.

This package knows triangles and rays only: nothing about warehouses or physics.
"""

from .embree import EmbreeCaster
from .grid import GridSpec
from .hits import NO_HIT, Hits
from .mesh import MeshError, TriangleMesh
from .rays import RayError
from .reference import NumpyCaster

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
    "CASTERS",
    "NO_HIT",
    "EmbreeCaster",
    "GridSpec",
    "Hits",
    "MeshError",
    "NumpyCaster",
    "RayError",
    "TriangleMesh",
    "make_caster",
]
