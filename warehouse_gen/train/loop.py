"""Training and evaluation loops (the two-stage scheme of the MapViT paper, Algorithm 1)."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable

import numpy as np
import torch

from warehouse_gen.loader import WhgenDataset
from warehouse_gen.torchdata import TorchDataset

from .channels import batch_channels, channel_context
from .hardware import amp_enabled, autocast, grad_scaler, resolve_device
from .metrics import evaluate_maps
from .models import build_model, n_params, reset_output_layer
from .tasks import TASK_TARGETS, task_dataset


def learned_target(batch, task: str):
    """The map the model learns: the loader's target, scaled for tasks of TASK_TARGETS."""
    if task in TASK_TARGETS:
        return (batch["target"] / TASK_TARGETS[task][1]).clamp(0.0, 1.0)
    return batch["target"]


def input_context(ds: WhgenDataset):
    """The :class:`.channels.ChannelContext` of a stage-2 view whose label set places its
    transmitter, lamps or heat sources per scene (None: depth only)."""
    if ds.task != "stage2" or ds.label is None:
        return None
    return channel_context(ds.manifest, ds.label)


def model_inputs(batch, in_channels: int, ctx=None):
    """The model input ``(B, in_channels, ny, nx)``: the window of a stage-1 batch, or a
    stage-2 frame repeated to ``in_channels`` channels, its last ``k`` replaced by the ``k``
    draw channels of ``ctx`` (so a stage-1 model fine-tunes with them; docs/training.md)."""
    x = batch["depth"]
    if x.dim() == 3:  # a single frame: repeat it to the model's input channels
        k = len(ctx.names) if ctx is not None else 0
        if k >= in_channels:
            raise ValueError(f"{in_channels} input channels leave no room for depth and {k} draw channels")  # fmt: skip
        x = x.unsqueeze(1).expand(-1, in_channels - k, -1, -1)
        if k:
            extra = torch.from_numpy(batch_channels(ctx, batch))
            x = torch.cat([x, extra.to(x.dtype)], dim=1)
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
    fresh_head: bool = False,
    limit: int | None = None,
    label: str | None = None,
    width: float = 1.0,
    eval_split: str | None = "test",
    device: str = "auto",
    workers: int = 0,
    val_fraction: float = 0.0,
    amp: bool | None = None,
    resume: tuple | None = None,
    on_step: Callable[[int, int, float], None] | None = None,
    on_epoch: Callable[[dict], None] | None = None,
    on_checkpoint: Callable[[object, dict, dict], None] | None = None,
):
    """Train one model; returns ``(model, config)`` (the model on the CPU).

    ``init`` = ``(model, config)`` of a checkpoint to start from (fine-tuning from the geometry
    foundation model; a copy is trained, ``init`` itself is left as it is); otherwise from
    scratch; with ``fresh_head`` the output layer of the copy is drawn afresh
    (:func:`.models.reset_output_layer`). Adam, MSE (over valid cells for labels).

    Parameters
    ----------
    eval_split : str or None
        Split scored after every epoch (global MSE and PSNR over valid cells); None, or a
        dataset without that split, skips it. Scoring draws no random numbers, so the trained
        weights do not depend on it.
    device : {"auto", "cpu", "cuda", "cuda:N", "mps"}
        ``auto`` picks CUDA, then MPS, then the CPU (:func:`.hardware.resolve_device`).
    workers : int
        DataLoader worker processes (0 reads in this process). The batches, and so the
        weights, do not depend on it.
    val_fraction : float in [0, 1)
        Share of the training split's sequences (the last ones, so the split is the same for
        every seed and ``limit``) held out as a validation split, scored after every epoch
        (``val_mse``, ``val_psnr_db``) and never trained on; ``limit`` then counts the rest.
    amp : bool or None
        Mixed precision (float16 autocast, gradient scaling); None: on CUDA only.
    resume : tuple, optional
        ``(model, config, state)`` of a checkpoint written with a training state
        (:func:`.checkpoint.load_training_state`): training goes on from its epoch with its
        optimizer (and scaler and RNG) state, up to ``epochs`` in all. The other arguments
        must describe the same run. ``train(epochs=2)`` and ``train(epochs=1)`` resumed to
        2 give the same weights (tested on the CPU).
    on_step : callable(step, total_steps, loss), optional
    on_epoch : callable(dict), optional
        Called after each epoch with ``epoch`` (1-based), ``epochs``, ``loss`` (mean training
        loss of the epoch), ``test_mse`` and ``test_psnr_db`` (None without ``eval_split``),
        ``val_mse`` and ``val_psnr_db`` (None without ``val_fraction``) and ``seconds`` (wall
        time of the epoch, scoring included).
    on_checkpoint : callable(model, config, state), optional
        Called after each epoch with what :func:`.checkpoint.save_checkpoint` needs to write
        a checkpoint that ``resume`` continues from.
    """
    if not 0 <= val_fraction < 1:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction!r}")
    if workers < 0:
        raise ValueError(f"workers must be >= 0, got {workers!r}")
    if fresh_head and init is None and resume is None:
        raise ValueError("--fresh-head needs --init (a model from scratch has no head to replace)")
    dev = resolve_device(device)
    use_amp = amp_enabled(dev, amp)
    torch.manual_seed(seed)
    ds = task_dataset(directory, task, "train", window, label)
    ds, val_ds = carve_validation(ds, val_fraction)
    if limit is not None:
        ds = ds.subset(range(min(int(limit), len(ds))))
    test_ds = _split_dataset(directory, task, eval_split, window, ds.label)
    size = int(ds.grid["nx"])
    ctx = input_context(ds)
    start = 0
    if resume is not None:
        model, base, state = resume
        _check_resume(base, model_name, task, ds.label, batch_size, lr, seed, fresh_head)
        _check_channels(base, ctx, "--resume", ds.label)
        in_channels, start = base["in_channels"], int(state["epoch"])
        if start >= epochs:
            raise ValueError(
                f"--resume: the checkpoint has trained {start} epochs already; "
                f"pass --epochs above {start}"
            )
    elif init is not None:
        model, base = init
        if base["model"] != model_name:
            raise ValueError(f"--init is a {base['model']} checkpoint, not {model_name}")
        _check_channels(base, ctx, "--init", ds.label)
        in_channels = base["in_channels"]
        # a copy: the caller's model stays the pre-trained one (reproduce.py starts several
        # fine-tunings from one stage-1 model; training it in place let each start from the last)
        model = copy.deepcopy(model)
        if fresh_head:
            reset_output_layer(model)
    else:
        # a stage-2 frame takes at least one channel, the draws one each
        in_channels = max(window, 1 + len(ctx.names)) if ctx is not None else window
        model = build_model(model_name, in_channels, size, width)
    model = model.to(dev)
    tds = TorchDataset(ds)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    scaler = grad_scaler(use_amp)
    if resume is not None:
        opt.load_state_dict(state["optimizer"])
        if use_amp and state.get("scaler"):
            scaler.load_state_dict(state["scaler"])
        torch.set_rng_state(state["torch_rng"])
    per_epoch = int(np.ceil(len(ds) / batch_size))
    steps, total = start * per_epoch, epochs * per_epoch
    config = {
        "model": model_name,
        "task": task,
        "in_channels": in_channels,
        "draw_channels": list(ctx.names) if ctx is not None else [],
        "draw_scales": draw_scales(ctx),
        "size": size,
        "width": width,
        "window": window,
        "label": ds.label,
        "epochs": epochs,
        "batch_size": batch_size,
        "lr": lr,
        "seed": seed,
        "train_samples": len(ds),
        "val_fraction": val_fraction,
        "val_samples": 0 if val_ds is None else len(val_ds),
        "init": None if init is None else init[1].get("task"),
        "fresh_head": fresh_head,
        "params": n_params(model),
    }
    if resume is not None:
        config["init"] = resume[1].get("init")
    model.train()
    for epoch in range(start, epochs):
        t0 = time.perf_counter()
        losses = []
        order = [int(i) for i in ds.epoch_order(seed, epoch)]
        loader = torch.utils.data.DataLoader(tds, batch_size=batch_size, sampler=order,
                                             num_workers=workers)  # fmt: skip
        for batch in loader:
            x = model_inputs(batch, in_channels, ctx).to(dev, non_blocking=True)
            y = learned_target(batch, task).unsqueeze(1).to(dev, non_blocking=True)
            with autocast(dev, use_amp):
                pred = model(x)
            pred = pred.float()
            if "valid" in batch:
                m = batch["valid"].unsqueeze(1).float().to(dev, non_blocking=True)
                loss = ((pred - y) ** 2 * m).sum() / m.sum().clamp(min=1.0)
            else:
                loss = torch.mean((pred - y) ** 2)
            opt.zero_grad()
            scaler.scale(loss).backward()
            scaler.step(opt)
            scaler.update()
            steps += 1
            losses.append(loss.item())
            if on_step:
                on_step(steps, total, losses[-1])
        if on_epoch:
            scores = _score(model, test_ds, in_channels, task) if test_ds is not None else None
            val = _score(model, val_ds, in_channels, task) if val_ds is not None else None
            model.train()
            on_epoch({
                "epoch": epoch + 1,
                "epochs": epochs,
                "loss": float(np.mean(losses)) if losses else float("nan"),
                "test_mse": scores["global"]["mse"] if scores else None,
                "test_psnr_db": scores["global"]["psnr_db"] if scores else None,
                "val_mse": val["global"]["mse"] if val else None,
                "val_psnr_db": val["global"]["psnr_db"] if val else None,
                "seconds": time.perf_counter() - t0,
            })  # fmt: skip
        if on_checkpoint:
            state = {"epoch": epoch + 1, "optimizer": opt.state_dict(),
                     "scaler": scaler.state_dict() if use_amp else {},
                     "torch_rng": torch.get_rng_state()}  # fmt: skip
            on_checkpoint(model, config, state)
    return model.cpu(), config


