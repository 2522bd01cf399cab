"""The ``whgen`` click group."""

from __future__ import annotations

import click

from warehouse_gen import __version__

from .export_cmd import export
from .import_cmd import import_
from .info_cmd import info
from .label_cmd import label
from .presets_cmd import presets
from .preview_cmd import preview
from .scenes_cmd import scenes
from .train_cmd import evaluate, train
from .verify_cmd import verify


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="whgen")
def main():
    """whgen: training data for radio-aware warehouse robots."""


main.add_command(scenes)
main.add_command(presets)
main.add_command(info)
main.add_command(label)
main.add_command(verify)
main.add_command(import_)
main.add_command(export)
main.add_command(preview)
main.add_command(train)
main.add_command(evaluate)
