"""``whgen verify DIR``: check every shard against the manifest."""

from __future__ import annotations

import json
import sys

import click

from warehouse_gen.store import verify_dataset
from warehouse_gen.text import plural

from .options import PathArg, json_option, translate_errors


@click.command()
@click.argument("directory", type=PathArg(file_okay=False))
@json_option
@translate_errors
def verify(directory, as_json):
    """Check every shard in DIRECTORY against the manifest (existence, size, sha256, schema,
    sample counts, chunk checksums). Exit code 0 only when all is well."""
    result = verify_dataset(directory)
    if as_json:
        click.echo(json.dumps(result, indent=1))
    else:
        for w in result["warnings"]:
            click.echo(f"warning: {w}", err=True)
        for p in result["problems"]:
            click.echo(f"problem: {p}")
        if result["ok"]:
            n, labels = result["scene_shards"], result["label_shards"]
            what = plural(n, "scene shard") + (
                f" and {plural(labels, 'label shard')}" if labels else ""
            )
            agree = "matches" if n + labels == 1 else "match"
            click.echo(f"OK: {what} {agree} the manifest")
        else:
            click.echo(f"{plural(len(result['problems']), 'problem')} in {directory}", err=True)
    sys.exit(0 if result["ok"] else 1)
