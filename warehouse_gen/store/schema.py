"""The on-disk format of a whgen dataset, described once: file names, datasets, dtypes, units.

The shard writers (:mod:`warehouse_gen.store.writer`), ``whgen verify``
(:mod:`warehouse_gen.store.verify`) and the loader all read it from here. A dataset directory
holds ``manifest.json``, scene shards ``<split>-<NNNNN>-of-<MMMMM>.h5`` and label shards
``labels/<set name>/<scene shard name>``. This module imports only numpy.
"""

from __future__ import annotations

import re

import numpy as np

#: Version of the on-disk layout (shards and manifest). Bump on any incompatible change.
SCHEMA_VERSION = 1

#: The commit marker of a dataset, written last (see :mod:`warehouse_gen.store.manifest`).
MANIFEST = "manifest.json"
#: Journal of finished shards of an unfinished run (one JSON object per line).
JOURNAL = ".whgen-progress.jsonl"
#: Folder of the label sets; a set's shards are ``labels/<set name>/<scene shard name>``.
LABELS_DIR = "labels"

#: Label-set names become directory names: letters, digits, ``-`` and ``_`` only.
LABEL_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_-]{0,63}$")
#: Shard file names a manifest may list: no directories, no hidden files, .h5 only.
SHARD_FILE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,200}\.h5$")

TMP_SUFFIX = ".tmp"
#: A temporary file: ``NAME.tmp-<pid>-<hex>`` (one name per writer, so that a task a cluster
#: runs twice never has two writers in one file; see :func:`warehouse_gen.store.files.temp_path`),
#: or the ``NAME.tmp`` of whgen versions before that.
TMP_PATTERN = re.escape(TMP_SUFFIX) + r"(?:-\d+-[0-9a-f]+)?"
TMP_NAME = re.compile(TMP_PATTERN + "$")
#: Files whgen owns in a dataset directory (what ``overwrite`` may delete), the ``labels/``
#: folder besides.
OWNED = re.compile(
    rf"^(?:[a-z]+-\d{{5}}-of-\d{{5}}\.h5|{re.escape(MANIFEST)}|{re.escape(JOURNAL)})"
    rf"(?:{TMP_PATTERN})?$"
)


def shard_name(split: str, index: int, count: int) -> str:
    """``<split>-<NNNNN>-of-<MMMMM>.h5`` (the TFDS / Hugging Face convention)."""
    return f"{split}-{index:05d}-of-{count:05d}.h5"


def label_file(set_name: str, scene_file: str) -> str:
    """The label shard of label set ``set_name`` for scene shard ``scene_file``, relative to
    the dataset directory."""
    return f"{LABELS_DIR}/{set_name}/{scene_file}"


#: Per-sample datasets every scene shard has besides ``depth`` ((N,) each, in this order).
SAMPLE_FIELDS = {
    "sample_index": np.int64,
    "sequence_id": np.int64,
    "base_scene": np.int64,
    "variant": np.int32,
    "frame_index": np.int32,
    "time_s": np.float64,
    "seed": np.uint64,
    "box_offset": np.int64,
    "box_count": np.int64,
}

#: Datasets of ``geometry/`` (the boxes of all samples back to back): name -> (dtype,
#: trailing shape).
GEOMETRY_FIELDS = {
    "boxes": (np.float32, (2, 3)),
    "kind": (np.uint8, ()),
    "material": (np.uint8, ()),
}
#: Rows per HDF5 chunk in ``geometry/``.
GEOMETRY_CHUNK = 16384

#: Datasets of ``geometry/surface/`` (an imported mesh): name -> (dtype, trailing shape).
SURFACE_FIELDS = {
    "vertices": (np.float32, (3,)),
    "faces": (np.int32, (3,)),
    "material": (np.uint8, ()),
    "kind": (np.uint8, ()),
    "solid": (np.int32, ()),
    "sheet_thickness_m": (np.float32, ()),
}

#: Group of a scene shard holding the per-scene draws (only where the dataset's ``draws``
#: section is on): name -> (dtype, unit, section key of the draw). Rows are per sample
#: (repeated over a sequence's frames); lamps and sources are padded to the count's upper
#: bound with NaN rows.
DRAWS_GROUP = "draws"
DRAW_FIELDS = {
    "tx_m": ("float64", "m", "tx"),
    "lamps_m": ("float64", "m", "lamps"),
    "heat_sources_m": ("float64", "m", "heat_sources"),
    "heat_power_w_per_m": ("float64", "W per metre of height", "heat_sources"),
}


