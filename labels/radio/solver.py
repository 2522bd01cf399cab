"""``label_radio``: the radio quality map of one scene, as named stages.

check inputs -> receivers -> per transmitter: direct path, plane reflections (images), the
Monte-Carlo multipath (specular chains, diffuse scattering), diffraction over the tops and
around the edges, each also adding its delays and arrival directions to the channel sums ->
sum -> normalise, channel maps.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from labels.errors import LabelInputError
from labels.geometry import LabelScene, receiver_points
from labels.materials import get_material, opaque_ids, permittivity_table
from raytrace import GridSpec

from . import diffraction
from .channel import ChannelSums
from .common import unit
from .config import RadioConfig, Transmitter
from .direct import direct_paths
from .images import image_paths
from .multipath import multipath_gain
from .result import RadioMap, rq_normalise, to_db
from .surfaces import surface_table

#: The mechanisms of :attr:`RadioMap.components_db`, each a path gain map.
COMPONENTS = ("direct", "images", "specular", "diffuse", "over_the_top", "around_edges")


def check_inputs(scene: LabelScene, transmitters, config: RadioConfig):
    """Materials known and valid at the frequency; transmitters inside the room, not in solids."""
    if not transmitters:
        raise LabelInputError("at least one transmitter is needed")
    used = set(np.unique(scene.mesh.material).tolist())
    missing = sorted(used - set(scene.materials))
    if missing:
        raise LabelInputError(f"material ids {missing} of the mesh have no material name")
    names = {k: v for k, v in scene.materials.items() if k in used}
    eta = permittivity_table(names, config.frequency_hz)
    for p in scene.planes:
        get_material(p.material).check_frequency(config.frequency_hz)
    pos = np.array([t.position_m for t in transmitters], dtype=np.float64)
    outside = ~scene.inside_bounds(pos)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        raise LabelInputError(
            f"transmitter {i} at {_fmt(pos[i])} m is outside the room {_fmt(scene.bounds_m[0])}-{_fmt(scene.bounds_m[1])} m"
        )
    inside = scene.inside_solid(pos)
    if inside.any():
        i = int(np.flatnonzero(inside)[0])
        raise LabelInputError(f"transmitter {i} at {_fmt(pos[i])} m is inside an obstacle")
    return eta, opaque_ids(names, config.frequency_hz)


def label_radio(
    scene: LabelScene,
    transmitters: list[Transmitter] | Transmitter,
    grid: GridSpec,
    config: RadioConfig | None = None,
    rng: np.random.Generator | None = None,
    threads: int = 1,
) -> RadioMap:
    """Radio quality map of ``scene`` on ``grid`` at ``config.rx_height_m``.

    Parameters
    ----------
    scene : LabelScene
    transmitters : Transmitter or list of them (powers add)
    grid : GridSpec of the receivers
    config : RadioConfig (defaults: 3.5 GHz, 1.5 m, every mechanism on)
    rng : Generator of the Monte-Carlo part; default ``default_rng(config.seed)``
    threads : threads for the Monte-Carlo part, the plane images and diffraction (Embree, the
        compiled loops and numpy's large loops release the GIL); the map is the same for any
        number
    """
    config = config or RadioConfig()
    if isinstance(transmitters, Transmitter):
        transmitters = [transmitters]
    rng = rng if rng is not None else np.random.default_rng(config.seed)
    eta, opaque = check_inputs(scene, transmitters, config)
    rx = receiver_points(grid, config.rx_height_m)
    valid = ~scene.inside_solid(rx) & scene.inside_bounds(rx)
    surfaces = surface_table(scene, config.frequency_hz, config.scattering_coefficient)
    if config.diffraction:
        diff_scene = diffraction.prepare(
            scene, grid, np.concatenate([rx, [t.position_m for t in transmitters]]), surfaces
        )

    n = len(rx)
    sums = ChannelSums.zeros(n) if config.channel else None
    total_mw = np.zeros(n)
    total_gain = np.zeros(n)
    los_any = np.zeros(n, dtype=bool)
    parts = {k: np.zeros(n) for k in COMPONENTS}
    for tx in transmitters:
        g = {k: np.zeros(n) for k in COMPONENTS}
        f_direct = f_img = np.zeros(n, dtype=np.complex128)
        tx_sums = ChannelSums.zeros(n) if sums is not None else None
        towards_tx, straight_m = unit(np.asarray(tx.position_m) - rx)
        direct = direct_paths(scene, tx, rx, config, eta, opaque)
        if config.direct:
            g["direct"], f_direct = direct.gain, direct.field
            if tx_sums is not None:
                tx_sums.add_paths(direct.gain, straight_m, towards_tx, deterministic=True)
        if config.image_order:
            g["images"], f_img = image_paths(scene, tx, rx, config, eta, opaque, tx_sums, threads)
        g["specular"], g["diffuse"] = multipath_gain(scene, tx, grid, config, surfaces, rng,
                                                     rx, valid, threads, tx_sums)  # fmt: skip
        if config.diffraction:
            other = g["direct"] + g["images"] + g["specular"] + g["diffuse"]
            g["over_the_top"], g["around_edges"] = diffraction.diffraction_gain(
                diff_scene, scene, tx, rx, direct.crossings, other, config.frequency_hz,
                tx_sums, threads)  # fmt: skip
        if tx_sums is not None:
            tx_sums.at_least(straight_m)
            sums.add(tx_sums)
        incoherent = g["specular"] + g["diffuse"] + g["over_the_top"] + g["around_edges"]
        if config.coherent:  # the deterministic specular paths as fields, the rest in power
            gain = np.abs(f_direct + f_img) ** 2 + incoherent
        else:
            gain = g["direct"] + g["images"] + incoherent
        for name in COMPONENTS:
            parts[name] += g[name]
        los_any |= direct.los
        total_gain += gain
        total_mw += gain * 10.0 ** (tx.power_dbm / 10.0)

    rss = np.where(valid, to_db(total_mw), np.nan)
    pg = np.where(valid, to_db(total_gain), np.nan)
    shape = grid.shape
    settings = {
        "config": dataclasses.asdict(config),
        "transmitters": [dataclasses.asdict(t) for t in transmitters],
    }
    return RadioMap(
        grid=grid,
        rss_dbm=rss.reshape(shape).astype(np.float32),
        path_gain_db=pg.reshape(shape).astype(np.float32),
        los=los_any.reshape(shape),
        valid=valid.reshape(shape),
        rqmap=rq_normalise(rss, valid, config.rss_floor_dbm, config.rss_max_dbm).reshape(shape),
        rss_floor_dbm=config.rss_floor_dbm,
        rss_max_dbm=config.rss_max_dbm,
        settings=settings,
        components_db={k: to_db(v).reshape(shape).astype(np.float32) for k, v in parts.items()},
        channel=sums.maps(shape, valid) if sums is not None else {},
    )


def _fmt(point) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in point) + ")"
