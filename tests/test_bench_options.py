"""The Sionna cross-check scripts refuse bad options before any work (exit 2, one line)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"


@pytest.mark.parametrize(
    "script, args, message",
    [
        ("bench_sionna.py", ["--max-depth", "5"], "--max-depth and --scattering-coefficient go together"),
        ("bench_sionna.py", ["--max-depth", "0", "--scattering-coefficient", "0.3"], "depth >= 1 and S in [0, 1]"),
        ("bench_sionna.py", ["--max-depth", "5", "--scattering-coefficient", "1.5"], "depth >= 1 and S in [0, 1]"),
        ("bench_sionna.py", ["--config", "5"], "must be MAX_DEPTH:S"),
        ("bench_sionna.py", ["--timing-repeat", "0"], "--timing-repeat must be at least 1"),
        ("bench_sionna_paths.py", ["--sionna-batch", "-1"], "--sionna-batch must be 0"),
    ],
)  # fmt: skip
def test_bad_options_are_refused_before_any_work(script, args, message):
    r = subprocess.run([sys.executable, str(BENCH / script), *args], capture_output=True, text=True,
                       timeout=60)  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert message in r.stderr.strip().splitlines()[-1], r.stderr
