"""Shared fixtures: tiny configs and presets files that run in well under a second."""

from __future__ import annotations

import os
import shutil
import textwrap
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows: each xdist worker builds its own copy of a shared fixture
    fcntl = None

# One OpenMP thread for torch (read when torch is imported, later than this) and for the
# commands the tests start: the training tests' models are tiny, and with a second process
# busy on a 2-core machine (another test worker, a benchmark) torch's spinning intra-op
# threads made one 4-epoch tiny run take 49 s instead of 4.
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
import pytest

from warehouse_gen.config import DatasetConfig, from_dict

#: A small warehouse: 20 x 20 x 6 m, 2 rows of 2 x 2 bays, 2 levels, 32 px maps.
TINY = {
    "seed": 7,
    "room": {"size_x_m": 20.0, "size_y_m": 20.0, "height_m": 6.0},
    "racks": {"rows": 2, "bays": 2, "levels": 2, "margin_m": 2.5},
    "obstacles": {
        "people": {"count": 2},
        "agvs": {"count": 1},
        "forklifts": {"count": 1},
    },
    "sequences": {"scenes": 3, "frames": 4, "test_fraction": 0.34},
    "augment": {"variants": 1},
    "render": {"resolution": 32, "dtype": "float32"},
    "storage": {"samples_per_shard": 5},
}


def tiny_config(**overrides) -> DatasetConfig:
    body = {**TINY, **overrides}
    return from_dict(DatasetConfig, body, "tiny")


#: Gather rays per receiver cell of the fixtures' radio labels (the default is 128): the tests
#: that use them need labels of every field, not converged ones, and 16 rays halve their cost.
#: :func:`tiny_labelled_dataset` also switches diffraction off (another third of the cost; the
#: radio tests check it on their own scenes).
FIXTURE_GATHER_RAYS = 16


def tiny_labelled_dataset(out, sbr_rays: int, **overrides):
    """A tiny dataset at ``out`` (:func:`tiny_config` with ``overrides``) with one radio label
    set ``radio`` of ``sbr_rays`` forward rays, :data:`FIXTURE_GATHER_RAYS` gather rays and no
    diffraction (a test needs labels of every field, not converged ones)."""
    from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
    from warehouse_gen.store import read_manifest

    generate_dataset(tiny_config(**overrides), out)
    radio = [f"sbr_rays={sbr_rays}", f"gather_rays={FIXTURE_GATHER_RAYS}", "diffraction=false"]
    label_dataset(out, resolve_label_sets(read_manifest(out), name="radio", overrides=radio))
    return out


#: The shared labelled dataset's frames per sequence (3 sequences, 2 train + 1 test).
SHARED_FRAMES = 6


