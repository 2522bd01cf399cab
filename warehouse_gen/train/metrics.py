"""MSE and PSNR on maps in [0, 1], skipping invalid cells, globally and per area (numpy)."""

from __future__ import annotations

import numpy as np

#: PSNR peak value: maps are normalised to [0, 1].
PEAK = 1.0


def masked_mse(pred, target, mask=None) -> float:
    p, t = np.asarray(pred, np.float64), np.asarray(target, np.float64)
    err = (p - t) ** 2
    if mask is not None:
        m = np.broadcast_to(np.asarray(mask, bool), err.shape)
        return float(err[m].mean()) if m.any() else float("nan")
    return float(err.mean())


def psnr(mse: float) -> float:
    """``10 log10(PEAK^2 / MSE)`` [dB] (inf for a perfect prediction)."""
    if not np.isfinite(mse):
        return float("nan")
    return float("inf") if mse == 0 else float(10.0 * np.log10(PEAK**2 / mse))


def evaluate_maps(preds, targets, valid=None, areas=None) -> dict:
    """MSE/PSNR over all maps: ``{"global": {...}, "area1": {...}, ...}``.

    The MSE of a region is the mean squared error over every valid cell of that region in every
    map (cells pooled, then PSNR), the usual image-restoration convention.
    """
    preds, targets = np.asarray(preds), np.asarray(targets)
    valid = np.ones(targets.shape, bool) if valid is None else np.asarray(valid, bool)
    out = {}
    regions = {"global": np.ones(targets.shape[-2:], bool), **(areas or {})}
    for name, region in regions.items():
        mask = valid & np.broadcast_to(region, targets.shape)
        mse = masked_mse(preds, targets, mask)
        out[name] = {"mse": mse, "psnr_db": psnr(mse)}
    return out
