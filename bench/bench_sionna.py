"""Cross-check whgen's radio map against NVIDIA Sionna RT on the same exported scenes.

Not part of CI: needs ``sionna-rt`` (CPU through Dr.Jit's LLVM backend; point
``DRJIT_LIBLLVM_PATH`` at LLVM 19, e.g. Debian's ``libllvm19``: older versions crash) in the
same environment as whgen. For every sample and every mechanism configuration the script

1. generates the warehouses of a preset (default ``quickstart``) at ``--resolution`` (or reads
   samples of an existing ``--dataset``, e.g. a ``whgen import``),
2. exports each with ``whgen export --format mitsuba --slabs volume`` (ITU radio materials;
   every box face a slab of half its box's extent, so both tools meet the same material
   through a box),
3. computes whgen's map (``label_radio``, its defaults but the configuration's ``max_depth``
   and scattering coefficient) and Sionna RT's ``RadioMapSolver`` map with the same
   transmitter (isotropic, power), frequency, receiver plane and cells, ``max_depth``,
   scattering coefficient on every material, refraction and diffraction; Sionna's wedge table
   enlarged to :data:`WEDGE_TABLE_SLOTS` (its default drops edges);
4. prints one table row per configuration, sample and comparison: |whgen - Sionna| (median,
   90th percentile) and the median signed difference over the valid cells both reach, split
   by whether whgen sees a line of sight, NLOS into open cells and cells under goods (upward
   clearance below half whgen's receiver slab: whgen's estimate there is the mean over the
   slab's free part below the box, Sionna's a point), by ``--region``; the ratio of the NLOS
   power sums (no log bias); whgen's time and Sionna's for ``--timing-rays`` rays (1e7, V,
   after a warm-up call that compiles the kernels), ``--timing-repeat`` rounds of one timed
   map each, in alternating order (whgen first, then Sionna first, ...): the median times and
   the median of the rounds' ratios with their range (default 3 rounds; before, the figure was
   a single pair, and two single pairs of the same code minutes apart differed by up to 1.5x
   on this shared machine).

The reference is like for like: ``--sionna-pol VH`` (default) averages a V- and an
H-polarised transmitter, the unpolarised field whgen traces (a V transmitter alone meets the
floor and ceiling in TM, 4.6-6.3 dB weaker per bounce near the Brewster angle); 4e7 rays.
Two comparisons per row: ``per cell``, whgen's label (its Monte-Carlo power a 2 m local mean)
against Sionna's per-cell estimates, heavy-tailed in NLOS (their median dB lies 1-3 dB below
their own local mean, and many NLOS cells get no ray); ``whgen's local mean``, Sionna's
linear map pooled over the same window and neighbours as whgen's own
(:mod:`labels.radio.local_mean`), so both sides estimate the same local mean.

Known difference left in: the export's ``--slabs volume`` gives each box face a slab of half
its box's extent at that face's angle, so a ray cutting a box's corner meets 1.1-1.7 times the
chord in Sionna (whgen: the chord); and whgen leaves out lit-side diffraction (Sionna: +0.5 dB
in LOS).

Usage::

    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \\
        python bench/bench_sionna.py --index 0 1 2 --config 3:0 --config 5:0.3 --table rows.md
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np


def dataset_scenes(preset, resolution, indices, workdir: Path, dataset=None):
    """Yield ``(index, scene, manifest, xml)`` for each sample, exported for Sionna."""
    from warehouse_gen.config import resolve_preset
    from warehouse_gen.exchange import export_scene, read_sample_scene
    from warehouse_gen.pipeline import generate_dataset

    if dataset is None:
        config = resolve_preset(preset, [f"render.resolution={resolution}"])
        dataset = workdir / "ds"
        generate_dataset(config, dataset, preset=preset)
    for index in indices:
        scene, manifest = read_sample_scene(dataset, index)
        xml = workdir / f"scene{index}.xml"
        export_scene(scene, xml, "mitsuba", slabs="volume")
        yield index, scene, manifest, xml


def whgen_call(scene, manifest, tx_position, args, max_depth, scattering):
    """``call(seed) -> (RadioMap, seconds)``: whgen's map of the scene with these mechanisms
    (its defaults otherwise, ``--threads``), and its grid."""
    from labels.radio import RadioConfig, Transmitter, label_radio
    from raytrace import GridSpec
    from warehouse_gen.labelscene import label_scene

    grid = GridSpec.from_attrs(manifest["grid"])
    config = RadioConfig(frequency_hz=args.frequency_hz, rx_height_m=args.rx_height_m,
                         max_depth=max_depth, scattering_coefficient=scattering)  # fmt: skip
    if args.whgen_rays:
        config = RadioConfig(**{**config.__dict__, "sbr_rays": args.whgen_rays})
    tx = Transmitter(tuple(tx_position), args.power_dbm)
    ls = label_scene(scene)

    def call(seed):
        t0 = time.perf_counter()
        m = label_radio(ls, tx, grid, config, rng=np.random.default_rng(seed),
                        threads=args.threads)  # fmt: skip
        return m, time.perf_counter() - t0

    return call, grid


def timing_rounds(call, xml, grid, tx, args, depth, s):
    """``--timing-repeat`` rounds of one timed whgen map (``call``, of :func:`whgen_call`,
    already warmed up) and one timed Sionna map (``--timing-rays``, V), whgen first in even
    rounds and Sionna first in odd ones, so that a slow minute of a shared machine slows both
    of a round. Returns the median seconds of each, and the median, lowest and highest of the
    rounds' Sionna / whgen ratios."""
    t_whgen, t_sionna = [], []
    for r in range(args.timing_repeat):
        # the order alternates, so that a steady drift of the machine's speed favours neither
        for whgen_turn in (r % 2 == 0, r % 2 == 1):
            if whgen_turn:
                t_whgen.append(call(0)[1])
            else:
                t_sionna.append(run_sionna(xml, grid, tx, args, depth, s, args.timing_rays,
                                           "V")[2])  # fmt: skip
    ratio = np.array(t_sionna) / np.array(t_whgen)
    return (float(np.median(t_whgen)), float(np.median(t_sionna)), float(np.median(ratio)),
            float(ratio.min()), float(ratio.max()))  # fmt: skip


