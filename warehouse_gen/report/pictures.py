"""Pictures of a dataset (the one module that uses matplotlib, imported lazily; extra ``[viz]``).

- :func:`preview_sample`: depth and every label map of one sample side by side, in physical
  units, with transmitters, lights and heat sources marked and the evaluation areas outlined;
  a row of channel maps (ns, degrees, dB) for each radio set that has them.
- :func:`preview_sequence`: a strip of frames of one sequence over time (depth on top, each
  label set below), like the paper's "Evolution of depth maps" figure.
- :func:`dataset_plots`: histograms of every label over the dataset (and of delay spread,
  angular spread and K-factor), and the radio path loss against distance from the
  transmitter, with the free-space (Friis) line.

Maps are drawn with ``origin="lower"`` over their grid's extent in metres (row 0 at y_min, the
dataset card's convention). Invalid cells (inside obstacles, outside the room) are grey.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from warehouse_gen.errors import BadInputError, WhgenError
from warehouse_gen.loader import cell_centres_m
from warehouse_gen.store import (
    check_output_file,
    check_shard,
    ensure_parent,
    entry_has_channel,
    entry_placements,
    locate_sample,
    read_manifest,
    read_rows,
)

#: What each label kind shows: (field, colour-bar title, colour map).
SHOWN = {
    "radio": ("rss_dbm", "received power [dBm]", "viridis"),
    "light": ("illuminance_lux", "illuminance [lx]", "magma"),
    "heat": ("temperature_c", "temperature [°C]", "inferno"),
}
#: The channel maps of a radio set with ``channel`` (docs/channel.md), as drawn: (field,
#: factor from the stored unit, colour-bar title, colour map); delays in ns, angles in degrees.
CHANNEL_SHOWN = (
    ("toa_s", 1e9, "time of arrival [ns]", "viridis"),
    ("mean_delay_s", 1e9, "mean delay [ns]", "viridis"),
    ("delay_spread_s", 1e9, "RMS delay spread [ns]", "plasma"),
    ("aoa_azimuth_deg", 1.0, "arrival azimuth [deg]", "twilight"),
    ("aoa_elevation_deg", 1.0, "arrival elevation [deg]", "coolwarm"),
    ("angular_spread_deg", 1.0, "angular spread [deg]", "cividis"),
    ("k_factor_db", 1.0, "Rician K-factor [dB]", "RdBu_r"),
)
#: Colour ranges fixed by the quantity (the rest follow the data).
CHANNEL_RANGE = {"aoa_azimuth_deg": (-180.0, 180.0), "k_factor_db": (-20.0, 20.0)}
INVALID_COLOR = "#bdbdbd"
#: Channel maps with a histogram in the dataset plots.
CHANNEL_HISTOGRAMS = ("delay_spread_s", "angular_spread_deg", "k_factor_db")
#: Samples read (evenly spaced) for the dataset histograms at most.
MAX_STAT_SAMPLES = 400


def _figure_class():
    try:
        from matplotlib.figure import Figure  # noqa: TID251 (the plotting module)
    except ImportError:
        raise WhgenError(
            "pictures need matplotlib: pip install matplotlib "
            "(in a clone of whgen: pip install -e '.[viz]')"
        ) from None
    return Figure


def _figure(width_in, height_in):
    return _figure_class()(figsize=(width_in, height_in), dpi=100, layout="constrained")


class PictureData:
    """Reads depth and label maps of a dataset by global sample index (h5py, manifest)."""

    def __init__(self, directory):
        self.root = Path(directory)
        self.m = read_manifest(self.root)
        g = self.m["grid"]
        self.extent = (g["x_min_m"], g["x_min_m"] + g["nx"] * g["cell_size_m"],
                       g["y_min_m"], g["y_min_m"] + g["ny"] * g["cell_size_m"])  # fmt: skip
        self.height_m = float(self.m["room_size_m"][2])
        self.n = int(self.m["n_samples"])
        # A set with stale shards has no maps for some samples: left out (and named) until
        # `whgen label` completes it.
        sets = self.m.get("labels", {})
        self.labels = {n: e for n, e in sets.items() if not e.get("stale")}
        self.stale = sorted(n for n, e in sets.items() if e.get("stale"))
        self.records = {r["file"]: r for r in self.m["shards"]}
        for entry in self.labels.values():
            self.records.update({r["file"]: r for r in entry.get("shards", [])})
        self.checked = set()

    def title(self, text):
        if self.stale:
            text += f" (left out, stale until `whgen label`: {', '.join(self.stale)})"
        return text

    def _locate(self, index):
        return locate_sample(self.m, index, self.root)

    def _read(self, rel, names, local):
        path = self.root / rel
        if rel not in self.checked:  # each shard's checksum once, before its first read
            check_shard(path, self.records[rel])
            self.checked.add(rel)
        return read_rows(path, names, local)

    def depth_m(self, index):
        rec, local = self._locate(index)
        (d,) = self._read(rec["file"], ["depth"], local)
        return d.astype(np.float64) * self.height_m

    def time_s(self, index):
        rec, local = self._locate(index)
        return float(self._read(rec["file"], ["time_s"], local)[0])

    def label(self, name, index, fields=None):
        """``{field: map}`` of label set ``name``, with invalid cells NaN."""
        entry = self.labels[name]
        field = SHOWN[entry["kind"]][0]
        fields = fields or [field]
        rec, local = self._locate(index)
        by_scene = {r["scene_file"]: r for r in entry["shards"]}
        arrays = self._read(by_scene[rec["file"]]["file"], [*fields, "valid"], local)
        valid = arrays[-1].astype(bool)
        return {k: np.where(valid, a.astype(np.float64), np.nan) for k, a in zip(fields, arrays)}

    def has_channel(self, name) -> bool:
        return entry_has_channel(self.labels[name])

    def places_m(self, name, index) -> np.ndarray:
        """(k, 3) float64: where label set ``name`` puts its transmitters, lights or sources
        in sample ``index`` [m]: those every scene shares, then the scene's drawn ones (heat
        sources on the floor, z = 0)."""
        fixed, drawn = entry_placements(self.labels[name])
        pts = [list(p) for p in fixed]
        if drawn:
            rec, local = self._locate(index)
            (row,) = self._read(rec["file"], [drawn], local)
            row = np.atleast_2d(np.asarray(row, np.float64))
            pts += [list(r) for r in row if np.isfinite(r).all()]  # less the NaN padding rows
        return np.array([p + [0.0] * (3 - len(p)) for p in pts], np.float64).reshape(-1, 3)

    def markers(self, name, index):
        """(x, y) of every place of :meth:`places_m`."""
        return [tuple(p[:2]) for p in self.places_m(name, index)]


def check_picture_path(out, overwrite: bool) -> Path:
    """Refuse a picture file before any work: not ``.png``, existing without ``overwrite``, or
    matplotlib missing. Returns ``out`` as a :class:`Path`."""
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise BadInputError(f"{out}: pictures are written as .png")
    out = check_output_file(out, overwrite)
    _figure_class()
    return out


def _map(fig, ax, data, ds: PictureData, title, unit, cmap, vmin=None, vmax=None, bar=True):
    import matplotlib as mpl  # noqa: TID251

    cm = mpl.colormaps[cmap].with_extremes(bad=INVALID_COLOR)
    im = ax.imshow(np.ma.masked_invalid(data), origin="lower", extent=ds.extent, cmap=cm,
                   vmin=vmin, vmax=vmax, interpolation="nearest")  # fmt: skip
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    if bar:
        cb = fig.colorbar(im, ax=ax, shrink=0.85)
        cb.set_label(unit, fontsize=8)
        cb.ax.tick_params(labelsize=7)
    return im


def _decorate(ax, ds: PictureData, name=None, index=0):
    """Outline the evaluation areas (black on the light depth maps, white on label maps) and
    mark label set ``name``'s transmitters, lights or heat sources in sample ``index``."""
    from matplotlib.patches import Rectangle  # noqa: TID251

    color = "black" if name is None else "white"
    for area, (x0, y0, x1, y1) in ds.m.get("areas_m", {}).items():
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec=color, lw=1.0, ls="--"))
        ax.text(x0 + 0.5, y1 - 0.5, area.replace("area", "A"), color=color, fontsize=7,
                va="top", ha="left")  # fmt: skip
    if name is not None:
        kind = ds.labels[name]["kind"]
        style = {
            "radio": ("*", "red", 120),
            "light": ("o", "yellow", 40),
            "heat": ("^", "cyan", 45),
        }
        marker, color, size = style[kind]
        pts = ds.markers(name, index)
        if pts:
            x, y = zip(*pts)
            ax.scatter(x, y, marker=marker, c=color, s=size, edgecolors="black", linewidths=0.6,
                       zorder=5)  # fmt: skip
    ax.set_xlim(ds.extent[0], ds.extent[1])
    ax.set_ylim(ds.extent[2], ds.extent[3])


