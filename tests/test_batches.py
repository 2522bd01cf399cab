"""Batched reads (warehouse_gen.batches): one batch, read per shard, against the per-item path.

Tolerance: none. Batches must equal the items ``ds[i]`` return, array for array and dtype for
dtype, cached or read from the files, across shard boundaries.
"""

from __future__ import annotations

import json
import pickle  # noqa: TID251 (the test checks that the dataset pickles without decoded maps)
import shutil

import numpy as np
import pytest

from warehouse_gen.loader import DatasetStateError, WhgenDataset
from warehouse_gen.store import MANIFEST

from .conftest import SHARED_FRAMES

FRAMES = SHARED_FRAMES
VIEWS = [("train", "stage1", 3), ("train", "stage1", None), ("test", "stage2", 0),
         ("test", "stage2", 2), ("train", "depth", None)]  # fmt: skip


@pytest.fixture(scope="module")
def dataset(shared_labelled):
    return shared_labelled


def assert_batch_is_items(ds, order, batch):
    assert len(batch["sample_index"]) == len(order)
    for j, i in enumerate(order):
        item = ds[int(i)]
        assert set(item) == set(batch)
        for key, value in item.items():
            assert batch[key].dtype == np.asarray(value).dtype, key
            np.testing.assert_array_equal(batch[key][j], value, err_msg=key)


@pytest.mark.parametrize("cache_mb", [None, 0])
@pytest.mark.parametrize(("split", "task", "window"), VIEWS)
def test_a_batch_is_its_items(dataset, split, task, window, cache_mb):
    ds = WhgenDataset(dataset, split, task, window=window, cache_mb=cache_mb)
    order = list(ds.epoch_order(0, 1)) + [0, 0, -1]  # shuffled, repeated, from the end
    assert_batch_is_items(ds, order, ds.get_batch(order))
    assert bool(ds._cache) == (cache_mb is None)  # the two ways of reading were both taken
    items = ds.__getitems__([2, 1])
    assert_batch_is_items(ds, [2, 1], {k: np.stack([it[k] for it in items]) for k in items[0]})


def test_without_the_cache_each_distinct_frame_of_a_batch_is_read_once(dataset, monkeypatch):
    """``cache_mb=0``: items 0, 0, 1 of a window-1 stage-1 view need three distinct frames (the
    two targets and the frame before the first), so three chunk reads, not six."""
    ds = WhgenDataset(dataset, "train", "stage1", window=1, cache_mb=0)
    reads, guard = [], type(ds)._guard

    def counting(self, rec, name, read, *args):
        reads.append((rec["file"], name, args[-1].start))
        return guard(self, rec, name, read, *args)

    monkeypatch.setattr(type(ds), "_guard", counting)
    batch = ds.get_batch([0, 0, 1])
    depth_reads = [r for r in reads if r[1] == "depth"]
    assert len(depth_reads) == len(set(depth_reads)) == 3
    monkeypatch.setattr(type(ds), "_guard", guard)
    assert_batch_is_items(ds, [0, 0, 1], batch)


def test_windows_across_shard_boundaries_are_read_from_both_shards(dataset):
    ds = WhgenDataset(dataset, "train", "stage1", window=3)
    first = [s["first_sample"] for s in ds._shards]
    across = [i for i in range(len(ds))
              if np.searchsorted(first, int(ds._items[i]) - 3, side="right")
              != np.searchsorted(first, int(ds._items[i]), side="right")]  # fmt: skip
    assert across  # shards of 4 samples, sequences of 6 frames
    for cache_mb in (None, 0):
        b = WhgenDataset(dataset, "train", "stage1", window=3, cache_mb=cache_mb).get_batch(across)
        assert_batch_is_items(ds, across, b)


def test_epoch_batches_cover_the_epoch_in_order(dataset):
    ds = WhgenDataset(dataset, "train", "stage1", window=2)
    order = ds.epoch_order(5, 2)
    got = list(ds.batches(5, seed=5, epoch=2))
    assert [len(b["target"]) for b in got] == [5] * (len(ds) // 5) + [len(ds) % 5]
    np.testing.assert_array_equal(
        np.concatenate([b["sample_index"] for b in got]), ds._items[order]
    )
    assert_batch_is_items(ds, order[5:10], got[1])
    assert len(list(ds.batches(5, seed=5, epoch=2, drop_last=True))) == len(ds) // 5
    plain = np.concatenate([b["sample_index"] for b in ds.batches(7)])
    np.testing.assert_array_equal(plain, ds._items)
    with pytest.raises(ValueError, match="batch_size"):
        next(ds.batches(0))


def test_bad_indices_missing_label_shards_and_damage_fail_as_per_item(dataset, tmp_path):
    ds = WhgenDataset(dataset, "test", "stage2")
    with pytest.raises(IndexError):
        ds.get_batch([0, len(ds)])
    with pytest.raises(IndexError):
        ds[len(ds)]
    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    manifest = json.loads((copy / MANIFEST).read_text())
    first_test = next(s["file"] for s in manifest["shards"] if s["split"] == "test")
    radio = manifest["labels"]["radio"]
    radio["shards"] = [r for r in radio["shards"] if r["scene_file"] != first_test]
    (copy / MANIFEST).write_text(json.dumps(manifest))
    partial = WhgenDataset(copy, "test", "stage2")
    missing = [i for i in range(len(partial)) if partial._locate(int(partial._items[i]))[0]
               ["file"] not in partial._label_files]  # fmt: skip
    assert missing
    for read in (lambda: partial[missing[0]], lambda: partial.get_batch(missing)):
        with pytest.raises(DatasetStateError, match="has no shard for"):
            read()
    scene = copy / manifest["shards"][0]["file"]
    scene.write_bytes(scene.read_bytes()[:-100])  # truncated: no longer its checksum
    damaged = WhgenDataset(copy, manifest["shards"][0]["split"], "depth")
    with pytest.raises(DatasetStateError, match="checksum"):
        damaged.get_batch([0])


def test_pickling_drops_the_decoded_maps(dataset):
    ds = WhgenDataset(dataset, "train", "stage1", window=2)
    ds.get_batch([0, 1])
    assert ds._cache
    again = pickle.loads(pickle.dumps(ds))
    assert again._cache == {} and again._handles == {}
    np.testing.assert_array_equal(again.get_batch([1])["target"], ds.get_batch([1])["target"])


def test_dataloader_fetches_batches_through_getitems(dataset):
    torch = pytest.importorskip("torch")
    from warehouse_gen.torchdata import TorchDataset

    class BatchedOnly(TorchDataset):
        def __getitem__(self, i):
            raise AssertionError("DataLoader read an item alone")

    ds = WhgenDataset(dataset, "train", "stage1", window=2)
    order = [int(i) for i in ds.epoch_order(0, 0)]
    loader = torch.utils.data.DataLoader(BatchedOnly(ds), batch_size=4, sampler=order)
    per_item = torch.utils.data.DataLoader(
        [TorchDataset(ds)[i] for i in order], batch_size=4, collate_fn=None
    )
    n = 0
    for got, want in zip(loader, per_item, strict=True):
        assert set(got) == set(want)
        for key in want:
            assert got[key].dtype == want[key].dtype and torch.equal(got[key], want[key]), key
        n += len(got["target"])
    assert n == len(ds)
    two = torch.utils.data.DataLoader(BatchedOnly(ds), batch_size=4, sampler=order, num_workers=2)
    assert torch.equal(
        torch.cat([b["target"] for b in two]), torch.cat([b["target"] for b in loader])
    )