def draw_scales(ctx) -> dict:
    """What the draw channels of ``ctx`` are scaled by (:mod:`.channels`): the room's diagonal
    [m] and the heat sources' upper power bound [W/m]; stored with a model, whose inputs mean
    other distances and powers under other scales."""
    if ctx is None:
        return {}
    return {"diagonal_m": float(ctx.diagonal_m), "power_max_w_per_m": float(ctx.power_max_w_per_m)}


def _check_scales(base, ctx, where: str) -> None:
    """Refuse (ValueError) draw channels scaled otherwise than checkpoint ``base``'s were."""
    trained, have = base.get("draw_scales") or {}, draw_scales(ctx)
    for key in sorted(set(trained) & set(have)):
        if not np.isclose(trained[key], have[key], rtol=1e-9):
            raise ValueError(
                f"{where}: the draw channels are scaled by {key}={have[key]:g}; the model was "
                f"trained with {key}={trained[key]:g} (another room or power range)"
            )


def _check_channels(base, ctx, flag: str, label) -> None:
    """Refuse (ValueError) a checkpoint ``base`` (resumed, fine-tuned or evaluated) whose
    inputs do not fit label set ``label``'s draw channels: a stage-2 model must have been trained
    with the same ones, and any model needs a channel for depth besides them (a stage-1
    model gives its newest frames' channels to the draws, docs/training.md)."""
    names = list(ctx.names) if ctx is not None else []
    trained = list(base.get("draw_channels", []))
    if (flag == "--resume" or base.get("task") != "stage1") and trained != names:
        had = f"the input channels {', '.join(trained)}" if trained else "depth only"
        raise ValueError(
            f"{flag}: the checkpoint was trained with {had}; label set {label!r} "
            f"gives {', '.join(names) or 'depth only'}"
        )
    if base.get("task") != "stage1":
        _check_scales(base, ctx, flag)
    if len(names) >= int(base["in_channels"]):
        raise ValueError(
            f"{flag}: the checkpoint's model takes {base['in_channels']} input channels; label "
            f"set {label!r} needs one for depth and {len(names)} for {', '.join(names)} "
            f"(pre-train with --window {len(names) + 1} or more)"
        )


