"""PyTorch adapter for :class:`warehouse_gen.loader.WhgenDataset` (needs torch).

``TorchDataset(WhgenDataset(...))`` yields dicts of tensors; it pickles without open HDF5
handles, so ``DataLoader(..., num_workers=N)`` works with fork and spawn start methods. A
``DataLoader`` with a batch size fetches each batch through ``__getitems__``: one batched read
(:meth:`WhgenDataset.get_batch`) instead of one read per item and frame; pass
``collate_fn=collate`` too and the batch is not split into items and stacked again.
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

    def __getitems__(self, indices) -> list[dict]:
        """The items ``indices`` (dicts of tensors, as ``self[i]``) from one batched read; the
        list also holds the stacked batch for :func:`collate`."""
        batch = {k: torch.from_numpy(v) for k, v in self.dataset.get_batch(indices).items()}
        return _Batch([{k: v[j] for k, v in batch.items()} for j in range(len(indices))], batch)


class _Batch(list):
    """Items of one batched read, and the batch they came from."""

    def __init__(self, items, stacked):
        super().__init__(items)
        self.stacked = stacked


def collate(items):
    """``DataLoader(collate_fn=collate)``: a batch read by ``__getitems__`` as it was read
    (no copy), anything else through torch's ``default_collate``; the same tensors either way."""
    if isinstance(items, _Batch):
        return items.stacked
    return torch.utils.data.default_collate(items)


def epoch_sampler(dataset: WhgenDataset, seed: int, epoch: int):
    """The dataset's deterministic ``(seed, epoch)`` order, for ``DataLoader(sampler=...)``."""
    return [int(i) for i in dataset.epoch_order(seed, epoch)]
