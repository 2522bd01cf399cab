"""Label-set settings as they appear in presets, manifests and on the command line.

A label set is named (``tx-corner``), has a ``kind``, and is resolved against the room into
the library objects it feeds:

- ``radio``: :class:`labels.radio.RadioConfig` and :class:`labels.radio.Transmitter`\\ s;
- ``light``: :class:`labels.IlluminationConfig` and :class:`labels.Light`\\ s;
- ``heat``: :class:`labels.ThermalConfig` and :class:`labels.HeatSource`\\ s.

Every physics setting of a label set *is* a field of those library classes: taken from them
with its name, type and default (:func:`physics_fields_of`), and range-checked by them (the
library's problems reported under the label set's key path). A label set adds only where
things are (named transmitter placements, lights and sources as room fractions) and its kind.
The maps a label shard of a set holds are its :meth:`LabelSet.fields`
(:func:`warehouse_gen.store.label_fields`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Literal

import numpy as np

from labels import (
    DEFAULT_REFLECTANCE,
    HeatSource,
    IlluminationConfig,
    Light,
    ThermalConfig,
    check_lights,
    label_illumination,
    label_temperature,
)
from labels.radio import RadioConfig, Transmitter
from warehouse_gen.seeding import STREAM_LABEL
from warehouse_gen.store import label_fields

from .labelbase import LabelSet, _fractions, _library_problems, physics_fields_of

#: The ``corner`` placement: this far from both walls at the (0, 0) corner [m].
CORNER_INSET_M = 1.0


#: The transmitter placement drawn per scene (the dataset's ``draws.tx``).
SCENE_TX = "scene"


def parse_tx(text: str, room_size_m, below_ceiling_m: float) -> tuple[float, float, float]:
    """``corner`` (:data:`CORNER_INSET_M` from both walls at the (0, 0) corner), ``center``
    or ``X,Y,Z`` metres; named placements hang ``below_ceiling_m`` under the ceiling.
    (``scene``, the per-scene draw, is no fixed position: see
    :meth:`RadioLabelConfig.transmitters`.)"""
    sx, sy, sz = room_size_m
    tx_height_m = float(sz - below_ceiling_m)
    if text == "corner":
        return (CORNER_INSET_M, CORNER_INSET_M, tx_height_m)
    if text in ("center", "centre"):
        return (sx / 2.0, sy / 2.0, tx_height_m)
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise ValueError(f"transmitter {text!r} must be corner, center, scene or X,Y,Z in metres")
    return values  # type: ignore[return-value]


#: A sector antenna of a label set aims from its corner at the room diagonal, 10 degrees
#: below the horizon; :class:`labels.radio.Transmitter` itself points along +x, level.
SECTOR_AIM = {"azimuth_deg": 45.0, "tilt_deg": 10.0}


@dataclass(frozen=True)
@physics_fields_of(RadioConfig, exclude=("seed",))
@physics_fields_of(Transmitter, exclude=("position_m",), defaults=SECTOR_AIM)
class RadioLabelConfig(LabelSet):
    """A radio label set: the transmitters (``power_dbm``, ``antenna``, ``azimuth_deg``,
    ``tilt_deg`` of :class:`labels.radio.Transmitter`, shared by all), plus every field of
    :class:`labels.radio.RadioConfig` but ``seed`` (which comes from the dataset's root seed
    and the sample).

    ``tx`` lists transmitters as ``corner``, ``center``, ``"x,y,z"`` or ``scene`` (at most
    once: the transmitter each scene draws, ``draws/tx_m`` of a dataset with ``draws.tx``).
    Named placements are ceiling mounts ``tx_below_ceiling_m`` under the ceiling.
    """

    kind: Literal["radio"] = "radio"
    tx: tuple[str, ...] = ("corner",)
    tx_below_ceiling_m: float = 0.5

    #: Keys of earlier versions, refused with the key that replaced them (the library's).
    RENAMED = RadioConfig.RENAMED

    def _problems(self):
        if not self.tx:
            yield "tx", "needs at least one transmitter"
        for i, t in enumerate(self.tx):
            if t == SCENE_TX:
                if self.tx.index(t) != i:
                    yield f"tx[{i}]", "scene may be listed once (each scene draws one transmitter)"
                continue
            try:
                parse_tx(t, (1.0, 1.0, 1.0), 0.0)
            except ValueError as err:
                yield f"tx[{i}]", str(err)
        if self.tx_below_ceiling_m < 0:
            yield "tx_below_ceiling_m", f"must be >= 0, got {self.tx_below_ceiling_m!r}"
        shared = self.library_fields(Transmitter, exclude=("position_m",))
        yield from _library_problems(lambda: Transmitter((0.0, 0.0, 0.0), **shared))
        yield from _library_problems(self.radio_config)

    def transmitters(self, room_size_m, draws=None) -> list[Transmitter]:
        """The transmitters of one scene (``scene``: its drawn ``tx_m`` from ``draws``)."""
        shared = self.library_fields(Transmitter, exclude=("position_m",))
        return [Transmitter(tuple(self._drawn(draws, "tx_m")) if t == SCENE_TX
                            else parse_tx(t, room_size_m, self.tx_below_ceiling_m), **shared)
                for t in self.tx]  # fmt: skip

    def uses_draws(self) -> tuple[str, ...]:
        return ("tx_m",) if SCENE_TX in self.tx else ()

    def fixed_transmitters(self, room_size_m) -> list[Transmitter]:
        """The transmitters every scene shares (all but ``scene``)."""
        kept = tuple(t for t in self.tx if t != SCENE_TX)
        return RadioLabelConfig.transmitters(dataclasses.replace(self, tx=kept), room_size_m) if kept else []  # fmt: skip

    def radio_config(self, seed: int = 0) -> RadioConfig:
        """The library's RadioConfig: every field of it that this label set shares, by name."""
        return RadioConfig(**self.library_fields(RadioConfig, exclude=("seed",)), seed=seed)

    def range_attrs(self) -> dict:
        return {"rss_floor_dbm": self.rss_floor_dbm, "rss_max_dbm": self.rss_max_dbm}

    def settings(self, room_size_m) -> dict:
        """The manifest entry: ``transmitters`` those every scene shares; with ``scene`` also
        ``scene_transmitter``, the settings of the drawn one (its position is per scene)."""
        out = {
            "label_config": self.to_dict(),
            "transmitters": [dataclasses.asdict(t) for t in self.fixed_transmitters(room_size_m)],
            "radio_config": {
                k: v for k, v in dataclasses.asdict(self.radio_config()).items() if k != "seed"
            },
            "sbr_seed": f"SeedSequence(root_seed, spawn_key=({STREAM_LABEL}, sample_index))",
        }
        if self.uses_draws():
            shared = self.library_fields(Transmitter, exclude=("position_m",))
            out["scene_transmitter"] = {"position_m": "draws/tx_m", **shared}
        return out

    def check(self, scene, room_size_m, draws=None) -> None:
        from labels.radio import check_inputs  # the solver loads on first use

        check_inputs(scene, self.transmitters(room_size_m, draws), self.radio_config())

    def fields(self) -> dict:
        """The radio maps, and with ``channel`` the channel maps (docs/channel.md)."""
        return label_fields(self.kind, self.channel)

    def compute(self, scene, grid, room_size_m, rng, threads: int = 1, draws=None) -> dict:
        from labels.radio import label_radio

        r = label_radio(scene, self.transmitters(room_size_m, draws), grid, self.radio_config(),
                        rng=rng, threads=threads)  # fmt: skip
        return {"rss_dbm": r.rss_dbm, "path_gain_db": r.path_gain_db, "rqmap": r.rqmap,
                "los": r.los, "valid": r.valid, **r.channel}  # fmt: skip


