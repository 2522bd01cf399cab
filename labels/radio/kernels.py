"""Per-ray loops of the Monte-Carlo part, compiled with numba.

One batch of rays at a time: :func:`hit_coefficients` computes what each ray meets (the
P.2040 slab or Fresnel powers, :mod:`labels.radio.surface_power`), into arrays that
:func:`forward_step` and :func:`gather_step` read to split that power (``split_power``),
deposit and branch, and :func:`slab_tally` scores the receiver slab. Array-at-a-time numpy
spends more time on the temporaries of these few dozen operations per ray than Embree spends
casting the ray; a compiled loop does not. Random numbers come in as arrays drawn from the
caller's ``numpy.random.Generator``, so results do not depend on how the work is split.

Conventions: rays in the caster's local float32 frame; table arrays as in
:class:`labels.radio.surfaces.SurfaceTable`. Helpers called per ray take at most a couple of
arrays: with a dozen, numba reference-counts and zeroes them on every call, which cost more
than the arithmetic. The same holds for a tuple of arrays unpacked inside a loop, and for
arrays handed to a helper inlined into it: unpack once, before the loop.

numba's on-disk cache (``cache=True``) checks only the timestamp of the file that defines a
function, not of the files its callees come from: after editing :mod:`labels.radio.sampling`
or :mod:`labels.radio.surface_power` alone, the loops here would run their old cached builds.
Clear the cache (``find labels raytrace -name '*.nb[ic]' -delete``) or touch this file. (An
installed or upgraded whgen writes every file anew, so users never meet this.)
"""

from __future__ import annotations

import math

import numba

from .sampling import JIT_OPTIONS, lambertian, patch_side
from .surface_power import slab_power_tabulated, split_power

_jit = numba.njit(**JIT_OPTIONS)

#: Step past a surface before casting again (metres); raytrace.crossings.SELF_HIT_OFFSET_M.
OFFSET = 1e-4
#: Cosine above which an exit face is parallel to the entry face; raytrace.crossings.PARALLEL_COS.
PARALLEL = 0.999


@_jit
def _exit_along(dk, pk, lo, hi):
    """Distance along one axis to the box bound the direction points to (slab method)."""
    if dk > 0:
        return (hi - pk) / dk
    if dk < 0:
        return (lo - pk) / dk
    return 1e30


@_jit
def hit_coefficients(o, d, t, tri, depth, depth_limit, cast_chord, cast_parallel, surfaces, point,
                     side, r_pow, t_pow, chord, back):  # fmt: skip
    """What each ray ``i`` that hit (``tri[i] >= 0``) after ``depth[i] < depth_limit``
    surfaces meets there, written to the arrays (the other rows are left as they are).

    ``surfaces`` is the tuple of :func:`labels.radio.sbr.surface_args` (normals, materials,
    solids, sheet thicknesses, opaque flags, permittivities, reflection and slab tables,
    wavenumber, box bounds, box flags, transmission on, max_depth). Writes the hit point
    ``point`` (float64, local frame), the unit normal on the side the ray came from ``side``,
    the unpolarised |R|^2 ``r_pow`` and |T|^2 ``t_pow`` (P.2040 slab,
    :func:`~labels.radio.surface_power.slab_power_tabulated`; half-space Fresnel, tabulated,
    for opaque materials), the chord from a solid's entry to its exit ``chord`` (box solids
    from their bounds, others from ``cast_chord``; 0: none) and whether the ray came from
    behind the triangle ``back``.

    The one home of what a ray meets at a hit (how that power splits:
    :func:`~labels.radio.surface_power.split_power`); :func:`forward_step` and
    :func:`gather_step` read its arrays. ``surfaces`` is unpacked once, outside the loop:
    unpacked per ray (or passed per ray to an inlined helper), numba reference-counts its dozen
    arrays on every ray, which took more than half of the time (93 against 222 ns per ray on a
    depth-2 batch of the default warehouse, measured back to back).
    """
    (normal, material, solid, sheet_thickness, opaque, eta, reflection, slab_table, wavenumber,
     box_lo, box_hi, is_box, transmission, max_depth) = surfaces  # fmt: skip
    for i in range(len(tri)):
        tr = tri[i]
        if tr < 0 or depth[i] >= depth_limit:
            continue
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        nx, ny, nz = normal[tr, 0], normal[tr, 1], normal[tr, 2]
        dn = dx * nx + dy * ny + dz * nz
        bk = dn > 0
        sgn = -1.0 if bk else 1.0
        cos_i = abs(dn)
        px = o[i, 0] + t[i] * dx
        py = o[i, 1] + t[i] * dy
        pz = o[i, 2] + t[i] * dz
        m = material[tr]
        s = solid[tr]
        rp = 0.0
        tp = 0.0
        ch = 0.0
        if opaque[m]:
            rp = reflection[m, int(min(cos_i, 1.0) * (reflection.shape[1] - 1) + 0.5)]
        elif s < 0:
            rp, tp = slab_power_tabulated(slab_table, m, sheet_thickness[tr], cos_i, wavenumber)
        elif not bk:
            par = False
            ok = True
            if is_box[s]:
                ex = _exit_along(dx, px, box_lo[s, 0], box_hi[s, 0])
                ey = _exit_along(dy, py, box_lo[s, 1], box_hi[s, 1])
                ez = _exit_along(dz, pz, box_lo[s, 2], box_hi[s, 2])
                if ex <= ey and ex <= ez:
                    ch, par = ex, abs(nx) > PARALLEL
                elif ey <= ez:
                    ch, par = ey, abs(ny) > PARALLEL
                else:
                    ch, par = ez, abs(nz) > PARALLEL
                ch = max(ch, 0.0)
            else:
                ch = cast_chord[i]
                par = cast_parallel[i]
                ok = ch >= 0
            if ok:
                cos_t = math.sqrt(max(1.0 - (1.0 - cos_i * cos_i) / max(eta[m].real, 1.0), 0.0))
                thick = ch * (cos_i if par else cos_t)
                rp, tp = slab_power_tabulated(slab_table, m, max(thick, 1e-6), cos_i, wavenumber)
            else:
                ch = 0.0
        if not transmission or (s >= 0 and max_depth - depth[i] < 2):
            tp = 0.0  # (a solid is left through a second surface)
        point[i, 0], point[i, 1], point[i, 2] = px, py, pz
        side[i, 0], side[i, 1], side[i, 2] = sgn * nx, sgn * ny, sgn * nz
        r_pow[i] = rp
        t_pow[i] = tp
        chord[i] = ch
        back[i] = bk


