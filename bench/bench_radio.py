"""Radio labelling cost: seconds per map, where the time goes, and throughput against raw Embree.

For each resolution, labels one default warehouse scene (corner transmitter) with the default
model, recording every ray batch the labeller hands to Embree (first hits, local-frame casts,
occlusion queries); then casts exactly those batches again with the bare embreex calls on the
same scene. ``throughput ratio`` = raw Embree time / labeller time = (rays per second inside the
labeller) / (raw embreex rays per second); 1.0 would mean zero work outside Embree. Also prints
the time of each stage, the time without the channel maps (``channel=False``, in pairs with the
default runs, ABBA order; the cost is the median over the pairs of the pair's ratio, with the
range), the map time on 2 threads (the same map: threads share its Monte-Carlo chunks,
plane-image sequences and diffraction blocks; one 2-thread map after each pair, the speed-up the
median over the rounds of the pair's one-thread map over it, with each threaded stage's own
speed-up), the Monte-Carlo noise between two seeds over the valid cells without line of sight
(median and 95th percentile of |difference|), where that noise comes from (a third map with the
first seed that changes only the final gather's random stream: the gather's share; the rest is
the forward rays'; and the noise of the open cells and of those under cover, whose upward
clearance is below half the receiver slab), and the cost of the Monte-Carlo part against the
rest. Timings on shared machines are noisy: compare the ratios measured in one run.

    python bench/bench_radio.py [--resolutions 128 256] [--repeat 2] [--sbr-rays N] [--gather-rays K]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import time

import numpy as np

from labels import receiver_points
from labels.radio import RadioConfig, Transmitter, label_radio
from labels.radio.local_mean import upward_clearance_m
from labels.radio.receiver_plane import under_cover
from warehouse_gen.config import DatasetConfig, RenderConfig
from warehouse_gen.generation import sequence_spec
from warehouse_gen.labelscene import label_scene

#: Stages timed: (label, module, function).
STAGES = (
    ("direct", "labels.radio.solver", "direct_paths"),
    ("images", "labels.radio.solver", "image_paths"),
    ("forward rays", "labels.radio.multipath", "forward_pass"),
    ("gather", "labels.radio.multipath", "gather_diffuse"),
    ("diffraction", "labels.radio.solver", "diffraction"),
)


class CastRecorder:
    """Wraps a caster's Embree entry points, keeping every batch and the time spent in Embree."""

    def __init__(self, caster):
        self.caster = caster
        self.batches = []
        scene = caster._scene
        self._run = scene.run

        def run(o, d, dists=None, query="INTERSECT", output=None):
            self.batches.append((o.copy(), d.copy(), None if dists is None else dists.copy(),
                                 query, output))  # fmt: skip
            return self._run(o, d, dists=dists, query=query, output=output)

        self._wrapped = run

    def __enter__(self):
        self.caster._scene = _Proxy(self.caster._scene, self._wrapped)
        return self

    def __exit__(self, *exc):
        self.caster._scene = self.caster._scene.inner

    def replay(self) -> float:
        """Seconds the bare embreex calls take on the recorded batches."""
        t0 = time.perf_counter()
        for o, d, t, query, output in self.batches:
            self._run(o, d, dists=t, query=query, output=output)
        return time.perf_counter() - t0

    @property
    def rays(self) -> int:
        return sum(len(b[0]) for b in self.batches)


class _Proxy:
    def __init__(self, inner, run):
        self.inner, self.run = inner, run


def timed_stages():
    """Patch the stage functions to accumulate their time; returns the dict."""
    import importlib

    times = {}
    for label, mod_name, fn_name in STAGES:
        mod = importlib.import_module(mod_name)
        fn = getattr(mod, fn_name)
        if fn_name == "diffraction":  # the module: time its entry point
            mod, fn_name = fn, "diffraction_gain"
            fn = getattr(mod, fn_name)

        def wrap(*a, _fn=fn, _label=label, **k):
            t0 = time.perf_counter()
            try:
                return _fn(*a, **k)
            finally:
                times[_label] = times.get(_label, 0.0) + time.perf_counter() - t0

        setattr(mod, fn_name, wrap)
    return times


