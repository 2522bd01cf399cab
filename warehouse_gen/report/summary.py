"""What a dataset directory holds, from its manifest (no shard is opened)."""

from __future__ import annotations

from pathlib import Path

from warehouse_gen.store import entry_placements, read_manifest
from warehouse_gen.text import plural


def dataset_info(directory) -> dict:
    """Summary of a whgen dataset: samples, shards, resolution, seed, bytes on disk, labels."""
    directory = Path(directory)
    m = read_manifest(directory)
    grid = m.get("grid", {})
    on_disk = sum(p.stat().st_size for p in directory.rglob("*") if p.is_file())
    return {
        "directory": str(directory),
        "kind": m.get("kind"),
        "preset": m.get("preset"),
        "whgen_version": m.get("whgen_version"),
        "schema_version": m.get("schema_version"),
        "root_seed": m.get("root_seed"),
        "n_samples": m.get("n_samples"),
        "frames_per_sequence": m.get("frames_per_sequence"),
        "splits": m.get("splits", {}),
        "n_shards": len(m.get("shards", [])),
        "resolution": [grid.get("ny"), grid.get("nx")],
        "cell_size_m": grid.get("cell_size_m"),
        "depth_dtype": m.get("depth_dtype"),
        "room_size_m": m.get("room_size_m"),
        "source": m.get("config", {}).get("source") if m.get("source") == "import" else None,
        "import_offset_m": m.get("import_offset_m"),
        "bytes_on_disk": on_disk,
        "labels": {
            name: {
                "kind": entry.get("kind"),
                "samples": sum(r.get("samples", 0) for r in entry.get("shards", [])),
                "stale_shards": len(entry.get("stale", [])),
                "transmitters_m": [t.get("position_m") for t in entry.get("transmitters", [])],
                "frequency_hz": entry.get("label_config", {}).get("frequency_hz"),
                "lights_m": [t.get("position_m") for t in entry.get("lights", [])],
                "sources_m": [t.get("position_m") for t in entry.get("sources", [])],
                "drawn_per_scene": entry_placements(entry)[1],
            }
            for name, entry in sorted(m.get("labels", {}).items())
        },
    }


def format_info(info: dict) -> str:
    """Human-readable multi-line summary of :func:`dataset_info`."""
    ny, nx = info["resolution"]
    lines = [
        f"dataset      {info['directory']}",
        f"preset       {info['preset'] or '-'} (seed {info['root_seed']}, whgen {info['whgen_version']})",
        f"samples      {info['n_samples']} ({plural(info['frames_per_sequence'], 'frame')} per sequence)",
    ]
    for split, s in info["splits"].items():
        counts = [plural(s["samples"], "sample"), plural(s["sequences"], "sequence"),
                  plural(s["shards"], "shard")]  # fmt: skip
        lines.append(f"  {split:<10} {', '.join(counts)}")
    lines += [
        f"shards       {info['n_shards']}",
        f"resolution   {ny} x {nx} (ny x nx), {info['cell_size_m']:.4g} m cells, depth {info['depth_dtype']}",
        f"room         {' x '.join(f'{v:g}' for v in info['room_size_m'])} m",
    ]
    if info.get("source"):
        src, off = info["source"], info.get("import_offset_m") or [0, 0, 0]
        lines.append(
            f"imported     {src.get('file')} ({src.get('format')}, sha256 {str(src.get('sha256'))[:12]}), "
            f"whgen origin at ({', '.join(f'{v:g}' for v in off)}) m of the file"
        )
    lines += [
        f"on disk      {_human(info['bytes_on_disk'])}",
    ]
    if not info["labels"]:
        lines.append("labels       none")
    for name, entry in info["labels"].items():
        where = {"radio": "transmitters_m", "light": "lights_m", "heat": "sources_m"}.get(
            entry["kind"]
        )
        fixed = "; ".join(",".join(f"{v:g}" for v in p) for p in entry.get(where) or [])
        places = [f"at {fixed} m"] if fixed else []
        if entry.get("drawn_per_scene"):
            places.append(f"drawn per scene ({entry['drawn_per_scene']})")
        pts = " and ".join(places) or "-"
        extra = f", {entry['frequency_hz'] / 1e9:g} GHz" if entry.get("frequency_hz") else ""
        what = {"radio": "tx", "light": "lights", "heat": "sources"}.get(entry["kind"], "at")
        maps = plural(entry["samples"], "map")
        if entry.get("stale_shards"):
            maps = (
                f"{entry['samples']} of {info['n_samples']} maps "
                f"({plural(entry['stale_shards'], 'stale shard')}: run `whgen label {info['directory']}`)"
            )
        lines.append(f"labels       {name}: {entry['kind']}, {maps}{extra}, {what} {pts}")
    return "\n".join(lines)


def _human(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{n} B"
        n /= 1024
    return f"{n} B"