def _check_resume(base, model_name, task, label, batch_size, lr, seed, fresh_head=False):
    """Refuse to resume a checkpoint into a different run (ValueError naming the key; a
    checkpoint from before ``fresh_head`` existed had none)."""
    want = {"model": model_name, "task": task, "label": label, "batch_size": batch_size,
            "lr": lr, "seed": seed, "fresh_head": fresh_head}  # fmt: skip
    defaults = {"fresh_head": False}
    for key, value in want.items():
        had = base.get(key, defaults.get(key))
        if had != value:
            raise ValueError(
                f"--resume: the checkpoint was trained with {key}={had!r}, "
                f"this run has {key}={value!r}"
            )


def carve_validation(ds: WhgenDataset, fraction: float):
    """``(train, val)``: the last ``ceil(fraction * sequences)`` sequences of ``ds`` as the
    validation view (None for ``fraction`` 0), the rest as training; deterministic (no draw),
    disjoint by sequence (stage-1 windows of one sequence never straddle the two)."""
    if fraction <= 0:
        return ds, None
    seq = sequence_ids(ds)
    uniq = np.unique(seq)
    n_val = int(np.ceil(fraction * len(uniq)))
    if n_val >= len(uniq):
        raise ValueError(
            f"val_fraction={fraction} leaves no training sequence ({len(uniq)} in the split)"
        )
    held = np.isin(seq, uniq[len(uniq) - n_val :])
    return ds.subset(np.nonzero(~held)[0]), ds.subset(np.nonzero(held)[0])


def sequence_ids(ds: WhgenDataset) -> np.ndarray:
    """(len(ds),) int64: the sequence of every item (from its sample index; nothing read)."""
    return ds.sample_indices // int(ds.manifest["frames_per_sequence"])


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
    # the same label-set name, placed otherwise: the inputs would not match
    _check_channels(config, input_context(ds), str(directory), ds.label)
    return _score(model, ds, config["in_channels"], config["task"])


@torch.no_grad()
def _score(model, ds, in_channels: int, task: str) -> dict:
    model.eval()
    dev = next(model.parameters()).device
    ctx = input_context(ds)
    preds, targets, valid = [], [], []
    t = 0.0
    loader = torch.utils.data.DataLoader(TorchDataset(ds), batch_size=16, num_workers=0)
    for batch in loader:
        x = model_inputs(batch, in_channels, ctx).to(dev)
        t0 = time.perf_counter()
        p = model(x)[:, 0].float().cpu()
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
