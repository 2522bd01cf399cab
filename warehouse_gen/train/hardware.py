"""Where training runs: the device (cpu, cuda, mps; auto by default) and mixed precision."""

from __future__ import annotations

import contextlib

import torch

from .tasks import DEVICES


def _mps_available() -> bool:
    mps = getattr(torch.backends, "mps", None)
    return bool(mps is not None and mps.is_available())


def resolve_device(name: str = "auto") -> torch.device:
    """The torch device for ``name`` (one of :data:`DEVICES`, or ``cuda:N``).

    Raises ValueError naming the device when it is not available on this machine.
    """
    name = str(name)
    base = name.split(":", 1)[0]
    if base not in DEVICES:
        raise ValueError(f"device must be one of {', '.join(DEVICES)} (or cuda:N), got {name!r}")
    if name == "auto":
        if torch.cuda.is_available():
            return torch.device("cuda")
        return torch.device("mps" if _mps_available() else "cpu")
    if base == "cuda" and not torch.cuda.is_available():
        raise ValueError(
            f"device {name!r}: CUDA is not available here (torch {torch.__version__}, "
            f"torch.cuda.is_available() is False); use --device cpu or auto"
        )
    if base == "mps" and not _mps_available():
        raise ValueError(f"device {name!r}: Apple MPS is not available here; use --device cpu")
    return torch.device(name)


def amp_enabled(device: torch.device, amp: bool | None) -> bool:
    """Mixed precision is on by default on CUDA only (float16 autocast with a gradient
    scaler); ``amp=True`` elsewhere is refused."""
    if amp is None:
        return device.type == "cuda"
    if amp and device.type != "cuda":
        raise ValueError(f"amp: mixed precision needs a CUDA device, not {device.type!r}")
    return bool(amp)


def autocast(device: torch.device, enabled: bool):
    """The autocast context of a forward pass (a no-op context when disabled)."""
    if not enabled:
        return contextlib.nullcontext()
    return torch.autocast(device_type=device.type, dtype=torch.float16)


def grad_scaler(enabled: bool):
    """A CUDA gradient scaler, disabled (a pass-through) without mixed precision."""
    return torch.amp.GradScaler("cuda", enabled=enabled)
