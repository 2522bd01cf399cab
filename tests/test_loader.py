"""The loader: windows, label views, subsets, shuffling, pickling, workers, integrity."""

from __future__ import annotations

import pickle  # noqa: TID251 (the test checks that the dataset pickles without handles)
import subprocess
import sys

import h5py
import numpy as np
import pytest

from warehouse_gen.loader import DatasetError, DatasetStateError, WhgenDataset
from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest

from .conftest import SHARED_FRAMES, tiny_config

FRAMES = SHARED_FRAMES


@pytest.fixture(scope="module")
def dataset(shared_labelled):
    return shared_labelled


def depth_of(root, sample, name="depth", label=None):
    """Map ``name`` of global ``sample`` read straight from its shard (``label``: from that
    label set's shard of it)."""
    m = read_manifest(root)
    for rec in m["shards"]:
        if rec["first_sample"] <= sample < rec["first_sample"] + rec["samples"]:
            file = rec["file"]
            if label is not None:
                file = next(r["file"] for r in m["labels"][label]["shards"]
                            if r["scene_file"] == file)  # fmt: skip
            with h5py.File(root / file, "r") as f:
                return f[name][sample - rec["first_sample"]]
    raise KeyError(sample)


def test_stage1_windows_never_cross_sequences(dataset):
    ds = WhgenDataset(dataset, "train", "stage1", window=3)
    # 2 train scenes x 2 variants = 4 sequences of 6 frames; targets are frames 3, 4, 5
    assert len(ds) == 4 * (FRAMES - 3)
    for i in range(len(ds)):
        item = ds[i]
        s = int(item["sample_index"])
        assert item["frame_index"] >= 3 and item["depth"].shape == (3, 32, 32)
        assert item["depth"].dtype == np.float32
        for j in range(3):  # the inputs are the 3 frames before the target, same sequence
            np.testing.assert_array_equal(item["depth"][j], depth_of(dataset, s - 3 + j))
            assert (s - 3 + j) // FRAMES == s // FRAMES
        np.testing.assert_array_equal(item["target"], depth_of(dataset, s))


def test_stage2_view_gives_label_targets_and_masks(dataset):
    ds = WhgenDataset(dataset, "test", "stage2", window=0)
    assert len(ds) == 2 * FRAMES and ds.label == "radio" and ds.target_field == "rqmap"
    item = ds[0]
    assert item["depth"].shape == (32, 32) and item["target"].shape == (32, 32)
    assert item["valid"].dtype == bool and 0 <= item["target"].min() <= item["target"].max() <= 1
    windowed = WhgenDataset(dataset, "test", "stage2", window=2)
    assert windowed[0]["depth"].shape == (2, 32, 32) and len(windowed) == 2 * (FRAMES - 2)
    for view in (ds, windowed):  # every item, the last of each shard among them
        for i in range(len(view)):
            item = view[i]
            s = int(item["sample_index"])
            np.testing.assert_array_equal(item["target"], depth_of(dataset, s, "rqmap", "radio"))
            np.testing.assert_array_equal(item["valid"], depth_of(dataset, s, "valid", "radio") > 0)
            for j in range(view.window):  # the window ends at the target's own frame
                frame = s - view.window + 1 + j
                np.testing.assert_array_equal(item["depth"][j], depth_of(dataset, frame))
            if not view.window:
                np.testing.assert_array_equal(item["depth"], depth_of(dataset, s))
    with pytest.raises(DatasetError, match="no label set 'nope'"):
        WhgenDataset(dataset, "test", "stage2", label="nope")
    with pytest.raises(DatasetError, match="no split 'val'"):
        WhgenDataset(dataset, "val")
    masks = ds.area_masks()
    assert set(masks) == {f"area{i}" for i in range(1, 6)} and masks["area1"].shape == (32, 32)