#: Slots of Sionna RT's wedge hash table (its default, 10 000, drops edges of a warehouse:
#: enlarged, its diffraction power rises by 1.4 dB on quickstart sample 0). It is read from
#: the class, so it is set there.
WEDGE_TABLE_SLOTS = 1 << 22


def run_sionna(xml: Path, grid, tx_position, args, max_depth, scattering, rays, polarization):
    """Sionna RT's path gain map (ny, nx, linear; 0 where no ray arrived), the cell centres,
    and the seconds of the timed call (after a warm-up call that compiles the kernels)."""
    import sionna.rt as rt

    rt.RadioMapSolver._WEDGE_INTERSECTIONS_SIZE = WEDGE_TABLE_SLOTS
    scene = rt.load_scene(str(xml))
    scene.frequency = args.frequency_hz
    array = dict(num_rows=1, num_cols=1, vertical_spacing=0.5, horizontal_spacing=0.5,
                 pattern="iso")  # fmt: skip
    scene.tx_array = rt.PlanarArray(**array, polarization=polarization)
    scene.rx_array = rt.PlanarArray(**array, polarization="V")  # the map sums both at the rx
    scene.add(rt.Transmitter(name="tx", position=list(map(float, tx_position)),
                             power_dbm=args.power_dbm))  # fmt: skip
    for material in scene.radio_materials.values():
        material.scattering_coefficient = scattering
    c = grid.cell_size_m
    size = (grid.nx * c, grid.ny * c)
    center = (grid.x_min_m + size[0] / 2, grid.y_min_m + size[1] / 2, args.rx_height_m)
    solver = rt.RadioMapSolver()
    kwargs = dict(center=list(center), orientation=[0.0, 0.0, 0.0], size=list(size),
                  cell_size=[c, c], samples_per_tx=int(rays), max_depth=max_depth,
                  refraction=True, diffuse_reflection=scattering > 0,
                  diffraction=not args.no_diffraction, seed=1)  # fmt: skip
    solver(scene, **{**kwargs, "samples_per_tx": min(int(rays), 100_000)})  # warm-up: compile
    t0 = time.perf_counter()
    rm = solver(scene, **kwargs)
    pg = np.asarray(rm.path_gain.numpy())[0]
    centers = np.asarray(rm.cell_centers.numpy())
    return pg, centers, time.perf_counter() - t0


