"""What a process loads: building a scene shard never imports the radio solver (numba kernels,
scipy.special: about 2 s of start-up per worker process), and importing the CLI or the
configuration loads no compiler and no sparse solver; each loads on first use. Checked in fresh interpreters."""

from __future__ import annotations

import subprocess
import sys


def assert_runs(code: str) -> None:
    """Run ``code`` in a fresh interpreter; its assertions must hold."""
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_a_scene_worker_does_not_import_the_radio_solver(tmp_path):
    assert_runs(
        "import sys\n"
        "from tests.conftest import tiny_config\n"
        "from warehouse_gen.pipeline import ShardTask, build_scene_shard, dataset_attrs\n"
        "c = tiny_config()\n"
        f"build_scene_shard(c, ShardTask('train', 0, 1, 0, 2), {str(tmp_path)!r}, dataset_attrs(c, None))\n"
        "assert 'labels.radio.solver' not in sys.modules, 'scene worker imported the solver'\n"
        "import labels, labels.radio\n"
        "assert labels.radio.label_radio.__module__ == 'labels.radio.solver'\n"
        "assert labels.check_radio_inputs is labels.radio.check_inputs\n"
        "assert 'labels.radio.solver' in sys.modules\n"
    )


def test_importing_the_cli_and_configuration_loads_no_compiler():
    """Every command imports the CLI and the configuration: numba (about 0.2-0.5 s), the
    radio solver and scipy.sparse (the heat solver's, about 0.35 s) load where a depth map or a
    label is computed, not on import."""
    assert_runs(
        "import sys\n"
        "import warehouse_gen.cli.main, warehouse_gen.config, warehouse_gen.geometry, raytrace\n"
        "lazy = ('numba', 'labels.radio.solver', 'scipy.sparse')\n"
        "loaded = sorted(m for m in lazy if m in sys.modules)\n"
        "assert not loaded, loaded\n"
    )
