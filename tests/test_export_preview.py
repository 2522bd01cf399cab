"""Tier 4: exporting stored scenes to standard 3D formats and drawing datasets as PNGs.

Checks: every export reloads with trimesh with one group per material and all triangles; the
Mitsuba XML names one ITU (or permittivity-given) radio material per group and meshes that
exist; every GLB, OBJ and PLY export imported back without options is the same room with the
same materials and reproduces the stored depth within DEPTH_TOL_M on at least
ROUNDTRIP_AGREEMENT of the cells (the rest may sample a box edge); pictures open as PNGs of the
expected layout and are not blank (at least MIN_COLOURS distinct colours, invalid cells in
the invalid grey).
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from collections import Counter

import numpy as np
import pytest
import trimesh
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.exchange import SIONNA_ITU_TYPES, read_sample_scene
from warehouse_gen.geometry import scene_kinds, scene_to_mesh
from warehouse_gen.loader import WhgenDataset
from warehouse_gen.scene import KINDS, MATERIAL_NAMES

#: Its module fixture labels a dataset: with `-n N --dist loadgroup` one worker runs this module.
pytestmark = pytest.mark.xdist_group("export_preview")

ROUNDTRIP_AGREEMENT = 0.99
DEPTH_TOL_M = 6.0 / 1024  # float16 storage of height / room height
MIN_COLOURS = 50

PIL = pytest.importorskip("PIL.Image")
pytest.importorskip("matplotlib")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def labelled(tmp_path_factory, presets_file_module):
    out = tmp_path_factory.mktemp("ds") / "tiny"
    assert run("scenes", "--preset", "tiny", "--presets", presets_file_module, "--out", out,
               "sequences.frames=3", "sequences.scenes=2").exit_code == 0  # fmt: skip
    r = run("label", out, "--labels", "radio,light,heat", "--workers", 2)
    assert r.exit_code == 0, r.output
    return out


@pytest.fixture(scope="module")
def presets_file_module(tmp_path_factory):
    import yaml

    from tests.conftest import FIXTURE_GATHER_RAYS, TINY

    path = tmp_path_factory.mktemp("presets") / "presets.yaml"
    # few rays, no diffraction: the exports and pictures need labels of every kind, not
    # converged ones
    body = dict(TINY, labels={"radio": {"kind": "radio", "sbr_rays": 5000, "diffraction": False,
                                        "gather_rays": FIXTURE_GATHER_RAYS}})  # fmt: skip
    path.write_text(yaml.safe_dump({"presets": {"tiny": body}}))
    return path


def material_names(scene):
    return {MATERIAL_NAMES[int(m)] for m in np.unique(scene.material)}


def test_glb_obj_ply_reload_with_material_groups(labelled, tmp_path):
    scene, _ = read_sample_scene(labelled, 2)
    n_tri = 12 * len(scene)
    for fmt in ("glb", "obj", "ply"):
        out = tmp_path / f"s.{fmt}"
        r = run("export", labelled, "--index", 2, "--format", fmt, "--out", out)
        assert r.exit_code == 0, r.output
        loaded = trimesh.load(out, process=False, force="scene" if fmt != "ply" else "mesh")
        if fmt == "ply":
            ids = loaded.metadata["_ply_raw"]["face"]["data"]["material_id"].ravel()
            np.testing.assert_array_equal(ids, np.repeat(scene.material, 12))
            assert len(loaded.faces) == n_tri
        else:
            groups = {g.visual.material.name: len(g.faces) for g in loaded.geometry.values()}
            assert set(groups) == material_names(scene) and sum(groups.values()) == n_tri
    assert (tmp_path / "s.mtl").exists()
    again = run("export", labelled, "--index", 2, "--format", "glb", "--out", tmp_path / "s.glb")
    assert again.exit_code == 1 and "--overwrite" in again.output


def test_mitsuba_scene_for_sionna(labelled, tmp_path):
    scene, _ = read_sample_scene(labelled, 0)
    xml = tmp_path / "scene.xml"
    assert run("export", labelled, "--format", "mitsuba", "--out", xml).exit_code == 0
    root = ET.parse(xml).getroot()
    bsdfs = {b.get("id"): b for b in root.iter("bsdf")}
    # one radio material per whgen material and slab thickness: mat-<name>-t<mm>mm
    names = {i[len("mat-") :].rsplit("-t", 1)[0] for i in bsdfs}
    assert names == set(material_names(scene))
    for bsdf_id, b in bsdfs.items():
        name, mm = bsdf_id[len("mat-") :].rsplit("-t", 1)
        if name in SIONNA_ITU_TYPES:
            assert b.get("type") == "itu-radio-material"
            assert b.find("string[@name='type']").get("value") == name
        else:
            assert b.get("type") == "radio-material"
            assert float(b.find("float[@name='relative_permittivity']").get("value")) > 1
        thickness = float(b.find("float[@name='thickness']").get("value"))
        assert thickness == pytest.approx(int(mm.removesuffix("mm")) / 1000)
    total = 0
    for shape in root.iter("shape"):
        mesh = trimesh.load(xml.parent / shape.find("string[@name='filename']").get("value"),
                            process=False)  # fmt: skip
        total += len(mesh.faces)
        assert shape.find("ref").get("id").startswith("mat-")
    assert total == 12 * len(scene)


def test_mitsuba_export_loads_in_sionna_where_installed(labelled, tmp_path):
    rt = pytest.importorskip("sionna.rt")  # optional: CPU Sionna needs Dr.Jit's LLVM backend
    xml = tmp_path / "scene.xml"
    assert run("export", labelled, "--format", "mitsuba", "--out", xml).exit_code == 0
    scene = rt.load_scene(str(xml))
    names = {o.radio_material.name.rsplit("-t", 1)[0] for o in scene.objects.values()}
    assert names >= {"metal", "concrete"}


def test_box_faces_are_slabs_of_half_the_box_so_a_crossing_meets_its_extent():
    """A 1.2 x 1.0 x 0.4 m box: its x faces are 0.6 m slabs, y faces 0.5 m, z faces 0.2 m, so a
    ray through two opposite faces meets the box's extent of material (as whgen's volume)."""
    from warehouse_gen.exchange import face_thickness_m
    from warehouse_gen.scene import Scene, make_boxes

    scene = Scene(make_boxes([[0, 0, 0]], [[1.2, 1.0, 0.4]]), [5], [2], (5.0, 5.0, 3.0))
    thick = face_thickness_m(scene, "volume")
    normals = np.abs(scene_to_mesh(scene).face_normals()).argmax(axis=1)
    for axis, extent in enumerate((1.2, 1.0, 0.4)):
        assert np.allclose(2 * thick[normals == axis], extent)


@pytest.mark.parametrize("fmt", ["glb", "obj", "ply", "mitsuba"])
def test_every_export_imports_back_as_the_same_scene(labelled, tmp_path, fmt):
    """Exported, then imported without options: the same room (interior, walls, floor and
    ceiling outside it, never obstacles inside), the same materials triangle for triangle,
    and the same depth on at least ROUNDTRIP_AGREEMENT of the cells."""
    path = tmp_path / f"s.{'xml' if fmt == 'mitsuba' else fmt}"
    assert run("export", labelled, "--index", 1, "--format", fmt, "--out", path).exit_code == 0
    out = tmp_path / "back"
    r = run("import", path, "--out", out, "--resolution", 32)  # no --up, no --materials
    assert r.exit_code == 0, r.output
    m0, m1 = (json.loads((d / "manifest.json").read_text()) for d in (labelled, out))
    assert m1["room_size_m"] == pytest.approx(m0["room_size_m"], abs=1e-5)
    assert m1["import_offset_m"] == pytest.approx([0, 0, 0], abs=1e-5)
    assert m1["grid"] == m0["grid"]
    scene, _ = read_sample_scene(labelled, 1)
    surf = read_sample_scene(out, 0)[0].surface
    mesh = scene_to_mesh(scene)
    names = np.vectorize(MATERIAL_NAMES.get)
    assert Counter(names(mesh.material)) == Counter(names(surf.material))
    shell = [KINDS["floor"], KINDS["wall"], KINDS["ceiling"]]
    kinds0 = Counter(k for k in scene_kinds(scene).tolist() if k in shell)
    assert Counter(k for k in surf.kind.tolist() if k in shell) == kinds0
    centre = surf.vertices[surf.faces].mean(axis=1)
    size = np.asarray(m0["room_size_m"])
    inside = ((centre > 0.01) & (centre < size - 0.01)).all(axis=1)
    assert (surf.kind[inside] == KINDS["scanned"]).all()  # the shell is not inside the room
    d0 = WhgenDataset(labelled, task="depth")
    i = [int(d0[k]["sample_index"]) for k in range(len(d0))].index(1)
    h = m0["room_size_m"][2]
    a, b = d0[i]["depth"] * h, WhgenDataset(out, task="depth")[0]["depth"] * h
    assert (np.abs(a - b) < DEPTH_TOL_M).mean() >= ROUNDTRIP_AGREEMENT


def test_glb_is_y_up_and_says_it_is_whgens(labelled, tmp_path):
    path = tmp_path / "s.glb"
    assert run("export", labelled, "--format", "glb", "--out", path).exit_code == 0
    lo, hi = trimesh.load(path, force="scene", process=False).bounds
    wall = 0.3  # the default room's slabs: 6 m interior + floor and ceiling slabs on the y axis
    assert hi[1] - lo[1] == pytest.approx(6.0 + 2 * wall, abs=1e-4)
    assert hi[2] - lo[2] == pytest.approx(20.0 + 2 * wall, abs=1e-4)
    from warehouse_gen.exchange.meshimport.reading import read_export_marker

    marker = read_export_marker(path, "glb")
    assert marker.up == "y" and marker.room_hi[1] == pytest.approx(6.0)
    refused = run("import", path, "--out", tmp_path / "x", "--up", "z")
    assert refused.exit_code == 2 and "+y up" in refused.output
    assert not (tmp_path / "x").exists()


def png(path):
    img = PIL.open(path)
    img.load()
    return img, np.asarray(img.convert("RGB"))


@pytest.mark.slow
def test_preview_of_one_sample(labelled, tmp_path):
    out = tmp_path / "p.png"
    r = run("preview", labelled, "--index", 4, "--out", out)
    assert r.exit_code == 0, r.output
    img, rgb = png(out)
    # depth + 3 labels on top; below, the radio set's 7 channel maps (3.6 in each)
    assert img.format == "PNG" and img.width == 7 * 360 and img.height == 2 * 380
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) >= MIN_COLOURS
    channel_row = rgb[380:]
    assert len(np.unique(channel_row.reshape(-1, 3), axis=0)) >= MIN_COLOURS
    grey = np.array([0xBD, 0xBD, 0xBD])
    assert (np.abs(rgb.astype(int) - grey).sum(axis=2) == 0).sum() > 50  # invalid cells shown
    assert run("preview", labelled, "--index", 4, "--out", out).exit_code == 1  # no overwrite
    bad = run("preview", labelled, "--index", 999, "--out", tmp_path / "q.png")
    assert bad.exit_code == 2 and "out of range" in bad.output  # bad input


def test_preview_of_a_sequence_strip(labelled, tmp_path):
    out = tmp_path / "seq.png"
    assert run("preview", labelled, "--sequence", 1, "--frames", 3, "--out", out).exit_code == 0
    img, rgb = png(out)
    assert img.width == int(2.6 * 3 * 100 + 100) and img.height == 4 * 250  # 3 frames, 4 rows
    assert rgb.std() > 10
    both = run("preview", labelled, "--index", 1, "--sequence", 1, "--out", tmp_path / "x.png")
    assert both.exit_code == 2


@pytest.mark.slow
def test_info_plots_histograms_and_path_loss(labelled, tmp_path):
    out = tmp_path / "stats.png"
    r = run("info", labelled, "--plots", out)
    assert r.exit_code == 0 and "wrote" in r.output
    img, rgb = png(out)
    # depth, 3 label histograms, path loss, delay spread, angular spread and K-factor
    assert img.width == 1200 and img.height == 3 * 330
    assert len(np.unique(rgb.reshape(-1, 3), axis=0)) >= MIN_COLOURS
