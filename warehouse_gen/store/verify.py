"""``whgen verify``: every shard against the manifest, every problem named with its file.

Checks per shard: existence, byte size, sha256, that it opens as HDF5, the schema (datasets,
shapes, dtypes), sample counts, and every chunk of every dataset read back (HDF5 verifies the
fletcher32 checksum of each chunk on read, so a flipped byte inside a chunk fails loudly); the
values where the schema says what they may be: no NaN or +inf in a valid cell of a label
shard's own maps, and a scene shard's per-scene draws against their configuration and the
room (:func:`draw_problems`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from warehouse_gen.errors import ShardError

from .files import sha256_file
from .manifest import read_manifest, stale_label_sets
from .reader import geometry_problems
from .schema import (
    DRAWS_GROUP,
    JOURNAL,
    LABEL_FIELDS,
    LABEL_NAME,
    MANIFEST,
    MAX_ATTR_BYTES,
    SAMPLE_FIELDS,
    TMP_NAME,
    draw_fields,
    entry_has_channel,
    label_fields,
    label_file,
)


def _h5py():
    import h5py  # noqa: TID251 (the store reads HDF5)

    return h5py


def _read_all(ds) -> None:
    """Read a dataset chunk by chunk (every fletcher32 checksum is verified on read)."""
    if ds.chunks is None or ds.size == 0:
        ds[...]
        return
    step = ds.chunks[0]
    for start in range(0, ds.shape[0], step):
        ds[start : start + step]


def check_attrs(f, where: str) -> list[str]:
    problems = []
    for key in f.attrs:
        try:
            value = f.attrs[key]
        except OSError as err:
            problems.append(f"{where}: attribute {key!r} unreadable ({err})")
            continue
        size = len(value) if isinstance(value, (str, bytes)) else np.asarray(value).nbytes
        if size > MAX_ATTR_BYTES:
            problems.append(f"{where}: attribute {key!r} is {size} bytes (limit {MAX_ATTR_BYTES})")
    return problems


def _dataset_problems(f, where: str, want: dict) -> list[str]:
    """``want``: dataset name -> (shape, dtype name); one message per missing or other one."""
    problems = []
    for name, (shape, dtype) in want.items():
        if name not in f:
            problems.append(f"{where}: dataset {name!r} is missing")
            continue
        ds = f[name]
        if tuple(ds.shape) != shape or ds.dtype.name != dtype:
            problems.append(
                f"{where}: {name} is {ds.dtype.name} {tuple(ds.shape)}, expected {dtype} {shape}"
            )
    return problems


def check_scene_shard(f, where: str, n_expected: int, grid_shape, depth_dtype,
                      draws: dict | None = None, draws_config: dict | None = None,
                      room_size_m=None) -> list[str]:  # fmt: skip
    """Schema problems of an open scene shard; ``draws`` the datasets of its ``draws`` group
    (:func:`~.schema.draw_fields` of the manifest's configuration; none: no such group), whose
    values are checked against ``draws_config`` (that configuration's ``draws`` section) and
    the room (``room_size_m``) where both are given."""
    want = {"depth": ((n_expected,) + tuple(grid_shape), depth_dtype)}
    want.update({k: ((n_expected,), np.dtype(v).name) for k, v in SAMPLE_FIELDS.items()})
    want.update({f"{DRAWS_GROUP}/{k}": ((n_expected,) + tail, dtype)
                 for k, (dtype, tail) in (draws or {}).items()})  # fmt: skip
    schema = _dataset_problems(f, where, want)
    problems = check_attrs(f, where) + schema
    if not draws and DRAWS_GROUP in f:
        problems.append(f"{where}: has a {DRAWS_GROUP!r} group its configuration does not draw")
    elif draws and not schema and draws_config is not None and room_size_m is not None:
        group = f[DRAWS_GROUP]
        values = {k: group[k][...] for k in draws}
        problems += [
            f"{where}: {DRAWS_GROUP}/{p}" for p in draw_problems(values, draws_config, room_size_m)
        ]
    return problems + geometry_problems(f, where)


def _padded_rows(rows, name: str, lo_hi) -> tuple[list[str], np.ndarray]:
    """Problems of ``rows`` (N, K, ...): each row all finite or all NaN, the finite ones first,
    their count per sample within ``lo_hi``; and the (N, K) mask of finite rows."""
    flat = rows.reshape(rows.shape[0], rows.shape[1], -1)
    used, empty = np.isfinite(flat).all(axis=2), np.isnan(flat).all(axis=2)
    out = []
    if not (used | empty).all():
        out.append(f"{name} has rows that are neither all finite nor all NaN")
    count = used.sum(axis=1)
    if not (used == (np.arange(used.shape[1])[None] < count[:, None])).all():
        out.append(f"{name} has NaN rows before finite ones")
    lo, hi = lo_hi
    if count.size and not ((count >= lo) & (count <= hi)).all():
        out.append(
            f"{name}: {int(count.min())}-{int(count.max())} per sample, configured {lo}-{hi}"
        )
    return out, used


def _outside(points, upper, name: str) -> list[str]:
    """``name`` has points (..., d) outside the box ``[0, upper[:d]]`` (NaN rows ignored)."""
    p = points.reshape(-1, points.shape[-1])
    p = p[np.isfinite(p).all(axis=1)]
    bad = int(((p < 0) | (p > np.asarray(upper, float)[: p.shape[1]])).any(axis=1).sum())
    return [f"{name}: {bad} point(s) outside the room"] if bad else []


def draw_problems(values: dict, config: dict, room_size_m) -> list[str]:
    """Value problems of one shard's draws (``values``: name -> (N, ...) array, as
    :func:`~.schema.draw_fields` names them) against the ``draws`` section ``config`` (plain
    data) and the room: finite where drawn, NaN padding after the last lamp or source, counts,
    heights and powers within their configured ranges, every place inside the room."""
    out = []
    if "tx_m" in values:
        tx = values["tx_m"]
        lo, hi = config["tx"]["height_m"]
        if not np.isfinite(tx).all():
            out.append("tx_m is not finite")
        elif not ((tx[:, 2] >= lo) & (tx[:, 2] <= hi)).all():
            out.append(f"tx_m: height outside the configured {lo}-{hi} m")
        out += _outside(tx, room_size_m, "tx_m")
    if "lamps_m" in values:
        rows, _ = _padded_rows(values["lamps_m"], "lamps_m", config["lamps"]["count"])
        out += rows + _outside(values["lamps_m"], room_size_m, "lamps_m")
    if "heat_sources_m" in values:
        cfg = config["heat_sources"]
        rows, used = _padded_rows(values["heat_sources_m"], "heat_sources_m", cfg["count"])
        out += rows + _outside(values["heat_sources_m"], room_size_m, "heat_sources_m")
        power = values["heat_power_w_per_m"]
        lo, hi = cfg["power_w_per_m"]
        if not (np.isfinite(power) == used).all():
            out.append("heat_power_w_per_m is not finite exactly where a source is drawn")
        elif not ((power[used] >= lo) & (power[used] <= hi)).all():
            out.append(f"heat_power_w_per_m: outside the configured {lo}-{hi} W/m")
    return out


def check_label_shard(
    f, where: str, kind: str, n_expected: int, grid_shape, scene_index, channel: bool = False
) -> list[str]:
    """Schema problems of an open label shard of ``kind`` (a radio set with ``channel``
    maps also holds those), and valid cells whose value in one of the kind's own float maps
    (:data:`~.schema.LABEL_FIELDS`; channel maps may be NaN where no path arrives) is NaN or
    +inf."""
    problems = check_attrs(f, where)
    if kind not in LABEL_FIELDS:
        return problems + [f"{where}: unknown label kind {kind!r}"]
    shape = (n_expected,) + tuple(grid_shape)
    want = {name: (shape, dtype) for name, (dtype, _) in label_fields(kind, channel).items()}
    schema_problems = _dataset_problems(f, where, want)
    problems += schema_problems
    if not schema_problems:  # no NaN or +inf in a valid cell of the kind's own maps (-inf dB:
        # no path under the mechanisms switched on, docs/dataset-card.md)
        valid = f["valid"][...].astype(bool)
        for name, (dtype, _) in LABEL_FIELDS[kind].items():
            if not dtype.startswith("float"):
                continue
            x = f[name][...]
            bad = int((valid & (np.isnan(x) | (x == np.inf))).sum())
            if bad:
                problems.append(f"{where}: {name} is NaN or +inf in {bad} valid cell(s)")
    if "sample_index" not in f:
        problems.append(f"{where}: dataset 'sample_index' is missing")
    elif scene_index is not None and not np.array_equal(f["sample_index"][...], scene_index):
        problems.append(f"{where}: sample_index does not match its scene shard")
    return problems


def _check_file(directory: Path, rec: dict, problems: list, check) -> None:
    h5py = _h5py()
    name = rec.get("file")
    path = directory / name
    if not path.is_file():
        problems.append(f"{name}: missing")
        return
    if path.stat().st_size != rec.get("bytes"):
        problems.append(
            f"{name}: {path.stat().st_size} bytes, the manifest says {rec.get('bytes')} (truncated or replaced)"
        )
    if sha256_file(path) != rec.get("sha256"):
        problems.append(f"{name}: sha256 differs from the manifest (corrupted)")
    try:
        with h5py.File(path, "r") as f:
            problems.extend(check(f, name))

            def visit(n, obj):
                if isinstance(obj, h5py.Dataset):
                    try:
                        _read_all(obj)
                    except (OSError, RuntimeError, ValueError) as err:
                        problems.append(f"{name}: dataset {n} fails its chunk checksums ({err})")

            f.visititems(visit)
    except Exception as err:  # h5py raises OSError, RuntimeError, KeyError... on damaged files
        problems.append(f"{name}: not a readable HDF5 file ({type(err).__name__}: {err})")


def verify_dataset(directory) -> dict:
    """Check a dataset; returns ``{"ok": bool, "problems": [...], "warnings": [...], "shards": n}``."""
    h5py = _h5py()
    directory = Path(directory)
    problems, warnings = [], []
    try:
        m = read_manifest(directory)
    except ShardError as err:
        return {"ok": False, "problems": [str(err)], "warnings": [], "shards": 0}
    grid = m.get("grid", {})
    shape = (int(grid.get("ny", 0)), int(grid.get("nx", 0)))
    dtype = m.get("depth_dtype", "float16")
    draws_config = m.get("config", {}).get(DRAWS_GROUP)
    draws = draw_fields(draws_config)
    room = m.get("room_size_m")
    scene_index = {}
    for rec in m.get("shards", []):
        n = int(rec.get("samples", -1))
        _check_file(directory, rec, problems,
                    lambda f, where, n=n: check_scene_shard(f, where, n, shape, dtype, draws,
                                                            draws_config, room))  # fmt: skip
        try:
            with h5py.File(directory / rec["file"], "r") as f:
                scene_index[rec["file"]] = f["sample_index"][...]
        except Exception:  # reported by _check_file above
            scene_index[rec["file"]] = None
    if sum(int(r.get("samples", 0)) for r in m.get("shards", [])) != m.get("n_samples"):
        problems.append("manifest.json: shard sample counts do not add up to n_samples")
    n_scene, n_label = len(m.get("shards", [])), 0
    for set_name, entry in m.get("labels", {}).items():
        if not LABEL_NAME.match(str(set_name)):
            problems.append(f"manifest.json: label set name {set_name!r} is not allowed")
            continue
        for rec in entry.get("shards", []):
            expected = label_file(set_name, rec.get("scene_file"))
            if rec.get("file") != expected or rec.get("scene_file") not in scene_index:
                problems.append(
                    f"manifest.json: label shard {rec.get('file')!r} is not {expected!r} of a known scene shard"
                )
                continue
            n = int(rec.get("samples", -1))
            idx = scene_index.get(rec["scene_file"])
            kind, ch = entry.get("kind"), entry_has_channel(entry)
            _check_file(directory, rec, problems,
                        lambda f, where, n=n, idx=idx, k=kind, ch=ch: check_label_shard(
                            f, where, k, n, shape, idx, ch))  # fmt: skip
            n_label += 1
    stale = set()
    for set_name, scenes in stale_label_sets(m).items():
        for scene in scenes:
            stale.add(label_file(set_name, scene))
            problems.append(
                f"{label_file(set_name, scene)}: stale: its scene shard was rebuilt with other bytes "
                f"since it was labelled; run `whgen label {directory}`"
            )
    listed = {MANIFEST} | {r["file"] for r in m.get("shards", [])}
    for entry in m.get("labels", {}).values():
        listed.update(r.get("file") for r in entry.get("shards", []))
    for p in sorted(directory.rglob("*")):
        if not p.is_file():
            continue
        rel = p.relative_to(directory).as_posix()
        if TMP_NAME.search(p.name) or p.name == JOURNAL:
            problems.append(f"{rel}: left over by an unfinished run (run the same command again)")
        elif rel in listed or rel in stale:
            continue
        elif p.suffix == ".h5":  # data whgen would write but does not account for
            problems.append(f"{rel}: not listed in the manifest")
        else:
            warnings.append(f"{rel}: not listed in the manifest")
    return {"ok": not problems, "problems": problems, "warnings": warnings,
            "shards": n_scene + n_label, "scene_shards": n_scene, "label_shards": n_label}  # fmt: skip