def test_subsets_and_deterministic_shuffle(dataset):
    ds = WhgenDataset(dataset, "train", "depth")
    assert [int(ds[i]["sample_index"]) for i in range(len(ds))] == ds.sample_indices.tolist()
    assert ds.subset([2, 0]).sample_indices.tolist() == ds.sample_indices[[2, 0]].tolist()
    few = WhgenDataset(dataset, "train", "depth", indices=range(5))
    assert len(few) == 5 and int(few[4]["sample_index"]) == int(ds[4]["sample_index"])
    sub = ds.subset([3, 1])
    assert [int(sub[i]["sample_index"]) for i in range(2)] == [
        int(ds[3]["sample_index"]),
        int(ds[1]["sample_index"]),
    ]
    a, b = ds.epoch_order(7, 0), ds.epoch_order(7, 0)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, ds.epoch_order(7, 1)) and sorted(a) == list(range(len(ds)))
    assert not np.array_equal(a, ds.epoch_order(8, 0))  # the seed counts as well as the epoch


def test_no_handle_in_init_and_pickling_drops_handles(dataset):
    ds = WhgenDataset(dataset, "train", "stage1", window=2)
    assert ds._handles == {}
    first = ds[0]
    assert ds._handles  # opened lazily
    again = pickle.loads(pickle.dumps(ds))
    assert again._handles == {}
    np.testing.assert_array_equal(again[0]["target"], first["target"])


@pytest.mark.slow  # worker processes, one set by spawn: their start is most of it
def test_two_worker_dataloader_reads_real_shards(dataset):
    torch = pytest.importorskip("torch")
    from warehouse_gen.torchdata import TorchDataset, epoch_sampler

    ds = WhgenDataset(dataset, "train", "stage1", window=2)
    loader = torch.utils.data.DataLoader(TorchDataset(ds), batch_size=4, num_workers=2,
                                         sampler=epoch_sampler(ds, 0, 0))  # fmt: skip
    seen = []
    for batch in loader:
        assert batch["depth"].shape[1:] == (2, 32, 32)
        seen += batch["sample_index"].tolist()
    assert sorted(seen) == sorted(int(ds[i]["sample_index"]) for i in range(len(ds)))
    ctx = torch.multiprocessing.get_context("spawn")
    spawn = torch.utils.data.DataLoader(
        TorchDataset(ds), batch_size=8, num_workers=2, multiprocessing_context=ctx
    )
    assert sum(len(b["target"]) for b in spawn) == len(ds)


