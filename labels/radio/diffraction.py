"""Diffraction into the shadows: over the obstacle tops and around their other edges.

Two disjoint sets of paths, so nothing is counted twice:

* over the tops (:mod:`labels.radio.over_the_top`): the knife edges of the height profile
  between transmitter and receiver, every top edge of the obstacles in a row at once (exact
  multiple knife-edge integral);
* around the edges (:mod:`labels.radio.wedge_diffraction`): first-order UTD on every other
  convex edge (vertical and lower edges) of the solids on the direct path.

Both only for receivers without line of sight, and both skip what cannot matter against the
receiver's power from the other mechanisms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from raytrace import GridSpec, Wedges, wedges

from .over_the_top import over_the_top_gain
from .profile import height_map_m, profile_grid
from .wedge_diffraction import around_edges_gain, top_edges


@dataclass(frozen=True, eq=False)
class DiffractionScene:
    """What diffraction needs of a scene, built once for all transmitters.

    Attributes
    ----------
    heights : (ny', nx') float64, metres: the height map on ``profile_grid``
    profile_grid : GridSpec
    wedges : Wedges, the candidate (non-top) wedges, sorted by solid
    wedge_start, wedge_count : (ns,) int64, each solid's wedges in ``wedges``
    eta, scattering : (m,) permittivity and scattering coefficient of each wedge's material
    """

    heights: np.ndarray
    profile_grid: GridSpec
    wedges: Wedges
    wedge_start: np.ndarray
    wedge_count: np.ndarray
    eta: np.ndarray
    scattering: np.ndarray


def prepare(scene, grid: GridSpec, points, surfaces) -> DiffractionScene:
    """Height map over the receivers and ``points`` (transmitters), and the candidate wedges."""
    pgrid = profile_grid(scene, grid, points)
    w = wedges(scene.mesh)
    nz = surfaces.normal[:, 2]
    w = w.take(np.flatnonzero(~top_edges(w, nz[w.triangle0], nz[w.trianglen])))
    w = w.take(np.argsort(w.solid, kind="stable"))
    ns = int(scene.mesh.solid.max(initial=-1)) + 1
    count = np.bincount(w.solid, minlength=ns).astype(np.int64)
    start = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
    mat = surfaces.material[w.triangle0].astype(np.intp)
    return DiffractionScene(height_map_m(scene, pgrid), pgrid, w, start, count,
                            surfaces.eta[mat], surfaces.scattering[mat])  # fmt: skip


def diffraction_gain(prep: DiffractionScene, scene, tx, rx, cross, other_gain, frequency_hz,
                     channel=None, threads=1):  # fmt: skip
    """``(tops, edges)``: (n,) path gains over the tops and around the edges (0 with line of
    sight). ``cross`` are the direct paths' crossings, ``other_gain`` (n,) the receivers'
    power from the other mechanisms; ``channel`` (ChannelSums or None) gets every path's
    length and arrival direction; ``threads`` (>= 1) share the work, the result does not
    depend on it."""
    n = len(rx)
    tops = np.zeros(n)
    nlos = np.flatnonzero(~cross.clear())
    if len(nlos):
        tops[nlos] = over_the_top_gain(prep.heights, prep.profile_grid, tx, rx, nlos,
                                       other_gain, frequency_hz, channel, threads)  # fmt: skip
    edges = around_edges_gain(scene, tx, rx, cross, (prep.wedges, prep.wedge_start,
                              prep.wedge_count), prep.eta, prep.scattering,
                              other_gain + tops, frequency_hz, channel, threads)  # fmt: skip
    return tops, edges
