"""Loader throughput: stage-1 windows (4 past 128 px float16 frames + target) per second, in one
process and through a 2-worker PyTorch DataLoader (ratio to one process), read per item (one
HDF5 read per frame, the path before batched reads) and in batches (``get_batch``: decoded
shards kept in memory, ``cache_mb=0``: one chunk read per distinct frame).

    python bench/bench_loader.py [--dir DIR] [--batch-size 16]   # default: a small 128 px dataset

Every figure is measured after one warm-up pass (page cache, checksums, decoded shards); the
first pass of the batched path (it decodes each shard once) is printed too.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from warehouse_gen.config import resolve_preset
from warehouse_gen.loader import WhgenDataset
from warehouse_gen.pipeline import generate_dataset


def rate(fn) -> float:
    t0 = time.perf_counter()
    n = fn()
    return n / (time.perf_counter() - t0)


def loader_rate(torch, ds, batch_size, workers, per_item) -> float:
    from warehouse_gen.torchdata import TorchDataset, collate, epoch_sampler

    class PerItem(TorchDataset):
        __getitems__ = None  # DataLoader falls back to one __getitem__ per item

    cls = PerItem if per_item else TorchDataset
    loader = torch.utils.data.DataLoader(cls(ds), batch_size=batch_size, num_workers=workers,
                                         sampler=epoch_sampler(ds, 0, 1),
                                         persistent_workers=workers > 0,
                                         collate_fn=None if per_item else collate)  # fmt: skip
    for _ in loader:  # start the workers, open the files, fill the caches
        pass
    return rate(lambda: sum(len(b["target"]) for b in loader))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dir", type=Path, default=None)
    ap.add_argument("--batch-size", type=int, default=16)
    args = ap.parse_args()
    root = args.dir
    if root is None:
        root = Path(tempfile.mkdtemp()) / "ds"
        cfg = resolve_preset(
            "mapvit-stage1",
            ["sequences.scenes=10", "sequences.frames=100", "storage.samples_per_shard=250"],
        )
        generate_dataset(cfg, root, workers=2)
    bs = args.batch_size
    ds = WhgenDataset(root, "train", "stage1", window=4)
    order = [int(i) for i in ds.epoch_order(0, 0)]
    for i in range(len(ds)):  # warm the page cache and the checksums
        ds[i]
    per_item = rate(lambda: len([ds[i] for i in order]))
    fresh = WhgenDataset(root, "train", "stage1", window=4)
    first = rate(lambda: sum(len(b["target"]) for b in fresh.batches(bs, seed=0, epoch=0)))
    batched = rate(lambda: sum(len(b["target"]) for b in fresh.batches(bs, seed=0, epoch=1)))
    direct = WhgenDataset(root, "train", "stage1", window=4, cache_mb=0)
    uncached = rate(lambda: sum(len(b["target"]) for b in direct.batches(bs, seed=0, epoch=1)))
    import torch

    rows = [
        ("per item, one process", per_item, per_item),
        ("get_batch, first pass", first, per_item),
        ("get_batch", batched, per_item),
        ("get_batch, cache_mb=0", uncached, per_item),
    ]
    for workers in (0, 2):
        for mode in (True, False):
            r = loader_rate(torch, ds, bs, workers, per_item=mode)
            base = per_item if mode else batched
            name = f"DataLoader, {workers} workers, {'per item' if mode else '__getitems__'}"
            rows.append((name, r, base))
    print(f"{len(ds)} stage-1 windows (4 x 128 x 128 float16 -> float32), batch size {bs}")
    print(f"{'':38} {'samples/s':>10}  ratio to one process (same read path)")
    for name, r, base in rows:
        print(f"{name:38} {r:10.1f}  {r / base:5.2f}")


if __name__ == "__main__":
    main()
