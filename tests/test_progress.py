"""Tier 4: what long runs tell a user whose stderr is not a terminal (a pipe, a log file).

``whgen label`` prints one line per finished shard with the counts, the rate and an ETA;
workers report every map (not only every shard) to the parent; ``whgen train`` prints the
epoch, the loss, the test metric and the time of every epoch and writes them as CSV next to
the checkpoint. (Bars on a terminal are tested in ``test_terminal``.)
"""

from __future__ import annotations

import csv
import re
from collections import Counter

import pytest
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest

from .conftest import tiny_config

#: One line per finished label shard when stderr is not a terminal.
SHARD_LINE = re.compile(
    r"^labels (\S+): (\d+) of (\d+) shards?, (\d+) of (\d+) maps, ([\d.e+]+) maps/s, "
    r"ETA \d+:\d\d:\d\d \((\S+\.h5)\)$",
    re.MULTILINE,
)
EPOCH_LINE = re.compile(
    r"^epoch (\d+)/(\d+): loss ([\d.]+), test MSE ([\d.]+) \(PSNR ([\d.-]+) dB\), ([\d.]+) s$",
    re.MULTILINE,
)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("progress") / "ds"
    config = tiny_config(sequences={"scenes": 2, "frames": 4, "test_fraction": 0.5},
                         storage={"samples_per_shard": 3})  # fmt: skip
    generate_dataset(config, out)  # 16 samples: shards of 3, 3, 2 per split
    return out


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def test_piped_label_prints_one_line_per_shard_with_rate_and_eta(dataset):
    result = run("label", dataset, "--labels", "light", "--name", "piped")
    assert result.exit_code == 0, result.output
    lines = SHARD_LINE.findall(result.output)
    m = read_manifest(dataset)
    assert [ln[6] for ln in lines] == [r["file"] for r in m["shards"]]
    assert [int(ln[1]) for ln in lines] == list(range(1, len(m["shards"]) + 1))
    assert int(lines[-1][3]) == int(lines[-1][4]) == m["n_samples"]
    assert all(float(ln[5]) > 0 for ln in lines)
    assert "\r" not in result.output  # no bar redraws in a log


@pytest.mark.parametrize("workers", [1, 2])
def test_every_map_is_reported_also_from_worker_processes(dataset, workers):
    sets = resolve_label_sets(read_manifest(dataset), kinds=["heat"], name=f"w{workers}")
    seen = Counter()
    shards = []
    m = label_dataset(dataset, sets, workers=workers,
                      on_map=lambda name, scene_file: seen.update([scene_file]),
                      on_shard=lambda name, rec: shards.append(rec.scene_file))  # fmt: skip
    assert sorted(shards) == sorted(r["file"] for r in m["shards"])
    assert seen == {r["file"]: r["samples"] for r in m["shards"]}


def test_piped_train_prints_every_epoch_and_writes_its_csv(dataset, tmp_path):
    pytest.importorskip("torch")
    assert run("label", dataset, "--labels", "light", "--name", "tl").exit_code == 0
    ck = tmp_path / "runs" / "light.pt"
    result = run("train", dataset, "--task", "light", "--label", "tl", "--model", "mlp",
                 "--out", ck, "--epochs", 3, "--batch-size", 4)  # fmt: skip
    assert result.exit_code == 0, result.output
    printed = EPOCH_LINE.findall(result.output)
    assert [(int(e[0]), int(e[1])) for e in printed] == [(1, 3), (2, 3), (3, 3)]
    with open(ck.with_suffix(".csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["epoch"] for r in rows] == ["1", "2", "3"]
    assert list(rows[0]) == ["epoch", "loss", "test_mse", "test_psnr_db", "val_mse", "val_psnr_db",
                             "seconds"]  # fmt: skip
    for line, row in zip(printed, rows):
        assert float(row["loss"]) == pytest.approx(float(line[2]), abs=1e-5)
        assert float(row["test_mse"]) == pytest.approx(float(line[3]), abs=1e-5)
        assert float(row["test_psnr_db"]) == pytest.approx(float(line[4]), abs=0.01)
        assert float(row["seconds"]) > 0
    assert "\r" not in result.output


def test_relative_dataset_paths_reach_worker_processes(dataset, tmp_path, monkeypatch):
    """joblib reuses its worker processes, which keep the directory they started in: a
    relative DIR must not be resolved there (found by the README test)."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sets = resolve_label_sets(read_manifest(dataset), kinds=["heat"], name="abs")
    label_dataset(dataset, sets, workers=2)  # starts (or reuses) workers here
    monkeypatch.chdir(dataset.parent)
    rel = type(dataset)(dataset.name)
    sets = resolve_label_sets(read_manifest(rel), kinds=["heat"], name="rel")
    m = label_dataset(rel, sets, workers=2)
    assert sum(r["samples"] for r in m["labels"]["rel"]["shards"]) == m["n_samples"]
    out = tmp_path / "scenes"
    monkeypatch.chdir(tmp_path)
    generate_dataset(tiny_config(), "scenes", workers=2)
    assert (out / "manifest.json").is_file()
