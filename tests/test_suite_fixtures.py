"""The suite's own machinery: a shared fixture is built once per run, also under pytest-xdist."""

from __future__ import annotations

import pytest

from .conftest import built_once_per_run, fcntl


class WorkerTemp:
    """What ``built_once_per_run`` uses of ``tmp_path_factory`` in one xdist worker: its
    basetemp is ``<run folder>/popen-<worker>``."""

    def __init__(self, run_folder, worker):
        self.base = run_folder / f"popen-{worker}"
        self.base.mkdir(parents=True, exist_ok=True)

    def getbasetemp(self):
        return self.base


@pytest.mark.skipif(fcntl is None, reason="no fcntl: each worker builds its own copy")
def test_a_shared_fixture_is_built_once_for_all_workers_and_again_after_a_failed_build(
    tmp_path, monkeypatch
):
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw0")
    builds = []

    def build(folder):
        builds.append(folder)
        (folder / "data").write_text("built")

    first = built_once_per_run(WorkerTemp(tmp_path, "gw0"), "shared", build)
    second = built_once_per_run(WorkerTemp(tmp_path, "gw1"), "shared", build)
    assert first == second == tmp_path / "shared" and len(builds) == 1
    assert (second / "data").read_text() == "built"

    def failing(folder):
        (folder / "half").write_text("half a build")
        raise RuntimeError("build failed")

    with pytest.raises(RuntimeError):
        built_once_per_run(WorkerTemp(tmp_path, "gw0"), "other", failing)
    again = built_once_per_run(WorkerTemp(tmp_path, "gw1"), "other", build)
    assert not (again / "half").exists() and (again / "data").read_text() == "built"


def test_without_xdist_each_call_builds_in_a_fresh_folder(tmp_path_factory, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_WORKER", raising=False)
    folders = [built_once_per_run(tmp_path_factory, "plain", lambda f: None) for _ in range(2)]
    assert folders[0] != folders[1] and all(f.is_dir() for f in folders)
