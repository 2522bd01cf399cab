"""What a dataset holds, for people: :mod:`.summary` (``whgen info``, from the manifest alone)
and :mod:`.pictures` (``whgen preview`` and ``whgen info --plots``; matplotlib is imported only
when a picture is drawn)."""

from .pictures import (
    PictureData,
    check_picture_path,
    dataset_plots,
    preview_sample,
    preview_sequence,
)
from .summary import dataset_info, format_info

__all__ = [
    "PictureData",
    "check_picture_path",
    "dataset_info",
    "dataset_plots",
    "format_info",
    "preview_sample",
    "preview_sequence",
]