def sionna_reference(xml, grid, tx, args, depth, s):
    """The reference map for the comparison, in whgen's polarisation model: ``--sionna-pol VH``
    (default) is the mean of a V- and an H-polarised transmitter, the unpolarised field whgen
    traces; V or H alone otherwise. Returns ``(pg (ny, nx), centres, seconds)``."""
    pols = ("V", "H") if args.sionna_pol == "VH" else (args.sionna_pol,)
    maps = [run_sionna(xml, grid, tx, args, depth, s, args.sionna_rays, p) for p in pols]
    pg = np.mean([m[0] for m in maps], axis=0)
    return pg, maps[0][1], sum(m[2] for m in maps)


def _stats(d):
    return {
        "cells": int(len(d)),
        "median_abs_db": float(np.median(np.abs(d))) if len(d) else None,
        "p90_abs_db": float(np.percentile(np.abs(d), 90)) if len(d) else None,
        "median_db": float(np.median(d)) if len(d) else None,
    }


def compare(whgen_map, pg_sionna, centers, grid, regions=(), clearance=None, pool_radius=0):
    """Statistics of ``whgen - Sionna`` (dB) over the valid cells both reach, split by line of
    sight, by ``regions`` and (with ``clearance``, the upward clearance of each cell, metres)
    into open cells and cells under goods; with ``pool_radius`` Sionna's linear map is first
    pooled over whgen's own local-mean window (labels.radio.local_mean, the same neighbours,
    a cell Sionna's rays missed counting as 0), so both sides are the same local mean."""
    from labels.radio.local_mean import local_mean
    from labels.radio.receiver_plane import under_cover

    x, y = grid.cell_centers_m()
    if not (
        np.allclose(centers[..., 0], x, atol=1e-3) and np.allclose(centers[..., 1], y, atol=1e-3)
    ):
        raise SystemExit("Sionna's cells do not line up with whgen's grid")
    valid = whgen_map.valid
    lin = np.where(valid, pg_sionna, 0.0)
    if pool_radius:
        lin = local_mean(lin.ravel(), valid.ravel().astype(float), clearance, grid.shape,
                         pool_radius).reshape(grid.shape)  # fmt: skip
    ours = whgen_map.path_gain_db.astype(np.float64)
    with np.errstate(divide="ignore"):
        theirs = np.where(valid & (lin > 0), 10 * np.log10(np.where(lin > 0, lin, 1.0)), np.nan)
    both = np.isfinite(ours) & np.isfinite(theirs) & valid
    diff = ours - theirs
    out = {
        "cells": int(grid.nx * grid.ny),
        "cells_both_reach": int(both.sum()),
        "whgen_only": int((np.isfinite(ours) & ~np.isfinite(theirs) & valid).sum()),
        "sionna_only": int((~np.isfinite(ours) & np.isfinite(theirs)).sum()),
    }
    nlos = both & ~whgen_map.los
    groups = [("all", both), ("los", both & whgen_map.los), ("nlos", nlos)]
    if clearance is not None:
        covered = under_cover(clearance, grid.cell_size_m).reshape(grid.shape)
        groups += [("nlos_open", nlos & ~covered), ("nlos_under_goods", nlos & covered)]
    for name, sel in groups:
        out[name] = _stats(diff[sel])
        w, t = 10 ** (ours[sel] / 10), 10 ** (theirs[sel] / 10)
        out[name]["sum_ratio_db"] = float(10 * np.log10(w.sum() / t.sum())) if sel.any() else None
    out["regions"] = {}
    for name, (x0, y0, x1, y1) in regions:
        inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
        out["regions"][name] = _stats(diff[both & inside])
    return out


def parse_region(text):
    """``NAME:x0,y0,x1,y1`` (metres) -> (name, (x0, y0, x1, y1))."""
    name, _, box = text.partition(":")
    try:
        values = tuple(float(v) for v in box.split(","))
    except ValueError:
        values = ()
    if not name or len(values) != 4:
        raise argparse.ArgumentTypeError(f"region {text!r} must be NAME:x0,y0,x1,y1")
    return name, values


