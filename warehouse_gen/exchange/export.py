"""``whgen export``: one stored scene as a standard 3D file, grouped by material.

Formats: ``glb`` (one mesh and one PBR material per whgen material, +Y up as glTF requires),
``obj`` (+ ``.mtl``, one ``usemtl`` group per material), ``ply`` (one mesh, face properties
``material_id`` and ``kind_id`` with whgen's ids), and ``mitsuba`` (a Mitsuba 3 XML scene with
one PLY mesh per material and ITU radio materials, loadable by Sionna RT's ``load_scene``).

All four carry a *whgen export marker* (:func:`export_marker`: the file's up axis, the room
interior in the file's coordinates and the material names of the ids) in the glTF
``asset.extras``, an OBJ comment, a PLY header comment and an XML comment, so that ``whgen
import`` reads whgen's own files back as the same room with the same materials.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from labels import DEFAULT_SHEET_THICKNESS_M, get_material
from labels.radio import RadioConfig
from warehouse_gen import __version__
from warehouse_gen.errors import WhgenError
from warehouse_gen.geometry import scene_kinds, scene_to_mesh
from warehouse_gen.scene import MATERIAL_NAMES, Scene
from warehouse_gen.store import (
    check_output_file,
    check_shard,
    locate_sample,
    read_manifest,
    read_scenes,
    write_bytes_atomic,
)

from .marker import MARKER, export_marker

FORMATS = ("glb", "obj", "ply", "mitsuba")
#: Frequency of the non-ITU materials' permittivity in a Mitsuba export: the radio labels' own.
DEFAULT_FREQUENCY_HZ = RadioConfig.frequency_hz
#: whgen (x, y, z) -> glTF (x, z, -y): +Y up, a proper rotation (winding is kept).
TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

#: Sionna RT's ``itu-radio-material`` types (ITU-R P.2040-3 Table 3); other whgen materials are
#: exported as ``radio-material`` with their permittivity and conductivity at the frequency.
SIONNA_ITU_TYPES = (
    "concrete", "brick", "plasterboard", "wood", "glass", "ceiling_board", "chipboard",
    "plywood", "marble", "metal",
)  # fmt: skip

#: Display colours (RGB in [0, 1]) of the materials in viewers.
COLORS = {
    "concrete": (0.62, 0.62, 0.60), "metal": (0.30, 0.42, 0.62), "cardboard": (0.76, 0.60, 0.38),
    "wood": (0.55, 0.38, 0.22), "plasterboard": (0.90, 0.90, 0.86), "glass": (0.70, 0.85, 0.90),
    "brick": (0.65, 0.30, 0.22), "chipboard": (0.72, 0.58, 0.40), "plywood": (0.78, 0.64, 0.44),
    "human_body": (0.90, 0.55, 0.45), "ceiling_board": (0.85, 0.85, 0.80),
    "marble": (0.92, 0.92, 0.92),
}  # fmt: skip


def read_sample_scene(directory, index: int) -> tuple[Scene, dict]:
    """The stored :class:`Scene` of global sample ``index`` of a dataset, and its manifest."""
    directory = Path(directory)
    manifest = read_manifest(directory)
    rec, local = locate_sample(manifest, index, directory)
    return read_scenes(check_shard(directory / rec["file"], rec), [local])[0], manifest


def material_groups(scene: Scene):
    """Yield ``(material name, vertices (nv, 3) float32, faces (nt, 3) int32)`` per material,
    each with only its own vertices."""
    mesh = scene_to_mesh(scene)
    for mid in np.unique(mesh.material):
        faces = mesh.faces[mesh.material == mid]
        used, inverse = np.unique(faces, return_inverse=True)
        yield (MATERIAL_NAMES[int(mid)], mesh.vertices[used],
               inverse.reshape(-1, 3).astype(np.int32))  # fmt: skip


def _marker_json(marker: dict) -> str:
    import json

    return json.dumps(marker, sort_keys=True, separators=(",", ":"))


def _glb(scene: Scene) -> bytes:
    import trimesh

    out = trimesh.Scene()
    for name, v, f in material_groups(scene):
        # glTF is +Y up (its specification): viewers show whgen's z-up frame on its side
        mesh = trimesh.Trimesh(v.astype(np.float64) @ TO_Y_UP.T, f, process=False)
        rgba = [*COLORS.get(name, (0.7, 0.7, 0.7)), 1.0]
        mesh.visual = trimesh.visual.TextureVisuals(
            material=trimesh.visual.material.PBRMaterial(name=name, baseColorFactor=rgba)
        )
        out.add_geometry(mesh, geom_name=name, node_name=name)
    marker = export_marker(scene, "y", TO_Y_UP)

    def mark(tree):
        tree["asset"]["generator"] = f"whgen {__version__} (trimesh)"
        tree["asset"]["extras"] = {MARKER: marker}

    return trimesh.exchange.gltf.export_glb(out, tree_postprocessor=mark)


def _obj(scene: Scene, mtl_name: str) -> tuple[bytes, bytes]:
    obj = ["# whgen scene: one group per material (whgen material names), +z up",
           f"# {MARKER} {_marker_json(export_marker(scene))}", f"mtllib {mtl_name}"]  # fmt: skip
    mtl = ["# whgen materials (display colours only)"]
    base = 1
    for name, v, f in material_groups(scene):
        obj.append(f"o {name}")
        obj.extend(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in v.astype(np.float64))
        obj.append(f"usemtl {name}")
        obj.extend(f"f {a} {b} {c}" for a, b, c in (f + base))
        base += len(v)
        r, g, b = COLORS.get(name, (0.7, 0.7, 0.7))
        mtl.extend([f"newmtl {name}", f"Kd {r:.3f} {g:.3f} {b:.3f}", ""])
    return ("\n".join(obj) + "\n").encode(), ("\n".join(mtl) + "\n").encode()


def _ply(scene: Scene) -> bytes:
    import trimesh

    mesh = scene_to_mesh(scene)
    tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    tm.face_attributes["material_id"] = mesh.material.astype(np.int32)
    tm.face_attributes["kind_id"] = scene_kinds(scene).astype(np.int32)
    data = trimesh.exchange.ply.export_ply(tm, encoding="binary", include_attributes=True)
    # The marker goes into the header as a comment (after the format line, where the PLY
    # specification allows comments): material names for the ids, up axis, room.
    head, sep, rest = data.partition(b"\n")
    comment = f"comment {MARKER} {_marker_json(export_marker(scene))}".encode("ascii")
    if not head.startswith(b"ply"):  # pragma: no cover - trimesh always writes the magic first
        raise WhgenError("unexpected PLY header from trimesh")
    fmt, sep2, body = rest.partition(b"\n")
    return head + sep + fmt + sep2 + comment + b"\n" + body


def _plain_ply(v, f) -> bytes:
    import trimesh

    tm = trimesh.Trimesh(v, f, process=False)
    return trimesh.exchange.ply.export_ply(tm, encoding="binary", include_attributes=False)


def mitsuba_bsdf(name: str, thickness_m: float, frequency_hz: float, bsdf_id: str) -> str:
    """The Mitsuba XML ``<bsdf>`` of a whgen material (as a slab of ``thickness_m``) for
    Sionna RT, with id ``bsdf_id``."""
    if name in SIONNA_ITU_TYPES:
        body = (f'    <string name="type" value="{name}"/>\n'
                f'    <float name="thickness" value="{thickness_m:g}"/>\n')  # fmt: skip
        kind = "itu-radio-material"
    else:
        mat = get_material(name)
        eps = mat.relative_permittivity(frequency_hz).real
        body = (f'    <float name="relative_permittivity" value="{eps:g}"/>\n'
                f'    <float name="conductivity" value="{mat.conductivity(frequency_hz):g}"/>\n'
                f'    <float name="thickness" value="{thickness_m:g}"/>\n')  # fmt: skip
        kind = "radio-material"
    return f'  <bsdf type="{kind}" id={quoteattr(bsdf_id)}>\n{body}  </bsdf>\n'


#: Slab thicknesses written for box faces are rounded to this (metres): a goods box's faces
#: then share a few radio materials.
VOLUME_THICKNESS_STEP_M = 0.01


#: How the Mitsuba export gives slab thicknesses: ``material`` (one per material, the default
#: sheet thickness; a box keeps all its faces in one shape, so ``whgen import`` reads it back
#: as the same solids) or ``volume`` (each box face half its box's extent, so Sionna RT meets
#: as much material through a goods box as whgen's volume does; a box's faces then sit in
#: several shapes, and an import reads them as sheets).
SLAB_MODES = ("material", "volume")


def face_thickness_m(scene: Scene, slabs: str = "material") -> np.ndarray:
    """(nt,) metres: the slab thickness of each triangle of :func:`scene_to_mesh` for tools that
    treat every surface as a thin slab (Sionna RT), by :data:`SLAB_MODES` ``slabs``. With
    ``volume`` a box face gets half the box's extent along its normal, so a ray crossing the box
    through two faces meets as much material as whgen's volume (the chord, at any angle through
    parallel faces); an imported sheet its own thickness; an imported solid its material's
    default sheet thickness. With ``material`` every face its material's default sheet
    thickness (a sheet its own)."""
    mesh = scene_to_mesh(scene)
    if slabs == "material":
        names = [MATERIAL_NAMES[int(m)] for m in mesh.material]
        out = np.array([DEFAULT_SHEET_THICKNESS_M[n] for n in names], dtype=np.float64)
        if scene.surface is not None:
            sheets = scene.surface.solid < 0
            tail = out[len(out) - scene.surface.n_triangles :]
            tail[sheets] = scene.surface.sheet_thickness_m[sheets]
        return out
    size = (scene.boxes[:, 1] - scene.boxes[:, 0]).astype(np.float64)
    n_box = 12 * len(scene)
    axis = np.abs(mesh.face_normals()[:n_box]).argmax(axis=1)
    half = 0.5 * size[np.repeat(np.arange(len(scene)), 12), axis]
    step = VOLUME_THICKNESS_STEP_M
    out = [np.maximum(np.round(half / step) * step, step)]
    if scene.surface is not None:
        surf = scene.surface
        default = np.array(
            [DEFAULT_SHEET_THICKNESS_M[MATERIAL_NAMES[int(m)]] for m in surf.material]
        )
        out.append(np.where(surf.solid >= 0, default, surf.sheet_thickness_m.astype(np.float64)))
    return np.concatenate(out)


def slab_groups(scene: Scene, slabs: str = "material"):
    """Yield ``(material name, thickness_m, vertices, faces)`` per material and face thickness
    (see :func:`face_thickness_m`), each with only its own vertices."""
    mesh = scene_to_mesh(scene)
    thickness = face_thickness_m(scene, slabs)
    keys = np.stack([mesh.material.astype(np.float64), thickness], axis=1)
    for mid, thick in np.unique(keys, axis=0):
        sel = (mesh.material == mid) & (thickness == thick)
        faces = mesh.faces[sel]
        used, inverse = np.unique(faces, return_inverse=True)
        yield (MATERIAL_NAMES[int(mid)], float(thick), mesh.vertices[used],
               inverse.reshape(-1, 3).astype(np.int32))  # fmt: skip


def _mitsuba(scene: Scene, xml_path: Path, frequency_hz: float, overwrite: bool,
             slabs: str) -> list[Path]:  # fmt: skip
    mesh_dir = xml_path.parent / "meshes"
    mesh_dir.mkdir(parents=True, exist_ok=True)
    bsdfs, shapes, written = [], [], []
    for name, thick, v, f in slab_groups(scene, slabs):
        key = f"{name}-t{thick * 1000:.0f}mm"
        ply = mesh_dir / f"{xml_path.stem}-{key}.ply"
        check_output_file(ply, overwrite)
        write_bytes_atomic(ply, _plain_ply(v, f))
        written.append(ply)
        bsdfs.append(mitsuba_bsdf(name, thick, frequency_hz, "mat-" + key))
        rel = f"meshes/{ply.name}"
        shapes.append(
            f'  <shape type="ply" id={quoteattr("mesh-" + key + "-surfaces")}>\n'
            f'    <string name="filename" value={quoteattr(rel)}/>\n'
            f'    <ref id={quoteattr("mat-" + key)} name="bsdf"/>\n'
            "  </shape>\n"
        )
    xml = ('<scene version="2.1.0">\n'
           f"  <!-- whgen scene; radio materials for {frequency_hz:g} Hz where not ITU -->\n"
           f"  <!-- {MARKER} {_marker_json(export_marker(scene))} -->\n"
           + "".join(bsdfs) + "".join(shapes) + "</scene>\n")  # fmt: skip
    write_bytes_atomic(xml_path, xml.encode())
    return [xml_path, *written]


def export_scene(
    scene: Scene, path, format: str, *, frequency_hz: float = DEFAULT_FREQUENCY_HZ,
    overwrite: bool = False,
    slabs: str = "material",
) -> list[Path]:  # fmt: skip
    """Write ``scene`` to ``path`` in ``format``; returns the files written.

    ``mitsuba`` writes ``path`` (the XML) and ``meshes/<stem>-<material>-t<mm>mm.ply`` beside
    it, one radio material per material and slab thickness (``slabs``, see
    :data:`SLAB_MODES`); ``obj`` writes ``path`` and ``<stem>.mtl``. Existing files are
    refused unless ``overwrite``.
    """
    if format not in FORMATS:
        raise WhgenError(f"unknown export format {format!r} (choose from {', '.join(FORMATS)})")
    if slabs not in SLAB_MODES:
        raise WhgenError(f"unknown slab mode {slabs!r} (choose from {', '.join(SLAB_MODES)})")
    path = Path(path)
    check_output_file(path, overwrite)
    if format == "glb":
        write_bytes_atomic(path, _glb(scene))
        return [path]
    if format == "ply":
        write_bytes_atomic(path, _ply(scene))
        return [path]
    if format == "obj":
        mtl = path.with_suffix(".mtl")
        check_output_file(mtl, overwrite)
        obj_bytes, mtl_bytes = _obj(scene, mtl.name)
        write_bytes_atomic(mtl, mtl_bytes)
        write_bytes_atomic(path, obj_bytes)
        return [path, mtl]
    return _mitsuba(scene, path, frequency_hz, overwrite, slabs)
