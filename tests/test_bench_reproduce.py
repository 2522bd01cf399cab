"""bench/reproduce.py end to end at a tiny scale (both preset families): every table of
docs/reproduction.md gets its rows, priors included, and results.json records the options."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")

ROOT = Path(__file__).resolve().parents[1]
MODELS = ["vit", "cnn", "mlp"]


@pytest.mark.slow
@pytest.mark.parametrize("family", ["", "-diverse"])
def test_reproduce_fills_every_table_at_a_tiny_scale(tmp_path, family):
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    out = tmp_path / "out"
    run = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "reproduce.py"), "--out", str(out), "--scale", "0.01",
         "--resolution", "32", "--workers", "1", f"--family={family}", "--radio", "sbr_rays=2000",
         "--radio", "gather_rays=8", "--fresh-head"],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-3000:]
    r = json.loads((out / "results.json").read_text())
    assert r["scale"]["fresh_head"] is True and r["scale"]["family"] == family
    assert set(r["stage1"]) == {*MODELS, "position"}
    assert set(r["stage2"]) == {*MODELS, "position", "free_space"}
    for name in r["stage2"]:
        assert {"global", "area1", "area5"} <= set(r["stage2"][name]), name
    assert (set(r["ood"]) == {*MODELS, "position", "free_space"}) == (family == "")
    tasks = {key.split("/")[0] for key in r["fewshot"]}
    assert tasks == {"radio", "light", "heat"}
    for task in tasks:
        assert {f"{task}/pretrained", f"{task}/scratch", f"{task}/position"} <= set(r["fewshot"])
    assert len(r["unexplained_fraction"]) == 3
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == sorted(
        f"{m}-stage{s}.pt" for m in MODELS for s in (1, 2)
    )
    assert "stage 2 RQMap PSNR" in run.stdout and "total" in run.stdout
