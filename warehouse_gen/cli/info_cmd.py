"""``whgen info DIR``: what a dataset holds."""

from __future__ import annotations

import json

import click

from warehouse_gen.info import dataset_info, format_info

from .options import json_option, translate_errors


@click.command()
@click.argument("directory", type=click.Path(file_okay=False))
@json_option
@translate_errors
def info(directory, as_json):
    """Print what the dataset in DIRECTORY holds (samples, shards, resolution, seed, size)."""
    summary = dataset_info(directory)
    click.echo(json.dumps(summary, indent=1) if as_json else format_info(summary))
