"""Batched reads for :class:`warehouse_gen.loader.WhgenDataset`: a whole batch from one read
per shard and map instead of one read per frame, and a NumPy batch iterator (JAX, plain NumPy).

Needs only numpy (the loader opens the files). A map (``depth``, a label map, ``valid``) is
read in one of two ways, both giving exactly what the per-item path gives:

- **cached**: when all of a split's rows of that map fit in the dataset's ``cache_mb``
  (default :data:`DEFAULT_CACHE_MB`), the first batch that needs a shard's map reads the whole
  map of that shard in one HDF5 call (HDF5 still checks each chunk's fletcher32) and keeps it
  decoded; later batches copy rows out of memory. Every frame of a stage-1 dataset is read
  about five times an epoch (four windows and one target), and an HDF5 read with its gzip
  inflate costs far more than the copy;
- **direct**: otherwise the distinct rows a batch needs are read one chunk each, straight into
  the batch array (no fancy-index HDF5 selection: h5py's is 10x slower per row).
"""

from __future__ import annotations

import numpy as np

#: Decoded maps one process keeps for batched reads, in MiB (per DataLoader worker). The
#: paper's stage-1 train split (9 000 128 x 128 frames, kept as float32) takes 562 MiB.
DEFAULT_CACHE_MB = 1024