def preview_sample(directory, index: int, out, *, overwrite: bool = False) -> Path:
    """PNG of sample ``index``: depth (height in metres) and each label set's map; below, a row
    of channel maps (delays, arrival angles, K-factor) for each radio set that has them."""
    ds = PictureData(directory)
    out = check_picture_path(out, overwrite)
    names = list(ds.labels)
    channel = [n for n in names if ds.has_channel(n)]
    cols = max(1 + len(names), len(CHANNEL_SHOWN) if channel else 0)
    fig = _figure(4.2 * cols if not channel else 3.6 * cols, 3.8 * (1 + len(channel)))
    axes = fig.subplots(1 + len(channel), cols, squeeze=False)
    for ax in axes.ravel():
        ax.set_axis_off()
    top = axes[0]
    top[0].set_axis_on()
    _map(fig, top[0], ds.depth_m(index), ds, f"depth (height), sample {index}", "height [m]",
         "Blues", 0.0, ds.height_m)  # fmt: skip
    _decorate(top[0], ds)
    for ax, name in zip(top[1:], names):
        ax.set_axis_on()
        kind = ds.labels[name]["kind"]
        field, unit, cmap = SHOWN[kind]
        data = ds.label(name, index)[field]
        _map(fig, ax, data, ds, f"{name} ({kind}): {field}", unit, cmap)
        _decorate(ax, ds, name, index)
    for row, name in zip(axes[1:], channel):
        maps = ds.label(name, index, [f for f, *_ in CHANNEL_SHOWN])
        for ax, (field, factor, unit, cmap) in zip(row, CHANNEL_SHOWN):
            ax.set_axis_on()
            vmin, vmax = CHANNEL_RANGE.get(field, (None, None))
            _map(fig, ax, maps[field] * factor, ds, f"{name}: {field}", unit, cmap, vmin, vmax)
            _decorate(ax, ds, name, index)
    fig.suptitle(ds.title(f"{ds.root.name}: sample {index} (grey: invalid cells, or no power)"),
                 fontsize=10)  # fmt: skip
    fig.savefig(ensure_parent(out))
    return out


