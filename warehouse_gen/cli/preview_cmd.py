"""``whgen preview DIR``: PNG pictures of one sample or one sequence."""

from __future__ import annotations

import click

from .options import PathArg, overwrite_option, translate_errors


@click.command()
@click.argument("directory", type=PathArg(file_okay=False))
@click.option("--index", type=click.IntRange(min=0), default=None,
              help="Global sample index (default 0 unless --sequence is given).")  # fmt: skip
@click.option("--sequence", type=click.IntRange(min=0), default=None,
              help="Draw a strip of frames of this sequence over time instead.")  # fmt: skip
@click.option("--frames", type=click.IntRange(min=1, max=32), default=None,
              help="Frames in a --sequence strip (default 6).")  # fmt: skip
@click.option("--out", "out_path", type=PathArg(dir_okay=False), default=None,
              help="PNG file (default whgen-preview-<index>.png or -seq<sequence>.png here).")  # fmt: skip
@overwrite_option("picture")
@translate_errors
def preview(directory, index, sequence, frames, out_path, overwrite):
    """Render depth and every label map of a sample (or a sequence strip) as a PNG.

    Maps are in physical units (m, dBm, lx, degrees C), transmitters, lights and heat sources
    are marked, the evaluation areas outlined, invalid cells grey. Needs matplotlib
    (pip install matplotlib).
    """
    from warehouse_gen.report import preview_sample, preview_sequence

    if index is not None and sequence is not None:
        raise click.UsageError("give --index or --sequence, not both")
    if frames is not None and sequence is None:
        raise click.UsageError("--frames applies to a --sequence strip; give --sequence S")
    if sequence is not None:
        out = preview_sequence(directory, sequence, out_path or f"whgen-preview-seq{sequence}.png",
                               frames=frames or 6, overwrite=overwrite)  # fmt: skip
    else:
        index = index or 0
        out = preview_sample(directory, index, out_path or f"whgen-preview-{index}.png",
                             overwrite=overwrite)  # fmt: skip
    click.echo(f"wrote {out}", err=True)
