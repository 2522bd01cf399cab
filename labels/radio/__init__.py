"""Radio quality maps: direct path with P.2040 slab transmission, image-method reflections off
the room's planes, SBR reflections off objects, and knife-edge diffraction over obstacle tops."""

from .config import RadioConfig, Transmitter
from .result import RadioMap
from .solver import label_radio

__all__ = ["RadioConfig", "RadioMap", "Transmitter", "label_radio"]
