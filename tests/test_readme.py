"""Tier 4: every code block of README.md and docs/*.md runs, in order, as a user would paste
it, and every relative link of those pages resolves.

Blocks are taken from the README itself, so an example that stops working fails here:

- ``bash``: every command (continuation lines joined, ``&&`` chains split, comments dropped)
  runs in one scratch directory, in README order: ``whgen ...`` through the CLI,
  ``python -m warehouse_gen.exchange.examplescan`` through its ``main``. To run in seconds, and only
  that way, ``--preset`` commands get the overrides of :data:`SHRINK` appended (tiny scenes,
  32 px, radio sets of few rays), ``--epochs N`` becomes ``--epochs 1``, and a command that
  labels one radio set gets the :data:`RAYS` settings. Commands that cannot run here are listed
  with the reason in :data:`NOT_RUN`, and every entry there must still be in the README.
- ``python``: executed in that directory (after the bash blocks before it).
- ``yaml``: a ``--materials`` mapping, read as one.
- ``console``: ``$ `` lines run, the lines after them are the expected output, exactly.
- ``text``: the command synopsis (lines starting with ``whgen``) is checked against the
  commands' options; other text blocks (the design diagram) are prose.
"""

from __future__ import annotations

import os
import re
import shlex
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from warehouse_gen.cli import main

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
#: The pages under docs/: their blocks run too, each page in its own directory (self-contained).
DOC_PAGES = sorted((ROOT / "docs").glob("*.md"))

#: Overrides appended to ``--preset NAME`` commands: the same presets, a few tiny scenes and
#: radio label sets of fewer rays.
#: Radio settings of the label commands here: few forward rays, few gather rays per cell.
RAYS = ["sbr_rays=2000", "gather_rays=8"]
FEW_RAYS = [f"labels.tx-corner.{r}" for r in RAYS]
SHRINK = {
    "quickstart": ["sequences.scenes=2", "sequences.frames=2", "render.resolution=32",
                   "storage.samples_per_shard=4", *FEW_RAYS],
    "mapvit-stage1": ["sequences.scenes=2", "sequences.frames=6", "render.resolution=32",
                      "storage.samples_per_shard=6"],
    "mapvit-stage2": ["sequences.scenes=12", "render.resolution=32", "storage.samples_per_shard=6",
                      *FEW_RAYS, *(f"labels.tx-center.{r}" for r in RAYS)],
}  # fmt: skip

#: Commands of the README that this test does not run, and why.
NOT_RUN = {
    "python -m pip install -e .": "installs whgen (this suite runs from that install)",
    'python -m pip install -e ".[dev]"': "installs whgen (this suite runs from that install)",
    "python -m pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu":
        "installs torch from the network (test_messages checks the README names the index)",
    "python -m pip install torch==2.13.0": "the test command; .ci/run runs it verbatim",
    'python -m pip install -e ".[test,train]"': "the test command; .ci/run runs it verbatim",
    "python -m pytest -q": "this suite itself",
    "ruff check .": "development tool, run before every commit",
    "ruff format --check .": "development tool, run before every commit",
    "dask scheduler": "a Dask cluster; test_dask_cluster_gives_the_same_dataset starts one",
    "dask worker tcp://HOST:8786 --nworkers 4 --nthreads 1": "a Dask cluster (see above)",
    "whgen scenes --preset mapvit-stage1 --out /shared/s1 --scheduler tcp://HOST:8786":
        "needs the cluster above",
    "whgen label /shared/s1 --scheduler tcp://HOST:8786": "needs the cluster above",
    "DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so python bench/bench_sionna.py "
    "--index 0 1 2 --config 3:0 --config 5:0.3 --table rows.md": "needs Sionna RT, not a dependency",
    "python bench/bench_sionna.py --dataset out/scan --tx 4,8,3 --config 3:0 --config 5:0.3":
        "needs Sionna RT, not a dependency",
    "DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so python bench/bench_sionna_paths.py "
    "--index 0 --points 192 --config 5:0.3 --sionna-rays 4000000 --sionna-batch 16 "
    "--max-paths 16000000 --json d5.json": "needs Sionna RT, not a dependency",
    "python bench/bench_sionna_paths.py --index 0 --points 192 --config 3:0 --sionna-rays 10000000 "
    "--json d3.json": "needs Sionna RT, not a dependency",
}  # fmt: skip


def blocks(page: Path = README) -> list[tuple[str, str, int]]:
    """``(language, body, line)`` of every fenced block, in order (indented ones included)."""
    out = []
    lines = page.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        m = re.match(r"^( *)```(\w*)$", lines[i])
        if m:
            indent, lang, start = len(m[1]), m[2], i + 1
            j = start
            while not re.match(r"^ *```$", lines[j]):
                j += 1
            body = "\n".join(line[indent:] for line in lines[start:j])
            out.append((lang, body, start))
            i = j
        i += 1
    return out


def commands(body: str) -> list[str]:
    """Shell commands of a bash block: continuations joined, ``&&`` split, comments dropped."""
    text = re.sub(r"\\\n\s*", " ", body)
    out = []
    for line in text.splitlines():
        line = line.split(" #")[0].strip()
        if line and not line.startswith("#"):
            out.extend(" ".join(part.split()) for part in line.split("&&"))
    return out


