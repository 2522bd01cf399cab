"""Input channels from the per-scene draws (no torch: the trainer and the priors use them).

A label set that places its transmitter, lamps or heat sources per scene (``tx: [scene]``,
``lights: scene``, ``sources: scene``) makes a map a function of the scene *and* of where
those were drawn; the models see the draw as one more input channel, a map of the grid:

- ``tx_distance``: distance [m] from each cell centre, at the receiver height, to the scene's
  transmitter, over the room's diagonal (so in [0, 1]);
- ``lamp_distance``: distance [m] from each cell centre, on the work plane, to the nearest
  lamp, over the room's diagonal;
- ``heat_sources``: ``sum_i (P_i / P_max) exp(-d_i / HEAT_LENGTH_M)``, clipped to [0, 1]:
  each source's power ``P_i`` [W/m] over the dataset's upper bound ``P_max`` of
  ``draws.heat_sources.power_w_per_m``, spread over a few metres (``d_i`` [m] from the cell
  centre to source i on the floor plane).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warehouse_gen.loader import cell_centres_m
from warehouse_gen.store import entry_placements

#: The channel each kind of per-scene placement gives (label kind -> channel name).
CHANNELS = {"radio": "tx_distance", "light": "lamp_distance", "heat": "heat_sources"}
#: Decay length of the ``heat_sources`` channel [m].
HEAT_LENGTH_M = 5.0


def label_channels(entry: dict) -> tuple[str, ...]:
    """The extra input channels of a label set (its manifest ``entry``): one where it places
    its transmitter, lamps or heat sources per scene, else none."""
    drawn = entry_placements(entry)[1]
    return (CHANNELS[entry["kind"]],) if drawn else ()


@dataclass(frozen=True)
class ChannelContext:
    """What the channels of one label set need besides the draws.

    Attributes
    ----------
    names : tuple of str
        The channels, in input order (:func:`label_channels`).
    x_m, y_m : (ny, nx) float64
        Cell centres [m].
    height_m : float
        Height of the map above the floor [m] (receiver height, work plane; 0 for heat).
    diagonal_m : float
        The room's diagonal [m].
    power_max_w_per_m : float
        Upper bound of the drawn heat-source powers [W/m] (1 where none are drawn).
    """

    names: tuple[str, ...]
    x_m: np.ndarray
    y_m: np.ndarray
    height_m: float
    diagonal_m: float
    power_max_w_per_m: float = 1.0


def channel_context(manifest: dict, label: str) -> ChannelContext | None:
    """The :class:`ChannelContext` of label set ``label`` of a dataset's ``manifest``, or None
    where the set gives no channel."""
    entry = manifest["labels"][label]
    names = label_channels(entry)
    if not names:
        return None
    xx, yy = cell_centres_m(manifest["grid"])
    kind = entry["kind"]
    if kind == "radio":
        height = float(entry["radio_config"]["rx_height_m"])
    elif kind == "light":
        height = float(entry["illumination_config"]["work_plane_height_m"])
    else:
        height = 0.0
    heat = (manifest.get("config") or {}).get("draws", {}).get("heat_sources", {})
    p_max = float((heat.get("power_w_per_m") or [1.0, 1.0])[1])
    diagonal = float(np.linalg.norm(manifest["room_size_m"]))
    return ChannelContext(names, xx, yy, height, diagonal, p_max)


def _distances(ctx: ChannelContext, points) -> np.ndarray:
    """(P, ny, nx) distances [m] from the cell centres (at ``ctx.height_m``) to ``points``
    (P, 2 or 3) [m]; NaN rows give NaN maps."""
    p = np.asarray(points, np.float64)
    dz = (p[:, 2] - ctx.height_m) if p.shape[1] == 3 else np.zeros(len(p))
    dx = ctx.x_m[None] - p[:, 0, None, None]
    dy = ctx.y_m[None] - p[:, 1, None, None]
    return np.sqrt(dx**2 + dy**2 + dz[:, None, None] ** 2)


def scene_channels(ctx: ChannelContext, draws: dict) -> np.ndarray:
    """(k, ny, nx) float32 channels of one scene from its ``draws`` (name -> row, as a loader
    item holds them, NaN-padded)."""
    out = []
    for name in ctx.names:
        if name == "tx_distance":
            d = _distances(ctx, np.asarray(draws["tx_m"], np.float64)[None])[0]
            out.append(np.clip(d / ctx.diagonal_m, 0.0, 1.0))
        elif name == "lamp_distance":
            d = np.nanmin(_distances(ctx, draws["lamps_m"]), axis=0)
            out.append(np.clip(d / ctx.diagonal_m, 0.0, 1.0))
        elif name == "heat_sources":
            w = np.asarray(draws["heat_power_w_per_m"], np.float64) / ctx.power_max_w_per_m
            k = np.exp(-_distances(ctx, draws["heat_sources_m"]) / HEAT_LENGTH_M)
            field = np.nansum(np.nan_to_num(w)[:, None, None] * k, axis=0)
            out.append(np.clip(field, 0.0, 1.0))
        else:
            raise ValueError(f"unknown input channel {name!r} (known: {', '.join(CHANNELS.values())})")  # fmt: skip
    return np.stack(out).astype(np.float32)


def batch_channels(ctx: ChannelContext, batch: dict) -> np.ndarray:
    """(B, k, ny, nx) float32: :func:`scene_channels` of every item of a loader batch (a dict
    of arrays with a leading batch axis, numpy or anything ``np.asarray`` takes)."""
    names = {"tx_distance": ("tx_m",), "lamp_distance": ("lamps_m",),
             "heat_sources": ("heat_sources_m", "heat_power_w_per_m")}  # fmt: skip
    need = sorted({k for n in ctx.names for k in names[n]})
    arrays = {k: np.asarray(batch[k], np.float64) for k in need}
    b = len(next(iter(arrays.values())))
    return np.stack([scene_channels(ctx, {k: v[j] for k, v in arrays.items()}) for j in range(b)])
