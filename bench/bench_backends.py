"""Shards per second on the same work: 1 local process, 2 local processes, a 2-worker Dask
cluster (scheduler and workers started here as separate processes on 127.0.0.1); then the
same for radio labels (default model) on ``--label-maps`` one-frame scenes, where "1 process"
is pinned to one core (a map otherwise uses every core's thread, see
``pipeline.labelling.threads_per_map``) and the default in-process run (threads) is printed
beside it.

    python bench/bench_backends.py [--shards 16] [--samples-per-shard 25] [--label-maps 6]

Prints ratios to the 1-process run measured in this run (the machine is shared and noisy),
and where a fresh worker process spends its first seconds: importing whgen, its first frame
(numba's start and the compiled loop loaded from its cache), a steady frame.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from warehouse_gen.config import DatasetConfig, RenderConfig, SequenceConfig, StorageConfig
from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


#: Run in a fresh interpreter: seconds to import the pipeline, to make the first and a second
#: default frame (what a new worker process pays before its first shard).
PROBE = """
import time
t0 = time.perf_counter()
from warehouse_gen.config import DatasetConfig
from warehouse_gen.pipeline.samples import make_sample
t1 = time.perf_counter()
make_sample(DatasetConfig(), 0)
t2 = time.perf_counter()
make_sample(DatasetConfig(), 1)
print(t1 - t0, t2 - t1, time.perf_counter() - t2)
"""


def timed(config, **kw) -> float:
    out = Path(tempfile.mkdtemp())
    try:
        t0 = time.perf_counter()
        generate_dataset(config, out / "ds", **kw)
        return time.perf_counter() - t0
    finally:
        shutil.rmtree(out)


def timed_labels(scenes: Path, one_core: bool = False, **kw) -> float:
    """Seconds to label a copy of the dataset ``scenes`` with the default radio set; with
    ``one_core`` this process is pinned to one core for the run."""
    out = Path(tempfile.mkdtemp()) / "ds"
    shutil.copytree(scenes, out)
    cores = os.sched_getaffinity(0)
    try:
        if one_core:
            os.sched_setaffinity(0, {min(cores)})
        sets = resolve_label_sets(read_manifest(out), kinds=["radio"])
        t0 = time.perf_counter()
        label_dataset(out, sets, **kw)
        return time.perf_counter() - t0
    finally:
        os.sched_setaffinity(0, cores)
        shutil.rmtree(out.parent)


def label_ratios(maps: int, resolution: int, scheduler: str) -> list[tuple[str, float]]:
    """(run, seconds) of labelling ``maps`` one-frame scenes: 1 process on one core, the same
    with its default threads, 2 processes, the Dask cluster at ``scheduler``."""
    config = DatasetConfig(
        sequences=SequenceConfig(scenes=maps, frames=1, test_fraction=0.0),
        render=RenderConfig(resolution=resolution),
        storage=StorageConfig(samples_per_shard=1),
    )
    scenes = Path(tempfile.mkdtemp()) / "scenes"
    try:
        generate_dataset(config, scenes)
        return [
            ("1 process, 1 core", timed_labels(scenes, one_core=True)),
            ("1 process, threads", timed_labels(scenes)),
            ("2 local processes", timed_labels(scenes, workers=2)),
            ("dask, 2 workers", timed_labels(scenes, scheduler=scheduler)),
        ]
    finally:
        shutil.rmtree(scenes.parent)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shards", type=int, default=16)
    ap.add_argument("--samples-per-shard", type=int, default=25)
    ap.add_argument("--label-maps", type=int, default=6, help="radio maps to label (0: none)")
    ap.add_argument("--label-resolution", type=int, default=64)
    args = ap.parse_args()
    config = DatasetConfig(
        sequences=SequenceConfig(
            scenes=args.shards, frames=args.samples_per_shard, test_fraction=0.0
        ),
        storage=StorageConfig(samples_per_shard=args.samples_per_shard),
    )
    n = args.shards
    t1 = timed(config, workers=1)
    t2 = timed(config, workers=2)
    port = free_port()
    sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", str(port),
                              "--dashboard-address", ":0", "--no-show"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    work = subprocess.Popen(["dask", "worker", f"tcp://127.0.0.1:{port}", "--nworkers", "2",
                             "--nthreads", "1", "--no-dashboard"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        from distributed import Client

        for _ in range(120):
            try:
                with Client(f"tcp://127.0.0.1:{port}", timeout=5) as c:
                    if len(c.scheduler_info()["workers"]) >= 2:
                        break
            except OSError:
                pass
            time.sleep(0.5)
        td = timed(config, scheduler=f"tcp://127.0.0.1:{port}")
        labels = []
        if args.label_maps:
            labels = label_ratios(args.label_maps, args.label_resolution, f"tcp://127.0.0.1:{port}")
    finally:
        for p in (work, sched):
            p.send_signal(signal.SIGINT)
        for p in (work, sched):
            p.wait(timeout=30)
    probe = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True,
                           check=True)  # fmt: skip
    imp, first, steady = map(float, probe.stdout.split())
    print(f"{n} shards of {args.samples_per_shard} default 128 px frames")
    print(
        f"a fresh worker: import {imp:.2f} s, first frame {first:.2f} s, then {steady:.3f} s/frame"
    )
    for label, t in (("1 local process", t1), ("2 local processes", t2), ("dask, 2 workers", td)):
        print(f"{label:<18} {n / t:6.2f} shards/s   ratio to 1 process {t1 / t:5.2f}")
    if labels:
        print(f"radio labels (default model), {args.label_maps} maps at {args.label_resolution} px")
        base = labels[0][1]
        for label, t in labels:
            print(
                f"{label:<20} {t / args.label_maps:6.2f} s/map   ratio to 1 process, 1 core {base / t:5.2f}"
            )


if __name__ == "__main__":
    main()
