"""Tier 4: work a user has done is never lost by running a command again.

- ``whgen label`` interrupted (SIGINT, SIGKILL) while it runs keeps the label shards it had
  journalled: the rerun does not write them again (same inode and mtime), only the rest.
- ``whgen scenes`` run again on a labelled dataset keeps every label set; label shards of scene
  shards that were rebuilt with other bytes are marked stale, and the next ``whgen label``
  rebuilds only those.
- ``whgen verify`` reports files under the dataset that the manifest does not list.

Kills are sent once the run's journal holds finished shards, so each one lands in a live run
(the test checks that the process was still running).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.store import MANIFEST

WHGEN = [sys.executable, "-m", "warehouse_gen.cli"]
#: Label shards journalled before the kill is sent.
DONE_BEFORE_KILL = 3


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def whgen(*args):
    return subprocess.run(
        [*WHGEN, *map(str, args)], capture_output=True, text=True, timeout=300, check=False
    )


@pytest.fixture
def presets(tmp_path):
    """The default warehouse at 32 px: 32 samples in 16 shards, a cheap radio set."""
    path = tmp_path / "presets.yaml"
    path.write_text(
        "presets:\n  k:\n    seed: 5\n"
        "    sequences: {scenes: 4, frames: 8, test_fraction: 0.25}\n"
        "    render: {resolution: 32}\n    storage: {samples_per_shard: 2}\n"
        "    labels: {r: {sbr_rays: 2000}}\n"
    )
    return path


def journal_files(path: Path) -> list[str]:
    """Label files of the complete lines of a journal (a line cut by a kill is skipped)."""
    if not path.exists():
        return []
    out = []
    for line in path.read_text(errors="replace").splitlines():
        try:
            out.append(json.loads(line)["file"])
        except (ValueError, KeyError):
            continue
    return out


def stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_ino, st.st_mtime_ns


def default_sigint() -> None:
    """In the child: Ctrl-C's default action, even where this suite runs as a background job
    (a shell starts those with SIGINT ignored, and Python then installs no handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def kill_when_journalled(out: Path, journal: Path, n: int, sig, workers=1) -> tuple[dict, str]:
    """Start ``whgen label out``, send ``sig`` to its process group (as a terminal's Ctrl-C
    does: worker processes get it too) once its journal lists ``n`` finished shards, while it
    still runs; the journalled shards' stamps, and its stderr."""
    proc = subprocess.Popen([*WHGEN, "label", str(out), "--workers", str(workers)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=default_sigint)  # fmt: skip
    deadline = time.time() + 120
    while len(journal_files(journal)) < n:
        assert proc.poll() is None, "label finished before the kill could land"
        assert time.time() < deadline, "label journalled nothing in time"
        time.sleep(0.02)
    kept = {f: stamp(out / f) for f in journal_files(journal)}
    assert proc.poll() is None  # the kill lands in a live run
    os.killpg(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert proc.returncode == 130, err
        assert "interrupted; run the same command again to resume" in err
        assert "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    return kept, err


@pytest.mark.slow
def test_interrupted_label_keeps_its_finished_shards(tmp_path, presets):
    """Ctrl-C (two worker processes, as the README runs it), then a rerun that is SIGKILLed,
    then a rerun to the end: no journalled shard is ever written twice."""
    out = tmp_path / "ds"
    assert run("scenes", "--preset", "k", "--presets", presets, "--out", out).exit_code == 0
    journal = out / "labels" / "r" / ".whgen-progress.jsonl"
    kept, _ = kill_when_journalled(out, journal, DONE_BEFORE_KILL, signal.SIGINT, workers=2)
    more, _ = kill_when_journalled(out, journal, len(kept) + DONE_BEFORE_KILL, signal.SIGKILL)
    for f, before in kept.items():
        assert more[f] == before, f"{f} was written again after SIGINT"
    again = whgen("label", out)
    assert again.returncode == 0, again.stderr
    resumed = re.search(r"resuming, (\d+) of (\d+)", again.stderr)
    assert resumed, again.stderr
    assert int(resumed[1]) >= len(more)
    for f, before in more.items():
        assert stamp(out / f) == before, f"{f} was written again after SIGKILL"
    assert not [p for p in out.rglob("*") if ".tmp" in p.name or p.name == journal.name]
    assert run("verify", out).exit_code == 0
    m = json.loads((out / MANIFEST).read_text())
    assert sum(r["samples"] for r in m["labels"]["r"]["shards"]) == 32


@pytest.fixture
def labelled(tmp_path):
    """A tiny dataset (4 scene shards) with the preset's light set and a second set ``l2``."""
    path = tmp_path / "presets.yaml"
    path.write_text(
        "presets:\n  t:\n    seed: 3\n"
        "    room: {size_x_m: 20.0, size_y_m: 20.0, height_m: 6.0}\n"
        "    racks: {rows: 2, bays: 2, levels: 2, margin_m: 2.5}\n"
        "    obstacles: {people: {count: 1}, agvs: {count: 0}, forklifts: {count: 0}}\n"
        "    sequences: {scenes: 2, frames: 5, test_fraction: 0.5}\n"
        "    augment: {variants: 1}\n    render: {resolution: 32}\n"
        "    storage: {samples_per_shard: 5}\n    labels: {light: {kind: light}}\n"
    )
    out = tmp_path / "ds"
    args = ["scenes", "--preset", "t", "--presets", path, "--out", out]
    assert run(*args).exit_code == 0
    assert run("label", out).exit_code == 0
    assert run("label", out, "--labels", "heat", "--name", "l2", "power_w_per_m=20").exit_code == 0
    return out, args


def manifest(out):
    return json.loads((out / MANIFEST).read_text())


def label_stamps(out):
    return {str(p.relative_to(out)): stamp(p) for p in sorted((out / "labels").rglob("*.h5"))}


def test_scenes_again_on_a_labelled_dataset_keeps_every_label_set(labelled):
    out, scenes = labelled
    before, stamps = manifest(out), label_stamps(out)
    again = run(*scenes)
    assert again.exit_code == 0, again.output
    after = manifest(out)
    assert after["labels"] == before["labels"]
    info = json.loads(run("info", out, "--json").output)
    assert info["labels"]["light"]["samples"] == 20 and info["labels"]["l2"]["samples"] == 20
    assert run("verify", out).exit_code == 0
    relabel = run("label", out)
    assert relabel.exit_code == 0, relabel.output
    assert "resuming, 4 of 4" in relabel.output
    assert label_stamps(out) == stamps  # nothing was labelled again


def test_label_again_removes_a_killed_writers_half_shard_and_rebuilds_only_the_missing(labelled):
    """A label shard deleted and a killed writer's half shard beside it (its temporary name):
    ``whgen label`` again builds the missing shard, keeps the others' files, and removes the
    half shard (the label store's own call of the temp-file cleanup)."""
    out, _ = labelled
    stamps = label_stamps(out)
    victim = manifest(out)["labels"]["light"]["shards"][2]["file"]
    (out / victim).unlink()
    half = out / f"{victim}.tmp-123-abcd"
    half.write_bytes(b"half a label shard")
    relabel = run("label", out)
    assert relabel.exit_code == 0, relabel.output
    assert not half.exists()
    now = label_stamps(out)
    assert {f for f in now if now[f] != stamps[f]} == {victim}
    assert run("verify", out).exit_code == 0


def test_a_rebuilt_scene_shard_makes_only_its_label_shards_stale(labelled, monkeypatch):
    out, scenes = labelled
    before, stamps = manifest(out), label_stamps(out)
    victim = before["shards"][1]["file"]
    (out / victim).unlink()
    # a newer whgen rebuilds the missing shard with other bytes (its version attribute)
    monkeypatch.setattr("warehouse_gen.pipeline.scenes.__version__", "0.0.0-rebuilt")
    again = run(*scenes)
    assert again.exit_code == 0, again.output
    assert "stale" in again.output and "whgen label" in again.output
    after = manifest(out)
    assert after["shards"][1]["sha256"] != before["shards"][1]["sha256"]
    for name in ("light", "l2"):
        entry = after["labels"][name]
        assert entry["stale"] == [victim]
        assert [r["scene_file"] for r in entry["shards"]] == [
            r["file"] for r in before["shards"] if r["file"] != victim
        ]
    info = json.loads(run("info", out, "--json").output)
    assert info["labels"]["light"]["samples"] == 15 and info["labels"]["light"]["stale_shards"] == 1
    assert "15 of 20 maps" in run("info", out).output
    checked = run("verify", out)
    assert checked.exit_code == 1
    assert f"labels/light/{victim}: stale" in checked.output
    assert f"labels/l2/{victim}: stale" in checked.output
    from warehouse_gen.loader import DatasetError, WhgenDataset

    with pytest.raises(DatasetError, match="stale"):
        WhgenDataset(out, "train", "stage2", label="light")
    # the next `whgen label` (no options) rebuilds the two stale shards and nothing else
    relabel = run("label", out)
    assert relabel.exit_code == 0, relabel.output
    now = label_stamps(out)
    rebuilt = {f for f in now if now[f] != stamps[f]}
    assert rebuilt == {f"labels/light/{victim}", f"labels/l2/{victim}"}
    final = manifest(out)
    assert all("stale" not in e for e in final["labels"].values())
    assert run("verify", out).exit_code == 0


def test_verify_reports_files_the_manifest_does_not_list(labelled):
    out, _ = labelled
    assert run("verify", out).exit_code == 0
    (out / "extra-00000-of-00001.h5").write_bytes(b"x")
    (out / "labels" / "old").mkdir()
    (out / "labels" / "old" / "train-00000-of-00002.h5").write_bytes(b"x")
    (out / "notes.txt").write_text("mine")
    result = run("verify", out)
    assert result.exit_code == 1
    for name in ("extra-00000-of-00001.h5", "labels/old/train-00000-of-00002.h5"):
        assert f"problem: {name}: not listed in the manifest" in result.output
    assert "notes.txt: not listed in the manifest" in result.output
