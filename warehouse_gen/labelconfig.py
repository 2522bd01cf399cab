"""Label-set settings as they appear in presets, manifests and on the command line.

A label set is named (``tx-corner``) and resolved against the room into the library's
:class:`labels.radio.RadioConfig` and :class:`labels.radio.Transmitter` objects.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal

from .configbase import Config

#: Label-set names become directory names: letters, digits, ``-`` and ``_`` only.
LABEL_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")


def parse_tx(text: str, room_size_m, below_ceiling_m: float) -> tuple[float, float, float]:
    """``corner`` (1 m from both walls at the (0, 0) corner), ``center`` or ``X,Y,Z`` metres;
    named placements hang ``below_ceiling_m`` under the ceiling."""
    sx, sy, sz = room_size_m
    tx_height_m = sz - below_ceiling_m
    if text == "corner":
        return (1.0, 1.0, float(tx_height_m))
    if text in ("center", "centre"):
        return (sx / 2.0, sy / 2.0, float(tx_height_m))
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise ValueError(f"transmitter {text!r} must be corner, center or X,Y,Z in metres")
    return values  # type: ignore[return-value]


@dataclass(frozen=True)
class RadioLabelConfig(Config):
    """A radio label set (see :class:`labels.radio.RadioConfig` for the physics).

    ``tx`` lists transmitters as ``corner``, ``center`` or ``"x,y,z"``; all share power and
    antenna. Named placements are ceiling mounts ``tx_below_ceiling_m`` under the ceiling.
    """

    kind: Literal["radio"] = "radio"
    tx: tuple[str, ...] = ("corner",)
    tx_below_ceiling_m: float = 0.5
    power_dbm: float = 5.0
    antenna: Literal["isotropic", "dipole", "sector"] = "isotropic"
    azimuth_deg: float = 45.0
    tilt_deg: float = 10.0
    frequency_hz: float = 3.5e9
    rx_height_m: float = 1.5
    direct: bool = True
    transmission: bool = True
    image_order: int = 1
    diffraction: bool = True
    sbr_rays: int = 100_000
    sbr_depth: int = 2
    coherent: bool = False
    max_crossings: int = 12
    rss_floor_dbm: float = -120.0
    rss_max_dbm: float = -40.0

    def _problems(self):
        if not self.tx:
            yield "tx", "needs at least one transmitter"
        for i, t in enumerate(self.tx):
            try:
                parse_tx(t, (1.0, 1.0, 1.0), 0.0)
            except ValueError as err:
                yield f"tx[{i}]", str(err)
        if self.frequency_hz <= 0:
            yield "frequency_hz", f"must be > 0, got {self.frequency_hz!r}"
        if self.tx_below_ceiling_m < 0:
            yield "tx_below_ceiling_m", f"must be >= 0, got {self.tx_below_ceiling_m!r}"
        if self.rx_height_m <= 0:
            yield "rx_height_m", f"must be > 0, got {self.rx_height_m!r}"
        for name in ("image_order", "sbr_rays", "sbr_depth", "max_crossings"):
            if getattr(self, name) < 0:
                yield name, f"must be >= 0, got {getattr(self, name)!r}"
        if self.image_order > 4:
            yield "image_order", f"must be <= 4, got {self.image_order}"
        if self.sbr_rays > 50_000_000:
            yield "sbr_rays", f"must be <= 5e7, got {self.sbr_rays}"
        if self.rss_max_dbm <= self.rss_floor_dbm:
            yield "rss_max_dbm", "must be greater than rss_floor_dbm"

    def transmitters(self, room_size_m):
        from labels.radio import Transmitter

        return [
            Transmitter(
                parse_tx(t, room_size_m, self.tx_below_ceiling_m),
                self.power_dbm,
                self.antenna,
                self.azimuth_deg,
                self.tilt_deg,
            )  # fmt: skip
            for t in self.tx
        ]

    def radio_config(self, seed: int = 0):
        from labels.radio import RadioConfig

        return RadioConfig(
            frequency_hz=self.frequency_hz,
            rx_height_m=self.rx_height_m,
            direct=self.direct,
            transmission=self.transmission,
            image_order=self.image_order,
            diffraction=self.diffraction,
            sbr_rays=self.sbr_rays,
            sbr_depth=self.sbr_depth,
            coherent=self.coherent,
            max_crossings=self.max_crossings,
            rss_floor_dbm=self.rss_floor_dbm,
            rss_max_dbm=self.rss_max_dbm,
            seed=seed,
        )