@_jit
def arrival(dx, dy, dz):
    """``(cos az, sin az, elevation rad)`` of the arrival direction ``(dx, dy, dz)`` (unit,
    from the receiver towards where the wave comes from); a vertical arrival has azimuth 0."""
    h = math.sqrt(dx * dx + dy * dy)
    if h > 1e-12:
        return dx / h, dy / h, math.asin(min(max(dz, -1.0), 1.0))
    return 1.0, 0.0, math.asin(min(max(dz, -1.0), 1.0))


@_jit
def add_moments(moments, earliest, j, p, length, ca, sa, el):
    """Add one path of power ``p``, unfolded ``length`` (metres) and arrival ``(ca, sa, el)`` to
    row ``j`` of the channel sums ``moments`` (receivers, 6; the columns of
    labels.radio.channel.MOMENTS, lengths in metres)."""
    moments[j, 0] += p
    moments[j, 1] += p * length
    moments[j, 2] += p * length * length
    moments[j, 3] += p * ca
    moments[j, 4] += p * sa
    moments[j, 5] += p * el
    if length < earliest[j]:
        earliest[j] = length


@_jit
def mirror_or_through(mirror, px, py, pz, dx, dy, dz, sx, sy, sz, chord, in_solid):
    """Where a ray goes on from the hit point ``p`` (local frame) with direction ``d``:
    mirrored about the side's unit normal ``s`` and stepped off the surface, or straight on
    through (past the ``chord`` to a solid's exit, or the sheet). Returns the new point and
    direction, the surfaces met (1; 2 through a solid: its far face too) and the extra path
    length (metres: the chord inside a solid)."""
    if mirror:
        dn = dx * sx + dy * sy + dz * sz
        dx, dy, dz = dx - 2 * dn * sx, dy - 2 * dn * sy, dz - 2 * dn * sz
        return px + OFFSET * sx, py + OFFSET * sy, pz + OFFSET * sz, dx, dy, dz, 1, 0.0
    step = chord + OFFSET
    px, py, pz = px + step * dx, py + step * dy, pz + step * dz
    if in_solid:
        return px, py, pz, dx, dy, dz, 2, chord
    return px, py, pz, dx, dy, dz, 1, 0.0


