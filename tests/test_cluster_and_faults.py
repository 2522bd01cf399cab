"""Tier 4: a real Dask cluster, SIGKILL at random moments and resume, disk full.

The cluster test starts ``dask scheduler`` and ``dask worker --nworkers 2`` as separate processes
on 127.0.0.1 and shuts them down at the end. Kill tests run ``whgen scenes`` / ``whgen label`` in
a subprocess, SIGKILL it after a random delay, run the same command again and compare with an
uninterrupted run.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from warehouse_gen.errors import WhgenError
from warehouse_gen.pipeline import generate_dataset
from warehouse_gen.store import MANIFEST

from .conftest import shard_arrays, tiny_config

#: Random kill delays [s] tried per test (seeded, so the test is deterministic in what it tries).
KILL_POINTS = 5
WHGEN = [sys.executable, "-m", "warehouse_gen.cli"]


def assert_same_shard_arrays(a: Path, b: Path):
    ra, rb = shard_arrays(a), shard_arrays(b)
    assert ra.keys() == rb.keys()
    for k in ra:
        np.testing.assert_array_equal(ra[k], rb[k], err_msg=str(k))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def presets(tmp_path):
    """The default warehouse at 32 px: 64 samples in 32 shards, so that kills land mid-run."""
    path = tmp_path / "presets.yaml"
    path.write_text(
        "presets:\n  k:\n    seed: 5\n"
        "    sequences: {scenes: 8, frames: 8, test_fraction: 0.25}\n"
        "    render: {resolution: 32}\n    storage: {samples_per_shard: 2}\n"
        "    labels: {r: {sbr_rays: 2000}}\n"
    )
    return path


def whgen(*args, **kw):
    return subprocess.run(
        [*WHGEN, *map(str, args)], capture_output=True, text=True, timeout=300, **kw
    )


@pytest.mark.slow
def test_dask_cluster_gives_the_same_dataset(tmp_path, presets):
    pytest.importorskip("distributed")
    port = free_port()
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__DAEMON="False")
    sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
                              "--dashboard-address", ":0", "--no-show"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)  # fmt: skip
    worker = subprocess.Popen(["dask", "worker", f"tcp://127.0.0.1:{port}", "--nworkers", "2",
                               "--nthreads", "1", "--no-dashboard", "--memory-limit", "2GB"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)  # fmt: skip
    try:
        from distributed import Client

        deadline = time.time() + 60
        while True:
            try:
                with Client(f"tcp://127.0.0.1:{port}", timeout=5) as c:
                    if len(c.scheduler_info()["workers"]) >= 2:
                        break
            except OSError:
                pass
            assert time.time() < deadline, "the Dask cluster did not come up"
            time.sleep(0.5)
        local, remote = tmp_path / "local", tmp_path / "remote"
        assert (
            whgen("scenes", "--preset", "k", "--presets", presets, "--out", local).returncode == 0
        )
        r = whgen("scenes", "--preset", "k", "--presets", presets, "--out", remote,
                  "--scheduler", f"tcp://127.0.0.1:{port}")  # fmt: skip
        assert r.returncode == 0, r.stderr
        assert_same_shard_arrays(local, remote)
        r = whgen("label", remote, "--scheduler", f"tcp://127.0.0.1:{port}")
        assert r.returncode == 0, r.stderr
        assert whgen("label", local, "--workers", 2).returncode == 0
        assert_same_shard_arrays(local, remote)
        assert whgen("verify", remote).returncode == 0
    finally:
        for p in (worker, sched):
            p.send_signal(signal.SIGINT)
        for p in (worker, sched):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


def test_unreachable_scheduler_is_a_clear_error(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    # nobody listens: refused at once, so a quarter second of retries is plenty
    monkeypatch.setattr("warehouse_gen.pipeline.backends.SCHEDULER_TIMEOUT_S", 0.25)
    with pytest.raises(WhgenError, match="cannot reach the Dask scheduler"):
        generate_dataset(tiny_config(), tmp_path / "x", scheduler=f"tcp://127.0.0.1:{free_port()}")


@pytest.mark.slow
def test_sigkill_at_random_moments_then_resume(tmp_path, presets):
    ref = tmp_path / "ref"
    assert whgen("scenes", "--preset", "k", "--presets", presets, "--out", ref).returncode == 0
    assert whgen("label", ref).returncode == 0
    rng = np.random.default_rng(0)
    passed = interrupted = 0
    for i in range(KILL_POINTS):
        out = tmp_path / f"run{i}"
        for stage in ("scenes", "label"):
            args = (
                ["scenes", "--preset", "k", "--presets", presets, "--out", out]
                if stage == "scenes"
                else ["label", out]
            )
            delay = float(rng.uniform(0.4, 1.0) if stage == "scenes" else rng.uniform(0.5, 2.5))
            proc = subprocess.Popen(
                [*WHGEN, *map(str, args)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
            time.sleep(delay)
            interrupted += proc.poll() is None  # still running: the kill lands mid-run
            proc.send_signal(signal.SIGKILL)
            proc.wait()
            again = whgen(*args)
            assert again.returncode == 0, again.stderr
        assert not [p for p in out.rglob("*") if ".tmp" in p.name]
        assert not list(out.rglob(".whgen-progress.jsonl"))
        assert_same_shard_arrays(ref, out)
        m_ref = json.loads((ref / MANIFEST).read_text())
        m_out = json.loads((out / MANIFEST).read_text())
        assert [s["sha256"] for s in m_ref["shards"]] == [s["sha256"] for s in m_out["shards"]]
        passed += 1
    assert passed == KILL_POINTS
    assert interrupted >= KILL_POINTS  # at least half of the 2 x KILL_POINTS kills hit a live run


def test_disk_full_leaves_no_partial_shard_and_the_manifest_untouched(tmp_path, monkeypatch):
    out = tmp_path / "ds"
    config = tiny_config()
    generate_dataset(config, out)
    before = (out / MANIFEST).read_bytes()
    victim = out / "train-00002-of-00004.h5"
    victim.unlink()

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("os.fsync", full)  # every writer fsyncs before its rename
    with pytest.raises(OSError, match="No space left"):
        generate_dataset(config, out)
    assert not victim.exists()
    assert not [p for p in out.iterdir() if ".tmp" in p.name]
    assert not (out / MANIFEST).exists() or (out / MANIFEST).read_bytes() == before
    monkeypatch.undo()
    m = generate_dataset(config, out)
    assert (out / MANIFEST).read_bytes() == before and m["n_samples"] == config.n_samples


def test_unwritable_output_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    from warehouse_gen.errors import DatasetExistsError

    with pytest.raises(DatasetExistsError, match="not a directory"):
        generate_dataset(tiny_config(), blocker)
    with pytest.raises(OSError):
        generate_dataset(tiny_config(), blocker / "sub")


def test_worker_version_mismatch_is_detected(tmp_path, monkeypatch):
    """The client pretends to be another whgen; the (real, local) workers run this one."""
    pytest.importorskip("distributed")
    import warehouse_gen

    monkeypatch.setattr(warehouse_gen, "__version__", "0.0.0-other")
    with pytest.raises(WhgenError, match="whgen version mismatch: this client runs 0.0.0-other"):
        generate_dataset(tiny_config(), tmp_path / "x", backend="dask", workers=1)
    assert not (tmp_path / "x" / MANIFEST).exists()
