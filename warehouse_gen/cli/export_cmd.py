"""``whgen export DIR --index I --format F --out PATH``: one scene as a 3D file."""

from __future__ import annotations

import click

from warehouse_gen.exchange import (
    DEFAULT_FREQUENCY_HZ,
    FORMATS,
    SLAB_MODES,
    export_scene,
    read_sample_scene,
)

from .options import PathArg, overwrite_option, translate_errors


@click.command()
@click.argument("directory", type=PathArg(file_okay=False))
@click.option("--index", type=click.IntRange(min=0), default=0, show_default=True,
              help="Global sample index.")  # fmt: skip
@click.option("--format", "fmt", type=click.Choice(FORMATS), required=True,
              help="glb, obj (+ .mtl), ply (material_id / kind_id face properties) or "
                   "mitsuba (XML + meshes/ for Sionna RT).")  # fmt: skip
@click.option("--out", "out_path", required=True, type=PathArg(dir_okay=False),
              help="Output file (the XML for mitsuba).")  # fmt: skip
@click.option("--frequency-hz", type=float, default=DEFAULT_FREQUENCY_HZ, show_default=True,
              help="mitsuba: frequency of the non-ITU materials' permittivity.")  # fmt: skip
@click.option("--slabs", type=click.Choice(SLAB_MODES), default="material", show_default=True,
              help="mitsuba: slab thickness of each face. material: the material's sheet "
                   "thickness (imports back as the same solids); volume: half its box's "
                   "extent, so Sionna RT meets as much material through a box as whgen.")  # fmt: skip
@overwrite_option("export")
@translate_errors
def export(directory, index, fmt, out_path, frequency_hz, slabs, overwrite):
    """Export the scene of sample INDEX of the dataset in DIRECTORY, grouped by material."""
    scene, _ = read_sample_scene(directory, index)
    files = export_scene(scene, out_path, fmt, frequency_hz=frequency_hz, overwrite=overwrite,
                         slabs=slabs)  # fmt: skip
    click.echo(f"wrote {', '.join(str(f) for f in files)}", err=True)
