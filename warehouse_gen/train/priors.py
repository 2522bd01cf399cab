"""Baselines that need no geometry, scored like the models (numpy only, no PyTorch).

- **position prior**: the per-cell mean of the training targets (over the maps where the cell
  is valid; a cell never valid in training gets the mean of all valid training cells). It is
  what a model learns from position alone, so a model that does not beat it has learned no
  geometry.
- **free-space prior**: the Friis free-space power from the transmitter(s) to every receiver
  cell, normalised like ``rqmap`` and then rescaled by a least-squares line ``a f + b`` fitted
  on the training targets (clipped to [0, 1]): the map a distance law alone explains. Radio
  label sets only; a set with ``tx: [scene]`` uses each scene's own drawn transmitter.
- **unexplained fraction**: the share of the label variance (valid cells of all maps pooled)
  left once every cell's own mean is subtracted, ``sum (y - mean_cell)^2 / sum (y - mean)^2``:
  near 0 when a map is mostly a function of position (a weak benchmark), 1 when position
  explains nothing.

All maps are the trainer's targets: the label set's map in [0, 1], after the scaling of
:data:`warehouse_gen.train.tasks.TASK_TARGETS`. Scores are :func:`.metrics.evaluate_maps`
(global and per area, invalid cells skipped).
"""

from __future__ import annotations

import numpy as np

from labels import free_space_path_gain, wavelength_m
from warehouse_gen.loader import WhgenDataset, cell_centres_m

from .metrics import evaluate_maps
from .tasks import TASK_TARGETS, TASKS, task_dataset


def stage2_view(directory, task: str, split: str, label: str | None = None) -> WhgenDataset:
    """The loader view the trainer uses for ``task`` (a label task, not ``stage1``)."""
    if task not in TASKS or task == "stage1":
        raise ValueError(f"priors need a label task, not {task!r}")
    return task_dataset(directory, task, split, 0, label)


def read_targets(ds: WhgenDataset, task: str, limit: int | None = None):
    """``(targets, valid)``: (N, ny, nx) float64 maps in [0, 1] and (N, ny, nx) bool."""
    n = len(ds) if limit is None else min(int(limit), len(ds))
    ys, vs = [], []
    for i in range(n):
        item = ds[i]
        y = np.asarray(item["target"], np.float64)
        if task in TASK_TARGETS:
            y = np.clip(y / TASK_TARGETS[task][1], 0.0, 1.0)
        ys.append(y)
        vs.append(np.asarray(item["valid"], bool))
    ny, nx = int(ds.grid["ny"]), int(ds.grid["nx"])
    if not ys:
        return np.zeros((0, ny, nx)), np.zeros((0, ny, nx), bool)
    return np.stack(ys), np.stack(vs)


def position_prior(targets, valid) -> np.ndarray:
    """(ny, nx) float64: the per-cell mean of ``targets`` (N, ny, nx) over valid maps."""
    targets, valid = np.asarray(targets, np.float64), np.asarray(valid, bool)
    count = valid.sum(axis=0)
    total = np.where(valid, targets, 0.0).sum(axis=0)
    overall = total.sum() / max(count.sum(), 1)
    return np.where(count > 0, total / np.maximum(count, 1), overall)


def unexplained_fraction(targets, valid) -> float:
    """Share of the pooled variance of the valid cells not explained by the per-cell mean."""
    targets, valid = np.asarray(targets, np.float64), np.asarray(valid, bool)
    if not valid.any():
        return float("nan")
    cell = position_prior(targets, valid)
    y = targets[valid]
    total = float(((y - y.mean()) ** 2).sum())
    within = float(((targets - cell[None]) ** 2)[valid].sum())
    return within / total if total > 0 else float("nan")


def friis_rqmap(grid: dict, tx_positions_m, power_dbm, frequency_hz: float, rx_height_m: float,
                floor_dbm: float, max_dbm: float) -> np.ndarray:  # fmt: skip
    """(ny, nx) float64: free-space received power of the transmitters (powers added), mapped
    to [0, 1] like ``rqmap``: ``clip((P - floor) / (max - floor), 0, 1)``.

    ``tx_positions_m`` (T, 3) [m], ``power_dbm`` (T,) [dBm] (isotropic antennas); the
    distance is floored at a tenth of a wavelength.
    """
    x, y = cell_centres_m(grid)
    lam = wavelength_m(frequency_hz)
    p_mw = np.zeros(x.shape)
    for (tx, ty, tz), p in zip(np.asarray(tx_positions_m, float), np.atleast_1d(power_dbm)):
        d = np.sqrt((x - tx) ** 2 + (y - ty) ** 2 + (rx_height_m - tz) ** 2)
        p_mw += 10 ** (p / 10) * free_space_path_gain(np.maximum(d, lam / 10), frequency_hz)
    p_dbm = 10 * np.log10(np.maximum(p_mw, 1e-30))
    return np.clip((p_dbm - floor_dbm) / (max_dbm - floor_dbm), 0.0, 1.0)


