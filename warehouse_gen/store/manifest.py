"""``manifest.json``, the commit marker of a dataset (written last and atomically), the
records it keeps of each shard, and the journal of an unfinished run."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path

from warehouse_gen.errors import BadInputError, ShardError, WhgenError

from .files import write_bytes_atomic
from .schema import JOURNAL, LABEL_NAME, MANIFEST, SCHEMA_VERSION, SHARD_FILE, label_file


class Record:
    """A manifest record: its fields, as JSON-able data (``to_dict``)."""

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class ShardRecord(Record):
    """What the manifest says of one scene shard."""

    file: str
    split: str
    samples: int
    first_sample: int
    bytes: int
    sha256: str


@dataclass(frozen=True)
class LabelRecord(Record):
    """What the manifest says of one label shard: its file (``labels/<set>/<scene file>``),
    the scene shard it labels and that shard's sha256 when it was labelled (a rebuilt scene
    shard with other bytes makes the label shard stale)."""

    file: str
    scene_file: str
    samples: int
    bytes: int
    sha256: str
    scene_sha256: str


def config_digest(config_dict: dict) -> str:
    """sha256 of the canonical JSON of a resolved config."""
    return hashlib.sha256(json.dumps(config_dict, sort_keys=True).encode()).hexdigest()


def locate_sample(manifest: dict, index: int, where) -> tuple[dict, int]:
    """The shard record holding global sample ``index`` and the sample's position in it;
    :class:`~warehouse_gen.errors.WhgenError` naming ``where`` if there is none."""
    n = int(manifest.get("n_samples", 0))
    if not 0 <= index < n:
        raise BadInputError(
            f"{where}: sample index {index} out of range (the dataset has samples 0 to {n - 1})"
        )
    for rec in manifest["shards"]:
        first = int(rec.get("first_sample", 0))
        if first <= index < first + int(rec["samples"]):
            return rec, index - first
    raise WhgenError(f"{where}: no shard holds sample {index}")


def build_manifest(attrs: dict, records, *, depth_dtype: str, frames_per_sequence: int,
                   n_samples: int, splits: dict, **extra) -> dict:  # fmt: skip
    """The manifest of a scene dataset from the attributes written into its shards
    (:func:`warehouse_gen.pipeline.scenes.dataset_attrs` or an import's) and its shard records;
    ``extra`` keys (an import's ``source``, ``import_offset_m``) are added as they are."""
    return {
        "schema_version": SCHEMA_VERSION,
        "whgen_version": attrs["whgen_version"],
        "kind": "whgen-scenes",
        "preset": attrs["preset"],
        "root_seed": attrs["root_seed"],
        "config": attrs["config_json"],
        "config_sha256": attrs["config_sha256"],
        "grid": attrs["grid_json"],
        "room_size_m": attrs["room_size_m"],
        "areas_m": attrs["areas_m_json"],
        "depth_dtype": depth_dtype,
        "frames_per_sequence": frames_per_sequence,
        "n_samples": n_samples,
        "splits": splits,
        "shards": [r.to_dict() for r in records],
        "labels": {},
        **extra,
    }


def write_json_atomic(path, data) -> None:
    """Canonical JSON (sorted keys, indent 1) written atomically (see :func:`write_bytes_atomic`)."""
    write_bytes_atomic(path, (json.dumps(data, indent=1, sort_keys=True) + "\n").encode("utf-8"))


def require_dataset_dir(directory) -> Path:
    """``directory`` as a :class:`Path` if it holds a manifest; otherwise
    :class:`~warehouse_gen.errors.BadInputError` saying what it is instead (missing, a file,
    an unfinished run, not a whgen dataset)."""
    directory = Path(directory)
    if not directory.exists():
        raise BadInputError(f"{directory}: no such directory")
    if not directory.is_dir():
        raise BadInputError(f"{directory}: is a file, not a dataset directory")
    if not (directory / MANIFEST).is_file():
        if (directory / JOURNAL).is_file():
            raise BadInputError(f"{directory}: an unfinished `whgen scenes` run (no {MANIFEST} "
                                "yet); run the same command again to finish it")  # fmt: skip
        raise BadInputError(f"{directory}: not a whgen dataset (no {MANIFEST})")
    return directory


def read_manifest(directory) -> dict:
    """Load and sanity-check ``DIR/manifest.json``.

    Raises :class:`~warehouse_gen.errors.BadInputError` if ``directory`` holds no dataset
    (see :func:`require_dataset_dir`) and :class:`ShardError` naming the file if its manifest
    is damaged or not one whgen reads.
    """
    path = require_dataset_dir(directory) / MANIFEST
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ShardError(f"{path}: unreadable manifest ({err})") from err
    if not isinstance(data, dict) or data.get("schema_version") != SCHEMA_VERSION:
        found = data.get("schema_version") if isinstance(data, dict) else None
        raise ShardError(f"{path}: schema_version {found!r}, this whgen reads {SCHEMA_VERSION}")
    shards = data.get("shards", [])
    if not isinstance(shards, list):
        raise ShardError(f"{path}: 'shards' must be a list")
    for rec in shards:
        name = rec.get("file", "") if isinstance(rec, dict) else ""
        if not plain_shard_name(name):
            raise ShardError(
                f"{path}: shard entry {name!r} is not a plain file name in the dataset"
            )
        for key, kind in (("samples", int), ("bytes", int), ("sha256", str)):
            if not isinstance(rec.get(key), kind) or isinstance(rec.get(key), bool):
                raise ShardError(f"{path}: shard entry {name!r} has no valid {key!r}")
    labels = data.get("labels", {})
    if not isinstance(labels, dict):
        raise ShardError(f"{path}: 'labels' must be a mapping")
    for set_name, entry in labels.items():
        if not LABEL_NAME.match(str(set_name)) or not isinstance(entry, dict):
            raise ShardError(f"{path}: label set {set_name!r} has a name or entry whgen refuses")
        for rec in entry.get("shards", []):
            file = rec.get("file") if isinstance(rec, dict) else rec
            if not plain_label_record(set_name, rec):
                raise ShardError(
                    f"{path}: label shard {file!r} is not labels/{set_name}/<scene shard>"
                )
        stale = entry.get("stale", [])
        if not isinstance(stale, list) or not all(plain_shard_name(s) for s in stale):
            raise ShardError(f"{path}: label set {set_name!r}: 'stale' must list scene shards")
    return data


def stale_label_sets(manifest: dict) -> dict[str, list[str]]:
    """``{set name: [scene files]}`` of the label sets whose shards for those scene shards are
    stale (the scene shards were rebuilt with other bytes; ``whgen label`` rebuilds them)."""
    return {
        name: list(entry["stale"])
        for name, entry in manifest.get("labels", {}).items()
        if entry.get("stale")
    }


def plain_label_record(set_name: str, rec) -> bool:
    """Whether a manifest's label-shard record ``rec`` names ``labels/<set_name>/<scene
    shard>`` of a plain scene shard name: what the CLI, ``whgen verify`` and the loader accept."""
    scene = rec.get("scene_file") if isinstance(rec, dict) else None
    return plain_shard_name(scene) and rec.get("file") == label_file(set_name, scene)


def plain_shard_name(name) -> bool:
    """Whether a manifest's ``name`` is a scene shard's file name in the dataset folder (no
    path, no ``..``): what the CLI, ``whgen verify`` and the loader accept."""
    return isinstance(name, str) and bool(SHARD_FILE.match(name)) and ".." not in name


def read_journal(directory, digest: str) -> dict[str, dict]:
    """Finished-shard records of an earlier run with the same config (others are ignored)."""
    path = Path(directory) / JOURNAL
    records = {}
    if not path.exists():
        return records
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
            if isinstance(rec, dict) and rec.get("config_sha256") == digest and "file" in rec:
                records[rec["file"]] = rec
    return records


def append_journal(directory, record: dict) -> None:
    with open(Path(directory) / JOURNAL, "a", encoding="utf-8") as f:
        f.write(json.dumps(record, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())


def carry_labels(old: dict, shards: list[dict]) -> dict:
    """The label sets of manifest ``old`` for a dataset whose scene shards are now ``shards``.

    A label shard stays listed when its scene shard has the bytes it was labelled from
    (``scene_sha256`` of its record, else the scene shard's checksum in ``old``); otherwise its
    scene file joins the set's ``stale`` list, and the next ``whgen label`` rebuilds it.
    Scene shards are deterministic, so a rebuilt shard usually has the same bytes; a newer
    whgen or HDF5 library may write other bytes, and then the labels no longer describe it.
    """
    now = {r["file"]: r["sha256"] for r in shards}
    was = {r["file"]: r["sha256"] for r in old.get("shards", [])}
    labels = {}
    for name, entry in old.get("labels", {}).items():
        keep, stale = [], set(entry.get("stale", []))
        for rec in entry.get("shards", []):
            scene = rec.get("scene_file")
            if scene in now and rec.get("scene_sha256", was.get(scene)) == now[scene]:
                keep.append(rec)
            else:
                stale.add(scene)
        entry = {k: v for k, v in entry.items() if k != "stale"}
        entry["shards"] = keep
        stale = sorted(s for s in stale if s in now)
        if stale:
            entry["stale"] = stale
        labels[name] = entry
    return labels
