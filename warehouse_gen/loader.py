"""Read a whgen dataset into any framework: a map-style dataset of NumPy arrays.

Needs only numpy and h5py. Built from ``manifest.json`` alone (no HDF5 file is opened in
``__init__``); shard files are opened lazily, once per process, and dropped when the dataset is
pickled, so PyTorch ``DataLoader`` workers (fork or spawn), Dask and Ray workers just work.

Views (``task``):

- ``"stage1"``: ``depth`` = the ``window`` past frames ``(k, ny, nx)`` of one sequence and
  ``target`` = the next frame ``(ny, nx)``; windows never cross a sequence boundary.
- ``"stage2"``: ``depth`` = the frame ``(ny, nx)`` (by default; with ``window`` = k, the k
  frames ending at it), ``target`` = a label map of label set ``label`` (its default map: ``rqmap``,
  ``illuminance_norm`` or ``temperature_norm``, or ``target_field``, any map the set holds, e.g.
  ``delay_spread_s``) and ``valid`` its mask (valid cells where the map is finite; NaN
  targets read as 0).
- ``"depth"``: single frames.

Every item also holds ``sample_index``, ``sequence_id`` and ``frame_index`` (of the target),
and in the ``stage2`` and ``depth`` views of a dataset with per-scene draws (its ``draws``
section; :attr:`WhgenDataset.draws` names them) the scene's draws: ``tx_m`` (3,),
``lamps_m`` (L, 3), ``heat_sources_m`` (H, 2) [m] and ``heat_power_w_per_m`` (H,) [W/m],
float64, lamps and sources padded with NaN rows (docs/dataset-card.md).
"""

from __future__ import annotations

import bisect
import json
import os
from pathlib import Path

import numpy as np

from .batches import DEFAULT_CACHE_MB, BatchReads
from .store import (
    DEFAULT_TARGET,
    DRAWS_GROUP,
    LABEL_FIELDS,
    MANIFEST,
    draw_fields,
    file_matches,
    plain_label_record,
    plain_shard_name,
)
from .text import plural

TASKS = ("stage1", "stage2", "depth")
#: Frames per input when ``window`` is not given: stage 1 predicts the next frame from 4 past
#: ones (the paper's setting); stage 2 and depth read single frames (stage-2 presets have
#: sequences of one frame, where any window would leave no items).
DEFAULT_WINDOW = {"stage1": 4, "stage2": 0, "depth": 0}


class DatasetError(ValueError):
    """A dataset cannot be read as asked (bad split, label set, window; or, as
    :class:`DatasetStateError`, a damaged dataset)."""


class DatasetStateError(DatasetError):
    """The dataset on disk cannot serve the request: a manifest or shard missing, damaged or
    not matching its checksum, stale labels (exit code 1 in the CLI, where asking for what
    does not exist is 2)."""


