"""Shared fixtures: tiny configs and presets files that run in well under a second."""

from __future__ import annotations

import textwrap

import pytest

from warehouse_gen.config import DatasetConfig
from warehouse_gen.configbase import from_dict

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
