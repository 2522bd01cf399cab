"""``whgen label DIR``: radio, illumination and temperature labels for every scene."""

from __future__ import annotations

import click

from warehouse_gen.config import RadioLabelConfig
from warehouse_gen.pipeline import label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest
from warehouse_gen.text import plural

from .options import (
    BadInput,
    PathArg,
    backend_options,
    overwrite_option,
    translate_errors,
    workers_option,
)
from .progress import Progress


@click.command()
@click.argument("directory", type=PathArg(file_okay=False))
@click.option(
    "--labels",
    "kinds",
    default=None,
    help="Label kinds, comma-separated: radio, light, heat (default: the preset's label sets).",
)
@click.option(
    "--tx",
    "tx",
    multiple=True,
    help="Transmitter: corner, center, scene (drawn per scene) or X,Y,Z in metres (repeatable).",
)
@click.option("--frequency-hz", type=float, default=None,
              show_default="the label set's, else "
              + f"{RadioLabelConfig.frequency_hz:g}".replace("e+0", "e"),
              help="Carrier frequency [Hz] of a radio set.")  # fmt: skip
@click.option(
    "--name", default=None, help="Label-set name (default: the preset's sets, else the kind)."
)
@workers_option
@backend_options
@overwrite_option("label")
@click.argument("overrides", nargs=-1)
@translate_errors
def label(
    directory, kinds, tx, frequency_hz, name, workers, backend, scheduler, overwrite, overrides
):
    """Label the scenes in DIRECTORY; scene shards are not modified.

    With no options, builds the label sets of the dataset's preset (or one default set named
    'radio': corner transmitter, 5 dBm, 3.5 GHz). --labels radio,light,heat picks kinds (a kind
    the preset lacks gets a default set named after it). OVERRIDES are KEY=VALUE settings of one
    label set, e.g. sbr_rays=0 image_order=2 (radio) or intensity_cd=8000 (light). Resumable like
    `whgen scenes`.
    """
    wanted = None
    if kinds is not None:
        wanted = [k.strip() for k in kinds.split(",") if k.strip()]
        if not wanted:
            raise BadInput("--labels: name at least one kind (radio, light, heat)")
    manifest = read_manifest(directory)
    sets = resolve_label_sets(
        manifest, kinds=wanted, name=name, tx=tx, frequency_hz=frequency_hz, overrides=overrides
    )
    with Progress() as progress:

        def on_plan(set_name, shards, todo):
            progress.plan(f"labels {set_name}", "maps", sum(r["samples"] for r in shards),
                          sum(r["samples"] for r in todo), len(shards), len(todo),
                          f"{set_name}: resuming, {{done}} of {{total}} shards done")  # fmt: skip

        manifest = label_dataset(
            directory,
            sets,
            workers=workers,
            backend=backend,
            scheduler=scheduler,
            overwrite=overwrite,
            on_plan=on_plan,
            on_shard=lambda set_name, rec: progress.shard(
                f"labels {set_name}", rec.scene_file, rec.samples
            ),
            on_map=lambda set_name, scene_file: progress.item(f"labels {set_name}", scene_file),
        )
    for set_name, cfg in sets.items():
        n = sum(r["samples"] for r in manifest["labels"][set_name]["shards"])
        click.echo(f"{set_name}: {plural(n, cfg.kind + ' map')} in {directory}/labels/{set_name}",
                   err=True)  # fmt: skip