def built_once_per_run(tmp_path_factory, name: str, build) -> Path:
    """``build(folder)`` once per test run, and its ``folder``.

    Under pytest-xdist every worker process has its own session, so a session fixture would be
    built once per worker: the first worker to ask builds it in the run's temporary folder,
    which all workers share, while the others wait on a file lock, and then every worker reads
    the same files (the xdist documentation's recipe). The names carry xdist's id of the run,
    so a folder left by another run (remote workers, whose temporary folders have another
    parent) is never taken for this one's. Without xdist (or without ``fcntl``) this is a plain
    build in a fresh temporary folder."""
    run_id = os.environ.get("PYTEST_XDIST_TESTRUNUID")
    if run_id is None or fcntl is None:
        folder = tmp_path_factory.mktemp(name)
        build(folder)
        return folder
    root = tmp_path_factory.getbasetemp().parent  # this run's folder, above each worker's
    tag = f"{name}-{run_id}"
    folder, done = root / tag, root / f"{tag}.done"
    with open(root / f"{tag}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if not done.exists():
            shutil.rmtree(folder, ignore_errors=True)  # a build that failed in another worker
            folder.mkdir()
            build(folder)
            done.touch()
    return folder


@pytest.fixture(scope="session")
def shared_labelled(tmp_path_factory):
    """One tiny labelled dataset for every module that only reads it (loader, batches,
    training, exit codes), built once per run (:func:`built_once_per_run`): 3 sequences of
    :data:`SHARED_FRAMES` frames, 32 px float16 depth, shards of 4 samples (so sequences cross
    shard boundaries). Tests that damage it work on a copy."""

    def build(folder):
        tiny_labelled_dataset(
            folder / "ds", 2000,
            sequences={"scenes": 3, "frames": SHARED_FRAMES, "test_fraction": 0.34},
            render={"resolution": 32, "dtype": "float16"}, storage={"samples_per_shard": 4})  # fmt: skip

    return built_once_per_run(tmp_path_factory, "shared", build) / "ds"


@pytest.fixture
def tiny():
    return tiny_config()


@pytest.fixture
def presets_file(tmp_path):
    """A presets file with one tiny preset named ``tiny`` (24 samples, 6 shards)."""
    path = tmp_path / "presets.yaml"
    path.write_text(
        textwrap.dedent(
            """
            presets:
              tiny:
                description: "tiny test preset"
                seed: 7
                room: {size_x_m: 20.0, size_y_m: 20.0, height_m: 6.0}
                racks: {rows: 2, bays: 2, levels: 2, margin_m: 2.5}
                obstacles: {people: {count: 2}, agvs: {count: 1}, forklifts: {count: 1}}
                sequences: {scenes: 3, frames: 4, test_fraction: 0.34}
                augment: {variants: 1}
                render: {resolution: 32, dtype: float16}
                storage: {samples_per_shard: 5}
            """
        )
    )
    return path


def shard_arrays(directory) -> dict:
    """Every dataset of every shard below ``directory`` (labels included), by
    ``(relative file, dataset name)``."""
    import h5py

    out = {}
    for path in sorted(directory.rglob("*.h5")):
        with h5py.File(path, "r") as f:
            names = []

            def collect(name, obj, names=names):
                if isinstance(obj, h5py.Dataset):
                    names.append(name)

            f.visititems(collect)
            out.update({(str(path.relative_to(directory)), n): f[n][...] for n in names})
    return out


def assert_handled(result, exit_code: int) -> None:
    """A CliRunner ``result`` that ended with ``exit_code`` through click (``SystemExit``), not
    through an exception the command let escape. CliRunner never writes a traceback into
    ``result.output``, so looking for one there cannot fail; an escaped exception shows up as
    ``result.exception`` (and exit code 1), which this names with its traceback."""
    import traceback

    escaped = result.exception is not None and not isinstance(result.exception, SystemExit)
    trace = "".join(traceback.format_exception(*result.exc_info)) if escaped else ""
    assert not escaped, f"uncaught {result.exception!r}\n{trace}\n{result.output}"
    assert result.exit_code == exit_code, (result.exit_code, result.output)


def files_of(root) -> dict:
    """Every file and folder below ``root``: relative path -> (size, mtime) (folders: None)."""
    return {
        str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) if p.is_file() else None
        for p in sorted(root.rglob("*"))
    }


#: Material names of :func:`light_heat_room`'s ids.
LIGHT_HEAT_NAMES = {0: "concrete", 2: "cardboard"}


def light_heat_room(boxes=(), mats=()):
    """The light and heat tests' room: 20 x 20 x 8 m on a concrete floor slab, its six planes,
    and ``boxes`` ((lo, hi) metres) of material ids ``mats`` (2: cardboard)."""
    from labels import LabelScene, room_planes
    from warehouse_gen.geometry import boxes_to_mesh

    shell = [[[-1, -1, -1], [21, 21, 0]]]
    mesh = boxes_to_mesh(np.array(shell + list(boxes), float), [0] + list(mats))
    bounds = ((0.0, 0.0, 0.0), (20.0, 20.0, 8.0))
    return LabelScene(mesh, LIGHT_HEAT_NAMES, bounds, room_planes(bounds))
