"""``whgen presets``: list the presets of datasets.yaml, one line each."""

from __future__ import annotations

import click

from warehouse_gen.presets import load_presets

from .options import presets_option, translate_errors


@click.command()
@presets_option
@translate_errors
def presets(presets_path):
    """List the dataset presets, one line each."""
    table = load_presets(presets_path)
    width = max((len(n) for n in table), default=0)
    for name, body in table.items():
        click.echo(f"{name:<{width}}  {body.get('description', '')}")