def parse_config(text):
    """``MAX_DEPTH:S`` -> (max_depth, scattering coefficient)."""
    depth, _, s = text.partition(":")
    try:
        out = int(depth), float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"config {text!r} must be MAX_DEPTH:S, e.g. 5:0.3"
        ) from None
    if out[0] < 1 or not 0 <= out[1] <= 1:
        raise argparse.ArgumentTypeError(f"config {text!r}: depth >= 1 and S in [0, 1]")
    return out


def row(source, index, depth, s, r, regions, kind):
    def cell(st):
        if not st["cells"]:
            return "-"
        return f"{st['median_abs_db']:.2f} / {st['p90_abs_db']:.2f} ({st['median_db']:+.2f})"

    parts = [f"{source} {index}", f"depth {depth}, S {s:g}", kind,
             f"{r['cells_both_reach']} ({r['whgen_only']} / {r['sionna_only']})",
             cell(r["los"]), cell(r["nlos"])]  # fmt: skip
    parts += [cell(r[k]) for k in ("nlos_open", "nlos_under_goods") if k in r]
    ratio = r["nlos"].get("sum_ratio_db")
    parts.append("-" if ratio is None else f"{ratio:+.2f}")
    parts += [cell(r["regions"][name]) for name, _ in regions]
    t = r.get("sionna_timing_s")
    speed = r.get("speed_ratio")
    spread = r.get("speed_ratio_range")
    parts += [f"{r['whgen_s']:.2f}", "-" if t is None else f"{t:.2f}",
              "-" if speed is None else f"{speed:.1f} ({spread[0]:.1f}-{spread[1]:.1f})"]  # fmt: skip
    return "| " + " | ".join(parts) + " |"


