"""Shoot-and-bounce (SBR): the forward rays of the Monte-Carlo part.

Rays leave the transmitter on a randomly rotated spherical Fibonacci lattice, each carrying
``1 / N`` of the transmit power (times the antenna gain in its direction; the solid angle
``4 pi / N``). At each surface a ray meets, the power splits three ways
(:func:`labels.radio.surface_power.split_power`): specular reflection, diffuse scattering
into the Lambertian lobe, transmission straight through the slab or solid. The ray samples
one branch with probability proportional to its power and its weight is multiplied by
the power kept in all (unbiased: each branch's expected weight is its power); rays below
:data:`ROULETTE_WEIGHT` of their launch weight play Russian roulette. Depth counts the
surfaces met, as Sionna RT's ``max_depth`` does: crossing a closed solid meets two.

Two estimators take what the rays carry:

* the receiver slab (:mod:`labels.radio.receiver_plane`) scores the paths without any diffuse
  event that the deterministic mechanisms do not already carry (a path is *counted* once it
  has reflected off anything but the image method's planes, or off those more often than
  ``image_order``; transmission alone is the direct path);
* the photon map (:mod:`labels.radio.photon_map`) gets, at every surface met, the power the ray
  would scatter diffusely there; the final gather (:mod:`labels.radio.gather`) turns it into
  the power of every path with a diffuse event.

Stages per depth: cast -> score -> what each ray meets (exits of non-box solids, coefficients:
:func:`coefficients`) -> photons, branch, roulette (one compiled loop,
:func:`labels.radio.kernels.forward_step`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from labels.electromagnetics import wavelength_m
from raytrace import PARALLEL_COS, SELF_HIT_OFFSET_M, GridSpec

from . import kernels
from .common import tx_gain
from .photon_map import PhotonMap
from .receiver_plane import RX_SLAB_CELLS, ReceiverSlab
from .surfaces import SurfaceTable

#: Rays whose weight falls below this fraction of their launch weight play Russian roulette:
#: they survive with probability ROULETTE_SURVIVAL and their weight is divided by it (unbiased).
#: Measured when they were chosen, on the default warehouse (2e6 rays, two seeds): 1e-4 / 0.2
#: casts 14.2 M rays for a NLOS noise of 0.44 / 2.81 dB (median / p95), 0.05 / 0.5 casts 11.1 M
#: for 0.46 / 2.75 dB, 0.1 / 0.5 10.6 M for 0.48 / 3.07 dB; the median map moves by under
#: 0.1 dB. (The model has changed since: bench/bench_radio.py now gives 11.6 M casts and
#: 0.42-0.43 / 2.73-2.86 dB at 0.05 / 0.5, on two machines whose Embree kernels differ.)
ROULETTE_WEIGHT = 0.05
ROULETTE_SURVIVAL = 0.5

_OFFSET = np.float32(SELF_HIT_OFFSET_M)


def fibonacci_sphere(n: int, start: int = 0, step: int = 1) -> np.ndarray:
    """Points ``start, start + step, ...`` of the ``n``-point spherical Fibonacci lattice
    (nearly uniform unit vectors), (len, 3)."""
    i = np.arange(start, n, step) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random 3 x 3 rotation (QR of a Gaussian matrix, sign-fixed)."""
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


@dataclass(eq=False)
class Rays:
    """Live forward rays, in the caster's local float32 frame.

    Attributes (``n`` rays)
    ----------
    origin, direction : (n, 3) float32
    weight : (n,) float64, fraction of the transmit power (antenna gain included)
    launch_weight : (n,) float64, the weight Russian roulette compares against
    path_m : (n,) float64, unfolded length travelled so far, metres
    depth : (n,) int64, surfaces met so far
    plane_bounces : (n,) int64, specular reflections off the image method's planes
    counted : (n,) bool, the path is not one the deterministic mechanisms carry
    diffuse : (n,) bool, the path has scattered diffusely
    """

    origin: np.ndarray
    direction: np.ndarray
    weight: np.ndarray
    launch_weight: np.ndarray
    path_m: np.ndarray
    depth: np.ndarray
    plane_bounces: np.ndarray
    counted: np.ndarray
    diffuse: np.ndarray

    def take(self, idx) -> Rays:
        return Rays(*(getattr(self, f.name)[idx] for f in fields(self)))

    def head(self, k: int) -> Rays:
        """The first ``k`` rays (views, no copy)."""
        return Rays(*(getattr(self, f.name)[:k] for f in fields(self)))

    @classmethod
    def empty(cls, n: int) -> Rays:
        f32, f64, i64 = np.float32, np.float64, np.int64
        return cls(np.empty((n, 3), f32), np.empty((n, 3), f32), np.empty(n, f64),
                   np.empty(n, f64), np.empty(n, f64), np.empty(n, i64), np.empty(n, i64),
                   np.empty(n, bool), np.empty(n, bool))  # fmt: skip

    def __len__(self) -> int:
        return len(self.weight)


