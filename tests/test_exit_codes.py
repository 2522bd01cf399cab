"""Tier 4: every subcommand on bad input, refused output and a damaged dataset, checked
against the exit-code table of docs/commands.md.

The table is read from docs/commands.md (the row whose meaning starts with "bad input" gives the
code of bad input, "refused or failed" the code of refusals and of damaged data), so the
docs and the behaviour cannot drift apart. Every case must also end with one ``Error:``
message naming what is wrong (no traceback: the exception is click's ``SystemExit``) and leave
the datasets and existing outputs exactly as they were. The last test checks that every
subcommand has cases.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.store import read_manifest

from .conftest import assert_handled, files_of

#: Its module fixture copies a labelled dataset and trains a checkpoint: with `-n N --dist
#: loadgroup` one worker runs this module.
pytestmark = pytest.mark.xdist_group("exit_codes")

#: The page with the exit-code table (the README links to it).
COMMANDS = Path(__file__).resolve().parent.parent / "docs" / "commands.md"


def exit_code_table() -> dict[str, int]:
    """``{"bad input": 2, "refused": 1, "damaged": 1, ...}`` from the documented table."""
    text = COMMANDS.read_text(encoding="utf-8")
    section = text.split("## Exit codes", 1)[1].split("\n#", 1)[0]
    rows = re.findall(r"^\| (\d+) \| ([^|]+) \| ([^|]*) \|$", section, re.MULTILINE)
    assert rows, "no exit-code table in docs/commands.md"
    codes = {}
    for code, meaning, examples in rows:
        if meaning.startswith("bad input"):
            codes["bad input"] = int(code)
        if meaning.startswith("refused or failed"):
            codes["refused"] = int(code)
        if "a damaged dataset" in examples:
            codes["damaged"] = int(code)
        if meaning.startswith("success"):
            codes["success"] = int(code)
    assert set(codes) == {"bad input", "refused", "damaged", "success"}, codes
    return codes


@pytest.fixture(scope="module")
def world(tmp_path_factory, shared_labelled):
    """A labelled dataset (a copy of the shared one: the cases must leave it as it was), a
    damaged copy, a checkpoint and other inputs, by placeholder."""
    root = tmp_path_factory.mktemp("codes")
    ds = root / "ds"
    shutil.copytree(shared_labelled, ds)
    broken = root / "broken"
    shutil.copytree(ds, broken)
    m = read_manifest(broken)
    for split in ("train", "test"):  # the first shard of each split, mid-file
        rec = next(r for r in m["shards"] if r["split"] == split)
        data = bytearray((broken / rec["file"]).read_bytes())
        data[len(data) // 2] ^= 0xFF
        (broken / rec["file"]).write_bytes(bytes(data))
    empty = root / "empty"
    empty.mkdir()
    bad_manifest = root / "bad-manifest"
    bad_manifest.mkdir()
    (bad_manifest / "manifest.json").write_text("{not json")
    (root / "exists.png").write_bytes(b"mine")
    (root / "exists.glb").write_bytes(b"mine")
    (root / "exists.pt").write_bytes(b"mine")
    (root / "notes.txt").write_text("not a checkpoint")
    (root / "bad-materials.yaml").write_text('"0": unobtainium\n')
    presets = root / "presets.yaml"
    import yaml

    from .conftest import TINY

    presets.write_text(yaml.safe_dump({"presets": {"tiny": TINY}}))
    from warehouse_gen.exchange.examplescan import example_scan, write_ply

    write_ply(root / "scan.ply", *example_scan())
    places = {
        "DS": ds, "BROKEN": broken, "BROKEN_TRAIN": broken / m["shards"][0]["file"],
        "BROKEN_TEST": broken / next(r for r in m["shards"] if r["split"] == "test")["file"],
        "TRAIN_SHARD": m["shards"][0]["file"], "MISSING": root / "nothing-here", "EMPTY": empty, "BADMANIFEST": bad_manifest,
        "NEW": root / "new" / "deeper", "PRESETS": presets, "ROOT": root,
    }  # fmt: skip
    try:
        import torch  # noqa: F401

        from warehouse_gen.train import save_checkpoint, train

        model, config = train("mlp", ds, "radio", epochs=1, batch_size=16, limit=4)
        save_checkpoint(root / "radio.pt", model, config)
        places["CKPT"] = root / "radio.pt"
    except ImportError:
        places["CKPT"] = None
    return places


def fill(args, places):
    out = []
    for a in args:
        for key in sorted(places, key=len, reverse=True):
            if isinstance(a, str) and key in a and places[key] is not None:
                a = a.replace(key, str(places[key]))
        out.append(a if isinstance(a, str) else str(a))
    return out


#: (args with placeholders, category of the exit-code table, fragment the message must hold)
CASES = [
    (["presets", "--show", "nope"], "bad input", "presets.nope: no such preset"),
    (["presets", "--presets", "ROOT/missing.yaml"], "bad input", "missing.yaml"),
    (["presets", "racks.rows=3"], "bad input", "need --show NAME"),
    (["scenes", "--preset", "tiny", "--presets", "PRESETS", "--out", "NEW", "racks.rows=-1"],
     "bad input", "presets.tiny.racks.rows"),
    (["scenes", "--preset", "tiny", "--presets", "PRESETS", "--out", "DS", "--seed", "3"],
     "refused", "--overwrite"),
    (["label", "DS", "--tx", "500,1,2"], "bad input", "outside the room"),
    (["label", "MISSING"], "bad input", "nothing-here: no such directory"),
    (["label", "EMPTY"], "bad input", "not a whgen dataset"),
    (["label", "DS", "--name", "radio", "sbr_rays=7"], "refused", "--overwrite"),
    (["label", "DS", "--labels", "light", "--name", "lamps", "lights=scene"], "bad input",
     "hold no draws/lamps_m"),
    (["label", "DS", "--labels", "radio", "--name", "probe", "max_depth=11"], "bad input",
     "max_depth: must be <= 10, got 11"),
    (["label", "DS", "--labels", "radio", "--name", "probe", "scattering_coefficient=1.5"],
     "bad input", "scattering_coefficient: must be a number in [0, 1] or null, got 1.5"),
    (["label", "DS", "--labels", "radio", "--name", "probe", "diffraction=maybe"], "bad input",
     "diffraction: expected true or false, got 'maybe'"),
    (["label", "DS", "--labels", "radio", "--name", "probe", "sbr_depth=3"], "bad input",
     "sbr_depth: no longer a setting: replaced by max_depth"),
    (["label", "DS", "--labels", "radio", "--name", "probe", "samples_per_tx=100"], "bad input",
     "samples_per_tx: unknown key (expected one of:"),
    (["label", "BROKEN", "--labels", "light"], "damaged", "BROKEN_TRAIN"),
    (["verify", "MISSING"], "bad input", "no such directory"),
    (["verify", "BROKEN"], "damaged", "problem: TRAIN_SHARD: sha256 differs"),
    (["info", "EMPTY"], "bad input", "not a whgen dataset"),
    (["info", "BADMANIFEST"], "damaged", "unreadable manifest"),
    (["info", "DS", "--plots", "ROOT/exists.png"], "refused", "exists.png: exists; pass --overwrite"),
    (["info", "DS", "--plots", "ROOT/stats.jpg"], "bad input", "written as .png"),
    (["preview", "DS", "--index", "999", "--out", "NEW/p.png"], "bad input", "out of range"),
    (["preview", "DS", "--frames", "3", "--out", "NEW/p.png"], "bad input", "--sequence"),
    (["preview", "DS", "--sequence", "99", "--out", "NEW/p.png"], "bad input", "out of range"),
    (["preview", "MISSING", "--out", "NEW/p.png"], "bad input", "no such directory"),
    (["preview", "DS", "--out", "ROOT/exists.png"], "refused", "--overwrite"),
    (["preview", "BROKEN", "--index", "0", "--out", "NEW/p.png"], "damaged", "BROKEN_TRAIN"),
    (["export", "DS", "--index", "999", "--format", "glb", "--out", "NEW/s.glb"], "bad input",
     "out of range"),
    (["export", "DS", "--format", "stl", "--out", "NEW/s.stl"], "bad input", "'stl'"),
    (["export", "DS", "--format", "glb", "--out", "ROOT/exists.glb"], "refused", "--overwrite"),
    (["export", "BROKEN", "--format", "glb", "--out", "NEW/s.glb"], "damaged", "BROKEN_TRAIN"),
    (["import", "ROOT/missing.ply", "--out", "NEW"], "bad input", "missing.ply: no such file"),
    (["import", "ROOT", "--out", "NEW"], "bad input", "MESH: File"),  # a folder for the mesh
    (["label", "ROOT/notes.txt"], "bad input", "DIRECTORY: Directory"),  # a file for the folder
    (["verify", "ROOT/notes.txt"], "bad input", "notes.txt' is a file"),
    (["import", "ROOT/scan.ply", "--out", "NEW", "--materials", "ROOT/bad-materials.yaml"],
     "bad input", "unobtainium"),
    (["import", "ROOT/scan.ply", "--out", "DS"], "refused", "--overwrite"),
    (["train", "DS", "--task", "sonar", "--model", "mlp", "--out", "NEW/x.pt"], "bad input",
     "'sonar'"),
    (["train", "MISSING", "--task", "stage1", "--model", "mlp", "--out", "NEW/x.pt"],
     "bad input", "no such directory"),
    (["train", "DS", "--task", "radio", "--model", "mlp", "--out", "NEW/x.pt", "--init",
      "ROOT/notes.txt"], "bad input", "notes.txt: not a PyTorch file"),
    (["train", "DS", "--task", "radio", "--model", "mlp", "--out", "ROOT/exists.pt"],
     "refused", "--overwrite"),
    (["train", "BROKEN", "--task", "radio", "--model", "mlp", "--out", "NEW/x.pt", "--epochs",
      "1"], "damaged", "BROKEN_TRAIN"),
    (["evaluate", "ROOT/notes.txt", "DS"], "bad input", "notes.txt: not a PyTorch file"),
    (["evaluate", "CKPT", "MISSING"], "bad input", "no such directory"),
    (["evaluate", "CKPT", "BROKEN"], "damaged", "BROKEN_TEST"),
]  # fmt: skip


@pytest.mark.parametrize(("args", "category", "fragment"), CASES,
                         ids=[" ".join(c[0][:3]) + f" [{c[1]}]" for c in CASES])  # fmt: skip
def test_exit_code_matches_the_readme_table(world, args, category, fragment):
    if args[0] in ("train", "evaluate"):
        pytest.importorskip("torch")
    codes = exit_code_table()
    before = files_of(world["ROOT"])
    result = CliRunner().invoke(main, fill(args, world))
    assert_handled(result, codes[category])
    if args[0] == "verify" and category == "damaged":  # verify's report: one line per problem
        assert "problem: " in result.output, result.output
    else:
        assert result.output.count("Error:") == 1, result.output
    assert fill([fragment], world)[0] in result.output, result.output
    assert "weights_only" not in result.output  # torch's advice to unpickle untrusted files
    assert files_of(world["ROOT"]) == before  # nothing written, nothing changed
    if category == "refused" and "--plots" in args:
        assert "dataset " not in result.output  # refused before the summary was printed


@pytest.mark.parametrize("args", [a for a, _, f in CASES if f.startswith(("MESH:", "DIRECTORY:"))
                                  or "' is a file" in f])  # fmt: skip
def test_a_path_of_the_wrong_kind_is_one_line_not_a_usage_block(world, args):
    """A file where a folder is needed (or a folder for a file) is bad input like any other:
    one ``Error:`` line naming the argument, not click's usage block."""
    result = CliRunner().invoke(main, fill(args, world))
    assert_handled(result, exit_code_table()["bad input"])
    assert "Usage:" not in result.output and result.output.count("\n") == 1, result.output


def test_every_subcommand_has_cases():
    covered = {args[0] for args, _, _ in CASES}
    assert covered == set(main.commands)
    for name in main.commands:
        kinds = {c for args, c, _ in CASES if args[0] == name}
        assert "bad input" in kinds, name


def test_codes_of_success_and_interruption_are_in_the_table():
    codes = exit_code_table()
    assert codes["success"] == 0
    text = COMMANDS.read_text(encoding="utf-8")
    assert "| 130 | interrupted (Ctrl-C) |" in text