def header(regions, timing_rays):
    cols = ["scene", "mechanisms", "Sionna map", "cells both reach (whgen only / Sionna only)",
            "LOS median / p90 |d| (median d)", "NLOS median / p90 |d| (median d)",
            "NLOS open", "NLOS under goods", "NLOS 10 log10(sum whgen / sum Sionna)"]  # fmt: skip
    cols += [f"{name} median / p90 |d| (median d)" for name, _ in regions]
    if timing_rays:
        cols += ["whgen s (median)", f"Sionna s ({timing_rays:.0e} rays, median)",
                 "Sionna / whgen (median of rounds, range)"]  # fmt: skip
    else:
        cols += ["whgen s", "Sionna s", "Sionna / whgen"]
    return "| " + " | ".join(cols) + " |\n|" + "---|" * len(cols)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--preset", default="quickstart")
    p.add_argument("--dataset", type=Path, default=None,
                   help="use samples of this existing dataset (e.g. a whgen import)")  # fmt: skip
    p.add_argument("--index", type=int, nargs="+", default=[0])
    p.add_argument("--resolution", type=int, default=128)
    p.add_argument("--frequency-hz", type=float, default=3.5e9)
    p.add_argument("--power-dbm", type=float, default=5.0)
    p.add_argument("--rx-height-m", type=float, default=1.5)
    p.add_argument("--tx", default="corner", help="corner, center or X,Y,Z (metres)")
    p.add_argument("--config", type=parse_config, action="append", default=None,
                   help="MAX_DEPTH:S, one table row each (default 3:0 and 5:0.3)")  # fmt: skip
    p.add_argument("--max-depth", type=int, default=None,
                   help="with --scattering-coefficient: one more configuration (Sionna's "
                        "max_depth; the same as --config MAX_DEPTH:S)")  # fmt: skip
    p.add_argument("--scattering-coefficient", type=float, default=None,
                   help="S of every material in both tracers, with --max-depth")  # fmt: skip
    p.add_argument("--whgen-rays", type=int, default=0, help="whgen sbr_rays (0: its default)")
    p.add_argument("--sionna-rays", type=float, default=4e7,
                   help="rays of the reference maps (4e7: at 1e7 a third of the NLOS cells "
                        "at depth 3 get no ray)")  # fmt: skip
    p.add_argument("--sionna-pol", choices=("VH", "V", "H"), default="VH",
                   help="VH: mean of a V and an H transmitter, the unpolarised field whgen "
                        "traces (default)")  # fmt: skip
    p.add_argument("--timing-rays", type=float, default=1e7,
                   help="rays of the timed Sionna run (V); 0 skips it")  # fmt: skip
    p.add_argument("--timing-repeat", type=int, default=3,
                   help="alternating rounds of one timed whgen and one timed Sionna map")  # fmt: skip
    p.add_argument("--no-diffraction", action="store_true", help="Sionna without diffraction")
    p.add_argument("--threads", type=int, default=2, help="whgen's threads (Sionna uses all cores)")
    p.add_argument("--region", type=parse_region, action="append", default=[],
                   help="also report cells in NAME:x0,y0,x1,y1 (metres); repeatable")  # fmt: skip
    p.add_argument("--table", type=Path, default=None, help="append the table rows here")
    p.add_argument("--json", type=Path, default=None, help="also write every figure here")
    p.add_argument("--save", type=Path, default=None,
                   help="folder for each row's maps (whgen and Sionna dB, los, valid) as .npz")  # fmt: skip
    args = p.parse_args()
    if args.timing_repeat < 1:
        p.error(f"--timing-repeat must be at least 1, got {args.timing_repeat}")
    configs = list(args.config or [])
    if (args.max_depth is None) != (args.scattering_coefficient is None):
        p.error("--max-depth and --scattering-coefficient go together (or use --config D:S)")
    if args.max_depth is not None:
        try:
            configs.append(parse_config(f"{args.max_depth}:{args.scattering_coefficient}"))
        except argparse.ArgumentTypeError as e:
            p.error(str(e))
    configs = configs or [(3, 0.0), (5, 0.3)]

    from labels.geometry import receiver_points
    from labels.radio.local_mean import upward_clearance_m
    from labels.radio.multipath import pool_radius_cells
    from warehouse_gen.config import parse_tx
    from warehouse_gen.labelscene import label_scene

    results, rows = [], []
    source = args.dataset.name if args.dataset else args.preset
    print(header(args.region, args.timing_rays))
    with tempfile.TemporaryDirectory() as tmp:
        for index, scene, manifest, xml in dataset_scenes(args.preset, args.resolution,
                                                          args.index, Path(tmp), args.dataset):  # fmt: skip
            tx = parse_tx(args.tx, manifest["room_size_m"], 0.5)
            for depth, s in configs:
                whgen, grid = whgen_call(scene, manifest, tx, args, depth, s)
                whgen(1)  # warm-up
                m, t_whgen = whgen(0)
                pg, centers, _ = sionna_reference(xml, grid, tx, args, depth, s)
                t_timing = timing = None
                if args.timing_rays:
                    timing = timing_rounds(whgen, xml, grid, tx, args, depth, s)
                    t_whgen, t_timing = timing[:2]
                caster = label_scene(scene).caster
                clearance = upward_clearance_m(caster, receiver_points(grid, args.rx_height_m),
                                               m.valid.ravel())  # fmt: skip
                radius = pool_radius_cells(m.settings["config"]["local_mean_m"], grid.cell_size_m)
                for kind, pool in (("per cell", 0), ("whgen's local mean", radius)):
                    r = compare(m, pg, centers, grid, args.region, clearance, pool)
                    r.update(source=str(source), index=index, max_depth=depth, scattering=s,
                             compared=kind, tx_m=list(tx), whgen_s=t_whgen,
                             sionna_timing_s=t_timing, sionna_rays=args.sionna_rays,
                             sionna_pol=args.sionna_pol, timing_rays=args.timing_rays,
                             timing_repeat=args.timing_repeat,
                             speed_ratio=None if timing is None else timing[2],
                             speed_ratio_range=None if timing is None else timing[3:],
                             whgen_threads=args.threads)  # fmt: skip
                    results.append(r)
                    rows.append(row(source, index, depth, s, r, args.region, kind))
                    print(rows[-1], flush=True)
                if args.save:
                    args.save.mkdir(parents=True, exist_ok=True)
                    theirs = 10 * np.log10(np.where(pg > 0, pg, np.nan))
                    np.savez(args.save / f"{source}-{index}-d{depth}-s{s:g}.npz",
                             whgen_db=m.path_gain_db, sionna_db=theirs, los=m.los, valid=m.valid,
                             clearance_m=clearance.reshape(grid.shape),
                             x_m=grid.cell_centers_m()[0], y_m=grid.cell_centers_m()[1])  # fmt: skip
    if args.table:
        with open(args.table, "a") as f:
            f.write("\n".join(rows) + "\n")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return results


if __name__ == "__main__":
    main()
