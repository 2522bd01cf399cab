"""Local mean of the Monte-Carlo power over neighbouring receivers of the same kind.

A radio map is a map of *local mean* power: the fast fading of a multipath field is averaged
over some 10-40 wavelengths (0.9-3.4 m at 3.5 GHz; Parsons, "The Mobile Radio Propagation
Channel", 2nd ed., section 5.3), which is also what an incoherent sum of paths represents. The
Monte-Carlo estimates of neighbouring cells are independent, so pooling them over a
``(2 r + 1)^2`` window divides their variance by up to the window's size. Only neighbours whose
upward clearance (distance from the receiver to the first surface straight above it) matches
the cell's within :data:`CLEARANCE_TOL` are pooled: an aisle with an aisle, a cell under goods
with cells under goods, so the mean does not leak across the cover that decides how much
scattered power comes down.
"""

from __future__ import annotations

import numpy as np

#: Relative tolerance on the upward clearance of pooled neighbours (and at least
#: CLEARANCE_TOL_M in absolute terms).
CLEARANCE_TOL = 0.15
CLEARANCE_TOL_M = 0.3


def upward_clearance_m(caster, rx_points, valid) -> np.ndarray:
    """(n,) metres from each valid receiver to the first surface above it (inf if none;
    NaN where not valid)."""
    p = np.asarray(rx_points, dtype=np.float64)
    out = np.full(len(p), np.nan)
    idx = np.flatnonzero(valid)
    if len(idx):
        o = (p[idx] - caster.local_origin_m).astype(np.float32)
        up = np.tile(np.array([0.0, 0.0, 1.0], np.float32), (len(idx), 1))
        t, tri = caster.intersect_local(o, up)
        out[idx] = np.where(tri >= 0, t, np.inf)
    return out


def pool_mask(clearance_m, shape, radius: int):
    """Neighbour offsets and, per offset, which cells may pool with that neighbour.

    Returns a list of ``((dy, dx), (ny, nx) bool)``; the centre is included.
    """
    c = np.asarray(clearance_m, dtype=np.float64).reshape(shape)
    finite = np.isfinite(c)
    cap = np.where(np.isinf(c), 1e6, c)
    out = []
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            nb = _shift(cap, dy, dx, np.nan)
            tol = np.maximum(CLEARANCE_TOL * np.minimum(cap, nb), CLEARANCE_TOL_M)
            ok = ~np.isnan(c) & ~np.isnan(nb) & (np.abs(nb - cap) <= tol)
            ok &= finite == _shift(finite, dy, dx, False)
            out.append(((dy, dx), ok))
    return out


def local_mean(values, weights, clearance_m, shape, radius: int, mask=None) -> np.ndarray:
    """``sum(values) / sum(weights)`` over each cell's pooled neighbours.

    For the receiver slab ``values`` are deposited powers and ``weights`` the free volumes (a
    larger volume of the same track-length estimator); for the gather ``values`` are
    estimates and ``weights`` 1 on valid cells. Cells of zero weight stay 0.

    Parameters
    ----------
    values : (ny * nx,) or (k, ny * nx) float, one map or ``k`` maps pooled alike
    weights : (ny * nx,) float
    clearance_m, shape, radius : see :func:`pool_mask`
    mask : the :func:`pool_mask` of ``clearance_m``, if already computed (it costs more than
        pooling one map)

    Returns
    -------
    (ny * nx,) or (k, ny * nx) float64, as ``values``
    """
    v = np.asarray(values, dtype=np.float64)
    lead = v.shape[:-1]
    v = v.reshape(lead + tuple(shape))
    w = np.asarray(weights, dtype=np.float64).reshape(shape)
    if radius <= 0:
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(w > 0, v / np.where(w > 0, w, 1.0), 0.0)
        return out.reshape(lead + (-1,))
    num = np.zeros(v.shape)
    den = np.zeros(shape)
    for (dy, dx), ok in mask if mask is not None else pool_mask(clearance_m, shape, radius):
        num += np.where(ok, _shift(v, dy, dx, 0.0), 0.0)
        den += np.where(ok, _shift(w, dy, dx, 0.0), 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(w > 0, num / np.where(den > 0, den, 1.0), 0.0)
    return out.reshape(lead + (-1,))


def _shift(a, dy, dx, fill):
    """``out[..., r, c] = a[..., r + dy, c + dx]`` (``fill`` off the grid)."""
    out = np.full_like(a, fill)
    ny, nx = a.shape[-2:]
    rs = slice(max(0, -dy), min(ny, ny - dy))
    cs = slice(max(0, -dx), min(nx, nx - dx))
    rd = slice(max(0, dy), min(ny, ny + dy))
    cd = slice(max(0, dx), min(nx, nx + dx))
    out[..., rs, cs] = a[..., rd, cd]
    return out
