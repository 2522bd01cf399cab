"""``whgen label``: label every scene of a dataset, one label shard per scene shard.

Label shards go to ``DIR/labels/<name>/<scene shard name>``; scene shards are never modified.
Each label set has its own journal (resume) and, when complete, an entry in the manifest with
its resolved configuration and per-shard checksums.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np

from warehouse_gen import __version__
from warehouse_gen.config import StorageConfig, from_dict
from warehouse_gen.errors import BadInputError, DatasetExistsError, WhgenError
from warehouse_gen.labelscene import label_scene
from warehouse_gen.seeding import label_rng
from warehouse_gen.store import (
    JOURNAL,
    LABELS_DIR,
    MANIFEST,
    SCHEMA_VERSION,
    LabelRecord,
    check_shard,
    config_digest,
    file_matches,
    label_file,
    read_draws,
    read_grid_and_index,
    read_journal,
    read_manifest,
    read_scenes,
    remove_temp_files,
    sha256_file,
    write_json_atomic,
    write_label_shard,
)

from .backends import runs_in_process
from .journalled import run_journalled
from .ticks import ticker


def preflight(directory: Path, manifest: dict, cfg) -> None:
    """Check the first scene with the label settings (transmitters, lights, materials,
    frequency) before anything is written."""
    if not manifest.get("shards"):
        raise WhgenError(f"{directory}: the dataset has no scene shards")
    first = directory / manifest["shards"][0]["file"]
    scene = read_scenes(first, [0])[0]
    draws = read_draws(first)
    missing = [name for name in cfg.uses_draws() if name not in draws]
    if missing:  # asked for what this dataset cannot give: bad input (exit code 2)
        raise BadInputError(
            f"{directory}: a {cfg.kind} label set placed per scene needs draws, but the scene "
            f"shards hold no draws/{missing[0]} (generate the dataset with the draws section on: "
            "docs/scene-model.md)"
        )
    cfg.check(label_scene(scene), scene.room_size_m, {k: v[0] for k, v in draws.items()})


def build_label_shard(directory, scene_rec: dict, name: str, cfg, root_seed, attrs, storage,
                      tick=None, threads: int = 1):  # fmt: skip
    """Label one scene shard (verified against its manifest checksum first); returns its record.

    ``storage`` is the dataset's :class:`~warehouse_gen.config.StorageConfig`; ``tick(scene
    file)``, if given, is called after each map (see :mod:`warehouse_gen.pipeline.ticks`);
    ``threads`` each map may use (the labels do not depend on it).
    """
    from raytrace import GridSpec

    directory = Path(directory)
    src = check_shard(directory / scene_rec["file"], scene_rec)
    grid_attrs, index = read_grid_and_index(src)
    grid = GridSpec.from_attrs(grid_attrs)
    scenes = read_scenes(src)
    draws = read_draws(src) if cfg.uses_draws() else {}
    fields = cfg.fields()
    maps = {k: np.empty((len(scenes),) + grid.shape, dtype) for k, (dtype, _) in fields.items()}
    for j, scene in enumerate(scenes):
        result = cfg.compute(label_scene(scene), grid, scene.room_size_m,
                             label_rng(root_seed, int(index[j])), threads=threads,
                             draws={k: v[j] for k, v in draws.items()})  # fmt: skip
        for k in maps:
            maps[k][j] = result[k]
        if tick is not None:
            tick(scene_rec["file"])
    rel = label_file(name, scene_rec["file"])
    path = directory / rel
    write_label_shard(path, fields, maps, index,
                      dict(attrs, scene_file=scene_rec["file"], scene_sha256=scene_rec["sha256"]),
                      storage)  # fmt: skip
    return LabelRecord(rel, scene_rec["file"], len(scenes), path.stat().st_size,
                       sha256_file(path), scene_rec["sha256"])  # fmt: skip


def threads_per_map(workers: int, in_process: bool, backend: str) -> int:
    """Threads each map may use: this machine's cores shared among the local workers (one
    per map on a cluster, whose workers share their own cores)."""
    if backend != "local":
        return 1
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return max(1, (cores or 1) // (1 if in_process else workers))


def _resume_candidates(entry: dict | None, journal: dict[str, dict]) -> dict[str, list[dict]]:
    """Records that may describe finished label shards, by scene file: the manifest's entry of
    the set (same settings) and the journal of an interrupted run. Journal records are keyed
    by their label file (``labels/<set>/<scene file>``); resuming looks them up by the scene
    file, which is what both kinds of record share."""
    out: dict[str, list[dict]] = {}
    for rec in [*(entry or {}).get("shards", []), *journal.values()]:
        scene = rec.get("scene_file") or Path(str(rec.get("file", ""))).name
        out.setdefault(scene, []).append(rec)
    return out


def _finished(out_dir: Path, scene_rec: dict, candidates: list[dict]) -> LabelRecord | None:
    """The record of a label shard that is complete on disk for the scene shard as it is now
    (the newest candidate first), or None: the shard must be (re)built."""
    for j in reversed(candidates):
        try:
            size, sha, samples = int(j["bytes"]), str(j["sha256"]), int(j["samples"])
        except (KeyError, TypeError, ValueError):
            continue
        # records from before scene_sha256 was kept cannot tell; the file's checksum still must
        if j.get("scene_sha256", scene_rec["sha256"]) != scene_rec["sha256"]:
            continue
        if file_matches(out_dir / scene_rec["file"], size, sha):
            rel = label_file(out_dir.name, scene_rec["file"])
            return LabelRecord(rel, scene_rec["file"], samples, size, sha, scene_rec["sha256"])
    return None


def dataset_storage(manifest: dict) -> StorageConfig:
    """The storage settings of a dataset, which its label shards are written with too (an
    imported dataset has none of its own: the defaults)."""
    return from_dict(StorageConfig, manifest.get("config", {}).get("storage", {}), "storage")


def label_dataset(
    directory,
    label_sets: dict,
    *,
    workers: int = 1,
    overwrite: bool = False,
    backend: str = "local",
    scheduler: str | None = None,
    on_plan: Callable[[str, list[dict], list[dict]], None] | None = None,
    on_shard: Callable[[str, LabelRecord], None] | None = None,
    on_map: Callable[[str, str], None] | None = None,
) -> dict:
    """Build every label set; returns the updated manifest (written after each complete set).

    Parameters
    ----------
    on_plan : callable(set name, scene shard records, records of the shards to build), optional
    on_shard : callable(set name, LabelRecord), optional
        Called as each label shard is written and journalled.
    on_map : callable(set name, scene file), optional
        Called as each map is computed (from a listener thread when workers are processes;
        see :mod:`warehouse_gen.pipeline.ticks`).
    """
    directory = Path(directory)
    manifest = read_manifest(directory)
    if workers < 1:
        raise WhgenError(f"workers must be >= 1, got {workers}")
    room = manifest["room_size_m"]
    storage = dataset_storage(manifest)
    # Every set's input first (bad input is reported before a refusal, and before any set is
    # built), then the sets that exist with other settings.
    for cfg in label_sets.values():
        preflight(directory, manifest, cfg)
    for name, cfg in label_sets.items():
        existing = manifest.get("labels", {}).get(name)
        digest = config_digest({"scenes": manifest["config_sha256"], **cfg.settings(room)})
        if existing and existing.get("config_sha256") != digest and not overwrite:
            raise DatasetExistsError(
                f"{directory / LABELS_DIR / name}: label set {name!r} exists with other "
                "settings; pass --overwrite or choose another --name"
            )
    for name, cfg in label_sets.items():
        settings = cfg.settings(room)
        digest = config_digest({"scenes": manifest["config_sha256"], **settings})
        existing = manifest.get("labels", {}).get(name)
        out_dir = directory / LABELS_DIR / name
        if (
            overwrite
            and out_dir.exists()
            and (existing is None or existing.get("config_sha256") != digest)
        ):
            shutil.rmtree(out_dir)
        remove_temp_files(out_dir)  # the folder is made with its first shard
        candidates = _resume_candidates(
            existing if existing and existing.get("config_sha256") == digest else None,
            read_journal(out_dir, digest),
        )
        done = {}
        for rec in manifest["shards"]:
            found = _finished(out_dir, rec, candidates.get(rec["file"], []))
            if found is not None:
                done[rec["file"]] = found
        todo = [rec for rec in manifest["shards"] if rec["file"] not in done]
        if on_plan:
            on_plan(name, manifest["shards"], todo)
        attrs = {
            "schema_version": SCHEMA_VERSION,
            "whgen_version": __version__,
            "label_name": name,
            "label_kind": cfg.kind,
            "label_settings_json": settings,
            "config_sha256": digest,
            "grid_json": manifest["grid"],
            "units_json": {name: unit for name, (_, unit) in cfg.fields().items()},
            **cfg.range_attrs(),
        }
        in_process = runs_in_process(len(todo), workers=workers, backend=backend,
                                     scheduler=scheduler)  # fmt: skip
        per_map = (lambda f, name=name: on_map(name, f)) if on_map else None
        with ticker(per_map, in_process=in_process) as tick:
            # absolute: worker processes (a reused joblib pool, a cluster) have their own cwd
            where = str(directory.absolute())
            threads = threads_per_map(workers, in_process, backend)
            jobs = [(where, rec, name, cfg, manifest["root_seed"], attrs, storage, tick, threads)
                    for rec in todo]  # fmt: skip
            for rec in run_journalled(
                build_label_shard, jobs, directory, out_dir, digest,
                workers=workers, backend=backend, scheduler=scheduler,
            ):  # fmt: skip
                done[rec.scene_file] = rec
                if on_shard:
                    on_shard(name, rec)
        manifest = read_manifest(directory)  # pick up label sets finished meanwhile
        manifest.setdefault("labels", {})[name] = {
            "kind": cfg.kind,
            "config_sha256": digest,
            "maps": {field: unit for field, (_, unit) in cfg.fields().items()},
            **settings,
            "shards": [done[r["file"]].to_dict() for r in manifest["shards"]],
        }
        write_json_atomic(directory / MANIFEST, manifest)
        (out_dir / JOURNAL).unlink(missing_ok=True)
    return manifest