def launch(tx, n: int, local_origin_m, rotation, chunk: int = 0, chunks: int = 1) -> Rays:
    """Rays ``chunk, chunk + chunks, ...`` of an ``n``-ray Fibonacci lattice rotated by
    ``rotation`` (3 x 3), each carrying ``1 / n`` of the transmit power (antenna included)."""
    d = np.einsum("ij,kj->ik", fibonacci_sphere(n, chunk, chunks), rotation)
    n_chunk = len(d)
    w = tx_gain(tx, d) / n
    o = np.asarray(tx.position_m, dtype=np.float64) - local_origin_m
    return Rays(
        origin=np.broadcast_to(o.astype(np.float32), (n_chunk, 3)).copy(),
        direction=d.astype(np.float32),
        weight=w,
        launch_weight=w.copy(),
        path_m=np.zeros(n_chunk),
        depth=np.zeros(n_chunk, dtype=np.int64),
        plane_bounces=np.zeros(n_chunk, dtype=np.int64),
        counted=np.zeros(n_chunk, dtype=bool),
        diffuse=np.zeros(n_chunk, dtype=bool),
    )


def free_slab_height_m(caster, grid: GridSpec, height_m: float, rx_valid) -> np.ndarray:
    """(ny * nx,) metres of each cell's receiver slab (centred on its centre at ``height_m``)
    that lies outside solids, from one upward and one downward cast per valid cell."""
    half = 0.5 * RX_SLAB_CELLS * grid.cell_size_m
    x, y = grid.cell_centers_m()
    out = np.zeros(x.size)
    idx = np.flatnonzero(np.asarray(rx_valid).ravel())
    if not len(idx):
        return out
    p = np.stack([x.ravel()[idx], y.ravel()[idx], np.full(len(idx), height_m)], axis=1)
    o = (p - caster.local_origin_m).astype(np.float32)
    reach = []
    for dz in (1.0, -1.0):
        d = np.tile(np.array([0.0, 0.0, dz], np.float32), (len(idx), 1))
        t, tri = caster.intersect_local(o, d, np.full(len(idx), half, np.float32))
        reach.append(np.where(tri >= 0, np.minimum(t, half), half))
    out[idx] = reach[0] + reach[1]
    return out


def solid_exits(caster, surf: SurfaceTable, origin, direction, t, tri, depth=None,
                depth_limit=None):  # fmt: skip
    """Chord to the exit and whether the exit face is parallel to the entry face, for rays
    entering closed solids that are not boxes (boxes are handled in the kernels); -1 where
    there is none. Rays with ``depth >= depth_limit`` are skipped (-1): the kernel does not
    read their chord, so their exit is not cast. Returns ``(chord (n,) float64, parallel (n,)
    bool)``."""
    n = len(tri)
    chord = np.full(n, -1.0)
    parallel = np.zeros(n, dtype=bool)
    if surf.is_box.all():
        return chord, parallel
    hit = tri >= 0
    if depth is not None and depth_limit is not None:
        hit &= np.asarray(depth) < depth_limit
    tri_ok = np.maximum(tri, 0)
    s = np.where(hit, surf.solid[tri_ok], -1)
    dn = np.einsum("ij,ij->i", direction, surf.normal[tri_ok])
    need = np.flatnonzero(
        (s >= 0) & ~surf.is_box[np.maximum(s, 0)] & ~surf.opaque[surf.material[tri_ok]] & (dn < 0)
    )
    if not len(need):
        return chord, parallel
    d = direction[need]
    start = origin[need] + (t[need, None] + _OFFSET) * d
    t_exit, tri_exit = caster.intersect_local(start.astype(np.float32), d)
    exit_tri = np.maximum(tri_exit, 0)
    n_out = surf.normal[exit_tri]
    ok = (tri_exit >= 0) & (surf.solid[exit_tri] == s[need]) & (np.einsum("ij,ij->i", d, n_out) > 0)
    chord[need] = np.where(ok, t_exit + SELF_HIT_OFFSET_M, -1.0)
    parallel[need] = np.einsum("ij,ij->i", surf.normal[tri[need]], n_out) < -PARALLEL_COS
    return chord, parallel


