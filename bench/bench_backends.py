"""Shards per second on the same work: 1 local process, 2 local processes, a 2-worker Dask
cluster (scheduler and workers started here as separate processes on 127.0.0.1).

    python bench/bench_backends.py [--shards 16]

Prints ratios to the 1-process run measured in this run (the machine is shared and noisy),
and where a fresh worker process spends its first seconds: importing whgen, its first frame
(numba's start and the compiled cast loaded from its cache, Embree's device), a steady frame.
"""

from __future__ import annotations

import argparse
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from warehouse_gen.config import DatasetConfig, SequenceConfig, StorageConfig
from warehouse_gen.pipeline import generate_dataset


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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shards", type=int, default=16)
    ap.add_argument("--samples-per-shard", type=int, default=25)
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
    finally:
        for p in (work, sched):
            p.send_signal(signal.SIGINT)
        for p in (work, sched):
            p.wait(timeout=30)
    code = (
        "import sys; sys.path.insert(0, %r); import bench_backends as b; print(*b.probe_start_up())"
    )
    probe = subprocess.run([sys.executable, "-c", code % str(Path(__file__).parent)],
                           capture_output=True, text=True, check=True)  # fmt: skip
    imp, first, steady = map(float, probe.stdout.split())
    print(f"{n} shards of {args.samples_per_shard} default 128 px frames")
    print(
        f"a fresh worker: import {imp:.2f} s, first frame {first:.2f} s, then {steady:.3f} s/frame"
    )
    for label, t in (("1 local process", t1), ("2 local processes", t2), ("dask, 2 workers", td)):
        print(f"{label:<18} {n / t:6.2f} shards/s   ratio to 1 process {t1 / t:5.2f}")


if __name__ == "__main__":
    main()
