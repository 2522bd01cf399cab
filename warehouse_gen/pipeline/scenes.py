"""Run a dataset: plan shards, skip finished ones, build the rest in parallel, write the manifest.

Crash safety: every shard is written under a temporary name and renamed when complete; each
finished shard is recorded (with its sha256) in a journal; the manifest is written last. A run
started again with the same config verifies journalled shards and builds only what is missing.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from warehouse_gen import __version__
from warehouse_gen.config import DatasetConfig
from warehouse_gen.errors import WhgenError
from warehouse_gen.generation import area_rects_m, draw_rows, scene_draws, sequence_spec
from warehouse_gen.seeding import sample_seed
from warehouse_gen.store import (
    JOURNAL,
    MANIFEST,
    SCENE_UNITS,
    SCHEMA_VERSION,
    ShardRecord,
    build_manifest,
    carry_labels,
    claim_output,
    config_digest,
    draw_fields,
    draw_units,
    file_matches,
    previous_manifest,
    sha256_file,
    shard_name,
    write_json_atomic,
    write_scene_shard,
)

from .journalled import run_journalled
from .samples import make_sample, sample_id, split_ranges


def dataset_attrs(config: DatasetConfig, preset: str | None) -> dict:
    """Attributes written into every scene shard (and mirrored in the manifest)."""
    resolved = config.to_dict()
    room = config.room
    return {
        "schema_version": SCHEMA_VERSION,
        "whgen_version": __version__,
        "preset": preset or "",
        "root_seed": config.seed,
        "config_json": resolved,
        "config_sha256": config_digest(resolved),
        "grid_json": config.grid_spec().to_attrs(),
        "room_size_m": [room.size_x_m, room.size_y_m, room.height_m],
        "areas_m_json": {
            k: v.tolist()
            for k, v in area_rects_m(config.areas, room.size_x_m, room.size_y_m).items()
        },
        "units_json": SCENE_UNITS | draw_units(config.draws),
    }


@dataclass(frozen=True)
class ShardTask:
    """One unit of work: global samples ``[start, stop)`` of ``split`` into shard ``index``."""

    split: str
    index: int
    count: int
    start: int
    stop: int

    @property
    def file(self) -> str:
        return shard_name(self.split, self.index, self.count)


def plan_shards(config: DatasetConfig) -> list[ShardTask]:
    per = config.storage.samples_per_shard
    tasks = []
    for split, (start, stop) in split_ranges(config).items():
        count = -(-(stop - start) // per)
        for k in range(count):
            a = start + k * per
            tasks.append(ShardTask(split, k, count, a, min(a + per, stop)))
    return tasks


def build_scene_shard(config: DatasetConfig, task: ShardTask, out_dir, attrs: dict) -> ShardRecord:
    """Generate and write one shard; returns its manifest record. Deterministic in its inputs."""
    dtype = np.dtype(config.render.dtype)
    n = task.stop - task.start
    grid = config.grid_spec()
    depth = np.empty((n,) + grid.shape, dtype=dtype)
    meta = {k: np.empty(n, dtype=np.float64 if k == "time_s" else np.int64) for k in (
        "sample_index", "sequence_id", "base_scene", "variant", "frame_index", "time_s")}  # fmt: skip
    meta["seed"] = np.empty(n, dtype=np.uint64)
    draws = {name: np.empty((n,) + tail) for name, (_, tail) in draw_fields(config.draws).items()}
    scenes = []
    spec, spec_key, rows = None, None, {}
    for j, index in enumerate(range(task.start, task.stop)):
        sid = sample_id(config, index)
        if spec_key != (sid.base, sid.variant):
            spec, spec_key = sequence_spec(config, sid.base, sid.variant), (sid.base, sid.variant)
            if draws:
                rows = draw_rows(config, scene_draws(config, spec, sid.base, sid.variant))
        for name, row in rows.items():
            draws[name][j] = row
        _, t, scene, d = make_sample(config, index, spec)
        depth[j] = d
        scenes.append(scene)
        meta["sample_index"][j] = index
        meta["sequence_id"][j] = sid.sequence_id
        meta["base_scene"][j] = sid.base
        meta["variant"][j] = sid.variant
        meta["frame_index"][j] = sid.frame
        meta["time_s"][j] = t
        meta["seed"][j] = sample_seed(config.seed, index)
    shard_attrs = dict(attrs, split=task.split, shard_index=task.index, shard_count=task.count,
                       first_sample=task.start)  # fmt: skip
    path = Path(out_dir) / task.file
    write_scene_shard(path, depth, meta, scenes, shard_attrs, config.storage, draws)
    return ShardRecord(task.file, task.split, n, task.start, path.stat().st_size, sha256_file(path))


def _verified(out: Path, tasks: list[ShardTask], journal: dict) -> dict[str, ShardRecord]:
    done = {}
    for task in tasks:
        rec = journal.get(task.file)
        if rec is not None and file_matches(out / task.file, rec.get("bytes"), rec.get("sha256")):
            done[task.file] = ShardRecord(
                task.file,
                task.split,
                task.stop - task.start,
                task.start,
                rec["bytes"],
                rec["sha256"],
            )
    return done


def generate_dataset(
    config: DatasetConfig,
    out_dir,
    *,
    preset: str | None = None,
    workers: int = 1,
    overwrite: bool = False,
    backend: str = "local",
    scheduler: str | None = None,
    on_plan: Callable[[int, int], None] | None = None,
    on_shard: Callable[[ShardRecord], None] | None = None,
) -> dict:
    """Generate the scene dataset of ``config`` into ``out_dir``; returns the manifest.

    Parameters
    ----------
    workers : int
        joblib worker processes (1 runs in this process). Output bytes do not depend on it.
    overwrite : bool
        Replace a different dataset in ``out_dir`` (only whgen's own files are deleted).
    backend, scheduler : see :func:`warehouse_gen.pipeline.backends.run_tasks` (``dask`` needs a
        directory every worker can write to).
    on_plan : callable(total_shards, shards_to_build), optional
    on_shard : callable(ShardRecord), optional
        Called in the parent process as each shard finishes (progress bars).
    """
    if workers < 1:
        raise WhgenError(f"workers must be >= 1, got {workers}")
    out = Path(out_dir)
    attrs = dataset_attrs(config, preset)
    digest = attrs["config_sha256"]
    journal = claim_output(out, digest, overwrite)
    old = previous_manifest(out)  # same config (claim_output refused others); its labels stay
    tasks = plan_shards(config)
    done = _verified(out, tasks, journal)
    todo = [t for t in tasks if t.file not in done]
    if on_plan:
        on_plan(len(tasks), len(todo))
    # An existing manifest of this config stays until the new one replaces it: it still holds
    # the checksums of the good shards if this run is interrupted too.
    # absolute: worker processes (a reused joblib pool, a cluster) have their own cwd
    jobs = [(config, t, str(out.absolute()), attrs) for t in todo]
    for rec in run_journalled(
        build_scene_shard,
        jobs,
        out,
        out,
        digest,
        workers=workers,
        backend=backend,
        scheduler=scheduler,
    ):
        done[rec.file] = rec
        if on_shard:
            on_shard(rec)
    manifest = _manifest(config, attrs, [done[t.file] for t in tasks])
    manifest["labels"] = carry_labels(old, manifest["shards"])
    write_json_atomic(out / MANIFEST, manifest)
    (out / JOURNAL).unlink(missing_ok=True)
    return manifest


def _manifest(config: DatasetConfig, attrs: dict, records: list[ShardRecord]) -> dict:
    splits = {}
    for split, (start, stop) in split_ranges(config).items():
        n = stop - start
        splits[split] = {
            "samples": n,
            "sequences": n // config.sequences.frames,
            "shards": sum(1 for r in records if r.split == split),
        }
    return build_manifest(
        attrs,
        records,
        depth_dtype=config.render.dtype,
        frames_per_sequence=config.sequences.frames,
        n_samples=config.n_samples,
        splits=splits,
    )