def cell_centres_m(grid: dict) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)``: each (ny, nx) float64, metres: the cell centres of a manifest's ``grid``
    (``x = x_min_m + (col + 0.5) * cell_size_m``, row 0 at ``y_min_m``; the dataset card's
    convention, as ``raytrace.GridSpec.cell_centers_m``)."""
    x = grid["x_min_m"] + (np.arange(grid["nx"]) + 0.5) * grid["cell_size_m"]
    y = grid["y_min_m"] + (np.arange(grid["ny"]) + 0.5) * grid["cell_size_m"]
    return np.meshgrid(x, y)


class WhgenDataset(BatchReads):
    """Map-style dataset over a whgen directory; batched reads (:meth:`get_batch`,
    ``__getitems__`` for PyTorch, :meth:`batches`) come from :mod:`warehouse_gen.batches`.

    Parameters
    ----------
    root : path of the dataset directory
    split : "train" or "test"
    task : "stage1", "stage2" or "depth" (see the module docstring)
    window : int, optional
        Frames per input; the default follows the task: 4 past frames for ``stage1``, the
        single frame (0) for ``stage2`` and ``depth``. For stage 2 a ``window`` of k stacks
        the k frames ending at the target (targets from frame k on, as in stage 1).
    label : str
        Label-set name for stage 2 (default: the only set, or the first radio set).
    target_field : str, optional
        Map of the label set to use as target (default by kind).
    indices : sequence of int, optional
        Restrict to these items of the view (few-shot subsets: ``indices=range(50)``).
    verify : {"open", "none"}
        ``open`` (default): the first time a process opens a shard, its size and sha256 are
        checked against the manifest; a mismatch raises :class:`DatasetError` naming the file.
        Chunk checksums (fletcher32) are checked by HDF5 on every read in any case.
    dtype : numpy dtype of the returned maps (default float32)
    cache_mb : float, optional
        Decoded maps this process may keep for batched reads, MiB (default
        :data:`~warehouse_gen.batches.DEFAULT_CACHE_MB`; 0 reads every batch from the files).
    """

    def __init__(self, root, split="train", task="stage1", window=None, label=None,
                 target_field=None, indices=None, verify="open", dtype=np.float32,
                 cache_mb=None):  # fmt: skip
        self.root = Path(root)
        if task not in TASKS:
            raise DatasetError(f"task must be one of {', '.join(TASKS)}, got {task!r}")
        if verify not in ("open", "none"):
            raise DatasetError(f"verify must be 'open' or 'none', got {verify!r}")
        path = self.root / MANIFEST
        if not self.root.is_dir():
            raise DatasetError(f"{self.root}: no such directory")
        if not path.is_file():
            raise DatasetError(f"{self.root}: not a whgen dataset (no manifest.json)")
        try:
            self.manifest = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as err:
            raise DatasetStateError(f"{path}: cannot read the manifest ({err})") from None
        m = self.manifest
        self.split, self.task, self.verify, self.dtype = split, task, verify, np.dtype(dtype)
        if window is None:
            window = DEFAULT_WINDOW[task]
        self.window = int(window)
        if task == "stage1" and self.window < 1:
            raise DatasetError("stage1 needs window >= 1")
        if self.window < 0:
            raise DatasetError(f"window must be >= 0, got {self.window}")
        shards = [s for s in m.get("shards", []) if s.get("split") == split]
        if not shards:
            splits = sorted({s.get("split") for s in m.get("shards", [])})
            raise DatasetError(
                f"{self.root}: no split {split!r} (has: {', '.join(map(str, splits))})"
            )
        for s in shards:
            name = s["file"]
            if not plain_shard_name(name):  # the check the CLI's manifest reader makes
                raise DatasetError(
                    f"{self.root}: manifest names {name!r}, not a file of the dataset"
                )
        self._shards = sorted(shards, key=lambda s: s["first_sample"])
        self._first = [int(s["first_sample"]) for s in self._shards]
        self._frames = int(m["frames_per_sequence"])
        self.grid = m["grid"]
        #: Names of the per-scene draws every item of a stage2 or depth view holds.
        self.draws = tuple(draw_fields((m.get("config") or {}).get(DRAWS_GROUP)))
        if task == "stage1":
            self.draws = ()
        self.label, self.target_field, self._label_files = None, None, {}
        if task == "stage2":
            self._setup_label(label, target_field)
        self._items = self._build_items()
        if not len(self._items) and m.get("n_samples"):
            raise DatasetError(
                f"{self.root}: window={self.window} leaves no items: sequences have "
                f"{self._frames} frames (pass window=0 for single frames)"
            )
        if indices is not None:
            idx = np.asarray(list(indices), dtype=np.int64)
            if len(idx) and (idx.min() < 0 or idx.max() >= len(self._items)):
                raise DatasetError(f"indices must lie in [0, {len(self._items)})")
            self._items = self._items[idx]
        self.cache_mb = DEFAULT_CACHE_MB if cache_mb is None else float(cache_mb)
        self._handles: dict = {}
        self._pid = None
        self._cache, self._cache_fits = {}, {}

    def _setup_label(self, label, target_field):
        sets = self.manifest.get("labels", {})
        if not sets:
            raise DatasetError(f"{self.root}: has no label sets (run `whgen label {self.root}`)")
        if label is None:
            radio = [n for n, e in sets.items() if e.get("kind") == "radio"]
            label = (
                next(iter(sets)) if len(sets) == 1 else (radio[0] if radio else next(iter(sets)))
            )
        if label not in sets:
            raise DatasetError(f"{self.root}: no label set {label!r} (has: {', '.join(sets)}; "
                               f"`whgen label {self.root}` makes a preset's sets)")  # fmt: skip
        entry = sets[label]
        if entry.get("stale"):
            raise DatasetStateError(
                f"{self.root}: label set {label!r} has "
                f"{plural(len(entry['stale']), 'stale shard')} (their scene shards were rebuilt); "
                f"run `whgen label {self.root}`"
            )
        field = target_field or DEFAULT_TARGET.get(entry.get("kind"))
        # the set's maps and units (sets labelled before they were listed: the kind's own)
        maps = entry.get("maps") or LABEL_FIELDS.get(entry.get("kind"), {})
        if field not in maps:
            raise DatasetError(
                f"{self.root}: label set {label!r} has no map {field!r} (has: {', '.join(maps)})"
            )
        for r in entry.get("shards", []):  # the check the CLI's manifest reader makes
            if not plain_label_record(label, r):
                name = r.get("file") if isinstance(r, dict) else r
                raise DatasetError(
                    f"{self.root}: label set {label!r} names {name!r}, not a file of the dataset"
                )
        self.label, self.target_field = label, field
        self._label_files = {r["scene_file"]: r for r in entry.get("shards", [])}

    def _build_items(self) -> np.ndarray:
        """Global sample index of every item's target, in dataset order."""
        ranges = [
            np.arange(s["first_sample"], s["first_sample"] + s["samples"]) for s in self._shards
        ]
        samples = np.concatenate(ranges) if ranges else np.zeros(0, np.int64)
        if self.task == "stage1" or self.window:
            k = self.window
            samples = samples[(samples % self._frames) >= k]  # k past frames in the same sequence
        return samples.astype(np.int64)

    # --- sizes and orders -------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._items)

    @property
    def sample_indices(self) -> np.ndarray:
        """(len(self),) int64: the global sample index of every item's target (a copy; no
        shard is read), e.g. ``ds.sample_indices // frames_per_sequence`` for its sequence."""
        return self._items.copy()

    def epoch_order(self, seed: int, epoch: int) -> np.ndarray:
        """A permutation of ``range(len(self))`` that depends only on ``(seed, epoch)``."""
        rng = np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(int(epoch),)))
        return rng.permutation(len(self))

    def subset(self, indices) -> WhgenDataset:
        """A dataset over the given items of this one (e.g. ``ds.subset(range(50))``)."""
        new = object.__new__(WhgenDataset)
        new.__dict__.update(self.__getstate__())
        new._items = self._items[np.asarray(list(indices), dtype=np.int64)]
        return new

    # --- file handles -----------------------------------------------------------------------
    def __getstate__(self):
        state = dict(self.__dict__)
        state["_handles"], state["_pid"] = {}, None  # h5py handles never cross processes
        state["_cache"], state["_cache_fits"] = {}, {}  # nor decoded maps
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)

    def _open(self, rel: str, rec: dict):
        import h5py  # noqa: TID251 (the loader reads shards with numpy and h5py alone)

        if self._pid != os.getpid():  # forked: the parent's handles are not ours
            self._handles, self._pid = {}, os.getpid()
        f = self._handles.get(rel)
        if f is None:
            path = self.root / rel
            if not path.is_file():
                raise DatasetStateError(f"{path}: missing shard")
            if self.verify == "open":
                if not file_matches(path, rec["bytes"], rec["sha256"]):
                    raise DatasetStateError(
                        f"{path}: does not match the manifest checksum (corrupted or truncated)"
                    )
            try:
                f = h5py.File(path, "r")  # set HDF5_USE_FILE_LOCKING=FALSE on NFS
            except OSError as err:
                raise DatasetStateError(f"{path}: not a readable HDF5 file ({err})") from None
            self._handles[rel] = f
        return f

    def _locate(self, sample: int):
        s = bisect.bisect_right(self._first, sample) - 1
        if s < 0 or sample >= self._first[s] + self._shards[s]["samples"]:
            raise DatasetError(f"sample {sample} is not in split {self.split!r}")
        return self._shards[s], sample - self._first[s]

    def _read(self, rec, name, local):
        try:
            return self._open(rec["file"], rec)[name][local]
        except (OSError, RuntimeError) as err:
            raise DatasetStateError(
                f"{self.root / rec['file']}: cannot read {name}[{local}] ({err})"
            ) from None

    def _depth(self, sample: int) -> np.ndarray:
        rec, local = self._locate(sample)
        return self._read(rec, "depth", local)

    # --- items ------------------------------------------------------------------------------
    def __getitem__(self, i) -> dict:
        if not -len(self) <= i < len(self):
            raise IndexError(i)
        sample = int(self._items[i])
        out = {
            "sample_index": np.int64(sample),
            "sequence_id": np.int64(sample // self._frames),
            "frame_index": np.int64(sample % self._frames),
        }
        k = self.window
        if self.task == "stage1":
            out["depth"] = np.stack([self._depth(s) for s in range(sample - k, sample)]).astype(
                self.dtype
            )
            out["target"] = self._depth(sample).astype(self.dtype)
            return out
        if k:
            out["depth"] = np.stack(
                [self._depth(s) for s in range(sample - k + 1, sample + 1)]
            ).astype(self.dtype)
        else:
            out["depth"] = self._depth(sample).astype(self.dtype)
        if self.draws:
            rec, local = self._locate(sample)
            out.update({n: np.asarray(self._read(rec, f"{DRAWS_GROUP}/{n}", local), np.float64)
                        for n in self.draws})  # fmt: skip
        if self.task == "stage2":
            rec, local = self._locate(sample)
            lrec = self._label_files.get(rec["file"])
            if lrec is None:
                raise DatasetStateError(f"label set {self.label!r} has no shard for {rec['file']}")
            target = self._read(lrec, self.target_field, local)
            out["target"] = np.nan_to_num(target).astype(self.dtype)
            # a channel map is NaN where no power arrives: not a cell to learn or score
            out["valid"] = self._read(lrec, "valid", local).astype(bool) & np.isfinite(target)
        return out

    def area_masks(self) -> dict:
        """``name -> (ny, nx) bool`` of the evaluation areas (cell centres inside the rectangle)."""
        X, Y = cell_centres_m(self.grid)
        return {
            name: (X >= x0) & (X < x1) & (Y >= y0) & (Y < y1)
            for name, (x0, y0, x1, y1) in self.manifest.get("areas_m", {}).items()
        }

    def close(self):
        for f in self._handles.values():
            f.close()
        self._handles = {}
        self._cache, self._cache_fits = {}, {}
