"""Tier 4 (library side): shards, manifest, determinism, resume, refusal to overwrite."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from warehouse_gen.errors import DatasetExistsError
from warehouse_gen.generation import sequence_spec
from warehouse_gen.geometry import render_depth
from warehouse_gen.pipeline import (
    generate_dataset,
    label_dataset,
    make_sample,
    plan_shards,
    resolve_label_sets,
)
from warehouse_gen.seeding import sample_rng
from warehouse_gen.store import (
    JOURNAL,
    MANIFEST,
    TMP_NAME,
    read_manifest,
    read_scenes,
    sha256_file,
)

from .conftest import TINY, shard_arrays, tiny_config


def test_manifest_and_shard_contents(tmp_path, tiny):
    m = generate_dataset(tiny, tmp_path / "ds", preset="tiny")
    ds = tmp_path / "ds"
    assert [s["file"] for s in m["shards"]] == [t.file for t in plan_shards(tiny)]
    assert m["n_samples"] == 24 and m["splits"]["train"]["samples"] == 16
    assert m["splits"]["test"]["sequences"] == 2  # one base scene and its variant
    for rec in m["shards"]:
        path = ds / rec["file"]
        assert path.stat().st_size == rec["bytes"] and sha256_file(path) == rec["sha256"]
    assert not (ds / JOURNAL).exists() and not [p for p in ds.iterdir() if TMP_NAME.search(p.name)]
    on_disk = json.loads((ds / MANIFEST).read_text())
    assert on_disk["config"]["racks"]["rows"] == 2 and on_disk["root_seed"] == 7
    with h5py.File(ds / "train-00000-of-00004.h5", "r") as f:
        assert f["depth"].shape == (5, 32, 32) and f["depth"].dtype == np.float32
        assert f["depth"].chunks == (1, 32, 32) and f["depth"].fletcher32
        assert f["depth"].compression == "gzip" and f["depth"].shuffle
        assert f["frame_index"][...].tolist() == [0, 1, 2, 3, 0]
        assert f["sequence_id"][...].tolist() == [0, 0, 0, 0, 1]
        assert f["geometry/boxes"].shape[1:] == (2, 3)
        assert json.loads(f.attrs["config_json"])["seed"] == 7
        assert json.loads(f.attrs["grid_json"])["nx"] == 32
        depth = f["depth"][...]
        assert 0 <= depth.min() and depth.max() <= 1
        np.testing.assert_allclose(np.diff(f["time_s"][:4]), tiny.sequences.dt_s)


def test_round_trip_rebuilds_the_exact_scene(tmp_path, tiny):
    generate_dataset(tiny, tmp_path)
    path = tmp_path / "test-00001-of-00002.h5"
    with h5py.File(path, "r") as f:
        stored = f["depth"][...]
        index = f["sample_index"][...]
    for j, scene in enumerate(read_scenes(path)):
        np.testing.assert_array_equal(render_depth(scene, tiny.grid_spec()), stored[j])
        _, _, direct, _ = make_sample(tiny, int(index[j]))
        np.testing.assert_array_equal(direct.boxes, scene.boxes)


def noisy_config():
    """:func:`tiny_config` with per-frame fill noise (a draw per sample) and frames 0.25 s apart."""
    return tiny_config(sequences={**TINY["sequences"], "dt_s": 0.25}, goods={"noise_std": 0.05})


def test_bytes_do_not_depend_on_worker_count(tmp_path):
    a = generate_dataset(noisy_config(), tmp_path / "w1", workers=1)
    b = generate_dataset(noisy_config(), tmp_path / "w2", workers=2)
    assert [s["sha256"] for s in a["shards"]] == [s["sha256"] for s in b["shards"]]
    ra, rb = shard_arrays(tmp_path / "w1"), shard_arrays(tmp_path / "w2")
    assert ra.keys() == rb.keys()
    for key in ra:
        np.testing.assert_array_equal(ra[key], rb[key])


def test_each_sample_is_its_sequence_at_t0_plus_frame_dt_with_its_own_noise(tmp_path):
    """Every stored sample: ``time_s = t0 + frame dt`` of its sequence, the depth that scene at
    that time with its own noise draw renders (rebuilt here from the stored time, not through
    the pipeline), and ``seed`` the first state word of ``SeedSequence(root, (2, index))``."""
    cfg = noisy_config()
    generate_dataset(cfg, tmp_path)
    arrays = shard_arrays(tmp_path)
    noise_seen = False
    for shard in sorted({f for f, _ in arrays}):
        a = {name: arrays[(shard, name)] for f, name in arrays if f == shard}
        for j, index in enumerate(a["sample_index"].tolist()):
            spec = sequence_spec(cfg, int(a["base_scene"][j]), int(a["variant"][j]))
            assert a["time_s"][j] == spec.t0_s + cfg.sequences.dt_s * int(a["frame_index"][j])
            scene = spec.scene_at(float(a["time_s"][j]), sample_rng(cfg.seed, index))
            np.testing.assert_array_equal(render_depth(scene, cfg.grid_spec()), a["depth"][j])
            clean = render_depth(spec.scene_at(float(a["time_s"][j])), cfg.grid_spec())
            noise_seen |= not np.array_equal(clean, a["depth"][j])
            word = np.random.SeedSequence(cfg.seed, spawn_key=(2, index)).generate_state(
                1, np.uint64
            )
            assert a["seed"][j] == word[0]
    assert noise_seen  # the fill noise shows in the depth, so its draw is checked too


def test_every_shard_is_written_under_a_temporary_name_then_renamed(tmp_path, monkeypatch):
    """No HDF5 file is ever opened for writing under its final name (scene shards, label
    shards): a run killed mid-write leaves a temporary file, never a half shard that looks
    done."""
    written, real = [], h5py.File

    class Recording(real):
        def __init__(self, name, mode="r", *args, **kwargs):
            if mode != "r":
                written.append(Path(name).name)
            super().__init__(name, mode, *args, **kwargs)

    monkeypatch.setattr(h5py, "File", Recording)
    out = tmp_path / "ds"
    generate_dataset(tiny_config(), out)
    label_dataset(out, resolve_label_sets(read_manifest(out), kinds=["light", "heat"]))
    n_scene = len(read_manifest(out)["shards"])  # each written as a scene, a light, a heat shard
    assert len(written) == 3 * n_scene and all(TMP_NAME.search(n) for n in written), written


def test_seed_changes_the_data(tmp_path, tiny):
    a = generate_dataset(tiny, tmp_path / "a")
    b = generate_dataset(tiny_config(seed=8), tmp_path / "b")
    assert a["shards"][0]["sha256"] != b["shards"][0]["sha256"]


def test_resume_rebuilds_only_the_deleted_shard(tmp_path, tiny):
    first = generate_dataset(tiny, tmp_path)
    victim = tmp_path / first["shards"][2]["file"]
    victim.unlink()
    # what a killed writer leaves: its own temporary name (see warehouse_gen.store.files.temp_path)
    leftover = tmp_path / "test-00000-of-00002.h5.tmp-123-abcd"
    leftover.write_bytes(b"half a shard")
    plan = {}
    built = []
    again = generate_dataset(tiny, tmp_path, on_plan=lambda total, todo: plan.update(total=total, todo=todo),
                             on_shard=lambda rec: built.append(rec.file))  # fmt: skip
    assert plan == {"total": 6, "todo": 1} and built == [victim.name]
    assert again == first
    assert not leftover.exists()


def test_an_interrupted_run_resumes_from_its_journal(tmp_path, tiny):
    class Stop(Exception):
        pass

    built = []

    def stop_after_two(rec):
        built.append(rec.file)
        if len(built) == 2:
            raise Stop

    with pytest.raises(Stop):
        generate_dataset(tiny, tmp_path, on_shard=stop_after_two)
    assert not (tmp_path / MANIFEST).exists() and (tmp_path / JOURNAL).exists()
    plan = {}
    m = generate_dataset(tiny, tmp_path, on_plan=lambda total, todo: plan.update(todo=todo))
    assert plan["todo"] == 4
    fresh = generate_dataset(tiny, tmp_path / "fresh")
    assert m["shards"] == fresh["shards"]


def test_a_corrupted_shard_is_rebuilt_on_rerun(tmp_path, tiny):
    m = generate_dataset(tiny, tmp_path)
    path = tmp_path / m["shards"][0]["file"]
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    plan = {}
    again = generate_dataset(tiny, tmp_path, on_plan=lambda total, todo: plan.update(todo=todo))
    assert plan["todo"] == 1 and again == m


def test_refuses_to_overwrite_a_different_dataset(tmp_path, tiny):
    generate_dataset(tiny, tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(DatasetExistsError, match="--overwrite"):
        generate_dataset(tiny_config(seed=99), tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    (tmp_path / "labels" / "old").mkdir(parents=True)
    (tmp_path / "labels" / "old" / "train-00000-of-00004.h5").write_bytes(b"stale")
    m = generate_dataset(tiny_config(seed=99), tmp_path, overwrite=True)
    assert m["root_seed"] == 99 and not (tmp_path / "labels").exists()


def test_refuses_a_foreign_non_empty_directory(tmp_path, tiny):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(DatasetExistsError, match="not empty"):
        generate_dataset(tiny, tmp_path)
    generate_dataset(tiny, tmp_path, overwrite=True)
    assert (tmp_path / "notes.txt").read_text() == "mine"  # overwrite deletes only whgen files


#: Memory a task keeps (MB): above loky's 300 MB leak guard, so the worker is replaced.
HELD_MB = 360
_held = []


def _hold_memory(i):
    """A task of over a second (loky checks a worker's memory at most once a second, against
    its size after the first task) whose process keeps HELD_MB more after it returns (as a
    radio worker keeps its scene, photon maps and compiled loops)."""
    import time

    _held.append(np.ones(HELD_MB * 2**20 // 8))
    time.sleep(1.1)
    return i


def test_joblib_finds_psutil_to_stop_its_workers_on_ctrl_c():
    """psutil is one of whgen's own dependencies and joblib's process pool (loky) finds it: its
    fallback without psutil can fail to kill the workers on Ctrl-C (seen: a label run hung 14
    minutes on exit while its workers went on writing shards the manifest never listed)."""
    import tomllib

    from joblib.externals.loky.backend import utils

    pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
    deps = tomllib.loads(pyproject.read_text(encoding="utf-8"))["project"]["dependencies"]
    assert any(d.split(">")[0].split("=")[0].strip() == "psutil" for d in deps), deps
    assert utils.psutil is not None


@pytest.mark.slow
def test_replacing_a_big_worker_is_not_a_warning_to_the_user(recwarn):
    """joblib's pool replaces a worker whose memory grew by 300 MB and warns when tasks are
    waiting: routine for radio workers, so whgen's local backend keeps it quiet, and every
    task still runs once."""
    from warehouse_gen.pipeline import run_tasks

    done = sorted(run_tasks(_hold_memory, [(i,) for i in range(6)], workers=2))
    assert done == list(range(6))
    assert not [w for w in recwarn if "A worker stopped" in str(w.message)]
