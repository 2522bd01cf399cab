"""PyTorch adapter for :class:`warehouse_gen.loader.WhgenDataset` (needs torch).

``TorchDataset(WhgenDataset(...))`` yields dicts of tensors; it pickles without open HDF5
handles, so ``DataLoader(..., num_workers=N)`` works with fork and spawn start methods.
"""

from __future__ import annotations

import numpy as np
import torch

from .loader import WhgenDataset


class TorchDataset(torch.utils.data.Dataset):
    """Dicts of ``torch.Tensor`` from a :class:`WhgenDataset`."""

    def __init__(self, dataset: WhgenDataset):
        self.dataset = dataset

    def __len__(self) -> int:
        return len(self.dataset)

    def __getitem__(self, i):
        return {k: torch.from_numpy(np.asarray(v)) for k, v in self.dataset[i].items()}


def epoch_sampler(dataset: WhgenDataset, seed: int, epoch: int):
    """The dataset's deterministic ``(seed, epoch)`` order, for ``DataLoader(sampler=...)``."""
    return [int(i) for i in dataset.epoch_order(seed, epoch)]
