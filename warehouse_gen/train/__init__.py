"""Slim training module (extra ``[train]``, PyTorch): three backbones, the two-stage scheme of
the MapViT paper (self-supervised next-depth-map pre-training, then supervised fine-tuning on a
label map), metrics per evaluation area, checkpoints.

What callers outside the package use is listed in ``__all__``. Importing the package loads
only :mod:`.tasks` (no torch): the command line imports it to list the tasks and devices, and
every other name is imported from its module, with torch, on first use.
"""

from .tasks import DEVICES, TASK_TARGETS, TASKS

#: Each lazily imported name and the module that defines it.
_LAZY = {
    "train": "loop",
    "evaluate": "loop",
    "input_context": "loop",
    "model_inputs": "loop",
    "save_checkpoint": "checkpoint",
    "load_checkpoint": "checkpoint",
    "load_training_state": "checkpoint",
    "history_path": "checkpoint",
    "read_history": "checkpoint",
    "write_history": "checkpoint",
    "score_priors": "priors",
    "stage1_position_prior": "priors",
    "resolve_device": "hardware",
}


def __getattr__(name):
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["DEVICES", "TASKS", "TASK_TARGETS", *_LAZY]