def preview_sequence(
    directory, sequence: int, out, *, frames: int = 6, overwrite: bool = False
) -> Path:
    """PNG strip of ``frames`` evenly spaced frames of ``sequence``: depth on top, each label
    set below (shared colour scale per row)."""
    ds = PictureData(directory)
    out = check_picture_path(out, overwrite)
    per = int(ds.m["frames_per_sequence"])
    n_seq = ds.n // per
    if not 0 <= sequence < n_seq:
        raise BadInputError(
            f"{ds.root}: sequence {sequence} out of range (the dataset has sequences 0 to {n_seq - 1})"
        )
    if frames < 1:
        raise WhgenError(f"frames must be >= 1, got {frames}")
    picks = np.unique(np.linspace(0, per - 1, min(frames, per)).round().astype(int))
    idx = [sequence * per + int(k) for k in picks]
    names = list(ds.labels)
    rows = [("depth", None)] + [(n, SHOWN[ds.labels[n]["kind"]]) for n in names]
    fig = _figure(2.6 * len(idx) + 1.0, 2.5 * len(rows))
    axes = fig.subplots(len(rows), len(idx), squeeze=False)
    for r, (name, shown) in enumerate(rows):
        maps = [ds.depth_m(i) if shown is None else ds.label(name, i)[shown[0]] for i in idx]
        finite = np.concatenate([m[np.isfinite(m)] for m in maps] or [np.zeros(1)])
        vmin, vmax = (0.0, ds.height_m) if shown is None else (finite.min(), finite.max())
        for c, (i, data) in enumerate(zip(idx, maps)):
            title = f"t = {ds.time_s(i):.0f} s" if r == 0 else ""
            unit = "height [m]" if shown is None else shown[1]
            cmap = "Blues" if shown is None else shown[2]
            im = _map(fig, axes[r, c], data, ds, title, unit, cmap, vmin, vmax, bar=False)
            _decorate(axes[r, c], ds, None if shown is None else name, i)
            if c:
                axes[r, c].set_ylabel("")
        cb = fig.colorbar(im, ax=list(axes[r]), shrink=0.9)
        cb.set_label(("depth: " if shown is None else f"{name}: ") + unit, fontsize=8)
    title = f"{ds.root.name}: sequence {sequence}, frames {picks.tolist()} of {per}"
    fig.suptitle(ds.title(title), fontsize=10)
    fig.savefig(ensure_parent(out))
    return out


