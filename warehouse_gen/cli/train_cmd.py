"""``whgen train`` and ``whgen evaluate`` (need the ``[train]`` extra: PyTorch)."""

from __future__ import annotations

import json
import sys

import click

from warehouse_gen.loader import DatasetError
from warehouse_gen.store import read_manifest
from warehouse_gen.train import DEVICES, TASKS

from .options import BadInput, PathArg, json_option, translate_errors
from .progress import stderr_is_terminal


def _torch():
    try:
        import torch  # noqa: F401
    except ImportError:
        raise click.ClickException(
            "training needs PyTorch: pip install torch==2.13.0 (the CPU build: pip install "
            "torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu; in a clone of "
            "whgen: pip install -e '.[train]')"
        ) from None


@click.command()
@click.argument("directory", type=PathArg(file_okay=False))
@click.option("--task", type=click.Choice(list(TASKS)), required=True,
              help="stage1: predict the next depth map from --window past ones "
                   "(self-supervised); radio, light, heat: depth map -> that label map; "
                   "delay_spread: depth map -> a radio set's RMS delay spread (over 100 ns).")  # fmt: skip
@click.option("--model", "model_name", type=click.Choice(["vit", "cnn", "mlp"]), required=True,
              help="Backbone of about 0.6 M parameters: ViT encoder, U-Net CNN or patch MLP.")  # fmt: skip
@click.option(
    "--out", "out_path", type=PathArg(dir_okay=False), required=True, help="Checkpoint to write."
)
@click.option("--init", "init_path", type=PathArg(dir_okay=False), default=None,
              help="Start from this checkpoint (fine-tune the stage-1 geometry model).")  # fmt: skip
@click.option("--fresh-head", is_flag=True,
              help="With --init: draw the output layer afresh, keep the rest of the model.")  # fmt: skip
@click.option("--epochs", type=click.IntRange(min=1), default=10, show_default=True,
              help="Passes over the training split.")  # fmt: skip
@click.option("--batch-size", type=click.IntRange(min=1), default=16, show_default=True,
              help="Maps per optimiser step.")  # fmt: skip
@click.option("--lr", type=click.FloatRange(min=0, min_open=True), default=1e-3,
              show_default=True, help="Adam learning rate.")  # fmt: skip
@click.option("--window", type=click.IntRange(min=1), default=4, show_default=True,
              help="Past depth frames per input (stage 1; stage 2 repeats the frame).")  # fmt: skip
@click.option(
    "--limit",
    type=click.IntRange(min=1),
    default=None,
    help="Use only the first N training samples.",
)
@click.option(
    "--label", default=None, help="Label-set name (default: the first of the task's kind)."
)
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the initial weights and of the epoch orders.")  # fmt: skip
@click.option("--overwrite", is_flag=True,
              help="Replace an existing checkpoint (and its history CSV).")  # fmt: skip
@click.option("--device", type=click.Choice(list(DEVICES)), default="auto", show_default=True,
              help="Where to train: auto picks cuda, then mps, then cpu.")  # fmt: skip
@click.option("--workers", type=click.IntRange(min=0), default=0, show_default=True,
              help="DataLoader worker processes (the weights do not depend on it).")  # fmt: skip
@click.option("--val-fraction", type=click.FloatRange(0, 1, max_open=True), default=0.0,
              show_default=True,
              help="Hold out the last sequences of the training split (this share of them) "
                   "as a validation split scored after every epoch.")  # fmt: skip
@click.option("--amp/--no-amp", default=None,
              help="Mixed precision (float16 autocast + gradient scaling); default: on CUDA only.")  # fmt: skip
@click.option("--resume", "resume_path", type=PathArg(dir_okay=False), default=None,
              help="Go on from this checkpoint (its weights, optimizer state and epoch) up to "
                   "--epochs; every epoch rewrites --out, so an interrupted run resumes from it.")  # fmt: skip
