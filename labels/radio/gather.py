"""Final gather: every path that scatters diffusely, seen from the receivers.

The power an isotropic receiver gets from a field of radiance ``L(omega)`` is
``lambda^2 / (4 pi) * integral L dOmega`` (``integral L dOmega`` is the power density). Each
valid receiver looks in ``gather_rays`` directions, stratified over the sphere (a spherical
Fibonacci set, randomly shifted per receiver), so ``integral L dOmega ~ 4 pi mean(L)``.
Where a gather ray meets a surface it reads the diffuse radiance of that patch side from the
photon map, restricted to photons whose depth leaves room for this path's remaining
interactions; then it goes on specularly or through the surface with probability equal to the
power kept (weight unchanged: Russian roulette at every surface) and reads again at the next.
This counts each path with at least one diffuse event once, at its diffuse event nearest the
receiver; the forward tally counts the paths with none.
"""

from __future__ import annotations

import numpy as np

from labels.electromagnetics import wavelength_m

from . import kernels
from .parallel import parallel_map
from .photon_map import PhotonMap
from .sampling import fibonacci_directions
from .sbr import coefficients

#: Receivers gathered per batch (bounds memory at GATHER_BATCH * gather_rays rays).
GATHER_BATCH = 4096

#: Golden-ratio step of the spherical Fibonacci set.
_GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)


def stratified_sphere(n_points: int, k: int, rng) -> np.ndarray:
    """(n_points * k, 3) float32: ``k`` directions per point, a spherical Fibonacci set with an
    independent random shift (in both lattice coordinates) per point."""
    shift_z = rng.random(n_points)
    shift_phi = rng.random(n_points)
    out = np.empty((n_points * k, 3), np.float32)
    fibonacci_directions(shift_z, shift_phi, k, _GOLDEN, out)
    return out


def gather_diffuse(caster, surf, photons: PhotonMap, rx_points, config, rng, threads=1):
    """(n,) path gain of the diffusely scattered paths at ``rx_points`` (n, 3), metres.

    Receivers are gathered in batches of :data:`GATHER_BATCH`, each with its own random stream
    spawned from ``rng``, on ``threads`` threads (the result does not depend on it).

    Returns ``(gain (n,), moments (n, 6), earliest_m (n,))``: where ``photons`` keeps channel
    sums, the path-gain-weighted sums of :func:`labels.radio.kernels.add_moments` (lengths in
    metres) and the shortest diffuse path; (0, 0) and (0,) arrays otherwise.
    """
    n = len(rx_points)
    out = np.zeros(n)
    channel = photons.channel
    moments = np.zeros((n, 6) if channel else (0, 0))
    earliest = np.full(n if channel else 0, np.inf)
    radiance = photons.radiance_table(config.max_depth - 1)
    starts = list(range(0, n, GATHER_BATCH))
    streams = rng.spawn(len(starts))

    def batch(b):
        start = starts[b]
        pts = np.asarray(rx_points[start : start + GATHER_BATCH], dtype=np.float64)
        part = slice(start, start + len(pts))
        g, mom, first = _gather_batch(caster, surf, photons, radiance, pts, config, streams[b])
        out[part] = g
        if channel:
            moments[part] = mom
            earliest[part] = first

    parallel_map(batch, range(len(starts)), threads)
    return out, moments, earliest


def _gather_batch(caster, surf, photons, radiance, pts, config, rng):
    """Path gain (m,) of the diffuse paths at the receivers ``pts`` (m, 3), and their channel
    sums (see :func:`gather_diffuse`)."""
    k = config.gather_rays
    m = len(pts)
    o = np.repeat((pts - caster.local_origin_m).astype(np.float32), k, axis=0)
    d = stratified_sphere(m, k, rng)
    first_d = d  # the direction each gather chain left its receiver along: its arrival
    first = np.arange(m * k, dtype=np.int64)
    w = np.full(m * k, 1.0 / k)
    owner = np.repeat(np.arange(m, dtype=np.int64), k)
    path = np.zeros(m * k)
    depth = np.zeros(m * k, dtype=np.int64)
    acc = np.zeros(m)  # sum of weight * radiance: the mean radiance seen by each receiver
    channel = photons.channel
    moments = np.zeros((m, 6) if channel else (0, 0))
    earliest = np.full(m if channel else 0, np.inf)
    while len(w):
        t, tri, u, v = caster.intersect_local(o, d, barycentric=True)
        # rays after max_depth - 1 surfaces read the photon map and end: nothing to meet
        hits = coefficients(caster, surf, config, o, d, t, tri, depth, config.max_depth - 1)
        nn = len(w)
        out_o, out_d = np.empty((nn, 3), np.float32), np.empty((nn, 3), np.float32)
        out_w, out_owner = np.empty(nn), np.empty(nn, np.int64)
        out_path, out_depth = np.empty(nn), np.empty(nn, np.int64)
        out_first = np.empty(nn, np.int64)
        kk = kernels.gather_step(
            o, d, t, tri, u, v, w, owner, path, depth, rng.random(nn), hits.point, hits.side,
            hits.reflected, hits.transmitted, hits.chord, surf.normal, surf.material,
            surf.solid, surf.scattering, config.max_depth, photons.splits, photons.base, radiance, acc, first, first_d, moments, earliest, out_o, out_d, out_w, out_owner, out_path, out_depth, out_first,
        )  # fmt: skip
        o, d, w, owner = out_o[:kk], out_d[:kk], out_w[:kk], out_owner[:kk]
        path, depth, first = out_path[:kk], out_depth[:kk], out_first[:kk]
    # integral L dOmega = 4 pi mean(L); the receiver gets lambda^2 / (4 pi) of that
    scale = wavelength_m(config.frequency_hz) ** 2
    return scale * acc, scale * moments, earliest
