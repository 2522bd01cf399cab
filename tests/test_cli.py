"""Tier 4: end-to-end CLI runs (click's CliRunner) on tiny presets, read back from disk."""

from __future__ import annotations

import json

import h5py
import pytest
from click.testing import CliRunner

from warehouse_gen.cli import main

from .conftest import assert_handled


@pytest.fixture
def runner():
    return CliRunner()


def run(runner, *args):
    return runner.invoke(main, [str(a) for a in args], catch_exceptions=False)


def test_presets_lists_one_line_each(runner, presets_file):
    result = run(runner, "presets")
    assert result.exit_code == 0
    lines = result.output.strip().splitlines()
    from warehouse_gen.config.presets import load_presets

    assert lines[0].startswith("quickstart") and len(lines) == len(load_presets()) == 7
    assert run(runner, "presets", "--presets", presets_file).output.startswith("tiny")


def test_scenes_then_info(runner, presets_file, tmp_path):
    out = tmp_path / "ds"
    result = run(runner, "scenes", "--preset", "tiny", "--presets", presets_file, "--out", out,
                 "--workers", 2, "sequences.frames=3")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "wrote 18 samples in 5 shards" in result.output
    info = json.loads(run(runner, "info", out, "--json").output)
    assert info["n_samples"] == 18 and info["n_shards"] == 5 and info["resolution"] == [32, 32]
    assert info["root_seed"] == 7 and info["preset"] == "tiny" and info["bytes_on_disk"] > 0
    text = run(runner, "info", out).output
    assert "18 (3 frames per sequence)" in text and "32 x 32" in text
    with h5py.File(out / "train-00000-of-00003.h5", "r") as f:
        assert f["depth"].dtype.name == "float16"
    # same command again: nothing to do, same data
    again = run(runner, "scenes", "--preset", "tiny", "--presets", presets_file, "--out", out,
                "sequences.frames=3")  # fmt: skip
    assert again.exit_code == 0 and "resuming: 5 of 5" in again.output


def test_seed_option_and_refusal_to_overwrite(runner, presets_file, tmp_path):
    out = tmp_path / "ds"
    assert (
        run(runner, "scenes", "--preset", "tiny", "--presets", presets_file, "--out", out).exit_code
        == 0
    )
    manifest = (out / "manifest.json").read_bytes()
    refused = run(
        runner, "scenes", "--preset", "tiny", "--presets", presets_file, "--out", out, "--seed", 3
    )
    assert refused.exit_code == 1 and "--overwrite" in refused.output
    assert (out / "manifest.json").read_bytes() == manifest
    ok = run(runner, "scenes", "--preset", "tiny", "--presets", presets_file, "--out", out,
             "--seed", 3, "--overwrite")  # fmt: skip
    assert ok.exit_code == 0
    assert json.loads((out / "manifest.json").read_text())["root_seed"] == 3


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["racks.rows=50"], "presets.tiny.racks.rows:"),
        (["racks.rowz=1"], "presets.tiny.racks.rowz: unknown key"),
        (["render.resolution=0"], "presets.tiny.render.resolution: must be >= 1"),
        (["racks.aisle_width_m=1.0"], "presets.tiny.racks.aisle_width_m:"),
        (["room.size_x_m=-5"], "presets.tiny.room.size_x_m: must be > 0"),
        (["noequals"], "must look like key.path=value"),
    ],
)
def test_bad_config_exits_2_and_writes_nothing(runner, presets_file, tmp_path, overrides, message):
    out = tmp_path / "ds"
    result = run(
        runner, "scenes", "--preset", "tiny", "--presets", presets_file, "--out", out, *overrides
    )
    assert_handled(result, 2)
    assert message in result.output
    assert not out.exists()


def test_bad_presets_file_and_unknown_preset(runner, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("presets:\n  x: {racks: {rows: -3, bays: lots}}\n")
    result = run(runner, "scenes", "--preset", "x", "--presets", bad, "--out", tmp_path / "o")
    assert result.exit_code == 2
    assert "presets.x.racks.rows: must be >= 0" in result.output
    assert "presets.x.racks.bays: expected an integer" in result.output
    result = run(runner, "scenes", "--preset", "nope", "--out", tmp_path / "o")
    assert result.exit_code == 2 and "presets.nope: no such preset" in result.output
    assert (
        run(runner, "scenes", "--preset", "x", "--out", tmp_path / "o", "--workers", 0).exit_code
        == 2
    )


def test_info_on_something_that_is_not_a_dataset(runner, tmp_path):
    result = run(runner, "info", tmp_path)  # bad input: DIR holds no dataset (the exit-code table)
    assert result.exit_code == 2 and "not a whgen dataset (no manifest.json)" in result.output
    (tmp_path / "manifest.json").write_text("{not json")
    result = run(runner, "info", tmp_path)
    assert result.exit_code == 1 and "unreadable manifest" in result.output
