"""Scene generation throughput: frames per second and the cost split against the raw Embree cast.

For each resolution, times the stages of every frame of one default 50 x 50 x 8 m sequence:
scene update (goods and obstacles at time t), the depth map as ``whgen scenes`` draws it (the
boxes' tops, :func:`raytrace.boxes_height_below`, no rays) and the shard write (HDF5, gzip)
per frame; and, in the same run, the Embree path of the previous release (meshing boxes ->
triangles, the scene build and the cast with Embree called directly,
:mod:`raytrace.embree_direct`), the bare ``embreex`` cast of exactly the same rays on exactly
the same scene, and the embreex path before that (``EmbreeCaster`` build + ``first_hit``).
Checks that the Embree paths agree bit for bit and that the drawn map meets the same surfaces
(within Embree's float32 rounding). Prints the ratio total / raw cast (machines here are
shared and noisy: compare ratios, not seconds).

    python bench/bench_scenes.py [--frames 200] [--resolutions 128 256]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from raytrace import EmbreeCaster, check_rays, embree_direct
from warehouse_gen.config import DatasetConfig, RenderConfig, SequenceConfig, StorageConfig
from warehouse_gen.generation import sequence_spec
from warehouse_gen.geometry import RAY_START_ABOVE_M, depth_mesh, down_rays, render_depth
from warehouse_gen.geometry.depth import height_to_depth
from warehouse_gen.pipeline import ShardTask, build_scene_shard, dataset_attrs


def bench(resolution: int, frames: int) -> dict:
    config = DatasetConfig(
        render=RenderConfig(resolution=resolution),
        storage=StorageConfig(samples_per_shard=frames),
        sequences=SequenceConfig(scenes=1, frames=frames, test_fraction=0.0),
    )
    spec = sequence_spec(config, 0)
    grid = config.grid_spec()
    start_z = config.room.height_m + RAY_START_ABOVE_M
    origins, directions = down_rays(grid, start_z)
    t = dict.fromkeys(("scene", "depth", "mesh", "build", "cast", "raw", "embreex"), 0.0)
    down32 = np.array([[0.0, 0.0, -1.0]], dtype=np.float32)
    worst = 0.0
    for frame in range(-1, frames):  # frame -1 warms the compiled loop and the caches
        t0 = time.perf_counter()
        scene = spec.scene_at(spec.time_s(max(frame, 0)))
        ta = time.perf_counter()
        depth = render_depth(scene, grid)
        t1 = time.perf_counter()
        mesh = depth_mesh(scene)
        t2 = time.perf_counter()
        offset, vertices32 = embree_direct.mesh_local_frame(mesh)
        direct = embree_direct.DirectEmbreeScene(vertices32, mesh.faces)
        t3 = time.perf_counter()
        o32 = (origins - offset).astype(np.float32)
        far = np.full(len(o32), embree_direct.TFAR_MAX, dtype=np.float32)
        dist, tri = direct.intersect(o32, down32, far)
        t4 = time.perf_counter()
        caster = EmbreeCaster(mesh)
        caster.raw_first_hit(*caster.prepare(*check_rays(origins[:1], directions[:1])))  # commit
        hits = caster.first_hit(origins, directions)
        t5 = time.perf_counter()
        raw_in = caster.prepare(*check_rays(origins, directions))
        t6 = time.perf_counter()
        raw = caster.raw_first_hit(*raw_in)
        t7 = time.perf_counter()
        assert np.array_equal(raw["primID"], hits.triangle) and np.array_equal(tri, hits.triangle)
        assert raw["tfar"].tobytes() == dist.tobytes()
        height = np.where(tri != -1, start_z - dist.astype(np.float64), 0.0)
        embree_depth = height_to_depth(height, config.room.height_m)
        worst = max(worst, float(np.abs(depth - embree_depth.reshape(depth.shape)).max()))
        # the same surfaces: within Embree's float32 rounding (tests/test_box_tops.py)
        assert worst <= 2 * float(np.spacing(np.float32(start_z))) / config.room.height_m, worst
        if frame < 0:
            continue
        t["scene"] += ta - t0
        t["depth"] += t1 - ta
        t["mesh"] += t2 - t1
        t["build"] += t3 - t2
        t["cast"] += t4 - t3
        t["embreex"] += t5 - t4
        t["raw"] += t7 - t6
    # The write: one whole shard of the same frames (generation included), minus what was timed.
    with tempfile.TemporaryDirectory() as tmp:
        attrs = dataset_attrs(config, "bench")
        task = ShardTask("train", 0, 1, 0, frames)
        w0 = time.perf_counter()
        rec = build_scene_shard(config, task, tmp, attrs)
        w1 = time.perf_counter()
        shard_bytes = (Path(tmp) / rec.file).stat().st_size
    end_to_end = (w1 - w0) / frames
    per = {k: v / frames for k, v in t.items()}
    write = max(end_to_end - (per["scene"] + per["depth"]), 0.0)
    embree_path = per["mesh"] + per["build"] + per["cast"]
    return {
        "resolution": resolution,
        "triangles": mesh.n_triangles,
        "per_frame_ms": {k: 1e3 * v for k, v in per.items()} | {"write": 1e3 * write},
        "end_to_end_ms": 1e3 * end_to_end,
        "frames_per_s": 1.0 / end_to_end,
        "ratio_total_to_raw_cast": end_to_end / per["raw"],
        "embree_frames_per_s": 1.0 / (end_to_end - per["depth"] + embree_path),
        "embreex_frames_per_s": 1.0 / (end_to_end - per["depth"] + per["mesh"] + per["embreex"]),
        "max_depth_difference": worst,
        "kib_per_frame": shard_bytes / frames / 1024,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--resolutions", type=int, nargs="+", default=[128, 256])
    args = ap.parse_args()
    print(f"whgen scene benchmark: {args.frames} frames of the default warehouse, one process")
    print(
        "ms per frame; depth = the boxes' tops drawn; (raw) = bare embreex cast of the same rays\n"
        "res  scene  depth  (raw)  write | ms/frame  frames/s  total/raw  KiB/frame | max |d depth|"
        " | Embree path: tris  mesh  build  cast  frames/s | embreex path: build+cast  frames/s"
    )
    for res in args.resolutions:
        r = bench(res, args.frames)
        p = r["per_frame_ms"]
        print(
            f"{res:<4} {p['scene']:5.2f} {p['depth']:6.2f} ({p['raw']:5.2f}) {p['write']:5.2f} | "
            f"{r['end_to_end_ms']:8.2f} {r['frames_per_s']:9.1f} {r['ratio_total_to_raw_cast']:9.2f} "
            f"{r['kib_per_frame']:9.1f} | {r['max_depth_difference']:13.1e} | {r['triangles']:17} "
            f"{p['mesh']:5.2f} {p['build']:6.2f} {p['cast']:5.2f} {r['embree_frames_per_s']:9.1f} | "
            f"{p['embreex']:24.2f} {r['embreex_frames_per_s']:9.1f}"
        )


if __name__ == "__main__":
    main()
