"""Reproduce the MapViT paper's comparisons on whgen data at a reduced, CPU-friendly scale.

Scale (default ``--scale 2``, 49 minutes on 2 quiet cores with the multipath labels): 64 x 64
maps; stage 1 on 40 sequences x 100 frames (4 000 frames, 9:1 split by sequence), window 4, 8
epochs; stage 2 on 500 independent scenes (9:1) labelled with the corner transmitter,
fine-tuned from stage 1 for 24 epochs; few-shot transfer with 50 labelled samples, 60 epochs,
with and without pre-training, for radio, illumination and temperature; the paper's
out-of-distribution test: the stage-2 models scored on 100 other scenes with every rack in
areas 1 and 4 removed (``mapvit-ood``, 90 of them scored). Adam, lr 1e-3, MSE, batch 16, as in the paper (which trains 50-100 epochs on
10k / 1k maps of 128 px).

Every table also scores two baselines that need no geometry
(:mod:`warehouse_gen.train.priors`): the position prior (the per-cell mean of the training
labels) and the free-space prior (Friis from the transmitter, rescaled by a line fitted on
the training labels; radio only), and the script reports per label set the share of the label
variance not explained by the per-position mean.

    python bench/reproduce.py --out out/reproduce [--scale 2] [--resolution 64]
    python bench/reproduce.py --out out/paper --paper --device cuda --workers 16   # a GPU machine

``--scale`` multiplies the base sizes (20 sequences x 50 frames, 250 scenes) and epochs (4, 12,
30); larger scales suit a GPU machine. Prints the tables and writes ``results.json`` (after
each step) and the trained models under ``checkpoints/``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch

from warehouse_gen.config import resolve_preset
from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest
from warehouse_gen.train import (
    evaluate,
    save_checkpoint,
    score_priors,
    stage1_position_prior,
    train,
)

PAPER = {
    "stage1": {"vit": 29.01, "cnn": 27.53, "mlp": 24.06},
    "stage2": {"vit": 21.00, "cnn": 20.36, "mlp": 19.69},
    "ood": {"vit": 14.50, "cnn": 14.06},
}
#: Label set of each few-shot task (the stage-2 radio set is the first).
FEWSHOT = (("radio", "tx-corner"), ("light", "light"), ("heat", "heat"))
#: ... of the diverse family, whose label sets place the transmitter, lamps and heat sources
#: where each scene drew them (and the models see the draws as input channels).
FEWSHOT_DIVERSE = (("radio", "tx-scene"), ("light", "light"), ("heat", "heat"))


def fewshot_sets(family: str = ""):
    """The (task, label set) pairs of a preset family."""
    return FEWSHOT_DIVERSE if family else FEWSHOT


PRIORS = ("position", "free_space")


#: The paper's sizes (``--paper``): 50 x 200 stage-1 frames, 1 000 stage-2 scenes, 50 / 100
#: epochs; the OOD set and the few-shot epochs are whgen's choice (the paper gives neither).
PAPER_SIZES = {"s1_scenes": 50, "s1_frames": 200, "s2_scenes": 1000, "ood_scenes": 200,
               "e1": 50, "e2": 100, "ef": 100}  # fmt: skip


def sizes(scale: float, paper: bool = False) -> dict:
    """Dataset sizes and epochs of a run: the paper's, or the base sizes times ``scale``."""
    if paper:
        return dict(PAPER_SIZES)
    e1, e2, ef = (max(1, round(e * scale)) for e in (4, 12, 30))
    return {"s1_scenes": max(10, int(20 * scale)), "s1_frames": max(10, int(50 * scale)),
            "s2_scenes": max(20, int(250 * scale)), "ood_scenes": max(20, int(50 * scale)),
            "e1": e1, "e2": e2, "ef": ef}  # fmt: skip