@_jit
def forward_step(
    o, d, t, tri, u, v, w, launch_w, path, depth, plane_b, counted, diffuse, rand,
    point, side, r_pow, t_pow, chord, back, material, solid, scattering, plane, image_order,
    max_depth, roulette_weight, roulette_survival, splits, base, photons, out_o, out_d, out_w, out_lw, out_path, out_depth, out_plane, out_counted, out_diffuse,
):  # fmt: skip
    """One forward interaction per ray (what it meets: the arrays of :func:`hit_coefficients`,
    ``point`` to ``back``): photon deposit of the diffuse share, branch, roulette.

    ``rand`` is ``(4, n)`` uniform: roulette, branch, two for a diffuse direction. Rays that
    hit nothing or have met ``max_depth`` surfaces end. ``photons`` is the photon map's
    (depths, patch sides, columns) array (labels.radio.photon_map): each photon adds its
    power, and with channel sums (4 columns) ``power x length``, ``power x length^2`` and the
    shortest length (metres from the transmitter to the patch). Writes the surviving rays to the
    ``out_*`` arrays and returns their number.
    """
    k = 0
    channel = photons.shape[2] > 3
    for i in range(len(tri)):
        tr = tri[i]
        if tr < 0 or depth[i] >= max_depth:
            continue
        px, py, pz = point[i, 0], point[i, 1], point[i, 2]
        sx, sy, sz = side[i, 0], side[i, 1], side[i, 2]
        ch, bk = chord[i], back[i]
        spec, diff, tp = split_power(r_pow[i], t_pow[i], scattering[material[tr]])
        if diff > 0.0:  # the diffusely scattered share, whatever branch the ray takes
            ps = patch_side(tr, u[i], v[i], bk, splits, base)
            dep = depth[i]
            photons[dep, ps, 0] += w[i] * diff
            if channel:
                length = path[i] + t[i]
                photons[dep, ps, 1] += w[i] * diff * length
                photons[dep, ps, 2] += w[i] * diff * length * length
                if length < photons[dep, ps, 3]:
                    photons[dep, ps, 3] = length
        total = spec + diff + tp
        if total <= 0.0:
            continue
        nw = w[i] * total
        nlw = launch_w[i]
        if nw < roulette_weight * nlw:
            if rand[0, i] >= roulette_survival:
                continue
            nw /= roulette_survival
            nlw = nw
        x = rand[1, i] * total
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        is_spec = x < spec
        is_diff = (not is_spec) and x < spec + diff
        on_plane = plane[tr]
        nplane = plane_b[i] + (1 if is_spec and on_plane else 0)
        if is_diff:
            dx, dy, dz = lambertian(sx, sy, sz, rand[2, i], rand[3, i])
            px, py, pz = px + OFFSET * sx, py + OFFSET * sy, pz + OFFSET * sz
            extra_depth, extra_path = 1, 0.0
        else:
            px, py, pz, dx, dy, dz, extra_depth, extra_path = mirror_or_through(
                is_spec, px, py, pz, dx, dy, dz, sx, sy, sz, ch, solid[tr] >= 0
            )
        out_o[k, 0], out_o[k, 1], out_o[k, 2] = px, py, pz
        out_d[k, 0], out_d[k, 1], out_d[k, 2] = dx, dy, dz
        out_w[k] = nw
        out_lw[k] = nlw
        out_path[k] = path[i] + t[i] + extra_path
        out_depth[k] = depth[i] + extra_depth
        out_plane[k] = nplane
        out_counted[k] = counted[i] or is_diff or (is_spec and not on_plane) or nplane > image_order
        out_diffuse[k] = diffuse[i] or is_diff
        k += 1
    return k


