"""Tier 4: help texts, messages and hints a new user reads (exit codes: ``test_exit_codes``)."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.pipeline import generate_dataset

from .conftest import tiny_config

ROOT = Path(__file__).resolve().parent.parent


def option(command: str, name: str):
    return next(p for p in main.commands[command].params if name in getattr(p, "opts", ()))


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("msg") / "ds"
    generate_dataset(tiny_config(sequences={"scenes": 2, "frames": 2, "test_fraction": 0.5}), out)
    return out


def test_overwrite_help_says_what_each_command_replaces():
    helps = {c: option(c, "--overwrite").help for c in ("scenes", "import", "label", "info",
                                                           "preview", "export", "train")}  # fmt: skip
    assert "dataset" in helps["scenes"] and helps["import"] == helps["scenes"]
    assert "label set" in helps["label"]
    assert "picture" in helps["info"] and "--plots" in helps["info"]
    assert "picture" in helps["preview"]
    assert "output files" in helps["export"]
    assert "checkpoint" in helps["train"]
    for c in ("label", "info", "preview", "export", "train"):
        assert "dataset" not in helps[c], (c, helps[c])  # they never replace a dataset


def test_every_option_has_help_and_label_frequency_shows_its_default():
    for name, command in main.commands.items():
        for p in command.params:
            if getattr(p, "opts", None) and p.opts[0].startswith("--") and p.name != "help":
                assert p.help, f"whgen {name} {p.opts[0]} has no help"
    shown = " ".join(run("label", "--help").output.split())  # as wrapped for any width
    assert (
        "--frequency-hz FLOAT Carrier frequency [Hz] of a radio set. [default: (the label "
        "set's, else 3.5e9)]" in shown
    )


def test_outputs_into_missing_directories_are_created(dataset, tmp_path):
    glb = tmp_path / "a" / "b" / "s.glb"
    r = run("export", dataset, "--format", "glb", "--out", glb)
    assert r.exit_code == 0, r.output
    assert glb.is_file()
    pytest.importorskip("matplotlib")
    png = tmp_path / "c" / "d" / "p.png"
    r = run("preview", dataset, "--out", png)
    assert r.exit_code == 0, r.output
    assert png.is_file()


def test_counts_read_right_in_the_singular(tmp_path):
    out = tmp_path / "one"
    generate_dataset(tiny_config(sequences={"scenes": 1, "frames": 1}, augment={"variants": 0},
                                 storage={"samples_per_shard": 1}), out)  # fmt: skip
    text = run("info", out).output
    assert "1 sample, 1 sequence, 1 shard" in text and "(1 frame per sequence)" in text
    assert not re.search(r"\b1 (shards|samples|sequences|frames|maps)\b", text), text
    assert "OK: 1 scene shard matches the manifest" in run("verify", out).output


def test_install_hints_work_for_a_clone(dataset, tmp_path, monkeypatch):
    """whgen is not on a package index: no hint may say pip install 'whgen[...]'."""
    sources = [*sorted((ROOT / "warehouse_gen").rglob("*.py")), ROOT / "README.md"]
    for path in sources:
        assert "whgen[" not in path.read_text(encoding="utf-8"), path
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)  # as if not installed
    r = run("preview", dataset, "--out", tmp_path / "p.png")
    assert r.exit_code == 1 and "pip install matplotlib" in r.output
    assert "pip install -e '.[viz]'" in r.output
    monkeypatch.setitem(sys.modules, "torch", None)
    r = run("train", dataset, "--task", "stage1", "--model", "mlp", "--out", tmp_path / "m.pt")
    assert r.exit_code == 1 and "pip install torch" in r.output
    assert "torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu" in r.output  # README's


def test_ci_runs_the_readmes_test_command_and_the_readme_says_how_to_get_cpu_torch():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    command = re.search(r"```bash\n(python -m pip install torch==[^\n]*pytest -q)\n```", readme)
    assert command, "the README's test command"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert command[1] in ci  # verbatim, one line of .ci/run
    cpu = "python -m pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu"
    assert cpu in readme
