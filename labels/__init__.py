"""Physics on ray results: radio (:mod:`labels.radio`), illumination, temperature.

Imports only :mod:`raytrace` from this project. What callers outside the package use is
listed here (and, for the radio model, in :mod:`labels.radio`).
"""

from .electromagnetics import free_space_path_gain, wavelength_m
from .errors import LabelConfigError, LabelInputError, is_finite_number
from .geometry import (
    PLANE_TOL_M,
    LabelScene,
    Plane,
    receiver_points,
    room_planes,
)
from .illumination import (
    DEFAULT_REFLECTANCE,
    IlluminationConfig,
    IlluminationMap,
    Light,
    check_lights,
    label_illumination,
)
from .materials import DEFAULT_SHEET_THICKNESS_M, MATERIALS, MaterialError, get_material
from .thermal import HeatSource, TemperatureMap, ThermalConfig, label_temperature


def __getattr__(name):
    if name == "check_radio_inputs":  # imported on first use, like the radio solver
        from .radio import check_inputs

        return check_inputs
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "DEFAULT_REFLECTANCE",
    "DEFAULT_SHEET_THICKNESS_M",
    "MATERIALS",
    "PLANE_TOL_M",
    "HeatSource",
    "IlluminationConfig",
    "IlluminationMap",
    "LabelConfigError",
    "LabelInputError",
    "is_finite_number",
    "LabelScene",
    "Light",
    "MaterialError",
    "Plane",
    "TemperatureMap",
    "ThermalConfig",
    "check_lights",
    "check_radio_inputs",
    "free_space_path_gain",
    "get_material",
    "label_illumination",
    "label_temperature",
    "receiver_points",
    "room_planes",
    "wavelength_m",
]
