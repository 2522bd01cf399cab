"""Cross-check whgen's radio map against NVIDIA Sionna RT on the same exported scene.

Not part of CI: needs ``sionna-rt`` (CPU through Dr.Jit's LLVM backend; point
``DRJIT_LIBLLVM_PATH`` at LLVM 19, e.g. Debian's ``libllvm19``: older versions crash) in the
same environment as whgen. The script

1. generates one warehouse of a preset (default ``quickstart``, sample 0) at ``--resolution``
   (or takes sample ``--index`` of an existing ``--dataset``, e.g. a ``whgen import``),
2. exports it with ``whgen export --format mitsuba`` (ITU radio materials, one mesh per
   material),
3. computes whgen's map (``label_radio``, default mechanisms) and Sionna RT's
   ``RadioMapSolver`` map with the same transmitter (isotropic, vertical polarisation, power),
   frequency, receiver plane and cells,
4. prints the difference of path gain over cells both tools reach (median and 90th
   percentile of ``|difference|``, median signed difference), the same split by whether whgen
   sees a line of sight, and both run times.

Usage::

    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \\
        python bench/bench_sionna.py --resolution 64 --sionna-rays 1000000 --depth 3
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np


def whgen_scene(preset: str, resolution: int, index: int, workdir: Path, dataset=None):
    from warehouse_gen.export import export_scene, read_sample_scene
    from warehouse_gen.pipeline import generate_dataset
    from warehouse_gen.presets import resolve_preset

    if dataset is None:
        config = resolve_preset(preset, [f"render.resolution={resolution}"])
        dataset = workdir / "ds"
        generate_dataset(config, dataset, preset=preset)
    scene, manifest = read_sample_scene(dataset, index)
    xml = workdir / "scene.xml"
    export_scene(scene, xml, "mitsuba")
    return scene, manifest, xml


def run_whgen(scene, manifest, tx_position, args):
    from labels.radio import RadioConfig, Transmitter, label_radio
    from raytrace import GridSpec
    from warehouse_gen.labelscene import label_scene

    grid = GridSpec.from_attrs(manifest["grid"])
    config = RadioConfig(frequency_hz=args.frequency_hz, sbr_rays=args.whgen_rays,
                         image_order=args.image_order, rx_height_m=args.rx_height_m)  # fmt: skip
    tx = Transmitter(tuple(tx_position), args.power_dbm)
    t0 = time.perf_counter()
    m = label_radio(label_scene(scene), tx, grid, config, rng=np.random.default_rng(0))
    return m, grid, time.perf_counter() - t0


def run_sionna(xml: Path, grid, tx_position, args):
    import sionna.rt as rt

    t0 = time.perf_counter()
    scene = rt.load_scene(str(xml))
    scene.frequency = args.frequency_hz
    array = dict(num_rows=1, num_cols=1, vertical_spacing=0.5, horizontal_spacing=0.5,
                 pattern="iso", polarization="V")  # fmt: skip
    scene.tx_array = rt.PlanarArray(**array)
    scene.rx_array = rt.PlanarArray(**array)
    scene.add(rt.Transmitter(name="tx", position=list(map(float, tx_position)),
                             power_dbm=args.power_dbm))  # fmt: skip
    c = grid.cell_size_m
    size = (grid.nx * c, grid.ny * c)
    center = (grid.x_min_m + size[0] / 2, grid.y_min_m + size[1] / 2, args.rx_height_m)
    t_load = time.perf_counter() - t0
    t1 = time.perf_counter()
    rm = rt.RadioMapSolver()(scene, center=list(center), orientation=[0.0, 0.0, 0.0],
                             size=list(size), cell_size=[c, c], samples_per_tx=args.sionna_rays,
                             max_depth=args.depth, refraction=True,
                             diffraction=args.sionna_diffraction, seed=1)  # fmt: skip
    pg = np.asarray(rm.path_gain.numpy())[0]
    centers = np.asarray(rm.cell_centers.numpy())
    return pg, centers, t_load, time.perf_counter() - t1


def _stats(d):
    return {
        "cells": int(len(d)),
        "median_abs_db": float(np.median(np.abs(d))) if len(d) else None,
        "p90_abs_db": float(np.percentile(np.abs(d), 90)) if len(d) else None,
        "median_db": float(np.median(d)) if len(d) else None,
    }


def compare(whgen_map, pg_sionna, centers, grid, regions=()):
    x, y = grid.cell_centers_m()
    if not (
        np.allclose(centers[..., 0], x, atol=1e-3) and np.allclose(centers[..., 1], y, atol=1e-3)
    ):
        raise SystemExit("Sionna's cells do not line up with whgen's grid")
    ours = whgen_map.path_gain_db.astype(np.float64)
    theirs = 10 * np.log10(np.where(pg_sionna > 0, pg_sionna, np.nan))
    both = np.isfinite(ours) & np.isfinite(theirs) & whgen_map.valid
    diff = ours - theirs
    out = {
        "cells": int(grid.nx * grid.ny),
        "cells_both_reach": int(both.sum()),
        "whgen_only": int((np.isfinite(ours) & ~np.isfinite(theirs) & whgen_map.valid).sum()),
        "sionna_only": int((~np.isfinite(ours) & np.isfinite(theirs)).sum()),
    }
    for name, sel in (
        ("all", both),
        ("los", both & whgen_map.los),
        ("nlos", both & ~whgen_map.los),
    ):
        out[name] = _stats(diff[sel])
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


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--preset", default="quickstart")
    p.add_argument("--dataset", type=Path, default=None,
                   help="use sample --index of this existing dataset (e.g. a whgen import)")  # fmt: skip
    p.add_argument("--index", type=int, default=0)
    p.add_argument("--resolution", type=int, default=64)
    p.add_argument("--frequency-hz", type=float, default=3.5e9)
    p.add_argument("--power-dbm", type=float, default=5.0)
    p.add_argument("--rx-height-m", type=float, default=1.5)
    p.add_argument("--tx", default="corner", help="corner, center or X,Y,Z (metres)")
    p.add_argument("--whgen-rays", type=int, default=100_000)
    p.add_argument("--image-order", type=int, default=1)
    p.add_argument("--sionna-rays", type=int, default=1_000_000)
    p.add_argument("--depth", type=int, default=3, help="Sionna max_depth")
    p.add_argument("--sionna-diffraction", action="store_true")
    p.add_argument("--region", type=parse_region, action="append", default=[],
                   help="also report cells in NAME:x0,y0,x1,y1 (metres); repeatable")  # fmt: skip
    p.add_argument("--json", type=Path, default=None, help="also write the figures here")
    p.add_argument("--save", type=Path, default=None,
                   help="also write both path-gain maps (dB), los and valid to this .npz")  # fmt: skip
    args = p.parse_args()

    from warehouse_gen.labelconfig import parse_tx

    with tempfile.TemporaryDirectory() as tmp:
        scene, manifest, xml = whgen_scene(args.preset, args.resolution, args.index, Path(tmp),
                                           args.dataset)  # fmt: skip
        tx = parse_tx(args.tx, manifest["room_size_m"], 0.5)
        m, grid, t_whgen = run_whgen(scene, manifest, tx, args)
        pg, centers, t_load, t_sionna = run_sionna(xml, grid, tx, args)
    result = compare(m, pg, centers, grid, args.region)
    result.update(
        preset=args.preset, resolution=args.resolution, tx_m=list(tx),
        frequency_hz=args.frequency_hz, whgen_s=round(t_whgen, 3),
        sionna_load_s=round(t_load, 3), sionna_s=round(t_sionna, 3),
        sionna_rays=args.sionna_rays, sionna_depth=args.depth,
        sionna_diffraction=args.sionna_diffraction, whgen_sbr_rays=args.whgen_rays,
    )  # fmt: skip
    a = result["all"]
    source = args.dataset or args.preset
    print(f"{source} sample {args.index}, {grid.ny} x {grid.nx} cells, tx {tuple(tx)}")
    print(f"cells both reach: {result['cells_both_reach']} of {result['cells']} "
          f"(whgen only {result['whgen_only']}, Sionna only {result['sionna_only']})")  # fmt: skip
    for name, r in [(n, result[n]) for n in ("all", "los", "nlos")] + list(
        result["regions"].items()
    ):
        if r["cells"]:
            print(f"  {name:<4} {r['cells']:>6} cells: |whgen - Sionna| median {r['median_abs_db']:.2f} dB, "
                  f"p90 {r['p90_abs_db']:.2f} dB; median whgen - Sionna {r['median_db']:+.2f} dB")  # fmt: skip
    print(f"time: whgen {t_whgen:.2f} s; Sionna RT {t_sionna:.2f} s (+ {t_load:.2f} s scene load), "
          f"ratio {t_sionna / t_whgen:.1f}x")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    if args.save:
        theirs = 10 * np.log10(np.where(pg > 0, pg, np.nan))
        np.savez(args.save, whgen_db=m.path_gain_db, sionna_db=theirs, los=m.los, valid=m.valid,
                 x_m=grid.cell_centers_m()[0], y_m=grid.cell_centers_m()[1])  # fmt: skip
    return a


if __name__ == "__main__":
    main()
