"""The suite's own machinery: a shared fixture is built once per run, also under pytest-xdist."""

from __future__ import annotations

import os
import time

import pytest

from .conftest import built_once_per_run, fcntl

needs_fcntl = pytest.mark.skipif(fcntl is None, reason="no fcntl: each worker builds its own")


class WorkerTemp:
    """What ``built_once_per_run`` uses of ``tmp_path_factory`` in one xdist worker: its
    basetemp is ``<run folder>/popen-<worker>``."""

    def __init__(self, run_folder, worker):
        self.base = run_folder / f"popen-{worker}"
        self.base.mkdir(parents=True, exist_ok=True)

    def getbasetemp(self):
        return self.base


@pytest.fixture
def under_xdist(monkeypatch):
    monkeypatch.setenv("PYTEST_XDIST_WORKER", "gw0")
    monkeypatch.setenv("PYTEST_XDIST_TESTRUNUID", "run1")


@needs_fcntl
def test_a_shared_fixture_is_built_once_for_all_workers_and_again_after_a_failed_build(
    tmp_path, under_xdist, monkeypatch
):
    builds = []

    def build(folder):
        builds.append(folder)
        (folder / "data").write_text("built")

    first = built_once_per_run(WorkerTemp(tmp_path, "gw0"), "shared", build)
    second = built_once_per_run(WorkerTemp(tmp_path, "gw1"), "shared", build)
    assert first == second and first.parent == tmp_path and len(builds) == 1
    assert (second / "data").read_text() == "built"
    monkeypatch.setenv("PYTEST_XDIST_TESTRUNUID", "run2")  # another run, same folder: rebuilt
    assert built_once_per_run(WorkerTemp(tmp_path, "gw0"), "shared", build) != first
    assert len(builds) == 2

    def failing(folder):
        (folder / "half").write_text("half a build")
        raise RuntimeError("build failed")

    with pytest.raises(RuntimeError):
        built_once_per_run(WorkerTemp(tmp_path, "gw0"), "other", failing)
    again = built_once_per_run(WorkerTemp(tmp_path, "gw1"), "other", build)
    assert not (again / "half").exists() and (again / "data").read_text() == "built"


@needs_fcntl
def test_two_processes_asking_at_once_build_once(tmp_path, under_xdist):
    """Forked children (no imports, so cheap): the second waits on the lock for the first's
    slow build instead of building too."""
    log = tmp_path / "builds.log"

    def build(folder):
        with open(log, "a") as f:
            f.write(f"{os.getpid()}\n")
        time.sleep(0.3)
        (folder / "data").write_text("built")

    children = []
    for worker in ("gw0", "gw1"):
        pid = os.fork()
        if pid == 0:  # the child: build or wait, then report through the exit status
            try:
                folder = built_once_per_run(WorkerTemp(tmp_path, worker), "shared", build)
                os._exit(0 if (folder / "data").read_text() == "built" else 1)
            except BaseException:
                os._exit(2)
        children.append(pid)
    statuses = [os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]) for pid in children]
    assert statuses == [0, 0] and len(log.read_text().split()) == 1


def test_without_xdist_each_call_builds_in_a_fresh_folder(tmp_path_factory, monkeypatch):
    monkeypatch.delenv("PYTEST_XDIST_TESTRUNUID", raising=False)
    folders = [built_once_per_run(tmp_path_factory, "plain", lambda f: None) for _ in range(2)]
    assert folders[0] != folders[1] and all(f.is_dir() for f in folders)
