"""Tier 4: every command that draws a progress bar, run in a real terminal (a pty).

Tests under CliRunner or with pipes never see a bar: click draws one only when stderr is a
terminal. Here ``whgen scenes``, ``label`` and ``train`` run as subprocesses whose stdin,
stdout and stderr are the slave side of a pseudo-terminal, as in a user's shell; each must exit
0 and draw its bar (carriage-return redraws).
"""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys
import time

import pytest

from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest

from .conftest import tiny_config

WHGEN = [sys.executable, "-m", "warehouse_gen.cli"]


def run_in_pty(*args, timeout=300) -> tuple[int, str]:
    """Run whgen with a pseudo-terminal as stdin, stdout and stderr; (exit code, output)."""
    master, slave = os.openpty()
    env = dict(os.environ, TERM="xterm", COLUMNS="120", LINES="40")
    proc = subprocess.Popen([*WHGEN, *map(str, args)], stdin=slave, stdout=slave, stderr=slave,
                            env=env, close_fds=True)  # fmt: skip
    os.close(slave)
    chunks, deadline = [], time.time() + timeout
    try:
        while time.time() < deadline:
            ready, _, _ = select.select([master], [], [], 0.5)
            if not ready:
                if proc.poll() is not None:
                    break
                continue
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the child closed its side
                break
            if not data:
                break
            chunks.append(data)
        proc.wait(timeout=max(1.0, deadline - time.time()))
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(master)
    return proc.returncode, b"".join(chunks).decode("utf-8", errors="replace")


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("tty") / "ds"
    config = tiny_config(sequences={"scenes": 2, "frames": 4, "test_fraction": 0.5},
                         storage={"samples_per_shard": 4})  # fmt: skip
    generate_dataset(config, out)
    label_dataset(out, resolve_label_sets(read_manifest(out), name="radio",
                                          overrides=["sbr_rays=1000"]))  # fmt: skip
    return out


@pytest.mark.slow
def test_scenes_and_label_bars_in_a_terminal(tmp_path, presets_file):
    out = tmp_path / "ds"
    rc, text = run_in_pty("scenes", "--preset", "tiny", "--presets", presets_file, "--out", out)
    assert rc == 0, text
    assert "\r" in text and "wrote 24 samples" in text
    rc, text = run_in_pty("label", out, "--labels", "light")
    assert rc == 0, text
    assert "\r" in text and "labels light" in text and "24 light maps" in text


@pytest.mark.slow
def test_train_bar_in_a_terminal(dataset, tmp_path):
    pytest.importorskip("torch")
    ck = tmp_path / "m.pt"
    rc, text = run_in_pty("train", dataset, "--task", "radio", "--model", "mlp", "--out", ck,
                          "--epochs", "2", "--batch-size", "4")  # fmt: skip
    assert rc == 0, text
    assert "\r" in text and "loss" in text and ck.is_file()


@pytest.mark.slow
def test_label_bar_ticks_per_map_with_an_eta(dataset):
    """16 maps in 4 shards of 4: a bar ticking per shard would only show 4/16, 8/16, ...
    Two worker processes, as the README runs it (their maps reach the parent's bar; in one
    process too, see test_progress); radio maps of 1e5 forward rays take long enough (click
    shows an ETA from the first tick a second after the bar starts)."""
    rc, text = run_in_pty("label", dataset, "--labels", "radio", "--name", "r2",
                          "--workers", 2, "sbr_rays=100000")  # fmt: skip
    assert rc == 0, text
    shown = {int(m[1]) for m in re.finditer(r"\b(\d+)/16\b", text)}
    between = shown - {4, 8, 12, 16}
    assert len(between) >= 6, sorted(shown)  # positions inside shards: per-map ticks
    assert re.search(r"\d\d:\d\d:\d\d", text), text  # the ETA