def test_corrupted_or_truncated_shard_raises_naming_the_file(dataset, tmp_path):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    rec = read_manifest(copy)["shards"][0]
    path = copy / rec["file"]
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    ds = WhgenDataset(copy, "train", "depth")
    with pytest.raises(DatasetError, match=rec["file"]):
        ds[0]
    path.write_bytes(bytes(data[: len(data) // 3]))
    with pytest.raises(DatasetError, match="corrupted or truncated"):
        WhgenDataset(copy, "train", "depth")[0]
    unchecked = WhgenDataset(copy, "train", "depth", verify="none")
    with pytest.raises(DatasetError, match="not a readable HDF5 file"):
        unchecked[0]


def test_a_shard_that_reads_fine_but_differs_from_its_manifest_is_refused(dataset, tmp_path):
    """The checksum check on open, alone: the file is intact (HDF5 reads it), only the
    manifest's sha256 differs; ``verify="none"`` is the one way to read it anyway."""
    import json
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    manifest = json.loads((copy / "manifest.json").read_text())
    rec = next(r for r in manifest["shards"] if r["split"] == "train")
    rec["sha256"] = "0" * 64
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DatasetStateError, match=f"{rec['file']}: does not match the manifest"):
        WhgenDataset(copy, "train", "depth")[0]
    unchecked = WhgenDataset(copy, "train", "depth", verify="none")[0]["depth"]
    np.testing.assert_array_equal(unchecked, WhgenDataset(dataset, "train", "depth")[0]["depth"])


def test_loader_imports_only_numpy_and_h5py():
    code = (
        "import sys; import warehouse_gen.loader as L; "
        "heavy = {'trimesh', 'embreex', 'click', 'yaml', 'scipy', 'joblib', 'torch', 'labels', 'raytrace'}; "
        "print(sorted(m for m in heavy if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_hugging_face_datasets_reads_the_shards(dataset):
    """``datasets.load_dataset("hdf5", ...)`` (only where installed; not a dependency)."""
    hf = pytest.importorskip("datasets")
    m = read_manifest(dataset)
    files = [
        str(dataset / r["file"])
        for r in m["labels"]["radio"]["shards"]
        if r["scene_file"].startswith("train")
    ]
    ds = hf.load_dataset("hdf5", data_files={"train": files}, split="train").with_format("numpy")
    ours = WhgenDataset(dataset, "train", "stage2", window=0)
    assert len(ds) == len(ours)
    np.testing.assert_array_equal(np.nan_to_num(ds[0]["rqmap"]), ours[0]["target"])


def test_the_default_window_follows_the_task(dataset, tmp_path):
    """Stage 2 reads single frames unless told otherwise; stage 1 keeps its 4 past frames."""
    ft = WhgenDataset(dataset, "test", "stage2")
    assert ft.window == 0 and len(ft) == 2 * FRAMES  # every sample, not frames >= 4 only
    assert ft[0]["depth"].shape == (32, 32) and ft[0]["target"].shape == (32, 32)
    assert WhgenDataset(dataset, "test", "depth").window == 0
    pre = WhgenDataset(dataset, "train", "stage1")
    assert pre.window == 4 and pre[0]["depth"].shape == (4, 32, 32)
    # a stage-2 dataset: sequences of one frame
    single = tmp_path / "s2"
    generate_dataset(
        tiny_config(sequences={"scenes": 3, "frames": 1, "test_fraction": 0.34}), single
    )
    label_dataset(single, resolve_label_sets(read_manifest(single), kinds=["heat"]))
    ds = WhgenDataset(single, "train", "stage2", label="heat")
    assert len(ds) == 4 and ds[0]["depth"].shape == (32, 32)  # 2 scenes x 2 variants
    with pytest.raises(DatasetError, match="window must be >= 0"):
        WhgenDataset(dataset, "test", "stage2", window=-1)


def label_of(root, sample, name, label="radio"):
    m = read_manifest(root)
    scene = {r["file"]: r for r in m["shards"]}
    for rec in m["labels"][label]["shards"]:
        first = scene[rec["scene_file"]]["first_sample"]
        if first <= sample < first + rec["samples"]:
            with h5py.File(root / rec["file"], "r") as f:
                return f[name][sample - first], f["valid"][sample - first].astype(bool)
    raise KeyError(sample)


def test_a_channel_map_is_a_target_and_its_nan_cells_are_masked(dataset, monkeypatch):
    ds = WhgenDataset(dataset, "test", "stage2", window=0, target_field="delay_spread_s")
    item = ds[0]
    spread, valid = label_of(dataset, int(item["sample_index"]), "delay_spread_s")
    np.testing.assert_array_equal(item["target"], np.nan_to_num(spread))
    np.testing.assert_array_equal(item["valid"], valid & np.isfinite(spread))
    assert 0 < item["target"][valid].max() < 1e-6  # seconds
    # a cell with no arriving power holds NaN: served as 0 and masked out
    read = WhgenDataset._read

    def with_a_hole(self, rec, name, local):
        out = np.array(read(self, rec, name, local), copy=True)
        if name == "delay_spread_s":
            out[..., 5, 5] = np.nan
        return out

    monkeypatch.setattr(WhgenDataset, "_read", with_a_hole)
    holed = ds[0]
    assert valid[5, 5] and not holed["valid"][5, 5] and holed["target"][5, 5] == 0
    keep = np.ones(valid.shape, bool)
    keep[5, 5] = False
    np.testing.assert_array_equal(holed["valid"][keep], item["valid"][keep])
    with pytest.raises(DatasetError, match="has no map 'nope'.*delay_spread_s"):
        WhgenDataset(dataset, "test", "stage2", target_field="nope")
