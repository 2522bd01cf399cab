"""Radio quality maps and channel maps: the direct path with P.2040 slab transmission,
image-method reflections off the room's planes, Monte-Carlo multi-bounce specular chains and
diffuse scattering (shoot-and-bounce rays, photon map, final gather), diffraction over the
obstacle tops (multiple knife edges) and around their edges (UTD); see docs/radio.md."""

from .channel import CHANNEL_FIELDS, K_FACTOR_RANGE_DB
from .config import RadioConfig, Transmitter
from .result import RadioMap

#: Names of the solver, imported on first use: the solver pulls in numba and scipy.special,
#: which a process that only reads configs or builds scenes (a scene worker) never needs.
_SOLVER_NAMES = ("COMPONENTS", "check_inputs", "label_radio")


def __getattr__(name):
    if name in _SOLVER_NAMES:
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CHANNEL_FIELDS",
    "COMPONENTS",
    "K_FACTOR_RANGE_DB",
    "RadioConfig",
    "RadioMap",
    "Transmitter",
    "check_inputs",
    "label_radio",
]