def build(out: Path, size: dict, res: int, workers: int, family: str = "", radio=()):
    """Generate and label the stage-1, stage-2 and (without ``family``) OOD sets of
    :func:`sizes` ``size``; returns their directories (OOD: None for a family). ``family`` is a
    preset suffix (``-diverse``), ``radio`` overrides of the radio set (``sbr_rays=200000``)."""
    s1 = out / "stage1"
    cfg1 = resolve_preset(f"mapvit-stage1{family}", [f"sequences.scenes={size['s1_scenes']}",
                                            f"sequences.frames={size['s1_frames']}",
                                            f"render.resolution={res}", "storage.samples_per_shard=250"])  # fmt: skip
    generate_dataset(cfg1, s1, preset=f"mapvit-stage1{family}", workers=workers)
    s2 = out / "stage2"
    cfg2 = resolve_preset(f"mapvit-stage2{family}", [f"sequences.scenes={size['s2_scenes']}",
                                            f"render.resolution={res}", "storage.samples_per_shard=50"])  # fmt: skip
    generate_dataset(cfg2, s2, preset=f"mapvit-stage2{family}", workers=workers)
    sets = fewshot_sets(family)
    _label(s2, tuple(label for _, label in sets), workers, radio, sets[0][1])
    if family:
        return s1, s2, None
    # the paper's OOD test: other scenes, racks removed in areas 1 and 4; 90 % of them scored
    ood = out / "ood"
    cfg3 = resolve_preset("mapvit-ood", [f"sequences.scenes={size['ood_scenes']}",
                                         "sequences.test_fraction=0.9",
                                         f"render.resolution={res}", "storage.samples_per_shard=50"])  # fmt: skip
    generate_dataset(cfg3, ood, preset="mapvit-ood", workers=workers)
    _label(ood, ("tx-corner",), workers, radio)
    return s1, s2, ood


def _label(directory: Path, names, workers: int, radio=(), radio_set: str = "tx-corner"):
    m = read_manifest(directory)
    sets = resolve_label_sets(m, kinds=["radio", "light", "heat"])
    sets = {k: v for k, v in sets.items() if k in names}
    if radio:
        sets |= resolve_label_sets(m, kinds=["radio"], name=radio_set, overrides=list(radio))
    label_dataset(directory, sets, workers=workers)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/reproduce"))
    ap.add_argument("--scale", type=float, default=2.0)
    ap.add_argument("--resolution", type=int, default=None, help="default 64 (128 with --paper)")
    ap.add_argument("--paper", action="store_true",
                    help="the paper's sizes (PAPER_SIZES, 128 px): a GPU machine's run")  # fmt: skip
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--family", default="", choices=["", "-diverse"],
                    help="preset family: '' (the paper's presets) or -diverse (diverse layouts; "
                         "no OOD test)")  # fmt: skip
    ap.add_argument(
        "--radio",
        action="append",
        default=[],
        help="override of the radio label set, e.g. sbr_rays=200000 (repeatable)",
    )
    ap.add_argument("--device", default="auto", help="auto, cpu, cuda or mps")
    ap.add_argument("--loader-workers", type=int, default=0, help="DataLoader workers")
    ap.add_argument("--fresh-head", action="store_true",
                    help="fine-tunings draw the output layer afresh (train --fresh-head)")  # fmt: skip
    args = ap.parse_args()
    torch.set_num_threads(args.workers)
    if args.resolution is None:
        args.resolution = 128 if args.paper else 64
    t0 = time.time()
    size = sizes(args.scale, args.paper)
    s1, s2, ood = build(args.out, size, args.resolution, args.workers, args.family, args.radio)
    results = {"scale": vars(args) | {"out": str(args.out)}, "sizes": size, "stage1": {}, "stage2": {},
               "ood": {}, "fewshot": {}, "unexplained_fraction": {}, "seconds_at": {}}  # fmt: skip
    results["seconds_at"]["data"] = time.time() - t0
    print(f"data ready in {time.time() - t0:.0f} s", flush=True)
    results["device"] = _device_name(args.device)
    run(args, results, s1, s2, ood, t0)
    print_tables(results)


def _device_name(device: str) -> str:
    from warehouse_gen.train import resolve_device

    dev = resolve_device(device)
    if dev.type == "cuda":
        return torch.cuda.get_device_name(dev)
    return f"{dev.type} ({torch.get_num_threads()} threads)"


def _log(results, key, r, t0):
    results["seconds_at"][key] = time.time() - t0
    psnr = r["global"]["psnr_db"]
    print(f"{key}: PSNR {psnr:.2f} dB ({time.time() - t0:.0f} s)", flush=True)


def _save(args, results):
    (args.out / "results.json").write_text(json.dumps(results, indent=1))