class BatchReads:
    """Mixed into :class:`~warehouse_gen.loader.WhgenDataset` (uses its ``_open``, ``_shards``,
    ``_first``, ``_items``, ``_frames``, ``_label_files``, ``window``, ``task``, ``dtype``)."""

    def _cached(self, rec: dict, name: str, dtype):
        """The whole map ``name`` of shard ``rec`` as ``dtype``, decoded and kept, or ``None``
        where the split's rows of that map do not fit the cache."""
        key = (rec["file"], name)
        arr = self._cache.get(key)
        if arr is None and self._cacheable(rec, name, dtype):
            ds = self._open(rec["file"], rec)[name]
            raw = np.empty(ds.shape, ds.dtype)
            self._guard(rec, name, ds.read_direct, raw)
            arr = self._cache[key] = raw.astype(dtype, copy=False)
        return arr

    def _guard(self, rec, name, read, *args):
        """``read(*args)``, an HDF5 failure raised as the loader's DatasetStateError."""
        from .loader import DatasetStateError

        try:
            read(*args)
        except (OSError, RuntimeError) as err:
            raise DatasetStateError(
                f"{self.root / rec['file']}: cannot read {name} ({err})"
            ) from None

    def _cacheable(self, rec: dict, name: str, dtype) -> bool:
        """Whether every shard's ``name`` of this split fits the cache (decided once per map)."""
        fits = self._cache_fits.get(name)
        if fits is None:
            ds = self._open(rec["file"], rec)[name]
            row = int(np.prod(ds.shape[1:], dtype=np.int64)) * np.dtype(dtype).itemsize
            total = row * sum(int(s["samples"]) for s in self._shards)
            budget = self.cache_mb * 2**20 - sum(a.nbytes for a in self._cache.values())
            fits = self._cache_fits[name] = total <= budget
        return fits

    def _fill(self, samples: np.ndarray, name: str, out: np.ndarray) -> np.ndarray:
        """``out[j]`` = map ``name`` at global sample ``samples[j]`` (``"depth"`` from the scene
        shards, any other name from the label set's), one copy per row; returns ``out``."""
        shard = np.searchsorted(self._first, samples, side="right") - 1
        for s in np.unique(shard).tolist():
            rec = self._shards[s]
            src = rec if name == "depth" else self._label_shard(rec)
            where = np.flatnonzero(shard == s).tolist()
            local = (samples[where] - rec["first_sample"]).tolist()
            arr = self._cached(src, name, out.dtype if name == "depth" else None)
            if arr is not None:
                for j, r in zip(where, local):
                    out[j] = arr[r]
                continue
            ds = self._open(src["file"], src)[name]
            row = np.empty((1,) + ds.shape[1:], ds.dtype)
            first = {}  # local row -> the out row that has it: each distinct frame read once
            for j, r in zip(where, local):
                if r in first:
                    out[j] = out[first[r]]
                    continue
                self._guard(src, name, ds.read_direct, row, np.s_[r : r + 1])
                out[j] = row[0]
                first[r] = j
        return out

    def _label_maps(self, samples: np.ndarray, name: str) -> np.ndarray:
        """``(len(samples), ny, nx)`` of label map ``name``, in the dtype it is stored in."""
        probe = samples[:1]
        if not len(probe):
            return np.zeros((0,) + self._shape(), np.float32)
        rec = self._shards[int(np.searchsorted(self._first, probe[0], side="right") - 1)]
        lrec = self._label_shard(rec)
        dtype = self._open(lrec["file"], lrec)[name].dtype
        return self._fill(samples, name, np.empty((len(samples),) + self._shape(), dtype))

    def _draw_rows(self, samples: np.ndarray, name: str) -> np.ndarray:
        """``(len(samples), ...)`` float64 rows of the per-scene draw ``name`` (each shard's
        column read whole: a few numbers per sample)."""
        from .store import DRAWS_GROUP

        rows = []
        shard = np.searchsorted(self._first, samples, side="right") - 1
        cols = {}
        for j, s in enumerate(shard.tolist()):
            rec = self._shards[s]
            if s not in cols:
                ds = self._open(rec["file"], rec)[f"{DRAWS_GROUP}/{name}"]
                cols[s] = np.empty(ds.shape, ds.dtype)
                self._guard(rec, name, ds.read_direct, cols[s])
            rows.append(cols[s][samples[j] - rec["first_sample"]])
        if not rows:  # an empty batch: the row shape of the dataset's draws section
            from .store import draw_fields

            tail = draw_fields((self.manifest.get("config") or {}).get(DRAWS_GROUP))[name][1]
            return np.zeros((0,) + tail, np.float64)
        return np.stack(rows).astype(np.float64)

    def _batch_samples(self, indices) -> np.ndarray:
        """(B,) int64 global samples of item ``indices`` (negative ones from the end)."""
        idx = np.asarray(list(indices) if not isinstance(indices, np.ndarray) else indices)
        idx = idx.astype(np.int64).ravel()
        n = len(self)
        if idx.size and ((idx < -n) | (idx >= n)).any():
            raise IndexError(int(idx[(idx < -n) | (idx >= n)][0]))
        return self._items[np.where(idx < 0, idx + n, idx)]

    def get_draws(self, indices) -> dict:
        """The per-scene draws of items ``indices`` alone (no map read): name of
        :attr:`draws` -> ``(B, ...)`` float64, as :meth:`get_batch` holds them."""
        sample = self._batch_samples(indices)
        return {name: self._draw_rows(sample, name) for name in self.draws}

    def get_batch(self, indices) -> dict:
        """Items ``indices`` stacked: the keys of ``self[i]``, each with a leading batch axis.

        Parameters
        ----------
        indices : sequence of int
            Item indices (negative ones count from the end, as for ``self[i]``).

        Returns
        -------
        dict of numpy arrays
            ``depth`` ``(B, k, ny, nx)`` for stage 1 (``(B, ny, nx)`` without a window),
            ``target`` ``(B, ny, nx)``, ``valid`` ``(B, ny, nx)`` bool for stage 2,
            ``sample_index``, ``sequence_id``, ``frame_index`` ``(B,)`` int64, and the draws
            of :attr:`draws` ``(B, ...)`` float64; equal, item by item, to what ``self[i]``
            returns (tested).
        """
        sample = self._batch_samples(indices)
        out = {
            "sample_index": sample.copy(),
            "sequence_id": sample // self._frames,
            "frame_index": sample % self._frames,
        }
        k, b = self.window, len(sample)
        shape = self._shape()
        if self.task == "stage1":  # windows and targets in one fill: a frame is read once
            frames = np.concatenate([(sample[:, None] + np.arange(-k, 0)).ravel(), sample])
            both = self._fill(frames, "depth", np.empty((b * (k + 1),) + shape, self.dtype))
            out["depth"] = both[: b * k].reshape((b, k) + shape)
            out["target"] = both[b * k :].copy()  # its own array: keeping it keeps no windows
            return out
        if k:
            frames = (sample[:, None] + np.arange(-k + 1, 1)).ravel()
            depth = np.empty((b, k) + shape, self.dtype)
            out["depth"] = depth
            self._fill(frames, "depth", depth.reshape((b * k,) + shape))
        else:
            out["depth"] = self._fill(sample, "depth", np.empty((b,) + shape, self.dtype))
        out.update({name: self._draw_rows(sample, name) for name in self.draws})
        if self.task == "stage2":
            target = self._label_maps(sample, self.target_field)
            out["target"] = np.nan_to_num(target).astype(self.dtype)
            out["valid"] = self._label_maps(sample, "valid").astype(bool) & np.isfinite(target)
        return out

    def __getitems__(self, indices) -> list[dict]:
        """The items ``indices`` as a list of dicts, read as one batch (:meth:`get_batch`);
        PyTorch's ``DataLoader`` calls this with each batch's indices."""
        batch = self.get_batch(indices)
        return [{key: v[j] for key, v in batch.items()} for j in range(len(batch["sample_index"]))]

    def batches(self, batch_size: int, *, seed=None, epoch: int = 0, drop_last: bool = False):
        """Iterate over the dataset in batches of :meth:`get_batch` dicts (NumPy arrays).

        Parameters
        ----------
        batch_size : int
        seed : int, optional
            Shuffle with :meth:`epoch_order` ``(seed, epoch)``; ``None`` keeps dataset order.
        epoch : int
        drop_last : bool
            Leave out a last batch smaller than ``batch_size``.
        """
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        order = np.arange(len(self)) if seed is None else self.epoch_order(seed, epoch)
        stop = len(order) - len(order) % batch_size if drop_last else len(order)
        for a in range(0, stop, batch_size):
            yield self.get_batch(order[a : a + batch_size])

    def _shape(self) -> tuple:
        return (int(self.grid["ny"]), int(self.grid["nx"]))

    def _label_shard(self, rec: dict) -> dict:
        from .loader import DatasetStateError

        lrec = self._label_files.get(rec["file"])
        if lrec is None:
            raise DatasetStateError(f"label set {self.label!r} has no shard for {rec['file']}")
        return lrec
