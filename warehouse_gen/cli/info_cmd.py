"""``whgen info DIR``: what a dataset holds."""

from __future__ import annotations

import json

import click

from warehouse_gen.report import dataset_info, format_info

from .options import PathArg, json_option, overwrite_option, translate_errors


@click.command()
@click.argument("directory", type=PathArg(file_okay=False))
@json_option
@click.option("--plots", "plots_path", type=PathArg(dir_okay=False), default=None,
              is_flag=False, flag_value="whgen-stats.png",
              help="Also write a PNG of label histograms and radio path loss vs distance "
                   "(default file whgen-stats.png).")  # fmt: skip
@overwrite_option("plots")
@translate_errors
def info(directory, as_json, plots_path, overwrite):
    """Print what the dataset in DIRECTORY holds (samples, shards, resolution, seed, size)."""
    summary = dataset_info(directory)
    if plots_path:  # refuse a bad picture file before printing anything
        from warehouse_gen.report import check_picture_path, dataset_plots

        check_picture_path(plots_path, overwrite)
    click.echo(json.dumps(summary, indent=1) if as_json else format_info(summary))
    if plots_path:
        click.echo(f"wrote {dataset_plots(directory, plots_path, overwrite=overwrite)}", err=True)
