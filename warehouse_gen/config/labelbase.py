"""The base of the label-set configs (:mod:`.labelsets`): what every set offers the label
pipeline, and the helpers that take a set's physics fields from the library classes."""

from __future__ import annotations

import dataclasses

import numpy as np

from labels import LabelConfigError, LabelInputError
from warehouse_gen.store import label_fields

from .base import Config


def physics_fields_of(source, exclude=(), defaults=None):
    """Class decorator (under ``@dataclass``): append every field of the dataclass ``source``
    but ``exclude`` to the class, with its name, type and default, so that a label set offers
    the library's keys without repeating them. ``defaults`` gives a field another default (say
    why where it is used). Stacked decorators apply bottom-up: the lowest one's fields come
    first, after the class's own."""
    defaults = defaults or {}

    def add(cls):
        annotations = dict(cls.__dict__.get("__annotations__", {}))
        for f in dataclasses.fields(source):
            if f.name in exclude or f.name in annotations:
                continue
            annotations[f.name] = f.type
            setattr(cls, f.name, defaults.get(f.name, f.default))
        cls.__annotations__ = annotations
        return cls

    return add


def _library_problems(build, rename=None):
    """The ``(field, message)`` problems the library reports when ``build()`` makes its
    object, under the label set's names (``rename``: library field -> label-set key)."""
    try:
        build()
    except LabelConfigError as err:
        for key, message in err.problems:
            yield (rename or {}).get(key, key), message


def _fractions(obj, name):
    for i, p in enumerate(getattr(obj, name)):
        if not all(0.0 <= v <= 1.0 for v in p):
            yield f"{name}[{i}]", f"must be fractions of the room in [0, 1], got {list(p)}"


class LabelSet(Config):
    """What every label-set config offers the label pipeline (``kind`` is its tag)."""

    def library_fields(self, source, exclude=()) -> dict:
        """This set's values of the fields of library class ``source`` (by name)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(source)
                if f.name not in exclude}  # fmt: skip

    def range_attrs(self) -> dict:
        """Attributes of the normalised map's range, stored in every label shard."""
        raise NotImplementedError

    def settings(self, room_size_m) -> dict:
        """Everything the set resolves to in this room (the manifest entry, digested)."""
        raise NotImplementedError

    def check(self, scene, room_size_m, draws=None) -> None:
        """Refuse (``LabelInputError``) a scene this set cannot label, before any work (heat
        sources are checked against the grid with each map)."""

    def fields(self) -> dict:
        """The maps this set's label shards hold: name -> (dtype, unit)."""
        return label_fields(self.kind)

    def uses_draws(self) -> tuple[str, ...]:
        """The per-scene draws (``draws/<name>`` of the scene shards) this set places its
        transmitter, lights or sources with; empty: fixed positions only."""
        return ()

    def compute(self, scene, grid, room_size_m, rng, threads: int = 1, draws=None) -> dict:
        """The maps of one scene, by the names of :meth:`fields`; ``draws`` the scene's row of
        each stored draw (name -> array, NaN-padded), needed where :meth:`uses_draws`."""
        raise NotImplementedError

    def _drawn(self, draws, name: str) -> np.ndarray:
        """The scene's draw ``name`` less its NaN padding rows."""
        if draws is None or name not in draws:
            raise LabelInputError(
                f"a {self.kind} label set placed per scene needs the scene shards' draws/{name} "
                "(switch on the dataset's draws section)"
            )
        value = np.asarray(draws[name], np.float64)
        return value if value.ndim < 2 else value[np.isfinite(value).all(axis=1)]

    def _without_default(self, out: dict, key: str, default) -> dict:
        """``out`` less ``key`` at its default (so the settings, and every byte of label
        sets stored before the key existed, stay what they were)."""
        if out.get(key) == default:
            out.pop(key)
        return out