def run(args, results, s1, s2, ood, t0):
    size = results.get("sizes") or sizes(args.scale)
    e1, e2, ef = size["e1"], size["e2"], size["ef"]
    dev = {"device": args.device, "workers": args.loader_workers}
    fresh = {"fresh_head": args.fresh_head}
    ckpt = args.out / "checkpoints"
    # the priors and the variance not explained by position: no training, so first
    results["stage1"]["position"] = stage1_position_prior(s1)
    fewshot = fewshot_sets(args.family)
    for task, label in fewshot:
        p = score_priors(s2, task, label)
        results["unexplained_fraction"][label] = {
            "train": p["unexplained_fraction"], "test": p["unexplained_fraction_test"]}  # fmt: skip
        if task == "radio":
            results["stage2"] |= {k: p[k] for k in PRIORS}
            if ood is not None:
                q = score_priors(s2, task, label, test_directory=ood)
                results["ood"] |= {k: q[k] for k in PRIORS}
        f = score_priors(s2, task, label, limit=50)
        for k in PRIORS:
            if f[k] is not None:
                results["fewshot"][f"{task}/{k}"] = f[k]
    _save(args, results)
    pre = {}
    for name in ("vit", "cnn", "mlp"):
        pre[name] = train(name, s1, "stage1", window=4, epochs=e1, batch_size=16, seed=0, **dev)
        save_checkpoint(ckpt / f"{name}-stage1.pt", *pre[name])
        results["stage1"][name] = r = evaluate(*pre[name], s1)
        _log(results, f"stage1 {name}", r, t0)
    _save(args, results)
    for name in ("vit", "cnn", "mlp"):
        tuned = train(
            name, s2, "radio", epochs=e2, batch_size=16, init=pre[name], label=fewshot[0][1],
            **fresh, **dev,
        )  # fmt: skip
        save_checkpoint(ckpt / f"{name}-stage2.pt", *tuned)
        results["stage2"][name] = r = evaluate(*tuned, s2)
        _log(results, f"stage2 {name}", r, t0)
        if ood is not None:
            results["ood"][name] = r = evaluate(*tuned, ood)
            _log(results, f"ood {name}", r, t0)
        _save(args, results)
    for task, label in fewshot:
        for init in ("pretrained", "scratch"):
            kw = {"init": pre["vit"], **fresh} if init == "pretrained" else {"window": 4}
            model = train(
                "vit",
                s2,
                task,
                epochs=ef,
                batch_size=16,
                limit=50,
                label=label,
                seed=0,
                **kw,
                **dev,
            )
            results["fewshot"][f"{task}/{init}"] = r = evaluate(*model, s2)
            _log(results, f"fewshot {task} {init}", r, t0)
    results["seconds"] = time.time() - t0
    _save(args, results)


def _row(r, regions):
    return " ".join(f"{r[k]['psnr_db']:6.2f}" for k in regions)


def print_tables(results):
    areas = ["global"] + [f"area{i}" for i in range(1, 6)]
    print("\nstage 1 PSNR [dB]   whgen   paper")
    for n in ("vit", "cnn", "mlp", "position"):
        paper = PAPER["stage1"].get(n)
        print(f"  {n:<10} {results['stage1'][n]['global']['psnr_db']:6.2f}  "
              f"{'' if paper is None else f'{paper:6.2f}'}")  # fmt: skip
    for key, title in (("stage2", "stage 2 RQMap"), ("ood", "OOD (racks removed in areas 1, 4)")):
        if not results[key]:
            continue
        print(f"{title} PSNR [dB], global and areas 1-5   (paper global)")
        for n in ("vit", "cnn", "mlp", *PRIORS):
            paper = PAPER[key].get(n)
            print(f"  {n:<10} {_row(results[key][n], areas)}"
                  f"{'' if paper is None else f'   ({paper:.2f})'}")  # fmt: skip
    print("few-shot (50 samples, ViT) PSNR [dB]: pretrained / scratch / position / free space")
    for task, _ in FEWSHOT:  # the same tasks in every family
        cells = [results["fewshot"].get(f"{task}/{k}") for k in ("pretrained", "scratch", *PRIORS)]
        print("  " + f"{task:<6} " + " / ".join("-" if c is None else f"{c['global']['psnr_db']:6.2f}"
                                               for c in cells))  # fmt: skip
    print("label variance not explained by the per-position mean (train / test split)")
    for label, u in results["unexplained_fraction"].items():
        print(f"  {label:<10} {100 * u['train']:5.1f} % / {100 * u['test']:5.1f} %")
    if "seconds" in results:
        print(f"total {results['seconds']:.0f} s")


if __name__ == "__main__":
    main()