def free_space_feature(entry: dict, grid: dict, tx_m=None) -> np.ndarray:
    """The Friis map of a radio label set's manifest ``entry`` (its transmitters and radio
    config): (ny, nx), or with ``tx_m`` (N, 3) [m], the scenes' drawn transmitters of a set
    with ``tx: [scene]``, (N, ny, nx) (each scene's with the fixed ones)."""
    txs = entry["transmitters"]
    rc = entry["radio_config"]
    args = (rc["frequency_hz"], rc["rx_height_m"], rc["rss_floor_dbm"], rc["rss_max_dbm"])
    pos, power = [t["position_m"] for t in txs], [t["power_dbm"] for t in txs]
    if "scene_transmitter" not in entry:
        return friis_rqmap(grid, pos, power, *args)
    p_scene = entry["scene_transmitter"]["power_dbm"]
    return np.stack([friis_rqmap(grid, pos + [list(t)], power + [p_scene], *args)
                     for t in np.asarray(tx_m, np.float64).reshape(-1, 3)])  # fmt: skip


def read_draw(ds: WhgenDataset, name: str, limit: int | None = None) -> np.ndarray:
    """(N, ...) float64: the per-scene draw ``name`` of the first ``limit`` items."""
    n = len(ds) if limit is None else min(int(limit), len(ds))
    return ds.get_draws(range(n))[name]  # one column read per shard, no maps


def fit_line(feature, targets, valid) -> tuple[float, float]:
    """Least-squares ``(a, b)`` of ``targets ~ a feature + b`` over valid cells; ``feature``
    is (ny, nx) (one map for every sample) or (N, ny, nx)."""
    f = np.broadcast_to(np.asarray(feature, np.float64), np.shape(targets))[valid]
    y = np.asarray(targets, np.float64)[valid]
    if f.size == 0:
        return 0.0, 0.0
    A = np.stack([f, np.ones_like(f)], axis=1)
    (a, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    return float(a), float(b)


def score_priors(directory, task: str, label: str | None = None, test_directory=None,
                 split: str = "test", limit: int | None = None) -> dict:  # fmt: skip
    """Fit the priors on ``directory``'s train split (its first ``limit`` maps, as the
    trainer's ``limit``), score them on ``split`` of ``test_directory`` (default: the same
    dataset).

    Returns ``{"position": scores, "free_space": scores or None, "unexplained_fraction":
    float, "unexplained_fraction_test": float, "label": name}``, scores as
    :func:`.metrics.evaluate_maps` (free space: radio sets only).
    """
    train_ds = stage2_view(directory, task, "train", label)
    test_ds = stage2_view(test_directory or directory, task, split, train_ds.label)
    y_tr, v_tr = read_targets(train_ds, task, limit)
    y_te, v_te = read_targets(test_ds, task)
    areas = test_ds.area_masks()
    prior = position_prior(y_tr, v_tr)
    out = {
        "label": train_ds.label,
        "position": evaluate_maps(np.broadcast_to(prior, y_te.shape), y_te, v_te, areas),
        "free_space": None,
        "train_samples": len(y_tr),
        "unexplained_fraction": unexplained_fraction(y_tr, v_tr),
        "unexplained_fraction_test": unexplained_fraction(y_te, v_te),
    }
    entry = train_ds.manifest["labels"][train_ds.label]
    if entry.get("kind") == "radio" and task == "radio":
        test_entry = test_ds.manifest["labels"][test_ds.label]
        f_tr = free_space_feature(
            entry,
            train_ds.grid,
            read_draw(train_ds, "tx_m", limit) if "scene_transmitter" in entry else None,
        )
        f_te = free_space_feature(test_entry, test_ds.grid, read_draw(test_ds, "tx_m")
                                  if "scene_transmitter" in test_entry else None)  # fmt: skip
        a, b = fit_line(f_tr, y_tr, v_tr)
        pred = np.clip(a * np.broadcast_to(f_te, y_te.shape) + b, 0.0, 1.0)
        out["free_space"] = evaluate_maps(pred, y_te, v_te, areas)
        out["free_space_fit"] = {"a": a, "b": b}
    for name in ("position", "free_space"):
        if out[name] is not None:
            out[name]["samples"] = len(test_ds)
    return out


def stage1_position_prior(directory, window: int = 4, split: str = "test") -> dict:
    """The position prior of stage 1: the per-cell mean of the training split's target depth
    maps, scored on ``split`` (every cell valid), as :func:`.metrics.evaluate_maps`."""
    train = WhgenDataset(directory, "train", "stage1", window=window)
    test = WhgenDataset(directory, split, "stage1", window=window)
    total = None
    for i in range(len(train)):
        t = np.asarray(train[i]["target"], np.float64)
        total = t if total is None else total + t
    prior = total / max(len(train), 1)
    targets = np.stack([np.asarray(test[i]["target"], np.float64) for i in range(len(test))])
    preds = np.broadcast_to(prior, targets.shape)
    out = evaluate_maps(preds, targets, None, test.area_masks())
    out["samples"] = len(test)
    return out