@dataclass(eq=False)
class Hits:
    """What each ray met (``n`` rays), from :func:`kernels.hit_coefficients`; rows of rays
    that hit nothing (or were not asked for) are undefined.

    Attributes
    ----------
    point, side : (n, 3) float64, local frame / unit normal on the side the ray came from
    reflected, transmitted : (n,) float64, unpolarised |R|^2 and |T|^2
    chord : (n,) float64, metres from a solid's entry to its exit (0 elsewhere)
    back : (n,) bool, the ray came from behind the triangle's normal
    """

    point: np.ndarray
    side: np.ndarray
    reflected: np.ndarray
    transmitted: np.ndarray
    chord: np.ndarray
    back: np.ndarray


def surface_args(surf: SurfaceTable, config) -> tuple:
    """The tuple of arrays and numbers :func:`labels.radio.kernels.hit_coefficients` reads."""
    return (surf.normal, surf.material, surf.solid, surf.sheet_thickness_m, surf.opaque,
            surf.eta, surf.reflection_table, surf.slab_table,
            2 * np.pi / wavelength_m(surf.frequency_hz), surf.box_lo, surf.box_hi, surf.is_box,
            bool(config.transmission), int(config.max_depth))  # fmt: skip


def coefficients(caster, surf: SurfaceTable, config, origin, direction, t, tri, depth,
                 depth_limit=None) -> Hits:  # fmt: skip
    """What every ray that hit after fewer than ``depth_limit`` surfaces (default: any)
    meets: non-box solids' exits by cast, the rest in the compiled kernel. The forward and
    gather loops branch on these arrays; tests compare them with the vectorised formulas."""
    n = len(tri)
    limit = np.iinfo(np.int64).max if depth_limit is None else int(depth_limit)
    cast_chord, cast_parallel = solid_exits(caster, surf, origin, direction, t, tri, depth, limit)
    out = Hits(np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty(n), np.empty(n),
               np.empty(n, bool))  # fmt: skip
    kernels.hit_coefficients(origin, direction, t, tri, depth, limit, cast_chord,
                             cast_parallel, surface_args(surf, config), out.point, out.side,
                             out.reflected, out.transmitted, out.chord, out.back)  # fmt: skip
    return out


def forward_pass(caster, tx, grid: GridSpec, config, surf: SurfaceTable, photons: PhotonMap,
                 rng, free_height_m, rotation, chunk=0, chunks=1) -> ReceiverSlab:  # fmt: skip
    """Trace one chunk of the forward rays (see :func:`launch`): fill ``photons``, and return
    the receiver slab with the power of the counted paths without a diffuse event (and their
    channel sums where ``photons`` keeps them)."""
    origin = caster.local_origin_m
    slab = ReceiverSlab(grid, config.rx_height_m, origin, free_height_m, photons.channel)
    rays = launch(tx, config.sbr_rays, origin, rotation, chunk, chunks)
    while len(rays):
        t, tri, u, v = caster.intersect_local(rays.origin, rays.direction, barycentric=True)
        slab.add(rays.origin, rays.direction, t, tri, rays.weight, rays.path_m,
                 rays.counted & ~rays.diffuse)  # fmt: skip
        hits = coefficients(caster, surf, config, rays.origin, rays.direction, t, tri,
                            rays.depth, config.max_depth)  # fmt: skip
        out = Rays.empty(len(rays))
        k = kernels.forward_step(
            rays.origin, rays.direction, t, tri, u, v, rays.weight, rays.launch_weight,
            rays.path_m, rays.depth, rays.plane_bounces, rays.counted, rays.diffuse,
            rng.random((4, len(rays))), hits.point, hits.side, hits.reflected,
            hits.transmitted, hits.chord, hits.back, surf.material, surf.solid,
            surf.scattering, surf.plane, config.image_order, config.max_depth, ROULETTE_WEIGHT,
            ROULETTE_SURVIVAL, photons.splits, photons.base, photons.writable().photons, out.origin,
            out.direction, out.weight, out.launch_weight, out.path_m, out.depth,
            out.plane_bounces, out.counted, out.diffuse,
        )  # fmt: skip
        rays = out.head(k)
    return slab
