"""Per-triangle radio properties of a scene at one frequency, as flat arrays for hot loops."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labels.electromagnetics import fresnel_reflection, unpolarised_power
from labels.materials import PEC_CONDUCTIVITY, get_material

#: Samples of the half-space reflection table over ``cos(theta)`` in [0, 1] (opaque materials:
#: |R|^2 varies smoothly, a 1/1024 step in cosine changes it by less than 1e-3).
REFLECTION_TABLE_SIZE = 1025

#: Samples of the slab table over ``cos(theta)`` in [0, 1]: what a slab's coefficients need of
#: the angle alone (``sqrt(eta - sin^2)``, both interface reflection coefficients) is smooth
#: in the cosine, and linear interpolation at a 1/4096 step is within 1e-7 of exact.
SLAB_TABLE_SIZE = 4097


@dataclass(frozen=True, eq=False)
class SurfaceTable:
    """What a ray needs to know about the triangle it hit.

    Attributes (``nt`` triangles, ``nm`` material ids, ``ns`` closed solids)
    ----------
    normal : (nt, 3) float64, unit outward normals
    material : (nt,) int16
    solid : (nt,) int32, -1 for open sheets
    sheet_thickness_m : (nt,) float64, metres (slab thickness where a sheet is crossed)
    plane : (nt,) bool, triangles on the image method's planes
    eta : (nm,) complex128, relative permittivity per material id
    scattering : (nm,) float64, scattering coefficient S per material id
    opaque : (nm,) bool, materials that transmit nothing (conductivity >= PEC_CONDUCTIVITY)
    reflection_table : (nm, REFLECTION_TABLE_SIZE) float64
        Unpolarised half-space |R|^2 against ``cos(theta)`` (opaque materials).
    slab_table : (nm, SLAB_TABLE_SIZE, 3) complex128
        Against ``cos(theta)``: ``sqrt(eta - sin^2 theta)`` (the decaying branch) and the
        interface reflection coefficients ``R'_TE``, ``R'_TM`` of ITU-R P.2040-3 eqs. (31)
        (see :func:`slab_table`); the three side by side, as a ray reads them together.
    box_lo, box_hi : (ns, 3) float64, solid bounds in the caster's local frame
    is_box : (ns,) bool, solids that are their bounding box (exits without a cast)
    frequency_hz : float
    """

    normal: np.ndarray
    material: np.ndarray
    solid: np.ndarray
    sheet_thickness_m: np.ndarray
    plane: np.ndarray
    eta: np.ndarray
    scattering: np.ndarray
    opaque: np.ndarray
    reflection_table: np.ndarray
    slab_table: np.ndarray
    box_lo: np.ndarray
    box_hi: np.ndarray
    is_box: np.ndarray
    frequency_hz: float


def surface_table(scene, frequency_hz: float, scattering_override=None) -> SurfaceTable:
    """Build the :class:`SurfaceTable` of a :class:`~labels.geometry.LabelScene`.

    Parameters
    ----------
    scattering_override : float in [0, 1] or None
        One scattering coefficient for every material; None takes each material's own
        (:attr:`labels.materials.RadioMaterial.scattering_coefficient`).
    """
    mesh = scene.mesh
    nm = int(max(max(scene.materials, default=0), mesh.material.max(initial=0))) + 1
    eta = np.ones(nm, dtype=np.complex128)
    scattering = np.zeros(nm)
    opaque = np.zeros(nm, dtype=bool)
    for mid, name in scene.materials.items():
        mat = get_material(name)
        eta[mid] = mat.relative_permittivity(frequency_hz)
        scattering[mid] = (
            mat.scattering_coefficient if scattering_override is None else scattering_override
        )
        opaque[mid] = mat.conductivity(frequency_hz) >= PEC_CONDUCTIVITY
    cos = np.linspace(0.0, 1.0, REFLECTION_TABLE_SIZE)
    # unpolarised power reflection of an air / medium interface (Fresnel, P.2040-3 R')
    reflection = np.stack([unpolarised_power(*fresnel_reflection(e, cos)) for e in eta])
    boxes = scene.box_solids
    origin = scene.caster.local_origin_m
    return SurfaceTable(
        normal=mesh.face_normals(),
        material=mesh.material,
        solid=mesh.solid,
        sheet_thickness_m=np.asarray(scene.sheet_thickness_table, dtype=np.float64),
        plane=scene.plane_triangle,
        eta=eta,
        scattering=scattering,
        opaque=opaque,
        reflection_table=reflection,
        slab_table=np.stack([slab_table(e) for e in eta]),
        box_lo=boxes.lo - origin,
        box_hi=boxes.hi - origin,
        is_box=boxes.is_box,
        frequency_hz=float(frequency_hz),
    )


def slab_table(eta: complex, size: int = SLAB_TABLE_SIZE) -> np.ndarray:
    """(size, 3) complex128 over ``cos(theta)`` in [0, 1]: ``root = sqrt(eta - sin^2 theta)``
    (imaginary part <= 0: the wave decays into the slab), ``R'_TE = (cos - root) / (cos +
    root)`` and ``R'_TM = (eta cos - root) / (eta cos + root)``."""
    c = np.linspace(0.0, 1.0, size)
    root = np.sqrt(complex(eta) - (1.0 - c * c) + 0j)
    root = np.where(root.imag > 0, -root, root)
    return np.stack([root, (c - root) / (c + root), (eta * c - root) / (eta * c + root)], axis=1)