def bench(resolution: int, repeat: int, config: RadioConfig, times: dict) -> dict:
    dcfg = DatasetConfig(render=RenderConfig(resolution=resolution))
    spec = sequence_spec(dcfg, 0)
    scene = label_scene(spec.scene_at(spec.time_s(0)))
    grid = dcfg.grid_spec()
    tx = Transmitter((1.0, 1.0, dcfg.room.height_m - 0.5))
    label_radio(scene, tx, grid, config)  # warm-up (Embree build, compiled loops, caches)
    plain = dataclasses.replace(config, channel=False)
    wall, wall_plain, two_threads = [], [], []
    for r in range(repeat):
        # pairs, each in the order of the one before reversed (ABBA): this machine's speed
        # drifts by up to 2x within minutes, and a pair's two maps see nearly the same speed
        for with_channel in (r % 2 == 1, r % 2 == 0):
            times.clear()
            t0 = time.perf_counter()
            if with_channel:
                m = label_radio(scene, tx, grid, config, rng=np.random.default_rng(1))
                wall.append(time.perf_counter() - t0)
                stages, stages_wall = dict(times), wall[-1]  # the last map with channel maps
            else:
                label_radio(scene, tx, grid, plain, rng=np.random.default_rng(1))
                wall_plain.append(time.perf_counter() - t0)
        times.clear()
        t0 = time.perf_counter()
        label_radio(scene, tx, grid, config, rng=np.random.default_rng(1), threads=2)
        two_threads.append(time.perf_counter() - t0)
        stages_two = dict(times)
    pair_cost = np.array(wall) / np.array(wall_plain) - 1.0
    speedup = np.array(wall) / np.array(two_threads)
    with CastRecorder(scene.caster) as rec:
        t0 = time.perf_counter()
        label_radio(scene, tx, grid, config, rng=np.random.default_rng(1))
        t_label = time.perf_counter() - t0
    t_raw = rec.replay()
    other = label_radio(scene, tx, grid, config, rng=np.random.default_rng(2), threads=2)
    with other_gather_stream(np.random.default_rng(3)):
        regathered = label_radio(scene, tx, grid, config, rng=np.random.default_rng(1), threads=2)
    nlos = m.valid & ~m.los
    diff = np.abs(m.path_gain_db[nlos] - other.path_gain_db[nlos])
    clearance = upward_clearance_m(scene.caster, receiver_points(grid, config.rx_height_m),
                                   m.valid.ravel()).reshape(grid.shape)  # fmt: skip
    covered = under_cover(clearance, grid.cell_size_m)

    def noise(a, b, cells):
        d = np.abs(a.path_gain_db[cells] - b.path_gain_db[cells])
        return float(np.median(d)), float(np.percentile(d, 95)), int(cells.sum())

    return {
        "resolution": resolution,
        "seconds_per_map": float(np.median(wall)),
        "seconds_without_channel": float(np.median(wall_plain)),
        "channel_cost": float(np.median(pair_cost)),
        "channel_cost_range": (float(pair_cost.min()), float(pair_cost.max())),
        "seconds_two_threads": float(np.median(two_threads)),
        "two_thread_speedup": float(np.median(speedup)),
        "two_thread_speedup_range": (float(speedup.min()), float(speedup.max())),
        "stages_s": stages,
        "stages_two_threads_s": stages_two,
        "stages_map_s": stages_wall,
        "rays": rec.rays,
        "labeller_mrays_s": rec.rays / t_label / 1e6,
        "raw_mrays_s": rec.rays / t_raw / 1e6,
        "throughput_ratio": t_raw / t_label,
        "nlos_seed_median_db": float(np.median(diff)),
        "nlos_seed_p95_db": float(np.percentile(diff, 95)),
        "finite": bool(np.isfinite(m.path_gain_db[m.valid]).all()),
        "noise_gather_only_db": noise(m, regathered, nlos),
        "noise_open_db": noise(m, other, nlos & ~covered),
        "noise_covered_db": noise(m, other, nlos & covered),
    }