def _stat_indices(n):
    return np.unique(np.linspace(0, n - 1, min(n, MAX_STAT_SAMPLES)).round().astype(int))


def dataset_plots(directory, out, *, overwrite: bool = False) -> Path:
    """PNG of per-label histograms over the dataset (valid cells of up to
    :data:`MAX_STAT_SAMPLES` evenly spaced samples), for each radio set path loss against
    distance from its first transmitter beside the free-space line, and for each radio set
    with channel maps the histograms of :data:`CHANNEL_HISTOGRAMS` (ns, degrees, dB)."""
    from labels import free_space_path_gain

    ds = PictureData(directory)
    out = check_picture_path(out, overwrite)
    names = list(ds.labels)
    radio = [n for n in names if ds.labels[n]["kind"] == "radio"]
    channel = [n for n in radio if ds.has_channel(n)]
    panels = 1 + len(names) + len(radio) + len(CHANNEL_HISTOGRAMS) * len(channel)
    fig = _figure(4.0 * min(panels, 3), 3.3 * -(-panels // 3))
    axes = fig.subplots(-(-panels // 3), min(panels, 3), squeeze=False).ravel()
    for ax in axes[panels:]:
        ax.set_axis_off()
    idx = _stat_indices(ds.n)
    depth = np.concatenate([ds.depth_m(int(i)).ravel() for i in idx])
    axes[0].hist(depth, bins=60, color="#4c72b0", log=True)
    axes[0].set(title="depth (height) over the dataset", xlabel="height [m]", ylabel="cells")
    k = 1
    for name in names:
        field, unit, _ = SHOWN[ds.labels[name]["kind"]]
        values = np.concatenate([ds.label(name, int(i))[field].ravel() for i in idx])
        values = values[np.isfinite(values)]
        axes[k].hist(values, bins=60, color="#dd8452")
        axes[k].set(title=f"{name}: {field}", xlabel=unit, ylabel="cells")
        k += 1
    xx, yy = cell_centres_m(ds.m["grid"])
    for name in radio:
        entry = ds.labels[name]
        rx_h = float(entry["label_config"]["rx_height_m"])
        f_hz = float(entry["label_config"]["frequency_hz"])
        d_all, pl_all = [], []
        for i in idx:  # distance to the sample's nearest transmitter (drawn ones per scene)
            tx = ds.places_m(name, int(i))
            dist = np.sqrt((xx[..., None] - tx[:, 0]) ** 2 + (yy[..., None] - tx[:, 1]) ** 2
                           + (rx_h - tx[:, 2]) ** 2).min(axis=-1)  # fmt: skip
            pl = -ds.label(name, int(i), ["path_gain_db"])["path_gain_db"]
            ok = np.isfinite(pl)
            d_all.append(dist[ok])
            pl_all.append(pl[ok])
        d_all, pl_all = np.concatenate(d_all), np.concatenate(pl_all)
        ax = axes[k]
        ax.hexbin(d_all, pl_all, gridsize=50, bins="log", cmap="Blues", mincnt=1)
        line_d = np.linspace(max(0.5, d_all.min(initial=1.0)), d_all.max(initial=2.0), 100)
        ax.plot(line_d, -10 * np.log10(free_space_path_gain(line_d, f_hz)), "r-", lw=1.2,
                label="free space (Friis)")  # fmt: skip
        ax.set(title=f"{name}: path loss vs distance", xlabel="distance to the nearest tx [m]",
               ylabel="path loss [dB]")  # fmt: skip
        ax.legend(fontsize=7, loc="lower right")
        k += 1
    shown = {f: (factor, unit) for f, factor, unit, _ in CHANNEL_SHOWN}
    for name in channel:
        for field in CHANNEL_HISTOGRAMS:
            factor, unit = shown[field]
            values = np.concatenate([ds.label(name, int(i), [field])[field].ravel() for i in idx])
            values = values[np.isfinite(values)] * factor
            axes[k].hist(values, bins=60, color="#55a868")
            axes[k].set(title=f"{name}: {field}", xlabel=unit, ylabel="cells")
            k += 1
    fig.suptitle(ds.title(f"{ds.root.name}: {len(idx)} of {ds.n} samples"), fontsize=10)
    fig.savefig(ensure_parent(out))
    return out