#: The paper's four lights along the central corridor (x = 0.5), as room fractions.
DEFAULT_LIGHTS = ((0.5, 0.125), (0.5, 0.375), (0.5, 0.625), (0.5, 0.875))
#: Three heat sources (chargers, engines) in free floor space, as room fractions.
DEFAULT_SOURCES = ((0.05, 0.5), (0.5, 0.5), (0.95, 0.2))

#: The light set's reflectance keys -> the faces of :attr:`IlluminationConfig.reflectance`.
REFLECTANCE_KEYS = {"floor_reflectance": "floor", "wall_reflectance": "walls",
                    "ceiling_reflectance": "ceiling"}  # fmt: skip


@dataclass(frozen=True)
@physics_fields_of(IlluminationConfig, exclude=("reflectance",))
@physics_fields_of(Light, exclude=("position_m",))
class LightLabelConfig(LabelSet):
    """An illumination label set: point lights (``intensity_cd`` and ``distribution`` of
    :class:`labels.Light`, shared by all) at room fractions ``lights_frac`` hanging
    ``below_ceiling_m`` under the ceiling, and every field of :class:`labels.IlluminationConfig`
    (its ``reflectance`` mapping as the three keys of :data:`REFLECTANCE_KEYS`).
    ``lights: scene`` places them instead where each scene drew its lamps (``draws/lamps_m``
    of a dataset with ``draws.lamps``; ``lights_frac`` and ``below_ceiling_m`` unused)."""

    kind: Literal["light"] = "light"
    lights: Literal["fixed", "scene"] = "fixed"
    lights_frac: tuple[tuple[float, float], ...] = DEFAULT_LIGHTS
    below_ceiling_m: float = 0.5
    floor_reflectance: float = DEFAULT_REFLECTANCE["floor"]
    wall_reflectance: float = DEFAULT_REFLECTANCE["walls"]
    ceiling_reflectance: float = DEFAULT_REFLECTANCE["ceiling"]

    def _problems(self):
        if not self.lights_frac:
            yield "lights_frac", "needs at least one light"
        yield from _fractions(self, "lights_frac")
        if self.below_ceiling_m < 0:
            yield "below_ceiling_m", f"must be >= 0, got {self.below_ceiling_m!r}"
        shared = self.library_fields(Light, exclude=("position_m",))
        yield from _library_problems(lambda: Light((0.0, 0.0, 0.0), **shared))
        rename = {f"reflectance.{face}": key for key, face in REFLECTANCE_KEYS.items()}
        yield from _library_problems(self.illumination_config, rename)

    def to_dict(self) -> dict:
        return self._without_default(super().to_dict(), "lights", "fixed")

    def uses_draws(self) -> tuple[str, ...]:
        return ("lamps_m",) if self.lights == "scene" else ()

    def placed_lights(self, room_size_m, draws=None) -> list[Light]:
        """The lights of one scene: fixed, or its drawn lamps (``lights: scene``)."""
        sx, sy, sz = room_size_m
        shared = self.library_fields(Light, exclude=("position_m",))
        if self.lights == "scene":
            return [Light(tuple(p), **shared) for p in self._drawn(draws, "lamps_m")]
        return [Light((fx * sx, fy * sy, sz - self.below_ceiling_m), **shared)
                for fx, fy in self.lights_frac]  # fmt: skip

    def illumination_config(self) -> IlluminationConfig:
        reflectance = {face: getattr(self, key) for key, face in REFLECTANCE_KEYS.items()}
        fields = self.library_fields(IlluminationConfig, exclude=("reflectance",))
        return IlluminationConfig(**fields, reflectance=reflectance)

    def range_attrs(self) -> dict:
        return {"lux_min": 0.0, "lux_max": self.lux_max}

    def settings(self, room_size_m) -> dict:
        """The manifest entry: ``lights`` those every scene shares (none when placed per
        scene: then ``scene_lights``, the settings of the drawn ones, position per scene)."""
        drawn = self.lights == "scene"
        out = {
            "label_config": self.to_dict(),
            "lights": [] if drawn else [dataclasses.asdict(x) for x in self.placed_lights(room_size_m)],
            "illumination_config": dataclasses.asdict(self.illumination_config()),
        }  # fmt: skip
        if drawn:
            shared = self.library_fields(Light, exclude=("position_m",))
            out["scene_lights"] = {"position_m": "draws/lamps_m", **shared}
        return out

    def check(self, scene, room_size_m, draws=None) -> None:
        check_lights(scene, self.placed_lights(room_size_m, draws))

    def compute(self, scene, grid, room_size_m, rng, threads: int = 1, draws=None) -> dict:
        lights = self.placed_lights(room_size_m, draws)
        m = label_illumination(scene, lights, grid, self.illumination_config())
        return {
            "illuminance_lux": m.illuminance_lux,
            "illuminance_norm": m.normalised,
            "valid": m.valid,
        }


