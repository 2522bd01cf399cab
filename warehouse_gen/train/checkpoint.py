"""Checkpoints: a state dict plus a JSON config, loadable with ``torch.load(weights_only=True)``."""

from __future__ import annotations

import json
import os
from pathlib import Path

import torch

from .models import build_model


def save_checkpoint(path, model, config: dict) -> None:
    """Write ``{"state_dict": ..., "config_json": "..."}`` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save(
        {"state_dict": model.state_dict(), "config_json": json.dumps(config, sort_keys=True)}, tmp
    )
    os.replace(tmp, path)


def load_checkpoint(path):
    """Returns ``(model, config)``; only tensors and strings are unpickled (``weights_only``)."""
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        config = json.loads(blob["config_json"])
        model = build_model(
            config["model"], config["in_channels"], config["size"], config.get("width", 1.0)
        )
        model.load_state_dict(blob["state_dict"])
    except Exception as err:  # torch raises UnpicklingError for anything but plain tensors
        first = str(err).splitlines()[0] if str(err) else ""
        raise ValueError(
            f"{path}: not a whgen checkpoint ({type(err).__name__}: {first[:200]})"
        ) from None
    return model, config
