"""The Monte-Carlo part of the radio map, as named stages.

forward rays (specular paths to the receiver slab; photons on the surfaces) -> final gather
(every path with a diffuse event) -> local mean over the ``local_mean_m`` window.
"""

from __future__ import annotations

import numpy as np

from labels.electromagnetics import wavelength_m
from raytrace import GridSpec

from .gather import gather_diffuse
from .local_mean import local_mean, pool_mask, upward_clearance_m
from .parallel import parallel_map
from .photon_map import PhotonMap
from .sbr import forward_pass, free_slab_height_m, random_rotation

#: The forward rays are traced as this many interleaved sub-lattices, each with its own random
#: stream, photon map and receiver slab, summed in order: the result is the same whether they
#: run one after the other or in parallel threads.
MC_CHUNKS = 2


def pool_radius_cells(window_m: float, cell_size_m: float) -> int:
    """Half-width in cells of the square window of side about ``window_m`` (0: no pooling)."""
    return max(int(round((window_m / cell_size_m - 1.0) / 2.0)), 0)


def multipath_gain(scene, tx, grid: GridSpec, config, surfaces, rng, rx, valid, threads=1,
                   channel=None):  # fmt: skip
    """(specular, diffuse): each (ny * nx,) linear path gain of the Monte-Carlo paths.

    ``threads`` (>= 1) runs the forward chunks and the gather batches in parallel (Embree and
    the compiled loops release the GIL); the result does not depend on it. ``channel``, a
    :class:`labels.radio.channel.ChannelSums`, gets the delays and arrival directions of
    both, with the same local mean as the power.
    """
    n = grid.nx * grid.ny
    specular, diffuse = np.zeros(n), np.zeros(n)
    if not (config.sbr_rays and config.max_depth):
        return specular, diffuse
    caster = scene.caster
    photons = PhotonMap(scene.mesh.triangles(), config.max_depth, channel is not None)
    rotation = random_rotation(rng)
    streams = rng.spawn(MC_CHUNKS + 1)
    free = free_slab_height_m(caster, grid, config.rx_height_m, valid)
    # chunk 0 fills ``photons`` itself, the others their own maps, added in order after
    chunk_maps = [photons] + [photons.empty_like() for _ in range(MC_CHUNKS - 1)]

    def trace(c):
        return forward_pass(caster, tx, grid, config, surfaces, chunk_maps[c], streams[c],
                            free, rotation, c, MC_CHUNKS)  # fmt: skip

    slabs = parallel_map(trace, range(MC_CHUNKS), threads)
    for m in chunk_maps[1:]:
        photons.add(m)
    power = np.sum([s.power for s in slabs], axis=0)
    radius = pool_radius_cells(config.local_mean_m, grid.cell_size_m)
    clearance = upward_clearance_m(caster, rx, valid) if radius else None
    mask = pool_mask(clearance, grid.shape, radius) if radius else None
    scale = wavelength_m(config.frequency_hz) ** 2 / (4.0 * np.pi)
    volume = grid.cell_size_m**2 * free

    def pooled(values, weights):
        return local_mean(values, weights, clearance, grid.shape, radius, mask)

    specular = scale * pooled(power, volume)
    if channel is not None:
        moments = np.sum([s.moments for s in slabs], axis=0)
        channel.add_moments(scale * pooled(moments.T, volume),
                            np.min([s.earliest_m for s in slabs], axis=0))  # fmt: skip
    if surfaces.scattering.any():
        idx = np.flatnonzero(valid)
        gain, moments, earliest = gather_diffuse(caster, surfaces, photons, rx[idx], config,
                                                 streams[MC_CHUNKS], threads)  # fmt: skip
        diffuse[idx] = gain
        ones = valid.astype(np.float64)
        diffuse = pooled(diffuse, ones)
        if channel is not None:
            full = np.zeros((6, n))
            full[:, idx] = moments.T
            first = np.full(n, np.inf)
            first[idx] = earliest
            channel.add_moments(pooled(full, ones), first)
    return specular, diffuse
