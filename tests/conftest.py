"""Shared fixtures: tiny configs and presets files that run in well under a second."""

from __future__ import annotations

import textwrap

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


def tiny_labelled_dataset(out, sbr_rays: int, **overrides):
    """A tiny dataset at ``out`` (:func:`tiny_config` with ``overrides``) with one radio label
    set ``radio`` of ``sbr_rays`` forward rays (few: a test needs labels, not converged ones)."""
    from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
    from warehouse_gen.store import read_manifest

    generate_dataset(tiny_config(**overrides), out)
    sets = resolve_label_sets(read_manifest(out), name="radio", overrides=[f"sbr_rays={sbr_rays}"])
    label_dataset(out, sets)
    return out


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
