"""Specular reflections off the room's planes by the image method (deterministic).

For a sequence of planes ``p1 .. pk`` the transmitter is mirrored in each in turn; the
reflection points follow by intersecting the line from the last image to the receiver with
``pk``, then back through the earlier images. Each leg carries the P.2040 slab transmission of
what it crosses; each bounce the specular share ``(1 - S^2) |R|^2`` of the plane's material.
A path meets at most ``max_depth`` surfaces: its ``k`` reflections and what its legs cross.
"""

from __future__ import annotations

import itertools

import numpy as np

from labels.electromagnetics import fresnel_reflection, unpolarised_power
from labels.materials import get_material

from .common import path_gain, unit
from .parallel import parallel_map
from .transmission import path_transmission, surfaces_met

#: Leg ends on a plane are pulled this far off it, so the plane's own solid is not "crossed".
PLANE_CLEARANCE_M = 2e-3


def plane_sequences(n_planes: int, order: int):
    """Every sequence of 1..order plane indices without immediate repeats."""
    for k in range(1, order + 1):
        for seq in itertools.product(range(n_planes), repeat=k):
            if all(a != b for a, b in zip(seq, seq[1:])):
                yield seq


def mirror(points, plane):
    p = np.array(points, dtype=np.float64, copy=True)
    p[..., plane.axis] = 2.0 * plane.position_m - p[..., plane.axis]
    return p


def image_paths(scene, tx, rx, config, eta_table, opaque, channel=None, threads=1):
    """Sum over all plane sequences up to ``config.image_order``.

    Returns gain (n,) and field (n,) complex, summed over the sequences. ``channel`` (a
    :class:`labels.radio.channel.ChannelSums`) gets each image path as a deterministic
    component: its unfolded length, arriving from the direction of its image source.
    ``threads`` (>= 1) traces the sequences in parallel; the result does not depend on it.
    """
    n = len(rx)
    gain = np.zeros(n)
    field = np.zeros(n, dtype=np.complex128)
    planes = scene.planes
    if not planes or config.image_order == 0:
        return gain, field
    lo, hi = (np.asarray(b, dtype=np.float64) for b in scene.bounds_m)
    eta_plane = [
        get_material(p.material).relative_permittivity(config.frequency_hz) for p in planes
    ]
    # The effective-roughness split: a plane reflects (1 - S^2) of |R|^2 specularly (field
    # factor sqrt(1 - S^2)); the scattered S^2 |R|^2 is the shoot-and-bounce part's.
    s_plane = [
        get_material(p.material).scattering_coefficient
        if config.scattering_coefficient is None
        else config.scattering_coefficient
        for p in planes
    ]
    tx_pos = np.asarray(tx.position_m, dtype=np.float64)

    def one_sequence(seq):
        """One plane sequence's paths: ``(receivers (k,) int, gain (k,), field (k,) complex,
        unfolded_m (k,), towards_image (k, 3) or None without ``channel``)``, or None where no
        receiver has one."""
        images = [tx_pos]
        for i in seq:
            images.append(mirror(images[-1], planes[i]))
        valid = np.ones(n, dtype=bool)
        target = rx
        points = []
        for j in range(len(seq) - 1, -1, -1):
            plane = planes[seq[j]]
            src = np.broadcast_to(images[j + 1], target.shape)
            denom = target[:, plane.axis] - src[:, plane.axis]
            with np.errstate(divide="ignore", invalid="ignore"):
                s = (plane.position_m - src[:, plane.axis]) / denom
            valid &= (s > 0) & (s < 1)
            s = np.where(valid, s, 0.5)
            point = src + s[:, None] * (target - src)
            inside = ((point >= lo - 1e-9) & (point <= hi + 1e-9)).all(axis=1)
            valid &= inside
            points.insert(0, point)
            target = point
        if not valid.any():
            return None
        idx = np.flatnonzero(valid)
        chain = [np.broadcast_to(tx_pos, (len(idx), 3))] + [p[idx] for p in points] + [rx[idx]]
        power = np.ones(len(idx))
        fld = np.ones(len(idx), dtype=np.complex128)
        # every path meets at most max_depth surfaces: its reflections, and what its legs cross
        room = np.full(len(idx), config.max_depth - len(seq))
        for a, b in zip(chain[:-1], chain[1:]):
            alive = np.flatnonzero((power > 0) & (room >= 0))
            if not len(alive):
                break
            d, _ = unit(b[alive] - a[alive])
            start = a[alive] + PLANE_CLEARANCE_M * d
            end = b[alive] - PLANE_CLEARANCE_M * d
            cross = scene.caster.crossings(
                start, end, stop_materials=opaque, max_hits=int(room[alive].max()) + 1
            )
            pw, fl = path_transmission(cross, eta_table, config.frequency_hz,
                                       enabled=config.transmission, max_surfaces=room[alive],
                                       sheet_thickness_m=scene.sheet_thickness_table)  # fmt: skip
            room[alive] -= surfaces_met(cross)
            power[alive] *= pw
            fld[alive] *= fl
        power[room < 0] = 0.0
        fld[power == 0] = 0.0
        for j, i in enumerate(seq):
            plane = planes[i]
            d_in, _ = unit(chain[j + 1] - chain[j])
            cos_t = np.abs(d_in[:, plane.axis])
            r_te, r_tm = fresnel_reflection(eta_plane[i], cos_t)
            specular = 1.0 - s_plane[i] ** 2
            power *= specular * unpolarised_power(r_te, r_tm)
            fld *= np.sqrt(specular) * (r_tm if plane.axis == 2 else r_te)  # vertical pol.
        # The unfolded path: length |last image - rx|, leaving along the first leg.
        first_dir, _ = unit(chain[1] - chain[0])
        _, unfolded_m = unit(rx[idx] - images[-1])
        g_path, f_path = path_gain(tx, first_dir, unfolded_m, config.frequency_hz)
        towards_image = unit(images[-1] - rx[idx])[0] if channel is not None else None
        return idx, g_path * power, f_path * fld, unfolded_m, towards_image

    # the sequences run on threads (Embree's casts and numpy's large loops release the GIL);
    # their sums are taken in sequence order, so the result does not depend on ``threads``
    sequences = list(plane_sequences(len(planes), config.image_order))
    for found in parallel_map(one_sequence, sequences, threads):
        if found is None:
            continue
        idx, g, f, unfolded_m, towards_image = found
        gain[idx] += g
        field[idx] += f
        if channel is not None:
            channel.add_paths(g, unfolded_m, towards_image, idx, deterministic=True)
    return gain, field
