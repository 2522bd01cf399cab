"""Reading shards back: scenes, single maps, attributes, each checked against the schema.

Everything here raises :class:`~warehouse_gen.errors.ShardError` naming the file for
anything that is not what whgen writes (missing datasets, wrong shapes or dtypes, box
addresses out of range, oversized attributes), so that every reader fails the same way.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from warehouse_gen.errors import ShardError
from warehouse_gen.scene import Scene, SurfaceMesh

from .files import file_matches
from .schema import DRAWS_GROUP, GEOMETRY_FIELDS, MAX_ATTR_BYTES, SURFACE_FIELDS


def _h5py():
    import h5py  # noqa: TID251 (the store reads HDF5)

    return h5py


def check_shard(path, record: dict) -> Path:
    """Refuse (:class:`ShardError`) a shard that is missing or does not match its manifest
    record's size and sha256, before anything reads it; returns ``path`` as a :class:`Path`.
    HDF5's chunk checksums catch most damage on read, but not all (a flipped byte outside the
    chunks, a truncated file that still opens), and readers must fail the same way."""
    path = Path(path)
    if not path.is_file():
        raise ShardError(f"{path}: shard is missing")
    if not file_matches(path, record.get("bytes"), record.get("sha256")):
        raise ShardError(
            f"{path}: does not match its manifest checksum (corrupted or truncated); "
            "`whgen verify` lists the damage"
        )
    return path


def read_attr(f, key: str, where) -> str:
    """A string attribute, refusing missing or oversized ones with a clear message."""
    if key not in f.attrs:
        raise ShardError(f"{where}: attribute {key!r} is missing")
    value = f.attrs[key]
    if isinstance(value, bytes):
        value = value.decode("utf-8", errors="replace")
    if not isinstance(value, str) or len(value) > MAX_ATTR_BYTES:
        raise ShardError(
            f"{where}: attribute {key!r} is not a string of at most {MAX_ATTR_BYTES} bytes"
        )
    return value


def read_surface(f, where) -> SurfaceMesh | None:
    """The ``geometry/surface`` mesh of an open shard, validated; None if it has none."""
    g = f.get("geometry/surface")
    if g is None:
        return None
    arrays = {}
    for name, (dtype, tail) in SURFACE_FIELDS.items():
        ds = g.get(name)
        if ds is None or ds.dtype != dtype or ds.shape[1:] != tail:
            raise ShardError(f"{where}: geometry/surface/{name} is missing or malformed")
        arrays[name] = ds[...]
    try:
        return SurfaceMesh(**arrays)
    except ValueError as err:
        raise ShardError(f"{where}: invalid geometry/surface ({err})") from err


def geometry_problems(f, where) -> list[str]:
    """What is wrong with the ``geometry/`` of an open scene shard and its box addressing
    (``box_offset``, ``box_count``), one message per problem, each naming ``where``."""
    g = f.get("geometry")
    if g is None:
        return [f"{where}: group 'geometry' is missing"]
    if any(g.get(name) is None for name in GEOMETRY_FIELDS):
        return [f"{where}: geometry needs {', '.join(GEOMETRY_FIELDS)}"]
    m = g["boxes"].shape[0]
    problems = []
    for name, (dtype, tail) in GEOMETRY_FIELDS.items():
        ds = g[name]
        if ds.shape != (m, *tail) or ds.dtype != dtype:
            shape = f"(M, {', '.join(map(str, tail))})" if tail else f"({m},)"
            problems.append(
                f"{where}: geometry/{name} is {ds.dtype} {ds.shape}, "
                f"expected {np.dtype(dtype).name} {shape}"
            )
    if "surface" in g:
        try:
            read_surface(f, where)
        except ShardError as err:
            problems.append(str(err))
    off, cnt = f.get("box_offset"), f.get("box_count")
    if off is None or cnt is None or off.ndim != 1 or off.shape != cnt.shape:
        problems.append(f"{where}: box_offset and box_count must be two (N,) datasets")
    elif not problems:
        off, cnt = off[...], cnt[...]
        if (off < 0).any() or (cnt < 0).any() or (off + cnt > m).any():
            problems.append(
                f"{where}: box_offset/box_count address boxes outside geometry/boxes ({m})"
            )
    return problems


def read_scenes(path, samples=None) -> list[Scene]:
    """Rebuild the stored scenes of a shard (all, or the listed local sample positions).

    Raises :class:`ShardError` naming the file for anything that is not a valid scene shard
    (missing geometry, wrong shapes or dtypes, box addresses out of range).
    """
    try:
        with _h5py().File(path, "r") as f:
            room = json.loads(read_attr(f, "room_size_m", path))
            problems = geometry_problems(f, path)
            if problems:
                raise ShardError(f"{path}: cannot read scene geometry ({'; '.join(problems)})")
            off, cnt = f["box_offset"][...], f["box_count"][...]
            arrays = [f["geometry"][name][...] for name in GEOMETRY_FIELDS]
            surface = read_surface(f, path)
    except (OSError, KeyError, ValueError, RuntimeError) as err:
        raise ShardError(f"{path}: cannot read scene geometry ({err})") from err
    if not (isinstance(room, list) and len(room) == 3):
        raise ShardError(f"{path}: attribute 'room_size_m' is not a list of 3 sizes")
    idx = range(len(off)) if samples is None else samples
    try:
        return [
            Scene(*(a[off[i] : off[i] + cnt[i]] for a in arrays),
                  tuple(float(v) for v in room), surface)
            for i in idx
        ]  # fmt: skip
    except (ValueError, TypeError, IndexError) as err:
        raise ShardError(f"{path}: invalid scene geometry ({err})") from err


def read_grid_and_index(path) -> tuple[dict, np.ndarray]:
    """The ``grid_json`` attribute (a :meth:`raytrace.GridSpec.to_attrs` mapping) and the
    ``sample_index`` (N,) int64 of a scene shard."""
    try:
        with _h5py().File(path, "r") as f:
            return json.loads(read_attr(f, "grid_json", path)), f["sample_index"][...]
    except (OSError, KeyError, ValueError, RuntimeError) as err:
        raise ShardError(f"{path}: not a readable whgen scene shard ({err})") from err


def read_draws(path) -> dict[str, np.ndarray]:
    """The per-scene draws of a scene shard: ``draws/<name>`` -> (N, ...) float64 (see
    :data:`~warehouse_gen.store.schema.DRAW_FIELDS`); empty for a shard without draws."""
    try:
        with _h5py().File(path, "r") as f:
            g = f.get(DRAWS_GROUP)
            return {} if g is None else {name: g[name][...] for name in g}
    except (OSError, KeyError, RuntimeError) as err:
        raise ShardError(f"{path}: cannot read its draws ({err})") from None


def read_rows(path, names, index: int) -> list[np.ndarray]:
    """Row ``index`` (one sample) of each dataset in ``names`` of a shard."""
    try:
        with _h5py().File(path, "r") as f:
            return [f[name][index] for name in names]
    except (OSError, KeyError, RuntimeError) as err:
        raise ShardError(f"{path}: cannot read {', '.join(names)} ({err})") from None
