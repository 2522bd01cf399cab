"""The shard writer: scene shards and label shards, one HDF5 layout and one atomic protocol.

Every shard is a complete HDF5 file written under a temporary name and renamed
(:func:`warehouse_gen.store.files.replaced_atomically`). Maps ``(N, ny, nx)`` are chunked one
map per chunk and compressed as the dataset's :class:`~warehouse_gen.config.StorageConfig`
says; per-sample columns ``(N,)`` are stored whole; geometry rows are chunked by
:data:`~warehouse_gen.store.schema.GEOMETRY_CHUNK`. Every dataset carries fletcher32
checksums. Only HDF5 built-in filters are used, so any HDF5 reader can open the files; no
pickled objects anywhere.
"""

from __future__ import annotations

import contextlib
import json

import numpy as np

from warehouse_gen.scene import KINDS, MATERIALS, Scene, SurfaceMesh

from .files import replaced_atomically
from .schema import DRAWS_GROUP, GEOMETRY_CHUNK, GEOMETRY_FIELDS, SAMPLE_FIELDS, SURFACE_FIELDS


def compression_filters(storage) -> dict:
    """h5py keyword arguments of ``storage`` (a StorageConfig): compression and shuffle."""
    if storage.compression == "gzip":
        return {
            "compression": "gzip",
            "compression_opts": storage.compression_level,
            "shuffle": True,
        }
    if storage.compression == "lzf":
        return {"compression": "lzf", "shuffle": True}
    return {}


@contextlib.contextmanager
def new_shard(path):
    """An open, empty HDF5 file that replaces ``path`` atomically when the block ends."""
    import h5py  # noqa: TID251 (the store writes HDF5)

    with replaced_atomically(path) as tmp:
        with h5py.File(tmp, "w", libver=("earliest", "v110")) as f:
            yield f


def _maps(f, name, data, filters) -> None:
    """(N, ny, nx) maps, one per chunk."""
    _, h, w = data.shape
    f.create_dataset(name, data=data, chunks=(1, h, w), fletcher32=True, **filters)


def _rows(group, name, data, filters) -> None:
    """A checksummed dataset chunked along its first axis (an empty one stays resizable, as
    HDF5 cannot chunk a zero-length extent otherwise)."""
    rows = max(1, min(GEOMETRY_CHUNK, len(data)))
    extra = {"maxshape": (None,) + data.shape[1:]} if len(data) == 0 else {}
    group.create_dataset(name, data=data, chunks=(rows,) + data.shape[1:], fletcher32=True,
                         **filters, **extra)  # fmt: skip


def _attrs(f, attrs: dict) -> None:
    """File attributes; dict and list values become JSON strings (sorted keys)."""
    for key, value in attrs.items():
        f.attrs[key] = (
            json.dumps(value, sort_keys=True) if isinstance(value, (dict, list)) else value
        )


def write_scene_shard(path, depth, meta: dict, scenes: list[Scene], attrs: dict, storage,
                      draws: dict | None = None) -> None:  # fmt: skip
    """Write a complete scene shard to ``path`` atomically.

    Parameters
    ----------
    depth : (N, H, W) float16 or float32
    meta : dict of (N,) arrays, the keys of :data:`SAMPLE_FIELDS` except the box addressing
    scenes : list of N :class:`Scene`
    attrs : dict of JSON-able values stored as file attributes (dicts become JSON strings)
    storage : StorageConfig
    draws : dict of (N, ...) float64 arrays, optional
        The per-scene draws (:func:`~warehouse_gen.store.schema.draw_fields`), written to
        ``draws/<name>``; None or empty: no ``draws`` group (datasets without draws).
    """
    counts = np.array([len(s) for s in scenes], dtype=np.int64)
    geometry = {
        "box_offset": np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64),
        "box_count": counts,
    }
    filters = compression_filters(storage)
    with new_shard(path) as f:
        _maps(f, "depth", depth, filters)
        for name, dtype in SAMPLE_FIELDS.items():
            data = geometry[name] if name in geometry else np.asarray(meta[name], dtype=dtype)
            f.create_dataset(name, data=data.astype(dtype), fletcher32=True)
        g = f.create_group("geometry")
        for name, (dtype, tail) in GEOMETRY_FIELDS.items():
            parts = [getattr(s, name) for s in scenes]
            data = np.concatenate(parts) if parts else np.zeros((0, *tail), dtype)
            _rows(g, name, data, filters)
        if draws:
            gd = f.create_group(DRAWS_GROUP)
            for name, data in draws.items():
                gd.create_dataset(name, data=np.asarray(data, np.float64), fletcher32=True)
        surface = _shared_surface(scenes)
        if surface is not None:
            gs = g.create_group("surface")
            for name in SURFACE_FIELDS:
                _rows(gs, name, getattr(surface, name), filters)
        _attrs(f, attrs)
        f.attrs["kinds_json"] = json.dumps(KINDS, sort_keys=True)
        f.attrs["materials_json"] = json.dumps(MATERIALS, sort_keys=True)


def _shared_surface(scenes) -> SurfaceMesh | None:
    surfaces = {id(s.surface): s.surface for s in scenes}
    if len(surfaces) > 1:
        raise ValueError("all scenes of a shard must share one surface mesh (or none)")
    return next(iter(surfaces.values()), None)


def write_label_shard(path, fields: dict, maps: dict, sample_index, attrs: dict, storage) -> None:
    """Write a complete label shard to ``path`` atomically.

    Parameters
    ----------
    fields : the shard's maps, name -> (dtype, unit) (:func:`label_fields`)
    maps : dict of (N, ny, nx) arrays, one per name of ``fields``
    sample_index : (N,) int, the scene shard's
    attrs : dict of JSON-able values stored as file attributes
    storage : StorageConfig of the dataset
    """
    filters = compression_filters(storage)
    with new_shard(path) as f:
        for name, (dtype, _) in fields.items():
            _maps(f, name, np.asarray(maps[name], dtype=dtype), filters)
        f.create_dataset("sample_index", data=np.asarray(sample_index, np.int64), fletcher32=True)
        _attrs(f, attrs)