def draw_fields(draws) -> dict[str, tuple[str, tuple[int, ...]]]:
    """The stored draws of a ``draws`` section (a :class:`~warehouse_gen.config.draws.DrawsConfig`
    or its plain data, as in a manifest's ``config``; None: none): name -> (dtype, trailing
    shape of one sample's row), e.g. ``lamps_m`` (L, 3) with L the lamp count's upper bound."""
    if draws is None:
        return {}
    d = draws if isinstance(draws, dict) else draws.to_dict()
    tails = {}
    if d.get("tx", {}).get("height_m"):
        tails["tx_m"] = (3,)
    if d.get("lamps", {}).get("count"):
        tails["lamps_m"] = (int(d["lamps"]["count"][1]), 3)
    if d.get("heat_sources", {}).get("count"):
        n = int(d["heat_sources"]["count"][1])
        tails |= {"heat_sources_m": (n, 2), "heat_power_w_per_m": (n,)}
    return {name: (DRAW_FIELDS[name][0], tail) for name, tail in tails.items()}


DEPTH_UNITS = "height above floor / room height, dimensionless in [0, 1]"
#: ``units_json`` of a generated dataset's scene shards, and of an imported one's.
SCENE_UNITS = {"depth": DEPTH_UNITS, "time_s": "s", "geometry/boxes": "m"}


def draw_units(draws) -> dict[str, str]:
    """``units_json`` entries of the draws a ``draws`` section stores (``draws/<name>`` ->
    unit; :func:`draw_fields`), added to :data:`SCENE_UNITS`."""
    return {f"{DRAWS_GROUP}/{name}": DRAW_FIELDS[name][1] for name in draw_fields(draws)}


IMPORT_UNITS = {"depth": DEPTH_UNITS, "geometry/surface/vertices": "m"}

#: The maps of a label shard of each kind ((N, ny, nx) each, in this order): name -> (dtype,
#: unit). Every label shard also has ``sample_index`` (N,) int64, the scene shard's.
LABEL_FIELDS = {
    "radio": {
        "rss_dbm": ("float32", "dBm"),
        "path_gain_db": ("float32", "dB"),
        "rqmap": ("float32", "dimensionless in [0, 1]"),
        "los": ("uint8", "bool (uint8)"),
        "valid": ("uint8", "bool (uint8)"),
    },
    "light": {
        "illuminance_lux": ("float32", "lx"),
        "illuminance_norm": ("float32", "dimensionless in [0, 1]"),
        "valid": ("uint8", "bool (uint8)"),
    },
    "heat": {
        "temperature_c": ("float32", "degC"),
        "temperature_norm": ("float32", "dimensionless in [0, 1]"),
        "valid": ("uint8", "bool (uint8)"),
    },
}
#: The map a model learns of each label kind, unless told otherwise (the loader's target).
DEFAULT_TARGET = {"radio": "rqmap", "light": "illuminance_norm", "heat": "temperature_norm"}


def label_fields(kind: str, channel: bool = False) -> dict[str, tuple[str, str]]:
    """The maps of a label shard of ``kind`` (name -> (dtype, unit), in order): those of
    :data:`LABEL_FIELDS`, and for a radio set with ``channel`` maps also the channel maps of
    :data:`labels.radio.CHANNEL_FIELDS` (float32, delays in s, angles in deg, K in dB)."""
    fields = dict(LABEL_FIELDS[kind])
    if kind == "radio" and channel:
        # imported here: the loader reads this module without loading the physics
        from labels.radio import CHANNEL_FIELDS

        fields.update({name: ("float32", unit) for name, unit in CHANNEL_FIELDS.items()})
    return fields


#: Where a manifest label-set entry keeps its kind's placements: kind -> (the list of those every
#: scene shares, each with ``position_m``; the key of the one each scene draws, whose
#: ``position_m`` names its ``draws/`` dataset, present only for sets placed per scene).
PLACEMENTS = {"radio": ("transmitters", "scene_transmitter"), "light": ("lights", "scene_lights"),
              "heat": ("sources", "scene_sources")}  # fmt: skip


def entry_placements(entry: dict) -> tuple[list, str | None]:
    """``(fixed, drawn)`` of a manifest label-set entry: the positions [m] every scene shares
    (a list of 2- or 3-lists), and the ``draws/`` dataset of the per-scene one (None: none)."""
    fixed_key, scene_key = PLACEMENTS.get(entry.get("kind"), ("", ""))
    fixed = [list(p["position_m"]) for p in entry.get(fixed_key, [])]
    scene = entry.get(scene_key)
    return fixed, (scene["position_m"] if scene else None)


def entry_has_channel(entry: dict) -> bool:
    """A manifest label-set entry whose shards hold the channel maps (radio, ``channel``
    true; sets labelled before channel maps existed have no such key and hold none)."""
    return entry.get("kind") == "radio" and bool(entry.get("label_config", {}).get("channel"))


def label_units(kind: str, channel: bool = False) -> dict[str, str]:
    """``units_json`` of a label shard of ``kind``: map name -> unit."""
    return {name: unit for name, (_, unit) in label_fields(kind, channel).items()}


#: Attributes read from shards larger than this are refused.
MAX_ATTR_BYTES = 1 << 20