@dataclass(frozen=True)
@physics_fields_of(ThermalConfig)
@physics_fields_of(HeatSource, exclude=("position_m",))
class HeatLabelConfig(LabelSet):
    """A temperature label set: heat sources (``power_w_per_m`` of :class:`labels.HeatSource`,
    shared by all) at room fractions ``sources_frac``, and every field of
    :class:`labels.ThermalConfig`; ``boundary`` ``insulated`` is refused, as a room with heat
    sources and insulated walls has no steady state. ``sources: scene`` places them instead
    where each scene drew its sources, each with its drawn power (``draws/heat_sources_m``
    and ``draws/heat_power_w_per_m`` of a dataset with ``draws.heat_sources``;
    ``sources_frac`` and ``power_w_per_m`` unused)."""

    kind: Literal["heat"] = "heat"
    sources: Literal["fixed", "scene"] = "fixed"
    sources_frac: tuple[tuple[float, float], ...] = DEFAULT_SOURCES

    def _problems(self):
        if not self.sources_frac:
            yield "sources_frac", "needs at least one heat source"
        yield from _fractions(self, "sources_frac")
        if self.boundary == "insulated":
            yield "boundary", "insulated walls around heat sources have no steady state"
        shared = self.library_fields(HeatSource, exclude=("position_m",))
        yield from _library_problems(lambda: HeatSource((0.0, 0.0), **shared))
        yield from _library_problems(self.thermal_config)

    def to_dict(self) -> dict:
        return self._without_default(super().to_dict(), "sources", "fixed")

    def uses_draws(self) -> tuple[str, ...]:
        return ("heat_sources_m", "heat_power_w_per_m") if self.sources == "scene" else ()

    def placed_sources(self, room_size_m, draws=None) -> list[HeatSource]:
        """The sources of one scene: fixed, or its drawn ones (``sources: scene``)."""
        sx, sy, _ = room_size_m
        if self.sources == "scene":
            xy = self._drawn(draws, "heat_sources_m")
            power = np.asarray(draws["heat_power_w_per_m"], np.float64)[: len(xy)]
            return [HeatSource(tuple(p), float(w)) for p, w in zip(xy, power)]
        shared = self.library_fields(HeatSource, exclude=("position_m",))
        return [HeatSource((fx * sx, fy * sy), **shared) for fx, fy in self.sources_frac]

    def thermal_config(self) -> ThermalConfig:
        return ThermalConfig(**self.library_fields(ThermalConfig))

    def range_attrs(self) -> dict:
        return {
            "temperature_min_c": self.ambient_c,
            "temperature_max_c": self.ambient_c + self.delta_max_k,
        }

    def settings(self, room_size_m) -> dict:
        """The manifest entry: ``sources`` those every scene shares (none when placed per
        scene: then ``scene_sources`` names the drawn positions and powers)."""
        drawn = bool(self.uses_draws())
        out = {
            "label_config": self.to_dict(),
            "sources": [] if drawn else [dataclasses.asdict(x) for x in self.placed_sources(room_size_m)],
            "thermal_config": dataclasses.asdict(self.thermal_config()),
        }  # fmt: skip
        if drawn:
            out["scene_sources"] = {"position_m": "draws/heat_sources_m",
                                    "power_w_per_m": "draws/heat_power_w_per_m"}  # fmt: skip
        return out

    def compute(self, scene, grid, room_size_m, rng, threads: int = 1, draws=None) -> dict:
        sources = self.placed_sources(room_size_m, draws)
        m = label_temperature(scene, sources, grid, self.thermal_config())
        return {
            "temperature_c": m.temperature_c,
            "temperature_norm": m.normalised,
            "valid": m.valid,
        }


LabelSetConfig = RadioLabelConfig | LightLabelConfig | HeatLabelConfig
LABEL_KINDS = {"radio": RadioLabelConfig, "light": LightLabelConfig, "heat": HeatLabelConfig}