def shrink(argv: list[str]) -> list[str]:
    argv = list(argv)
    if "--epochs" in argv:
        argv[argv.index("--epochs") + 1] = "1"
    if argv[:2] == ["whgen", "label"] and ("--tx" in argv or any("=" in a for a in argv)):
        keys = {r.split("=")[0] for r in RAYS}  # one radio set: its rays as here
        argv = [a for a in argv if a.split("=")[0] not in keys] + RAYS
    if argv[:2] == ["whgen", "scenes"]:
        preset = argv[argv.index("--preset") + 1]
        assert preset in SHRINK, f"add preset {preset!r} to SHRINK"
        argv += SHRINK[preset]
    return argv


def run_command(command: str) -> None:
    argv = shrink(shlex.split(command))
    if argv[0] == "whgen":
        result = CliRunner().invoke(main, argv[1:])
        assert result.exit_code == 0, f"{command}\n{result.output}"
        assert result.exception is None or isinstance(result.exception, SystemExit)
    elif argv[:3] == ["python", "-m", "warehouse_gen.exchange.examplescan"]:
        from warehouse_gen.exchange.examplescan import main as examplescan

        assert examplescan(argv[3:]) == 0, command
    else:
        raise AssertionError(f"README command {command!r}: neither run here nor in NOT_RUN")


def check_synopsis(body: str) -> None:
    for line in body.splitlines():
        words = line.split()
        assert words[0] == "whgen" and words[1] in main.commands, line
        known = {o for p in main.commands[words[1]].params for o in getattr(p, "opts", ())}
        for option in re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", line):
            assert option in known, f"{line}: whgen {words[1]} has no {option}"


def check_console(body: str) -> None:
    lines = body.splitlines()
    i = 0
    while i < len(lines):
        assert lines[i].startswith("$ "), lines[i]
        argv = shlex.split(lines[i][2:])
        expected = []
        i += 1
        while i < len(lines) and not lines[i].startswith("$ "):
            expected.append(lines[i])
            i += 1
        result = CliRunner().invoke(main, argv[1:])
        assert result.output.strip().splitlines() == expected, result.output


def run_blocks(page: Path, tmp_path) -> tuple[set, int]:
    """Run every block of ``page`` in order; returns the NOT_RUN commands it has and how many
    blocks ran."""
    used, ran = set(), 0
    for lang, body, line in blocks(page):
        where = f"{page.name} line {line}"
        if lang == "bash":
            for command in commands(body):
                if command in NOT_RUN:
                    used.add(command)
                    continue
                run_command(command)
                ran += 1
        elif lang == "python":
            code = compile(body, where, "exec")
            exec(code, {"__name__": "__readme__"})  # noqa: S102 (the README's own snippet)
            ran += 1
        elif lang == "yaml":
            from warehouse_gen.exchange.meshimport import read_material_map

            path = tmp_path / "readme-materials.yaml"
            path.write_text(body)
            assert read_material_map(path), where
            assert yaml.safe_load(body)
        elif lang == "console":
            check_console(body)
            ran += 1
        elif lang == "text":
            if body.startswith("whgen "):
                check_synopsis(body)
        else:
            raise AssertionError(f"{where}: a ```{lang} block; give it a language this test runs")
    return used, ran


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_every_readme_block_runs(tmp_path, monkeypatch):
    pytest.importorskip("torch")  # the training block
    pytest.importorskip("matplotlib")  # the preview block
    monkeypatch.chdir(tmp_path)
    used, ran = run_blocks(README, tmp_path)
    for page in DOC_PAGES:
        (tmp_path / page.stem).mkdir()
        monkeypatch.chdir(tmp_path / page.stem)
        more, n = run_blocks(page, tmp_path / page.stem)
        used |= more
        ran += n
    monkeypatch.chdir(tmp_path)
    assert set(NOT_RUN) == used, f"NOT_RUN entries no longer in the pages: {set(NOT_RUN) - used}"
    assert ran >= 15  # the blocks did run (a parsing slip would skip them)
    assert os.path.isfile("training/vit-radio.pt") and os.path.isfile("import-export/site.png")


def anchors(page: Path) -> set[str]:
    """GitHub's anchors of a page's headings (lower case, punctuation dropped, spaces -> -)."""
    heads = re.findall(r"^#+ (.+)$", page.read_text(encoding="utf-8"), flags=re.M)
    return {re.sub(r"[^\w\- ]", "", h.lower()).replace(" ", "-") for h in heads}


@pytest.mark.parametrize("page", [README, *DOC_PAGES], ids=lambda p: p.name)
def test_every_relative_link_resolves(page):
    """``[text](target)`` and ``![alt](target)``: a relative target is a file of the
    repository (from the page's folder), and a ``#fragment`` a heading of that file."""
    text = page.read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    relative = [t for t in links if not re.match(r"^[a-z]+:", t)]
    assert page != README or len(relative) >= 10, relative  # the README links to docs/
    for target in relative:
        path, _, fragment = target.partition("#")
        resolved = (page.parent / path).resolve() if path else page
        assert resolved.is_file(), f"{page.name}: {target} does not exist"
        if fragment and resolved.suffix == ".md":
            assert fragment in anchors(resolved), f"{page.name}: no heading #{fragment}"
