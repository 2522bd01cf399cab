"""bench/bench_paper_scale.py at a tiny scale, as the CI runs it: every stage runs, is timed
and measured, and the full-scale extrapolation follows from the per-item times."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_paper_scale_bench_runs_every_stage_at_a_tiny_scale(tmp_path):
    out = tmp_path / "figures.json"
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    )
    run = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "bench_paper_scale.py"), "--scale", "0.002",
         "--workers", "1", "--sets", "light", "heat", "--out", str(tmp_path / "data"),
         "--json", str(out)],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    figures = json.loads(out.read_text())
    stages = {s["stage"]: s for s in figures["stages"]}
    assert list(stages) == ["scenes stage 1", "scenes stage 2", "labels light", "labels heat"]
    assert stages["scenes stage 1"]["items"] == 20 and stages["scenes stage 2"]["items"] == 2
    for s in stages.values():
        assert s["wall_s"] > 0 and s["cpu_s"] > 0 and s["peak_rss_mib"] > 20, s
        assert s["output_mib"] > 0
        full = 10_000 if s["unit"] == "frames" else 1_000
        assert s["full_scale_s"] == pytest.approx(s["wall_s"] / s["items"] * full)
    data = tmp_path / "data" / "mapvit-stage2"
    assert sorted(p.name for p in (data / "labels").iterdir()) == ["heat", "light"]
    assert "full scale on 1 workers, extrapolated:" in run.stdout
    assert "largest stage:" in run.stdout