@translate_errors
def train(
    directory,
    task,
    model_name,
    out_path,
    init_path,
    fresh_head,
    epochs,
    batch_size,
    lr,
    window,
    limit,
    label,
    seed,
    overwrite,
    device,
    workers,
    val_fraction,
    amp,
    resume_path,
):
    """Train a backbone on DIRECTORY and save a checkpoint (state dict + JSON config).

    After every epoch it prints the epoch, the mean training loss, the test split's MSE and
    PSNR and the epoch's time, and writes them to the CSV next to the checkpoint (OUT with the
    suffix .csv, replaced with the checkpoint).
    """
    _torch()
    from pathlib import Path

    from warehouse_gen.train import (
        history_path,
        load_checkpoint,
        load_training_state,
        read_history,
        save_checkpoint,
        write_history,
    )
    from warehouse_gen.train import train as run_train

    read_manifest(directory)  # no such dataset (2) or a damaged manifest (1), before any work
    resuming_in_place = resume_path is not None and Path(resume_path) == Path(out_path)
    if Path(out_path).exists() and not overwrite and not resuming_in_place:
        raise click.ClickException(f"{out_path}: exists; pass --overwrite to replace it")
    if resume_path and init_path:
        raise BadInput("--resume and --init exclude each other (a resumed run keeps its start)")
    history = history_path(out_path)
    if history == Path(out_path):
        raise BadInput(f"--out {out_path}: a checkpoint cannot be a .csv file (its history is)")
    try:
        init = load_checkpoint(init_path) if init_path else None
        resume = None
        if resume_path:
            resume = (*load_checkpoint(resume_path), load_training_state(resume_path))
    except ValueError as err:
        raise BadInput(str(err)) from None
    terminal = stderr_is_terminal()
    bar, rows = {}, []
    if resume is not None:  # the history so far, from the checkpoint's CSV where there is one
        rows = [r for r in read_history(history_path(resume_path))
                if r["epoch"] <= resume[2]["epoch"]]  # fmt: skip

    def show_loss(loss):
        # click draws the bar (and asks for its item) before the first step has a loss
        return None if loss is None else f"loss {loss:.5f}"

    def on_step(step, total, loss):
        if not terminal:
            return  # piped: one line per epoch, no bar
        if "bar" not in bar:
            per_epoch = -(-total // epochs)
            bar["bar"] = click.progressbar(length=per_epoch, label=f"epoch {len(rows) + 1}/{epochs}",
                                           file=sys.stderr, item_show_func=show_loss)  # fmt: skip
            bar["bar"].__enter__()
        bar["bar"].update(1, current_item=loss)

    def on_epoch(stats):
        if "bar" in bar:
            bar.pop("bar").__exit__(None, None, None)
        rows.append(stats)
        click.echo(format_epoch(stats), err=True)
        write_history(history, rows)

    def on_checkpoint(model, config, state):
        save_checkpoint(out_path, model, {**config, "dataset": str(directory)}, state)

    try:
        model, config = run_train(model_name, directory, task, window=window, epochs=epochs,
                                  batch_size=batch_size, lr=lr, seed=seed, init=init,
                                  fresh_head=fresh_head, limit=limit, label=label,
                                  device=device, workers=workers, val_fraction=val_fraction,
                                  amp=amp, resume=resume,
                                  on_step=on_step, on_epoch=on_epoch,
                                  on_checkpoint=on_checkpoint)  # fmt: skip
    except DatasetError:
        raise  # translate_errors: a damaged dataset (1) or a missing split (2)
    except ValueError as err:
        raise BadInput(str(err)) from None
    finally:
        if "bar" in bar:
            bar["bar"].__exit__(None, None, None)
    click.echo(
        f"{model_name} ({config['params']} parameters) trained on {config['train_samples']} samples "
        f"-> {out_path} (history {history})",
        err=True,
    )


def format_epoch(stats: dict) -> str:
    """One line per epoch: ``epoch 2/10: loss 0.01234, test MSE 0.00567 (PSNR 22.46 dB), 3.1 s``."""
    test = (
        f"test MSE {stats['test_mse']:.5f} (PSNR {stats['test_psnr_db']:.2f} dB)"
        if stats.get("test_mse") is not None
        else "no test split"
    )
    if stats.get("val_mse") is not None:
        test += f", val MSE {stats['val_mse']:.5f} (PSNR {stats['val_psnr_db']:.2f} dB)"
    return (
        f"epoch {stats['epoch']}/{stats['epochs']}: loss {stats['loss']:.5f}, {test}, "
        f"{stats['seconds']:.1f} s"
    )


@click.command()
@click.argument("checkpoint", type=PathArg(dir_okay=False, exists=True))
@click.argument("directory", type=PathArg(file_okay=False))
@click.option("--split", default="test", show_default=True, help="Split to score.")
@json_option
@translate_errors
def evaluate(checkpoint, directory, split, as_json):
    """MSE and PSNR of CHECKPOINT on DIRECTORY, globally and per area (invalid cells skipped)."""
    _torch()
    from warehouse_gen.train import evaluate as run_eval
    from warehouse_gen.train import load_checkpoint

    read_manifest(directory)

    try:
        model, config = load_checkpoint(checkpoint)
        result = run_eval(model, config, directory, split)
    except DatasetError:
        raise  # translate_errors: a damaged dataset (1) or a missing split (2)
    except ValueError as err:
        raise BadInput(str(err)) from None
    result = {
        "checkpoint": str(checkpoint),
        "model": config["model"],
        "task": config["task"],
        **result,
    }
    if as_json:
        click.echo(json.dumps(result, indent=1))
        return
    click.echo(f"{config['model']} on {config['task']} ({result['samples']} {split} maps, "
               f"{result['inference_ms_per_map']:.2f} ms/map)")  # fmt: skip
    click.echo(f"{'region':<8} {'MSE':>10} {'PSNR [dB]':>10}")
    for region in ["global"] + sorted(k for k in result if k.startswith("area")):
        r = result[region]
        click.echo(f"{region:<8} {r['mse']:10.5f} {r['psnr_db']:10.2f}")
