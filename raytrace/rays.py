"""Input checking shared by the casters."""

from __future__ import annotations

import numpy as np


class RayError(ValueError):
    """Ray origins or directions are malformed."""


def check_rays(origins, directions, max_distance_m=None):
    """Validate and normalise a batch of rays.

    Parameters
    ----------
    origins : (n, 3) array_like, metres
    directions : (n, 3) array_like
        Any non-zero length; normalised here.
    max_distance_m : None, float or (n,) array_like, metres
        Farthest hit distance accepted along each ray (``None``: unbounded).

    Returns
    -------
    origins : (n, 3) float64
    directions : (n, 3) float64, unit length
    max_distance_m : (n,) float64 (``inf`` where unbounded)
    """
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    if o.ndim != 2 or o.shape[1] != 3:
        raise RayError(f"origins must have shape (n, 3), got {o.shape}")
    if d.shape != o.shape:
        raise RayError(f"directions must have the shape of origins {o.shape}, got {d.shape}")
    norm2 = np.einsum("ij,ij->i", d, d)
    if not (np.isfinite(norm2).all() and np.isfinite(o.sum())):
        raise RayError("origins and directions must be finite")
    if (norm2 == 0).any():
        raise RayError(f"{int((norm2 == 0).sum())} ray directions have zero length")
    d = d / np.sqrt(norm2)[:, None]
    if max_distance_m is None:
        t = np.full(len(o), np.inf)
    else:
        t = np.broadcast_to(np.asarray(max_distance_m, dtype=np.float64), (len(o),)).copy()
        if np.isnan(t).any() or (t <= 0).any():
            raise RayError("max_distance_m must be > 0 (inf allowed)")
    return o, d, t
