"""``whgen scenes``: generate a dataset of warehouse scenes and depth maps."""

from __future__ import annotations

import click

from warehouse_gen.config import resolve_preset
from warehouse_gen.pipeline import generate_dataset
from warehouse_gen.store import stale_label_sets
from warehouse_gen.text import plural

from .options import (
    PathArg,
    backend_options,
    overwrite_option,
    presets_option,
    translate_errors,
    workers_option,
)
from .progress import Progress


@click.command()
@click.option(
    "--preset", required=True, help="Preset name from datasets.yaml (see `whgen presets`)."
)
@click.option("--out", "out_dir", required=True, type=PathArg(), help="Output directory.")
@click.option(
    "--seed",
    type=click.IntRange(min=0, max=2**63 - 1),
    default=None,
    help="Root seed (overrides the preset's).",
)
@workers_option
@backend_options
@overwrite_option("dataset")
@presets_option
@click.argument("overrides", nargs=-1)
@translate_errors
def scenes(preset, out_dir, seed, workers, backend, scheduler, overwrite, presets_path, overrides):
    """Generate scenes and depth maps into OUT.

    OVERRIDES are KEY=VALUE settings on top of the preset, e.g. racks.rows=6 render.resolution=64.
    An interrupted run resumes when started again with the same command.
    """
    config = resolve_preset(preset, overrides, seed=seed, path=presets_path)
    resumed = "resuming: {done} of {total} shards already complete"
    with Progress() as progress:
        manifest = generate_dataset(
            config,
            out_dir,
            preset=preset,
            backend=backend,
            scheduler=scheduler,
            workers=workers,
            overwrite=overwrite,
            on_plan=lambda n, todo: progress.plan("scenes", "shards", n, todo, n, todo, resumed),
            on_shard=lambda rec: progress.shard("scenes", rec.file, 1),
        )
    click.echo(
        f"wrote {plural(manifest['n_samples'], 'sample')} in "
        f"{plural(len(manifest['shards']), 'shard')} to {out_dir}",
        err=True,
    )
    for name in manifest["labels"]:
        click.echo(f"kept label set {name}", err=True)
    for name, scenes in stale_label_sets(manifest).items():
        click.echo(f"label set {name}: {plural(len(scenes), 'shard')} stale (scene shards rebuilt "
                   f"with other bytes); `whgen label {out_dir}` rebuilds them", err=True)  # fmt: skip
