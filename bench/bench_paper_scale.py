"""The paper-scale datasets, stage by stage: wall time, CPU time, peak RSS per process, output.

Generates ``mapvit-stage1`` (10 000 linked frames) and ``mapvit-stage2`` (1 000 scenes) and
labels stage 2 with each of its preset's label sets (``tx-corner``, ``tx-center``, ``light``,
``heat``: the radio sets at their default multipath fidelity), each stage a ``whgen`` command
run as users run it. ``--scale`` shrinks the scene counts (stage 1 keeps its sequences of up to
200 frames) and the shard sizes with them (as many shards as at full scale, so the workers
share the work as they would there); every stage then prints its time per frame or map and the linear extrapolation of
its wall time to full scale (per-item cost x full item count: start-up is not scaled away,
so small scales overestimate).

    python bench/bench_paper_scale.py                          # full scale, --workers 2
    python bench/bench_paper_scale.py --scale 0.02 --out /tmp/ps
    python bench/bench_paper_scale.py --scale 0.002 --sets light heat   # what the tests run

CPU time is the command's and its worker processes' (user + system); peak RSS is the largest
resident size any one process of the stage reached (the command or one worker), sampled every
0.1 s. The machine's load changes wall times: compare stages within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

#: Full-scale sizes of the two presets (datasets.yaml): sequences x frames, and scenes, and
#: their samples per shard (20 and 10 shards).
STAGE1_SCENES, STAGE1_FRAMES, STAGE2_SCENES = 50, 200, 1000
STAGE1_SHARD, STAGE2_SHARD = 500, 100


def scaled(scale: float) -> dict:
    """Scene and frame counts of both presets at ``scale`` (at least 1 sequence of 5 frames
    and 2 stage-2 scenes, so that every stage has work), and shard sizes scaled with them so
    that the workers share about as many shards as at full scale."""
    frames_total = max(5, round(STAGE1_SCENES * STAGE1_FRAMES * scale))
    s1 = max(1, round(STAGE1_SCENES * scale))
    return {
        "stage1_scenes": s1,
        "stage1_frames": max(5, min(STAGE1_FRAMES, round(frames_total / s1))),
        "stage2_scenes": max(2, round(STAGE2_SCENES * scale)),
        "stage1_shard": max(5, round(STAGE1_SHARD * scale)),
        "stage2_shard": max(1, round(STAGE2_SHARD * scale)),
    }


class Sampler(threading.Thread):
    """Polls a process tree: the largest RSS and the last CPU time seen of every process."""

    def __init__(self, pid: int):
        super().__init__(daemon=True)
        import psutil

        self.root, self.psutil = psutil.Process(pid), psutil
        self.rss, self.cpu, self.done = {}, {}, threading.Event()

    def run(self):
        while not self.done.is_set():
            try:
                procs = [self.root] + self.root.children(recursive=True)
            except self.psutil.Error:
                procs = []
            for p in procs:
                try:
                    self.rss[p.pid] = max(self.rss.get(p.pid, 0), p.memory_info().rss)
                    t = p.cpu_times()
                    self.cpu[p.pid] = t.user + t.system
                except self.psutil.Error:
                    pass
            self.done.wait(0.1)


def run_stage(args: list[str]) -> dict:
    """Run ``python -m warehouse_gen.cli ARGS``; wall, CPU and peak RSS of its process tree."""
    cmd = [sys.executable, "-m", "warehouse_gen.cli", *args]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    sampler = Sampler(proc.pid)
    sampler.start()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    sampler.done.set()
    sampler.join()
    err = proc.stderr.read().decode(errors="replace")
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{err}")
    waited = usage.ru_utime + usage.ru_stime  # the command and the workers it waited for
    return {
        "wall_s": wall,
        "cpu_s": max(waited, sum(sampler.cpu.values())),
        "peak_rss_mib": max(sampler.rss.values(), default=0) / 2**20,
        "processes": len(sampler.rss),
    }


def size_mib(path: Path) -> float:
    files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
    return sum(p.stat().st_size for p in files) / 2**20


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0, help="fraction of the paper's sizes")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="keep the datasets here")
    ap.add_argument("--sets", nargs="+", default=None, help="label sets (default: all)")
    ap.add_argument("--json", type=Path, default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    if not 0 < args.scale <= 1:
        ap.error("--scale must lie in (0, 1]")
    n = scaled(args.scale)
    root = args.out or Path(tempfile.mkdtemp(prefix="whgen-paper-"))
    root.mkdir(parents=True, exist_ok=True)
    s1, s2 = root / "mapvit-stage1", root / "mapvit-stage2"
    for d in (s1, s2):
        shutil.rmtree(d, ignore_errors=True)
    w = ["--workers", str(args.workers)]
    rows = []

    def stage(name, cmd, out, items, full_items, unit):
        r = run_stage(cmd)
        r.update(stage=name, items=items, unit=unit, output_mib=size_mib(out))
        r["ms_per_item"] = 1e3 * r["wall_s"] / items
        r["full_scale_s"] = r["wall_s"] / items * full_items
        rows.append(r)
        print(f"  {name:<18} {items:>6} {unit:<7} {r['wall_s']:8.1f} s  done", flush=True)

    print(f"whgen paper-scale benchmark, scale {args.scale:g}, {args.workers} workers, in {root}")
    frames1 = n["stage1_scenes"] * n["stage1_frames"]
    stage("scenes stage 1", ["scenes", "--preset", "mapvit-stage1", "--out", str(s1), *w,
                             f"sequences.scenes={n['stage1_scenes']}",
                             f"sequences.frames={n['stage1_frames']}",
                             f"storage.samples_per_shard={n['stage1_shard']}"],
          s1, frames1, STAGE1_SCENES * STAGE1_FRAMES, "frames")  # fmt: skip
    stage("scenes stage 2", ["scenes", "--preset", "mapvit-stage2", "--out", str(s2), *w,
                             f"sequences.scenes={n['stage2_scenes']}",
                             f"storage.samples_per_shard={n['stage2_shard']}"],
          s2, n["stage2_scenes"], STAGE2_SCENES, "scenes")  # fmt: skip
    sets = json.loads((s2 / "manifest.json").read_text())["config"]["labels"]
    for name in args.sets or list(sets):
        if name not in sets:
            raise SystemExit(f"mapvit-stage2 has no label set {name!r} (has: {', '.join(sets)})")
        stage(f"labels {name}", ["label", str(s2), "--name", name, *w],
              s2 / "labels" / name, n["stage2_scenes"], STAGE2_SCENES, "maps")  # fmt: skip
    report(rows, args)
    if args.json:
        args.json.write_text(json.dumps({"scale": args.scale, "workers": args.workers,
                                         "sizes": n, "stages": rows}, indent=1))  # fmt: skip
    if args.out is None:
        shutil.rmtree(root, ignore_errors=True)
    return rows


def report(rows: list[dict], args) -> None:
    print()
    print(f"{'stage':<18} {'items':>13} {'wall s':>8} {'CPU s':>8} {'CPU/wall':>8} "
          f"{'peak RSS MiB':>12} {'output MiB':>10} {'ms/item':>8} {'full-scale s':>12}")  # fmt: skip
    for r in rows:
        print(f"{r['stage']:<18} {r['items']:>6} {r['unit']:<6} {r['wall_s']:8.1f} "
              f"{r['cpu_s']:8.1f} {r['cpu_s'] / r['wall_s']:8.2f} {r['peak_rss_mib']:12.0f} "
              f"{r['output_mib']:10.1f} {r['ms_per_item']:8.1f} {r['full_scale_s']:12.0f}")  # fmt: skip
    wall = sum(r["wall_s"] for r in rows)
    full = sum(r["full_scale_s"] for r in rows)
    top = max(rows, key=lambda r: r["full_scale_s"])
    print(f"{'total':<18} {'':>13} {wall:8.1f} {sum(r['cpu_s'] for r in rows):8.1f}"
          f"{'':>41}{full:12.0f}")  # fmt: skip
    print(
        f"full scale on {args.workers} workers, extrapolated: {full / 60:.1f} min "
        f"(target 15 min); largest stage: {top['stage']} ({top['full_scale_s'] / full:.0%})"
    )


if __name__ == "__main__":
    main()
