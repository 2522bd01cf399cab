"""The training tasks (no PyTorch here: the CLI lists them without importing it)."""

from __future__ import annotations

#: Task -> the label kind it learns; ``stage1`` is next-depth-map prediction.
TASKS = {"stage1": None, "radio": "radio", "light": "light", "heat": "heat",
         "delay_spread": "radio"}  # fmt: skip

#: Tasks that learn another map than their kind's default: task -> (map, scale). The model
#: learns ``clip(map / scale, 0, 1)`` (scores are PSNR on that scale): the RMS delay spread
#: over 100 ns (warehouse spreads are some 10-60 ns).
TASK_TARGETS = {"delay_spread": ("delay_spread_s", 100e-9)}

#: Where training runs (``--device``); ``auto`` picks cuda, then mps, then cpu.
DEVICES = ("auto", "cpu", "cuda", "mps")
