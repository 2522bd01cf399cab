"""Training and evaluation loops (the two-stage scheme of the MapViT paper, Algorithm 1)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch

from warehouse_gen.loader import WhgenDataset
from warehouse_gen.torchdata import TorchDataset

from .metrics import evaluate_maps
from .models import build_model, n_params
from .tasks import TASK_TARGETS, TASKS


def task_dataset(
    directory, task: str, split: str, window: int, label=None, limit=None
) -> WhgenDataset:
    """The loader view of a task: stage-1 windows, or depth -> label map."""
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r} (choose {', '.join(TASKS)})")
    if task == "stage1":
        ds = WhgenDataset(directory, split, "stage1", window=window)
    else:
        field = TASK_TARGETS.get(task, (None,))[0]
        if label is None:
            sets = _read_manifest(directory).get("labels", {})
            kinds = [n for n, e in sets.items() if e.get("kind") == TASKS[task]
                     and (field is None or field in e.get("maps", {}))]  # fmt: skip
            if not kinds:
                kind = TASKS[task]
                raise ValueError(
                    f"{directory}: no {kind} label set"
                    + (f" with {field} maps (channel=true)" if field else "")
                    + f" (run `whgen label {directory} --labels {kind}`)"
                )
            label = kinds[0]
        ds = WhgenDataset(directory, split, "stage2", window=0, label=label, target_field=field)
    if limit is not None:
        ds = ds.subset(range(min(int(limit), len(ds))))
    return ds


def learned_target(batch, task: str):
    """The map the model learns: the loader's target, scaled for tasks of TASK_TARGETS."""
    if task in TASK_TARGETS:
        return (batch["target"] / TASK_TARGETS[task][1]).clamp(0.0, 1.0)
    return batch["target"]


def _inputs(batch, in_channels: int):
    x = batch["depth"]
    if x.dim() == 3:  # a single frame: repeat it to the model's input channels
        x = x.unsqueeze(1).expand(-1, in_channels, -1, -1)
    return x.contiguous()


def train(
    model_name: str,
    directory,
    task: str,
    *,
    window: int = 4,
    epochs: int = 10,
    batch_size: int = 16,
    lr: float = 1e-3,
    seed: int = 0,
    init: tuple | None = None,
    limit: int | None = None,
    label: str | None = None,
    width: float = 1.0,
    eval_split: str | None = "test",
    on_step: Callable[[int, int, float], None] | None = None,
    on_epoch: Callable[[dict], None] | None = None,
):
    """Train one model; returns ``(model, config)``.

    ``init`` = ``(model, config)`` of a checkpoint to start from (fine-tuning from the geometry
    foundation model); otherwise from scratch. Adam, MSE (over valid cells for labels).

    Parameters
    ----------
    eval_split : str or None
        Split scored after every epoch (global MSE and PSNR over valid cells); None, or a
        dataset without that split, skips it. Scoring draws no random numbers, so the trained
        weights do not depend on it.
    on_step : callable(step, total_steps, loss), optional
    on_epoch : callable(dict), optional
        Called after each epoch with ``epoch`` (1-based), ``epochs``, ``loss`` (mean training
        loss of the epoch), ``test_mse`` and ``test_psnr_db`` (None without ``eval_split``)
        and ``seconds`` (wall time of the epoch, scoring included).
    """
    torch.manual_seed(seed)
    ds = task_dataset(directory, task, "train", window, label, limit)
    test_ds = _split_dataset(directory, task, eval_split, window, ds.label)
    size = int(ds.grid["nx"])
    if init is not None:
        model, base = init
        if base["model"] != model_name:
            raise ValueError(f"--init is a {base['model']} checkpoint, not {model_name}")
        in_channels = base["in_channels"]
    else:
        in_channels = window
        model = build_model(model_name, in_channels, size, width)
    tds = TorchDataset(ds)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    steps = 0
    total = epochs * int(np.ceil(len(ds) / batch_size))
    model.train()
    for epoch in range(epochs):
        t0 = time.perf_counter()
        losses = []
        order = [int(i) for i in ds.epoch_order(seed, epoch)]
        loader = torch.utils.data.DataLoader(
            tds, batch_size=batch_size, sampler=order, num_workers=0
        )
        for batch in loader:
            x = _inputs(batch, in_channels)
            y = learned_target(batch, task).unsqueeze(1)
            pred = model(x)
            if "valid" in batch:
                m = batch["valid"].unsqueeze(1).float()
                loss = ((pred - y) ** 2 * m).sum() / m.sum().clamp(min=1.0)
            else:
                loss = torch.mean((pred - y) ** 2)
            opt.zero_grad()
            loss.backward()
            opt.step()
            steps += 1
            losses.append(loss.item())
            if on_step:
                on_step(steps, total, losses[-1])
        if on_epoch:
            scores = _score(model, test_ds, in_channels, task) if test_ds is not None else None
            model.train()
            on_epoch({
                "epoch": epoch + 1,
                "epochs": epochs,
                "loss": float(np.mean(losses)) if losses else float("nan"),
                "test_mse": scores["global"]["mse"] if scores else None,
                "test_psnr_db": scores["global"]["psnr_db"] if scores else None,
                "seconds": time.perf_counter() - t0,
            })  # fmt: skip
    config = {
        "model": model_name,
        "task": task,
        "in_channels": in_channels,
        "size": size,
        "width": width,
        "window": window,
        "label": ds.label,
        "epochs": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        "train_samples": len(ds),
        "init": None if init is None else init[1].get("task"),
        "params": n_params(model),
    }
    return model, config


def _split_dataset(directory, task, split, window, label):
    """The loader view of ``split`` for per-epoch scores, or None if the dataset has none."""
    if split is None:
        return None
    splits = {s.get("split") for s in _read_manifest(directory).get("shards", [])}
    if split not in splits:
        return None
    return task_dataset(directory, task, split, window, label)


def _read_manifest(directory) -> dict:
    from warehouse_gen.store import read_manifest

    return read_manifest(directory)


def evaluate(model, config: dict, directory, split: str = "test", limit=None) -> dict:
    """Global and per-area MSE/PSNR on a split, and inference time per map."""
    ds = task_dataset(
        directory, config["task"], split, config.get("window", 4), config.get("label"), limit
    )
    return _score(model, ds, config["in_channels"], config["task"])


@torch.no_grad()
def _score(model, ds, in_channels: int, task: str) -> dict:
    model.eval()
    preds, targets, valid = [], [], []
    t = 0.0
    loader = torch.utils.data.DataLoader(TorchDataset(ds), batch_size=16, num_workers=0)
    for batch in loader:
        x = _inputs(batch, in_channels)
        t0 = time.perf_counter()
        p = model(x)[:, 0]
        t += time.perf_counter() - t0
        preds.append(p.numpy())
        targets.append(learned_target(batch, task).numpy())
        valid.append(batch["valid"].numpy() if "valid" in batch else np.ones(p.shape, bool))
    result = evaluate_maps(
        np.concatenate(preds), np.concatenate(targets), np.concatenate(valid), ds.area_masks()
    )
    result["samples"] = len(ds)
    result["inference_ms_per_map"] = 1e3 * t / max(len(ds), 1)
    return result
