"""Sample bookkeeping and the work of one scene shard (pure: config + task in, file out)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .config import DatasetConfig
from .depth import render_depth
from .seeding import sample_rng, sample_seed
from .sequence import SequenceSpec, sequence_spec
from .storage import ShardRecord, sha256_file, shard_name, write_scene_shard


@dataclass(frozen=True)
class SampleId:
    """Where global sample ``index`` sits: sequence ``sequence_id`` = ``base * (1 + variants) +
    variant``, frame ``frame`` of it."""

    index: int
    sequence_id: int
    base: int
    variant: int
    frame: int


def sample_id(config: DatasetConfig, index: int) -> SampleId:
    frames = config.sequences.frames
    seq, frame = divmod(int(index), frames)
    base, variant = divmod(seq, config.sequences_per_scene)
    return SampleId(int(index), seq, base, variant, frame)


def split_ranges(config: DatasetConfig) -> dict[str, tuple[int, int]]:
    """Global sample range ``[start, stop)`` of each split; test = the last base scenes."""
    per_base = config.sequences_per_scene * config.sequences.frames
    n_train = config.sequences.scenes - config.n_test_scenes
    ranges = {"train": (0, n_train * per_base)}
    if config.n_test_scenes:
        ranges["test"] = (n_train * per_base, config.sequences.scenes * per_base)
    return ranges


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


def make_sample(config: DatasetConfig, index: int, spec: SequenceSpec | None = None):
    """Scene and depth map of global sample ``index`` (exactly what the shard stores)."""
    sid = sample_id(config, index)
    if spec is None:
        spec = sequence_spec(config, sid.base, sid.variant)
    t = spec.time_s(sid.frame)
    scene = spec.scene_at(t, sample_rng(config.seed, index))
    depth = render_depth(scene, config.grid_spec())
    return sid, t, scene, depth


def build_scene_shard(config: DatasetConfig, task: ShardTask, out_dir, attrs: dict) -> ShardRecord:
    """Generate and write one shard; returns its manifest record. Deterministic in its inputs."""
    dtype = np.dtype(config.render.dtype)
    n = task.stop - task.start
    grid = config.grid_spec()
    depth = np.empty((n,) + grid.shape, dtype=dtype)
    meta = {k: np.empty(n, dtype=np.float64 if k == "time_s" else np.int64) for k in (
        "sample_index", "sequence_id", "base_scene", "variant", "frame_index", "time_s")}  # fmt: skip
    meta["seed"] = np.empty(n, dtype=np.uint64)
    scenes = []
    spec, spec_key = None, None
    for j, index in enumerate(range(task.start, task.stop)):
        sid = sample_id(config, index)
        if spec_key != (sid.base, sid.variant):
            spec, spec_key = sequence_spec(config, sid.base, sid.variant), (sid.base, sid.variant)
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
    write_scene_shard(path, depth, meta, scenes, shard_attrs, config.storage)
    return ShardRecord(task.file, task.split, n, task.start, path.stat().st_size, sha256_file(path))
