"""The training tasks and their loader views (no PyTorch here: the CLI lists the tasks and the
priors build their views without importing it)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from warehouse_gen.loader import WhgenDataset

#: Task -> the label kind it learns; ``stage1`` is next-depth-map prediction.
TASKS = {"stage1": None, "radio": "radio", "light": "light", "heat": "heat",
         "delay_spread": "radio"}  # fmt: skip

#: Tasks that learn another map than their kind's default: task -> (map, scale). The model
#: learns ``clip(map / scale, 0, 1)`` (scores are PSNR on that scale): the RMS delay spread
#: over 100 ns (warehouse spreads are some 10-60 ns).
TASK_TARGETS = {"delay_spread": ("delay_spread_s", 100e-9)}

#: Where training runs (``--device``); ``auto`` picks cuda, then mps, then cpu.
DEVICES = ("auto", "cpu", "cuda", "mps")


def task_dataset(
    directory, task: str, split: str, window: int, label=None, limit=None
) -> WhgenDataset:
    """The loader view of a task: stage-1 windows, or depth -> label map (the first label set
    of the task's kind that holds its map, unless ``label`` names one)."""
    from warehouse_gen.loader import WhgenDataset
    from warehouse_gen.store import read_manifest

    if task not in TASKS:
        raise ValueError(f"unknown task {task!r} (choose {', '.join(TASKS)})")
    if task == "stage1":
        ds = WhgenDataset(directory, split, "stage1", window=window)
    else:
        field = TASK_TARGETS.get(task, (None,))[0]
        if label is None:
            sets = read_manifest(directory).get("labels", {})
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
