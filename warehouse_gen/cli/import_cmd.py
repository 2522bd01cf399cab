"""``whgen import MESH --out DIR``: a user's own mesh as a one-scene dataset."""

from __future__ import annotations

import click

from warehouse_gen.config import MAX_RESOLUTION
from warehouse_gen.exchange import ImportConfig, read_material_map
from warehouse_gen.exchange.meshimport import UP_ROTATIONS
from warehouse_gen.pipeline import import_mesh
from warehouse_gen.scene import MATERIALS

from .options import PathArg, overwrite_option, translate_errors


@click.command(name="import")
@click.argument("mesh", type=PathArg(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=PathArg(), help="Output directory.")
@click.option(
    "--scale",
    type=float,
    default=ImportConfig.scale,
    show_default=True,
    help="Multiply coordinates into metres (0.001 for millimetres).",
)
@click.option(
    "--up",
    type=click.Choice(list(UP_ROTATIONS)),
    default=None,
    help="The file's up axis (default: y for glTF, as its specification says; z for PLY, OBJ "
    "and Mitsuba XML). whgen's own exports say theirs, and a contradicting --up is refused.",
)
@click.option(
    "--materials",
    "materials_path",
    type=PathArg(dir_okay=False),
    default=None,
    help="JSON or YAML mapping of the mesh's material keys to whgen materials, e.g. "
    '{"0": "concrete", "1": {"material": "wood", "thickness_m": 0.05}}.',
)
@click.option(
    "--default-material",
    type=click.Choice(list(MATERIALS)),
    default=ImportConfig.default_material,
    show_default=True,
    help="Material of faces the mapping does not cover.",
)
@click.option(
    "--resolution",
    type=click.IntRange(1, MAX_RESOLUTION),
    default=ImportConfig.resolution,
    show_default=True,
    help="Grid cells along the longer side of the mesh's plan.",
)
@click.option(
    "--ceiling-m",
    type=float,
    default=None,
    help="Ceiling height above the floor [m] (default: detected; everything above it is "
    "left out of the depth map, kept for the labels).",
)
@click.option(
    "--max-faces",
    type=click.IntRange(min=1),
    default=ImportConfig.max_faces,
    show_default=True,
    help="Refuse meshes with more triangles.",
)
@click.option(
    "--seed",
    type=click.IntRange(min=0, max=2**63 - 1),
    default=ImportConfig.seed,
    show_default=True,
    help="Root seed of the dataset (labels' Monte-Carlo parts use it).",
)
@overwrite_option("dataset")
@translate_errors
def import_(
    mesh, out_dir, scale, up, materials_path, default_material, resolution, ceiling_m,
    max_faces, seed, overwrite,
):  # fmt: skip
    """Import MESH (.ply, .obj, .glb, .gltf, or a Mitsuba .xml scene) as a one-scene dataset in OUT.

    Label it with `whgen label OUT`; positions (--tx X,Y,Z) are in whgen's frame: x and y from
    the mesh's lower plan corner, z from the floor (the offset is printed and stored).
    """
    config = ImportConfig(
        scale=scale,
        up=up,
        materials=read_material_map(materials_path) if materials_path else {},
        default_material=default_material,
        resolution=resolution,
        ceiling_m=ceiling_m,
        max_faces=max_faces,
        seed=seed,
    )
    manifest, report = import_mesh(mesh, out_dir, config, overwrite=overwrite,
                                   on_stage=lambda text: click.echo(text + " ...", err=True))  # fmt: skip
    for line in report.lines():
        click.echo(line, err=True)
    grid = manifest["grid"]
    click.echo(f"wrote 1 scene ({grid['ny']} x {grid['nx']} cells) to {out_dir}", err=True)
