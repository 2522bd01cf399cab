"""Cross-check whgen's channel maps against Sionna RT's PathSolver at receiver points.

Not part of CI: needs ``sionna-rt`` 2.2 in the same environment as whgen (see
bench/bench_sionna.py for the LLVM note). For each sample the script exports the scene as
bench_sionna does (``whgen export --format mitsuba --slabs volume``), picks ``--points``
valid receiver cells at random (seeded; half with line of sight to the transmitter, half
without, where there are enough), and computes at each

* whgen: the channel maps of ``label_radio`` (its defaults but ``max_depth`` and the
  scattering coefficient of ``--config``, default depth 3 without diffuse scattering), read at
  the cell, once per ``--local-mean-m`` window (default: per-cell estimates, and whgen's own
  2 m local mean, the label a user gets; one table row each);
* Sionna RT: ``PathSolver`` (``synthetic_array``, line of sight, specular reflection,
  refraction, diffraction; diffuse reflection only if S > 0) at the cell centre, isotropic V
  transmitter and a V+H isotropic receiver (both polarisations' power, as whgen's
  unpolarised paths); from its paths ``|a|^2``, ``tau`` and ``phi_r, theta_r`` the same
  statistics as whgen's (:mod:`labels.radio.channel`): earliest delay, power-weighted RMS
  delay spread (ITU-R P.1407), circular mean arrival azimuth.

``--replay RUN.json`` takes Sionna's figures from the ``--json`` of an earlier run at the
same points (Sionna at 1e7 rays takes many minutes) and recomputes only whgen's side.

It prints, per sample, the median |toa difference| (ns), the median |relative delay spread
difference| and the median |arrival azimuth difference| (degrees) over the points where one
path dominates Sionna's channel (its strongest path carries at least ``--dominant`` of the
power), with the LOS / NLOS split, and both run times.

Usage::

    DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so \\
        python bench/bench_sionna_paths.py --index 0 1 2 --points 64 --table rows.md
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_sionna import dataset_scenes, parse_config  # noqa: E402

SPEED_OF_LIGHT_M_S = 299_792_458.0


def pick_points(m, count, rng):
    """Flat cell indices: up to ``count // 2`` with line of sight, the rest without."""
    valid = m.valid.ravel()
    los = m.los.ravel() & valid
    nlos = ~m.los.ravel() & valid
    n_los = min(count // 2, int(los.sum()))
    n_nlos = min(count - n_los, int(nlos.sum()))
    pick = np.concatenate([rng.choice(np.flatnonzero(los), n_los, replace=False),
                           rng.choice(np.flatnonzero(nlos), n_nlos, replace=False)])  # fmt: skip
    return np.sort(pick)


def run_whgen(scene, grid, tx_position, args, depth, s, local_mean_m):
    from labels.radio import RadioConfig, Transmitter, label_radio
    from warehouse_gen.labelscene import label_scene

    config = RadioConfig(frequency_hz=args.frequency_hz, rx_height_m=args.rx_height_m,
                         max_depth=depth, scattering_coefficient=s,
                         local_mean_m=local_mean_m)  # fmt: skip
    tx = Transmitter(tuple(tx_position))
    ls = label_scene(scene)
    label_radio(ls, tx, grid, config, threads=args.threads)  # warm-up
    t0 = time.perf_counter()
    m = label_radio(ls, tx, grid, config, rng=np.random.default_rng(0), threads=args.threads)
    return m, time.perf_counter() - t0


def run_sionna(xml, points_m, tx_position, args, depth, s, warm_up=True):
    """Per point: (power (k,), tau_s (k,), phi_r (k,), theta_r (k,)) of the valid paths;
    ``warm_up``: solve once untimed first (kernel compilation; Dr.Jit caches the compiled
    kernels, so only the first batch warms up)."""
    import sionna.rt as rt

    scene = rt.load_scene(str(xml))
    scene.frequency = args.frequency_hz
    scene.tx_array = rt.PlanarArray(num_rows=1, num_cols=1, pattern="iso", polarization="V")
    scene.rx_array = rt.PlanarArray(num_rows=1, num_cols=1, pattern="iso", polarization="VH")
    scene.add(rt.Transmitter(name="tx", position=list(map(float, tx_position))))
    for i, p in enumerate(points_m):
        scene.add(rt.Receiver(name=f"rx{i}", position=list(map(float, p))))
    for material in scene.radio_materials.values():
        material.scattering_coefficient = s
    solver = rt.PathSolver()
    kwargs = dict(max_depth=depth, samples_per_src=args.sionna_rays,
                  max_num_paths_per_src=args.max_paths, los=True, specular_reflection=True,
                  diffuse_reflection=s > 0, refraction=True, diffraction=True,
                  synthetic_array=True, seed=1)  # fmt: skip
    if warm_up:
        solver(scene, **kwargs)  # kernel compilation
    t0 = time.perf_counter()
    paths = solver(scene, **kwargs)
    elapsed = time.perf_counter() - t0
    a_re, a_im = (np.asarray(x.numpy()) for x in paths.a)
    power = (a_re**2 + a_im**2).sum(axis=(1, 3))[:, 0]  # (rx, paths): both rx polarisations
    tau = np.asarray(paths.tau.numpy())[:, 0]
    phi = np.asarray(paths.phi_r.numpy())[:, 0]
    theta = np.asarray(paths.theta_r.numpy())[:, 0]
    valid = np.asarray(paths.valid.numpy())[:, 0] & (tau >= 0) & (power > 0)
    out = [(power[i][valid[i]], tau[i][valid[i]], phi[i][valid[i]], theta[i][valid[i]])
           for i in range(len(points_m))]  # fmt: skip
    if int(valid.sum()) >= 0.5 * args.max_paths:
        # Sionna stores at most max_num_paths_per_src candidates (diffuse paths to every
        # receiver and specular chains share the budget) and drops the rest silently
        print(f"warning: {int(valid.sum())} Sionna paths against a budget of {args.max_paths}: "
              "candidates may have been dropped (raise --max-paths)", file=sys.stderr)  # fmt: skip
    return out, elapsed


def sionna_stats(power, tau, phi):
    """toa (s), RMS delay spread (s), circular mean azimuth (deg), strongest path's share."""
    if not len(power):
        return np.nan, np.nan, np.nan, np.nan
    total = power.sum()
    mean = (power * tau).sum() / total
    spread = np.sqrt(max((power * tau**2).sum() / total - mean**2, 0.0))
    az = np.degrees(np.angle((power * np.exp(1j * phi)).sum()))
    return tau.min(), spread, az, power.max() / total


def angle_diff_deg(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0)


def summarise_sionna(sionna):
    """Per point: the statistics of :func:`sionna_stats`, the path gain (dB, the power sum of
    the paths) and the number of paths, as a dict of lists (what ``--replay`` reads back)."""
    st = np.array([sionna_stats(p, t, f) for p, t, f, _ in sionna])
    with np.errstate(divide="ignore"):
        gain = [float(10 * np.log10(p.sum())) if len(p) else -np.inf for p, *_ in sionna]
    return {"sionna_toa_s": st[:, 0].tolist(), "sionna_delay_spread_s": st[:, 1].tolist(),
            "sionna_azimuth_deg": st[:, 2].tolist(), "sionna_strongest_share": st[:, 3].tolist(),
            "sionna_path_gain_db": gain, "sionna_paths": [len(p[0]) for p in sionna]}  # fmt: skip


def compare(m, cells, sionna, dominant):
    """``sionna``: the dict of :func:`summarise_sionna` at ``cells``."""
    ch = {k: v.ravel()[cells].astype(np.float64) for k, v in m.channel.items()}
    st = np.stack([np.asarray(sionna[k], dtype=np.float64) for k in
                   ("sionna_toa_s", "sionna_delay_spread_s", "sionna_azimuth_deg",
                    "sionna_strongest_share")], axis=1)  # fmt: skip
    both = np.isfinite(st[:, 0]) & np.isfinite(ch["toa_s"])
    los = m.los.ravel()[cells]
    toa_ns = np.abs(ch["toa_s"] - st[:, 0]) * 1e9
    with np.errstate(divide="ignore", invalid="ignore"):
        spread_rel = np.abs(ch["delay_spread_s"] / st[:, 1] - 1.0)
    az = angle_diff_deg(ch["aoa_azimuth_deg"], st[:, 2])
    dom = both & (st[:, 3] >= dominant)

    def med(x, sel):
        x = x[sel & np.isfinite(x)]
        return float(np.median(x)) if len(x) else None

    whgen_db = m.path_gain_db.ravel()[cells].astype(np.float64)
    # runs before the path gain was recorded have none
    sionna_db = sionna.get("sionna_path_gain_db", [np.nan] * len(cells))
    gain_diff = whgen_db - np.asarray(sionna_db, dtype=np.float64)
    out = {"points": int(len(cells)), "both": int(both.sum()), "dominant": int(dom.sum()),
           "sionna_paths_total": int(sum(sionna["sionna_paths"]))}  # fmt: skip
    for name, sel in (("all", both), ("los", both & los), ("nlos", both & ~los)):
        out[name] = {"toa_ns": med(toa_ns, sel), "delay_spread_rel": med(spread_rel, sel),
                     "azimuth_deg": med(az, sel & dom), "points": int(sel.sum()),
                     "dominant": int((sel & dom).sum()),
                     "gain_whgen_minus_sionna_db": med(gain_diff, sel)}  # fmt: skip
    out["per_point"] = dict(sionna) | {
        "whgen_toa_s": ch["toa_s"].tolist(), "whgen_delay_spread_s": ch["delay_spread_s"].tolist(),
        "whgen_azimuth_deg": ch["aoa_azimuth_deg"].tolist(), "los": los.tolist(),
        "cells": cells.tolist(), "whgen_path_gain_db": whgen_db.tolist(),
        "whgen_components_db": {k: v.ravel()[cells].astype(np.float64).tolist()
                                for k, v in m.components_db.items()},
    }  # fmt: skip
    return out


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def row(source, index, depth, s, r):
    lm = r["local_mean_m"]
    parts = [f"{source} {index}", f"depth {depth}, S {s:g}",
             f"{lm:g} m" if lm else "per cell", f"{r['both']} ({r['dominant']})"]  # fmt: skip
    for name in ("los", "nlos", "all"):
        v = r[name]
        parts.append(
            f"{fmt(v['toa_ns'], '.2f')} / {fmt(100 * v['delay_spread_rel'] if v['delay_spread_rel'] is not None else None, '.0f')} % / {fmt(v['azimuth_deg'], '.1f')}"
        )
    parts.append(
        " / ".join(fmt(r[n]["gain_whgen_minus_sionna_db"], "+.1f") for n in ("los", "nlos"))
    )
    parts += [f"{r['sionna_paths_total']}", f"{r['whgen_s']:.2f}", f"{r['sionna_s']:.2f}"]
    return "| " + " | ".join(parts) + " |"


HEADER = (
    "| scene | mechanisms | whgen local mean | points (one dominant path) | LOS: toa ns / spread / azimuth deg "
    "| NLOS: toa ns / spread / azimuth deg | all: toa ns / spread / azimuth deg "
    "| path gain whgen - Sionna dB, LOS / NLOS | Sionna paths | whgen s (map) | Sionna s (points) |"
    "\n|---|---|---|---|---|---|---|---|---|---|---|"
)


def main():
    from raytrace import GridSpec
    from warehouse_gen.config import parse_tx

    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--preset", default="quickstart")
    p.add_argument("--dataset", type=Path, default=None, help="samples of an existing dataset")
    p.add_argument("--index", type=int, nargs="+", default=[0])
    p.add_argument("--resolution", type=int, default=128)
    p.add_argument("--frequency-hz", type=float, default=3.5e9)
    p.add_argument("--rx-height-m", type=float, default=1.5)
    p.add_argument("--tx", default="corner", help="corner, center or X,Y,Z (metres)")
    p.add_argument("--config", type=parse_config, default=(3, 0.0),
                   help="MAX_DEPTH:S (default 3:0)")  # fmt: skip
    p.add_argument("--points", type=int, default=64, help="receiver points per sample (>= 50)")
    p.add_argument("--dominant", type=float, default=0.5,
                   help="the strongest Sionna path's share of the power for the azimuth median")  # fmt: skip
    p.add_argument("--sionna-rays", type=int, default=1_000_000)
    p.add_argument("--max-paths", type=int, default=1_000_000)
    p.add_argument("--sionna-batch", type=int, default=0,
                   help="receivers per PathSolver run (0: all in one). Diffuse paths to every "
                        "receiver share the run's --max-paths budget, so fewer receivers per "
                        "run let each have more rays' worth of paths within it")  # fmt: skip
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--local-mean-m", type=float, nargs="+", default=[0.0, 2.0],
                   help="whgen's local-mean windows, one row each (0: per-cell estimates; "
                        "2: whgen's default)")  # fmt: skip
    p.add_argument("--replay", type=Path, default=None,
                   help="take Sionna's figures at the same points from this --json of an "
                        "earlier run (same scene, points and mechanisms) instead of running it")  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="of the receiver points")
    p.add_argument("--table", type=Path, default=None, help="append the table rows here")
    p.add_argument("--json", type=Path, default=None, help="also write every figure here")
    args = p.parse_args()
    if args.sionna_batch < 0:
        p.error(f"--sionna-batch must be 0 (all receivers in one run) or more, got "
                f"{args.sionna_batch}")  # fmt: skip
    depth, s = args.config
    source = args.dataset.name if args.dataset else args.preset
    results, rows = [], []
    print(HEADER)
    with tempfile.TemporaryDirectory() as tmp:
        for index, scene, manifest, xml in dataset_scenes(args.preset, args.resolution,
                                                          args.index, Path(tmp), args.dataset):  # fmt: skip
            grid = GridSpec.from_attrs(manifest["grid"])
            tx = parse_tx(args.tx, manifest["room_size_m"], 0.5)
            maps = {lm: run_whgen(scene, grid, tx, args, depth, s, lm) for lm in args.local_mean_m}
            # the points depend only on validity and line of sight, the same for every window
            cells = pick_points(next(iter(maps.values()))[0], args.points,
                                np.random.default_rng([args.seed, index]))  # fmt: skip
            if args.replay:
                old = {(r["index"], r["max_depth"], r["scattering"]): r
                       for r in json.loads(args.replay.read_text())}  # fmt: skip
                earlier = old[(index, depth, s)]
                if earlier["per_point"]["cells"] != cells.tolist():
                    raise SystemExit(f"{args.replay}: other points than this run's")
                sionna = {k: v for k, v in earlier["per_point"].items() if k.startswith("sionna")}
                t_sionna, sionna_rays = earlier["sionna_s"], earlier["sionna_rays"]
            else:
                x, y = grid.cell_centers_m()
                pts = np.stack([x.ravel()[cells], y.ravel()[cells],
                                np.full(len(cells), args.rx_height_m)], axis=1)  # fmt: skip
                paths, t_sionna = [], 0.0
                step = args.sionna_batch or max(len(pts), 1)
                for a in range(0, len(pts), step):
                    part, t_part = run_sionna(xml, pts[a : a + step], tx, args, depth, s,
                                              warm_up=a == 0)  # fmt: skip
                    paths += part
                    t_sionna += t_part
                sionna, sionna_rays = summarise_sionna(paths), args.sionna_rays
            for lm, (m, t_whgen) in maps.items():
                r = compare(m, cells, sionna, args.dominant)
                r.update(source=str(source), index=index, max_depth=depth, scattering=s,
                         local_mean_m=lm, whgen_s=t_whgen, sionna_s=t_sionna, tx_m=list(tx),
                         sionna_rays=sionna_rays, sionna_batch=args.sionna_batch)  # fmt: skip
                results.append(r)
                rows.append(row(source, index, depth, s, r))
                print(rows[-1], flush=True)
    if args.table:
        with open(args.table, "a") as f:
            f.write("\n".join(rows) + "\n")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    return results


if __name__ == "__main__":
    main()
