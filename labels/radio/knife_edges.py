"""Diffraction over several knife edges in a row: the exact Fresnel-Kirchhoff multiple integral.

For ``N`` absorbing half-screens between a point transmitter and receiver, with horizontal
spacings ``r_1 .. r_{N+1}`` (transmitter to edge 1, ..., edge N to receiver) and edge heights
``h_m`` above the straight transmitter-receiver line, the field relative to free space is
(Vogler, "An attenuation function for multiple knife-edge diffraction", Radio Sci. 17(6), 1982,
in the paraxial Fresnel-Kirchhoff form)::

    A = sqrt(j^N r_T / (lambda^N prod r_m)) int_{h_1}^inf ... int_{h_N}^inf
        exp(-j k/2 y^T M y) dy,      M tridiagonal: M_mm = 1/r_m + 1/r_{m+1}, M_m,m+1 = -1/r_{m+1}

On the rotated contour ``y = h + e^{-j pi/4} s`` (exact, M is positive definite) the integrand is
a product of neighbour kernels, so the N-fold integral is a chain of ``N + 1`` small
matrix-vector products over Gauss-Legendre nodes: O(N n^2) per path, no case logic, and the
limits are exact: one edge gives ITU-R P.526-15's ``J(nu)`` (eq. 31 is its approximation), N
equally spaced edges at grazing give ``1/(N+1)``. Unlike Bullington (one equivalent edge,
optimistic by up to 9 dB for racks in a row) or Deygout (pessimistic by up to 14 dB), it is
right for several obstacles in a row (tests against the closed forms and P.526's two-edge
method).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.special import fresnel

#: Gauss-Legendre nodes per edge: 32 converge convex profiles (every edge above the chord of
#: its neighbours) to 1e-6 dB; a concave profile needs 64 (32 gives nonsense there), which
#: :func:`multi_edge_field` switches to by itself. 64 is not enough for concave profiles with
#: steep steps between neighbours (|dh| / r above about 0.4, e.g. edges centimetres apart; found
#: among random profiles), where the result can be wrong by many dB without tripping
#: FIELD_MAX; the over-the-top paths never pass a concave profile (their taut string is convex).
NODES = 32
CONCAVE_NODES = 64

#: Paths evaluated together (bounds memory at a few PATH_BATCH * NODES^2 float64 arrays).
PATH_BATCH = 2048

#: |A| above which the chain has failed (:func:`guarded_multi_edge_field`): one edge peaks at
#: |F| = 1.17 (ITU-R P.526-15 Fig. 9), and edges in a row only block more.
FIELD_MAX = 2.0

_C = np.exp(-1j * np.pi / 4)


def single_edge_field(nu) -> np.ndarray:
    """Complex knife-edge field ``F(nu) = (1 + j)/2 int_nu^inf exp(-j pi t^2 / 2) dt``
    (ITU-R P.526-15 section 4.1; ``J(nu) = -20 log10 |F(nu)|``)."""
    s, c = fresnel(np.asarray(nu, dtype=np.float64))
    return (1 + 1j) / 2 * ((0.5 - c) - 1j * (0.5 - s))


def multi_edge_field(spacing_m, height_m, wavelength_m: float, nodes: int | None = None):
    """Complex field relative to free space over knife edges in a row.

    Parameters
    ----------
    spacing_m : (p, N + 1) float, metres
        Horizontal spacings transmitter -> edge 1 -> ... -> edge N -> receiver (all > 0).
    height_m : (p, N) float, metres
        Edge heights above the straight transmitter-receiver line (negative: below it).
    wavelength_m : float
    nodes : int, optional
        Gauss-Legendre nodes per edge for every path (default: :data:`NODES`, and
        :data:`CONCAVE_NODES` for the concave profiles that need them).

    Returns
    -------
    (p,) complex128 ``A``; ``|A|^2`` is the power relative to free space over the path.
    """
    r = np.atleast_2d(np.asarray(spacing_m, dtype=np.float64))
    h = np.atleast_2d(np.asarray(height_m, dtype=np.float64))
    p, n_edges = h.shape
    if r.shape != (p, n_edges + 1):
        raise ValueError(f"spacing_m must have shape ({p}, {n_edges + 1}), got {r.shape}")
    if n_edges == 0:
        return np.ones(p, dtype=np.complex128)
    out = np.empty(p, dtype=np.complex128)
    if nodes is None:
        concave = _concave(r, h)
        plan = ((NODES, ~concave), (CONCAVE_NODES, concave))
    else:
        plan = ((nodes, np.ones(p, dtype=bool)),)
    for count, sel in plan:
        idx = np.flatnonzero(sel)
        for a in range(0, len(idx), PATH_BATCH):
            i = idx[a : a + PATH_BATCH]
            out[i] = _chain(r[i], h[i], wavelength_m, count)
    return out


def guarded_multi_edge_field(spacing_m, height_m, wavelength_m: float):
    """:func:`multi_edge_field` where the chain holds, the most obstructive edge alone where it
    fails.

    The chain's neighbour kernels grow like ``exp(k dh^2 / (4 r))``: an edge metres above the
    line a few millimetres from its neighbour (a transmitter right beside a rack, whose tops
    the taut string then holds at almost no horizontal distance) overflows it, and such paths
    are far outside the paraxial approximation anyway. Where the result is not finite or its
    magnitude exceeds :data:`FIELD_MAX` (screens only block), the path gets the exact single
    edge field ``F(nu)`` (ITU-R P.526-15 section 4.1) of its largest ``nu``: deep in shadow,
    as such a path is, that is tiny. Same parameters and result as :func:`multi_edge_field`.
    """
    r = np.atleast_2d(np.asarray(spacing_m, dtype=np.float64))
    h = np.atleast_2d(np.asarray(height_m, dtype=np.float64))
    with np.errstate(over="ignore", invalid="ignore"):
        out = multi_edge_field(r, h, wavelength_m)
    failed = ~np.isfinite(out) | (np.abs(out) > FIELD_MAX)
    if failed.any():
        rf = r[failed]
        d1 = np.cumsum(rf, axis=1)[:, :-1]  # each edge's distances to the two ends
        d2 = rf.sum(axis=1, keepdims=True) - d1
        nu = h[failed] * np.sqrt(2.0 * (d1 + d2) / (wavelength_m * d1 * d2))  # P.526 eq. (26)
        out[failed] = single_edge_field(nu.max(axis=1))
    return out


def _concave(r, h) -> np.ndarray:
    """(p,) bool: some edge lies below the chord joining its neighbours (the ends at 0)."""
    x = np.cumsum(r, axis=1)[:, :-1]  # edge positions from the transmitter
    xx = np.concatenate([np.zeros((len(h), 1)), x, r.sum(axis=1, keepdims=True)], axis=1)
    hh = np.concatenate([np.zeros((len(h), 1)), h, np.zeros((len(h), 1))], axis=1)
    frac = (xx[:, 1:-1] - xx[:, :-2]) / (xx[:, 2:] - xx[:, :-2])
    chord = hh[:, :-2] + frac * (hh[:, 2:] - hh[:, :-2])
    return (hh[:, 1:-1] < chord - 1e-12).any(axis=1)


def _chain(r, h, wavelength_m, nodes):
    p, n_edges = h.shape
    k = 2.0 * np.pi / wavelength_m
    diag = 1.0 / r[:, :-1] + 1.0 / r[:, 1:]  # M_mm
    m_h = diag * h  # M h, tridiagonal product
    m_h[:, 1:] -= h[:, :-1] / r[:, 1:-1]
    m_h[:, :-1] -= h[:, 1:] / r[:, 1:-1]
    scale = np.sqrt(k * diag / 2.0)  # s = t / scale: the diagonal of the Gaussian is 1
    lin_real = (k * np.exp(-3j * np.pi / 4) * m_h).real
    # the linear term moves the integrand's peak out by up to lin / (2 scale): widen the window
    window = 9.0 + 2.0 * np.maximum(0.0, lin_real / scale / 2.0).max(axis=1)
    x, w = leggauss(nodes)
    unit_nodes = 0.5 * (x + 1.0)
    s_nodes = window[:, None, None] * unit_nodes[None, None, :] / scale[:, :, None]  # (p, N, n)
    s_w = 0.5 * window[:, None, None] * w[None, None, :] / scale[:, :, None]
    hh = np.concatenate([np.zeros((p, 1)), h, np.zeros((p, 1))], axis=1)
    v = np.ones((p, 1), dtype=np.complex128)
    log_scale = np.zeros(p)
    prev_nodes = np.zeros((p, 1))
    prev_w = np.ones((p, 1))
    for m in range(1, n_edges + 2):
        cur_nodes = s_nodes[:, m - 1] if m <= n_edges else np.zeros((p, 1))
        dh = hh[:, m] - hh[:, m - 1]
        rm = r[:, m - 1]
        # The neighbour kernel exp(-j k dh^2/(2 rm) - j k C dh ds/rm - k ds^2/(2 rm)), ds = c_j -
        # p_i (this edge's node minus the previous one's), C = e^{-j pi/4}, split as
        # e^{j(phi0 - a c_j)} e^{j a p_i} exp(-a ds - k ds^2/(2 rm)), a = k dh/(sqrt(2) rm),
        # phi0 = -k dh^2/(2 rm): the phase factors are unit-modulus and separable, so only the
        # real magnitude is a full (n_prev x n_cur) exponential, and it is the very magnitude of
        # the unsplit kernel (so it overflows where that one did: the guard sees the same paths).
        a = (k * dh / (np.sqrt(2.0) * rm))[:, None]
        ds = cur_nodes[:, None, :] - prev_nodes[:, :, None]
        magnitude = ds * (k / (2 * rm))[:, None, None]
        magnitude += a[:, :, None]
        magnitude *= ds
        np.negative(magnitude, out=magnitude)
        np.exp(magnitude, out=magnitude)
        left = v * prev_w * np.exp(1j * a * prev_nodes)
        right = np.exp(1j * ((-k * dh * dh / (2 * rm))[:, None] - a * cur_nodes))
        # a complex row times a real matrix: two real batched products
        prod = np.matmul(np.stack([left.real, left.imag], axis=1), magnitude)
        v = (prod[:, 0] + 1j * prod[:, 1]) * right
        big = np.abs(v).max(axis=1)
        big = np.where(big > 0, big, 1.0)
        v /= big[:, None]
        log_scale += np.log(big)
        if m <= n_edges:
            prev_nodes, prev_w = cur_nodes, s_w[:, m - 1]
    value = v[:, 0] * np.exp(log_scale) * _C**n_edges
    pref = np.exp(1j * np.pi / 4 * n_edges) * np.sqrt(
        r.sum(axis=1) / (wavelength_m**n_edges * np.prod(r, axis=1))
    )
    return pref * value