@_jit
def gather_step(
    o, d, t, tri, u, v, w, owner, path, depth, rand, point, side, r_pow, t_pow, chord, normal,
    material, solid, scattering, max_depth, splits, base, radiance, acc, first, first_d,
    moments, earliest, out_o, out_d, out_w, out_owner, out_path, out_depth, out_first,
):  # fmt: skip
    """One gather interaction per ray (what it meets: the arrays of :func:`hit_coefficients`,
    computed where ``depth < max_depth - 1``, ``point`` to ``chord``): read the patch's
    diffuse radiance (photons that left room for this path, ``radiance[max_depth - 1 -
    depth, patch, 0]``, the photon map's radiance table) into ``acc[owner]``; go on specularly or through with probability equal to the
    power kept (weight unchanged); rays that hit nothing end. ``rand`` is ``(n,)``. Returns
    the number of rays written.

    With channel sums (the table's columns 1-3: radiance x length and x length^2 from the
    transmitter, the shortest length; ``moments`` (receivers, 6) and ``earliest``; (0, 0)
    and (0,) without), each read also adds the delay moments of the patch's photons shifted by
    this ray's length from the receiver, and the arrival direction ``first_d[first]`` the ray
    left the receiver along."""
    k = 0
    n_rad = radiance.shape[0]
    channel = moments.shape[0] > 0 and radiance.shape[2] > 3
    for i in range(len(tri)):
        tr = tri[i]
        if tr < 0:
            continue
        room = max_depth - 1 - depth[i]
        if room >= 0:
            bk = d[i, 0] * normal[tr, 0] + d[i, 1] * normal[tr, 1] + d[i, 2] * normal[tr, 2] > 0
            ps = patch_side(tr, u[i], v[i], bk, splits, base)
            row = min(room, n_rad - 1)
            rad = radiance[row, ps, 0]
            acc[owner[i]] += w[i] * rad
            if channel and rad > 0.0:
                j = owner[i]
                f = first[i]
                ca, sa, el = arrival(first_d[f, 0], first_d[f, 1], first_d[f, 2])
                lg = path[i] + t[i]  # receiver to patch
                rp = radiance[row, ps, 1]
                p = w[i] * rad
                moments[j, 0] += p
                moments[j, 1] += w[i] * (rp + lg * rad)
                moments[j, 2] += w[i] * (radiance[row, ps, 2] + 2.0 * lg * rp + lg * lg * rad)
                moments[j, 3] += p * ca
                moments[j, 4] += p * sa
                moments[j, 5] += p * el
                e = radiance[row, ps, 3] + lg
                if e < earliest[j]:
                    earliest[j] = e
        if room <= 0:
            continue
        px, py, pz = point[i, 0], point[i, 1], point[i, 2]
        sx, sy, sz = side[i, 0], side[i, 1], side[i, 2]
        ch = chord[i]
        spec, _, tp = split_power(r_pow[i], t_pow[i], scattering[material[tr]])
        x = rand[i]
        if x >= spec + tp:
            continue
        px, py, pz, dx, dy, dz, extra_depth, extra_path = mirror_or_through(
            x < spec, px, py, pz, d[i, 0], d[i, 1], d[i, 2], sx, sy, sz, ch, solid[tr] >= 0
        )
        out_o[k, 0], out_o[k, 1], out_o[k, 2] = px, py, pz
        out_d[k, 0], out_d[k, 1], out_d[k, 2] = dx, dy, dz
        out_w[k] = w[i]
        out_owner[k] = owner[i]
        out_first[k] = first[i]
        out_path[k] = path[i] + t[i] + extra_path
        out_depth[k] = depth[i] + extra_depth
        k += 1
    return k


@_jit
def slab_tally(o, d, t, tri, w, path, scored, escape, z_lo, z_hi, x0, y0, cell, nx, ny,
               piece_cells, power, moments, earliest):  # fmt: skip
    """Track-length scoring of segments in the receiver slab (see receiver_plane): for the rays
    where ``scored``, the part of ``o + s d``, ``0 <= s <= t`` (``escape`` where ``tri < 0``)
    inside ``z_lo <= z <= z_hi``, in pieces at most ``piece_cells`` cells long in plan, adds
    ``w * piece length`` to the cell of the piece's midpoint. With channel sums (``moments``
    (cells, 6), ``earliest`` (cells); shape (0, 0) and (0,) without) each piece also adds its
    unfolded length ``path + s`` and arrival direction ``-d``. Returns the pieces scored."""
    count = 0
    channel = moments.shape[0] > 0
    for i in range(len(w)):
        if not scored[i]:
            continue
        length = escape if tri[i] < 0 else t[i]
        oz = o[i, 2]
        dz = d[i, 2]
        if abs(dz) < 1e-7:
            if oz < z_lo or oz > z_hi:
                continue
            t0, t1 = 0.0, length
        else:
            ta = (z_lo - oz) / dz
            tb = (z_hi - oz) / dz
            t0 = max(min(ta, tb), 0.0)
            t1 = min(max(ta, tb), length)
        if t1 <= t0:
            continue
        track = t1 - t0
        plan = track * math.sqrt(max(1.0 - dz * dz, 0.0))
        pieces = max(int(math.ceil(plan / (piece_cells * cell))), 1)
        piece = track / pieces
        ca, sa, el = arrival(-d[i, 0], -d[i, 1], -dz)
        for p in range(pieces):
            tm = t0 + (p + 0.5) * piece
            col = math.floor((o[i, 0] + tm * d[i, 0] - x0) / cell)
            row = math.floor((o[i, 1] + tm * d[i, 1] - y0) / cell)
            if 0 <= col < nx and 0 <= row < ny:
                j = row * nx + col
                power[j] += w[i] * piece
                if channel:
                    add_moments(moments, earliest, j, w[i] * piece, path[i] + tm, ca, sa, el)
                count += 1
    return count
