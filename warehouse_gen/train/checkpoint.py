"""Checkpoints: a state dict plus a JSON config, loadable with ``torch.load(weights_only=True)``."""

from __future__ import annotations

import json
from pathlib import Path

import torch

from .models import build_model


def save_checkpoint(path, model, config: dict, state: dict | None = None) -> None:
    """Write ``{"state_dict": ..., "config_json": "..."}`` atomically (the store's protocol:
    :func:`warehouse_gen.store.replaced_atomically`).

    ``state``: the training state ``train(on_checkpoint=...)`` hands over (``epoch``,
    ``optimizer``, ``scaler``, ``torch_rng``), stored as ``training_state`` so that
    ``whgen train --resume`` can go on (tensors and plain values only: still
    ``weights_only``-loadable).
    """
    from warehouse_gen.store import replaced_atomically

    body = {"state_dict": model.state_dict(), "config_json": json.dumps(config, sort_keys=True)}
    if state is not None:
        body["training_state"] = state
    with replaced_atomically(path) as tmp:
        torch.save(body, tmp)


#: First bytes of files a user may pass instead of a checkpoint, and what they are.
_MAGIC = (
    (b"PK\x03\x04", "zip"),
    (b"\x89HDF\r\n\x1a\n", "an HDF5 file (a whgen shard?), not a checkpoint"),
    (b"\x80", "a pickle file, which whgen never loads"),
    (b"{", "a JSON file (a manifest?), not a checkpoint"),
    (b"\x89PNG", "a PNG picture, not a checkpoint"),
)


def describe_non_checkpoint(path, err: Exception | None = None) -> str:
    """What ``path`` is, for a user who passed it as a checkpoint (instead of torch's own
    advice, which suggests unpickling untrusted files)."""
    try:
        with open(path, "rb") as f:
            head = f.read(8)
    except OSError as e:
        return f"cannot be read ({e.strerror or e})"
    if not head:
        return "an empty file, not a checkpoint"
    for magic, what in _MAGIC:
        if head.startswith(magic):
            if what != "zip":
                return what
            # torch's weights_only loader refuses other objects with an UnpicklingError
            if err is not None and type(err).__name__ == "UnpicklingError":
                return ("a PyTorch file holding Python objects besides tensors: not one `whgen "
                        "train` wrote (whgen loads only tensors and a JSON config)")  # fmt: skip
            return "a PyTorch file, but not a whgen checkpoint (no state_dict and config_json)"
    return "not a PyTorch file"


def load_checkpoint(path):
    """Returns ``(model, config)``; only tensors and strings are unpickled (``weights_only``).

    Raises ValueError saying what the file is when it is not a whgen checkpoint.
    """
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises UnpicklingError for anything but plain tensors
        raise ValueError(f"{path}: {describe_non_checkpoint(path, err)}") from None
    try:
        config = json.loads(blob["config_json"])
        state = blob["state_dict"]
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"{path}: {describe_non_checkpoint(path)}") from None
    try:
        model = build_model(
            config["model"], config["in_channels"], config["size"], config.get("width", 1.0)
        )
        model.load_state_dict(state)
    except Exception as err:  # KeyError, ValueError, RuntimeError (shape mismatch)
        first = str(err).splitlines()[0][:160] if str(err) else type(err).__name__
        raise ValueError(
            f"{path}: a whgen checkpoint whose weights do not fit its config ({first}); "
            "damaged, or written by another whgen version"
        ) from None
    return model, config


def load_training_state(path) -> dict:
    """The training state saved with a checkpoint (``epoch``, ``optimizer``, ...).

    Raises ValueError when the checkpoint holds none (one written by ``whgen train`` before
    it saved them, or by :func:`save_checkpoint` without ``state``).
    """
    load_checkpoint(path)  # the same refusals for files that are no checkpoint
    blob = torch.load(path, map_location="cpu", weights_only=True)
    state = blob.get("training_state")
    if not isinstance(state, dict) or "epoch" not in state or "optimizer" not in state:
        raise ValueError(f"{path}: a checkpoint without a training state; cannot resume it")
    return state


#: Columns of the per-epoch history written next to a checkpoint.
HISTORY_COLUMNS = ("epoch", "loss", "test_mse", "test_psnr_db", "val_mse", "val_psnr_db",
                   "seconds")  # fmt: skip


def history_path(checkpoint) -> Path:
    """The per-epoch history CSV of a checkpoint: ``vit-s1.pt`` -> ``vit-s1.csv``."""
    return Path(checkpoint).with_suffix(".csv")


def write_history(path, rows: list[dict]) -> None:
    """Write per-epoch rows (:data:`HISTORY_COLUMNS`; a missing score is an empty cell) as
    CSV, atomically, so that a reader never sees half a file."""
    import csv
    import io

    from warehouse_gen.store import write_bytes_atomic

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(HISTORY_COLUMNS)
    for row in rows:
        w.writerow(["" if row.get(c) is None else _cell(row[c]) for c in HISTORY_COLUMNS])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(path, buf.getvalue().encode("utf-8"))


def read_history(path) -> list[dict]:
    """The rows of a history CSV (``epoch`` int, the rest float or None); [] without one."""
    import csv

    path = Path(path)
    if not path.is_file():
        return []
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for raw in csv.DictReader(f):
            row = {c: (float(v) if v not in ("", None) else None) for c, v in raw.items()}
            row["epoch"] = int(row["epoch"])
            rows.append(row)
    return rows


def _cell(value) -> str:
    return str(value) if isinstance(value, int) else f"{float(value):.6g}"