@contextlib.contextmanager
def other_gather_stream(rng):
    """Within the block, the final gather draws from ``rng`` instead of the map's own stream:
    a map that differs from the one with the same seed only by the gather's noise."""
    import labels.radio.multipath as multipath

    inner = multipath.gather_diffuse

    def gather(caster, surfaces, photons, points, config, _own_rng, threads=1):
        return inner(caster, surfaces, photons, points, config, rng, threads)

    multipath.gather_diffuse = gather
    try:
        yield
    finally:
        multipath.gather_diffuse = inner


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolutions", type=int, nargs="+", default=[128, 256])
    ap.add_argument("--repeat", type=int, default=2, help="pairs of maps with and without the "
                    "channel maps (>= 1)")  # fmt: skip
    ap.add_argument("--sbr-rays", type=int, default=RadioConfig().sbr_rays)
    ap.add_argument("--gather-rays", type=int, default=RadioConfig().gather_rays)
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be at least 1, got {args.repeat}")
    try:
        config = RadioConfig(sbr_rays=args.sbr_rays, gather_rays=args.gather_rays)
    except ValueError as e:  # the config's own message names the key and the range
        ap.error(str(e))
    times = timed_stages()
    print(f"whgen radio benchmark: default warehouse, corner tx, default model (max_depth "
          f"{config.max_depth}, {config.sbr_rays} rays, {config.gather_rays} gather rays, "
          f"per-material S, diffraction, channel maps), one process")  # fmt: skip
    print(
        "res  s/map  s/map(2 thr)  rays       Mrays/s label  raw   ratio  NLOS seed median/p95 dB"
    )
    for res in args.resolutions:
        r = bench(res, args.repeat, config, times)
        print(f"{res:<4} {r['seconds_per_map']:5.2f}  {r['seconds_two_threads']:10.2f}  "
              f"{r['rays']:<10d} {r['labeller_mrays_s']:12.2f}  {r['raw_mrays_s']:5.2f}  "
              f"{r['throughput_ratio']:5.2f}  {r['nlos_seed_median_db']:.2f} / "
              f"{r['nlos_seed_p95_db']:.2f}  finite={r['finite']}")  # fmt: skip
        g, o, c = r["noise_gather_only_db"], r["noise_open_db"], r["noise_covered_db"]
        print(f"     NLOS seed noise, median / p95 dB: the final gather's stream alone {g[0]:.2f} / "
              f"{g[1]:.2f}; open cells {o[0]:.2f} / {o[1]:.2f} ({o[2]}), cells under cover "
              f"{c[0]:.2f} / {c[1]:.2f} ({c[2]})")  # fmt: skip
        lo, hi = r["channel_cost_range"]
        print(f"     without the channel maps {r['seconds_without_channel']:.2f} s/map: the "
              f"channel maps add {100 * r['channel_cost']:.0f} % (median of {args.repeat} "
              f"pairs; range {100 * lo:+.0f} to {100 * hi:+.0f} %)")  # fmt: skip
        lo, hi = r["two_thread_speedup_range"]
        # the stages that share the threads inside one call (the forward chunks are separate
        # calls on the threads, so their summed time says nothing of the wall time)
        shared = [
            k for k in ("images", "gather", "diffraction") if r["stages_two_threads_s"].get(k)
        ]
        print(f"     2 threads {r['seconds_two_threads']:.2f} s/map: {r['two_thread_speedup']:.2f}x "
              f"(median of {args.repeat} rounds; range {lo:.2f}-{hi:.2f}x); stages on 2 threads "
              f"(s, last round, against one thread): " + ", ".join(
                  f"{k} {r['stages_two_threads_s'][k]:.2f} "
                  f"({r['stages_s'][k] / r['stages_two_threads_s'][k]:.2f}x)" for k in shared))  # fmt: skip
        total = sum(r["stages_s"].values())
        print("     stages (s, one thread): " + ", ".join(
            f"{k} {v:.2f}" for k, v in r["stages_s"].items()) + f"; other {r['stages_map_s'] - total:.2f} (of one "
              f"{r['stages_map_s']:.2f} s map)")  # fmt: skip


if __name__ == "__main__":
    main()
