"""Tiers 2 and 4: importing a user's own mesh (tiny analytic "scans" written at test time),
then labelling it and reading it back through the loader; every refusal with its message.

Tolerances: heights in the depth map within DEPTH_TOL_M (float16 storage of height / 6 m);
an exported-then-imported procedural scene reproduces the original depth on at least
ROUNDTRIP_AGREEMENT of the cells (the rest straddle a box edge on the shifted grid).
"""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
import trimesh
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.errors import MeshImportError
from warehouse_gen.exchange.examplescan import RACKS_X_M, SIZE_M, example_scan, write_ply
from warehouse_gen.exchange.meshimport import ImportConfig, MaterialEntry, find_solids
from warehouse_gen.labelscene import label_scene
from warehouse_gen.loader import WhgenDataset
from warehouse_gen.pipeline import import_mesh
from warehouse_gen.scene import KINDS, MATERIAL_NAMES, MATERIALS
from warehouse_gen.store import read_scenes

from .conftest import assert_handled

DEPTH_TOL_M = 6.0 / 1024
ROUNDTRIP_AGREEMENT = 0.95
SX, SY, H = SIZE_M
RACKS_X = RACKS_X_M  # two closed metal racks, 1.2 m deep, 4 m tall, y in [3, 13]


def scan_mesh(ceiling=True, scale=1.0, closed_shell=False):
    """The example room (warehouse_gen.exchange.examplescan): floor, walls and ceiling single sheets
    (id 0, concrete), a 4 cm wood partition sheet (id 2), two closed metal racks (id 1)."""
    return example_scan(ceiling=ceiling, scale=scale, closed_shell=closed_shell)


MAPPING = {"0": MaterialEntry("concrete"), "1": MaterialEntry("metal"),
           "2": MaterialEntry("wood", 0.04)}  # fmt: skip


@pytest.fixture
def scan_ply(tmp_path):
    return write_ply(tmp_path / "scan.ply", *scan_mesh())


def heights(out):
    with h5py.File(out / "train-00000-of-00001.h5", "r") as f:
        return f["depth"][0].astype(np.float64) * json.loads(f.attrs["room_size_m"])[2]


def test_scan_becomes_a_dataset_whose_depth_hides_the_ceiling(scan_ply, tmp_path):
    out = tmp_path / "ds"
    manifest, report = import_mesh(scan_ply, out, ImportConfig(materials=MAPPING, resolution=40))
    assert manifest["room_size_m"] == [SX, SY, H] and manifest["n_samples"] == 1
    assert (manifest["grid"]["nx"], manifest["grid"]["ny"]) == (40, 32)
    assert report.solids == 2 and report.placement.floor_found and report.placement.ceiling_found
    assert report.kinds["ceiling"] == 2 and report.kinds["floor"] == 2 and report.kinds["wall"] == 8
    h = heights(out)
    x = (np.arange(40) + 0.5) * 0.5
    y = (np.arange(32) + 0.5) * 0.5
    xx, yy = np.meshgrid(x, y)
    rack = np.zeros_like(xx, bool)
    for x0 in RACKS_X:
        rack |= (xx > x0) & (xx < x0 + 1.2) & (yy > 3) & (yy < 13)
    wall = (np.abs(xx - 8) < 0.5) & (yy > 1.5) & (yy < 14.5)  # cells the partition touches
    free = ~rack & ~wall
    np.testing.assert_allclose(h[rack], 4.0, atol=DEPTH_TOL_M)
    np.testing.assert_allclose(h[free], 0.0, atol=DEPTH_TOL_M)  # the ceiling is not drawn
    # the partition sheet has no thickness: drawn at its 3 m top in the column holding x = 8
    partition = (np.floor(xx / 0.5) == 16) & (yy > 2) & (yy < 14)
    np.testing.assert_allclose(h[partition], 3.0, atol=DEPTH_TOL_M)
    scene = read_scenes(out / "train-00000-of-00001.h5")[0]
    assert scene.surface is not None and len(scene) == 0
    assert set(np.unique(scene.surface.material)) == {
        MATERIALS[m] for m in ("concrete", "metal", "wood")
    }
    wood = scene.surface.material == MATERIALS["wood"]
    assert np.allclose(scene.surface.sheet_thickness_m[wood], 0.04)
    ls = label_scene(scene)
    assert len(ls.planes) == 6 and ls.overhead.sum() == 2  # the labels still see the ceiling
    assert ls.inside_solid([[12.6, 8, 1.0]])[0] and not ls.inside_solid([[5, 8, 1.0]])[0]


def test_import_label_verify_and_load_through_the_cli(scan_ply, tmp_path):
    mats = tmp_path / "materials.yaml"
    mats.write_text('"0": concrete\n"1": metal\n"2": {material: wood, thickness_m: 0.04}\n')
    out = tmp_path / "ds"
    runner = CliRunner()
    r = runner.invoke(main, ["import", str(scan_ply), "--out", str(out), "--materials", str(mats),
                             "--resolution", "32"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "2 closed solids" in r.output and "material key '2': 2 triangles -> wood" in r.output
    # a tenth of the default forward rays: the contrasts below are the deterministic paths'
    r = runner.invoke(main, ["label", str(out), "--tx", "4,8,3", "sbr_rays=200000"])
    assert r.exit_code == 0, r.output
    assert runner.invoke(main, ["verify", str(out)]).exit_code == 0
    info = runner.invoke(main, ["info", str(out)]).output
    assert "imported     scan.ply (ply" in info
    with pytest.raises(ValueError, match="window=0 for single frames"):
        WhgenDataset(out, task="stage2", label="radio", window=4)
    ds = WhgenDataset(out, task="stage2", label="radio")  # the default: the single frame
    item = ds[0]
    assert item["depth"].shape == (26, 32) and item["target"].shape == (26, 32)
    with h5py.File(out / "labels/radio/train-00000-of-00001.h5", "r") as f:
        rss, valid = f["rss_dbm"][0], f["valid"][0].astype(bool)
    cell = SX / 32
    row = int(8 / cell)
    col = lambda x: int(x / cell)  # noqa: E731
    assert not valid[row, col(12.6)] and valid[row, col(5)]  # inside a rack: invalid
    # behind the 4 cm wood partition: a little weaker than in front of it, far stronger than
    # behind the metal racks
    assert rss[row, col(7.5)] - rss[row, col(9.0)] < 6.0
    assert rss[row, col(9.0)] > rss[row, col(16.8)] + 15.0


def test_same_file_same_bytes_and_refusals_leave_data_untouched(scan_ply, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    cfg = ImportConfig(materials=MAPPING, resolution=24)
    import_mesh(scan_ply, a, cfg)
    import_mesh(scan_ply, b, cfg)
    assert (a / "train-00000-of-00001.h5").read_bytes() == (
        b / "train-00000-of-00001.h5"
    ).read_bytes()
    before = (a / "manifest.json").read_bytes()
    with pytest.raises(Exception, match="different whgen dataset"):
        import_mesh(scan_ply, a, ImportConfig(resolution=16))
    assert (a / "manifest.json").read_bytes() == before
    import_mesh(scan_ply, a, ImportConfig(resolution=16), overwrite=True)
    assert json.loads((a / "manifest.json").read_text())["grid"]["nx"] == 16


def test_millimetre_scan_needs_scale_and_y_up_glb_matches_z_up(tmp_path):
    v, f, ids = scan_mesh(scale=1000.0)
    mm = write_ply(tmp_path / "mm.ply", v, f, ids)
    runner = CliRunner()
    r = runner.invoke(main, ["import", str(mm), "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and "too large for a building" in r.output and "--scale" in r.output
    assert not (tmp_path / "x").exists()  # nothing written
    ok = runner.invoke(main, ["import", str(mm), "--out", str(tmp_path / "mm"), "--scale", "0.001",
                              "--resolution", "40"])  # fmt: skip
    assert ok.exit_code == 0, ok.output
    # the same room as a y-up glTF with one material per group
    v1, f1, ids1 = scan_mesh()
    yup = v1[:, [0, 2, 1]] * [1, 1, -1]  # (x, y, z) -> (x, z, -y): glTF's +y up
    scene = trimesh.Scene()
    for mid, name in ((0, "concrete"), (1, "metal"), (2, "wood")):
        sub = trimesh.Trimesh(yup, f1[ids1 == mid], process=False)
        sub.remove_unreferenced_vertices()
        sub.visual = trimesh.visual.TextureVisuals(
            material=trimesh.visual.material.PBRMaterial(name=name)
        )
        scene.add_geometry(sub, geom_name=name)
    glb = tmp_path / "scan.glb"
    glb.write_bytes(scene.export(file_type="glb"))
    r = runner.invoke(main, ["import", str(glb), "--out", str(tmp_path / "glb"), "--up", "y",
                             "--resolution", "40"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "material key 'metal': 24 triangles -> metal (by name)" in r.output
    np.testing.assert_allclose(
        heights(tmp_path / "glb"), heights(tmp_path / "mm"), atol=DEPTH_TOL_M
    )
    # glTF is +y up by its specification: the default for .glb without --up
    r = runner.invoke(main, ["import", str(glb), "--out", str(tmp_path / "auto"),
                             "--resolution", "40"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "up axis y" in r.output
    np.testing.assert_array_equal(heights(tmp_path / "auto"), heights(tmp_path / "glb"))


def test_a_malformed_whgen_export_marker_is_refused(tmp_path):
    v, f, ids = scan_mesh()
    path = write_ply(tmp_path / "scan.ply", v, f, ids)
    data = path.read_bytes()
    head, _, rest = data.partition(b"\n")
    fmt, _, body = rest.partition(b"\n")
    bad = b'comment whgen-export {"up": "sideways", "room_m": [[0, 0, 0], [1, 1, 1]]}\n'
    path.write_bytes(head + b"\n" + fmt + b"\n" + bad + body)
    r = CliRunner().invoke(main, ["import", str(path), "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and "whgen-export marker is malformed" in r.output
    assert not (tmp_path / "x").exists()


def test_obj_groups_map_by_name_with_a_default(tmp_path):
    v, f, ids = scan_mesh()
    names = {0: "shell", 1: "steel", 2: "panel"}
    lines = ["mtllib scan.mtl"] + [f"v {x} {y} {z}" for x, y, z in v]
    for mid, name in names.items():
        lines.append(f"usemtl {name}")
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f[ids == mid]]
    (tmp_path / "scan.obj").write_text("\n".join(lines) + "\n")
    (tmp_path / "scan.mtl").write_text(
        "".join(f"newmtl {n}\nKd 0.5 0.5 0.5\n" for n in names.values())
    )
    cfg = ImportConfig(materials={"steel": MaterialEntry("metal")}, default_material="plasterboard",
                       resolution=20)  # fmt: skip
    _, report = import_mesh(tmp_path / "scan.obj", tmp_path / "ds", cfg)
    assert report.materials["steel"] == (24, "metal")
    assert report.materials["panel"] == (2, "plasterboard (default)")
    assert report.solids == 2
    # without its .mtl file the groups keep their usemtl names
    (tmp_path / "scan.mtl").unlink()
    _, report = import_mesh(tmp_path / "scan.obj", tmp_path / "ds2", cfg)
    assert report.materials["steel"] == (24, "metal") and "shell" in report.materials


def test_a_watertight_room_shell_is_walls_not_an_obstacle(tmp_path):
    path = write_ply(tmp_path / "shell.ply", *scan_mesh(closed_shell=True))
    manifest, report = import_mesh(
        path, tmp_path / "ds", ImportConfig(materials=MAPPING, resolution=20)
    )
    assert report.solids == 2  # the racks; the shell is sheets
    scene = read_scenes(tmp_path / "ds" / "train-00000-of-00001.h5")[0]
    assert not label_scene(scene).inside_solid([[5.0, 8.0, 1.5]])[0]
    assert heights(tmp_path / "ds").max() == pytest.approx(4.0, abs=DEPTH_TOL_M)


def test_the_radio_label_sees_the_ceiling_the_depth_map_hides(tmp_path):
    """Same room with and without its ceiling sheet: identical depth maps, but the ceiling's
    reflection adds power in line of sight (image method off the detected ceiling plane)."""
    cfg = ImportConfig(materials=MAPPING, resolution=20, ceiling_m=H)
    with_c = write_ply(tmp_path / "with.ply", *scan_mesh(ceiling=True))
    without = write_ply(tmp_path / "without.ply", *scan_mesh(ceiling=False))
    maps = {}
    for name, path in (("with", with_c), ("without", without)):
        out = tmp_path / name
        import_mesh(path, out, cfg)
        r = CliRunner().invoke(main, ["label", str(out), "--tx", "4,8,3", "sbr_rays=0"])
        assert r.exit_code == 0, r.output
        with h5py.File(out / "labels/radio/train-00000-of-00001.h5", "r") as f:
            maps[name] = (f["rss_dbm"][0], f["los"][0].astype(bool))
    np.testing.assert_array_equal(heights(tmp_path / "with"), heights(tmp_path / "without"))
    (a, los), (b, _) = maps["with"], maps["without"]
    gain = (a - b)[los]
    assert np.median(gain) > 0.1 and (gain > -1e-3).all()  # ~0.2 dB off a concrete ceiling


def test_ceiling_detection_and_the_ceiling_option(tmp_path):
    open_top = write_ply(tmp_path / "open.ply", *scan_mesh(ceiling=False))
    _, report = import_mesh(
        open_top, tmp_path / "a", ImportConfig(materials=MAPPING, resolution=20)
    )
    assert not report.placement.ceiling_found and report.placement.size_m[2] == pytest.approx(H)
    _, report = import_mesh(open_top, tmp_path / "b",
                            ImportConfig(materials=MAPPING, resolution=20, ceiling_m=5.0))  # fmt: skip
    assert report.placement.ceiling_found and report.placement.size_m[2] == pytest.approx(5.0)
    assert report.kinds.get("ceiling", 0) == 0  # the walls reach 6 m but are not ceiling sheets
    # the wall sheets' tops above 5 m are not drawn either: only racks remain in the depth map
    assert heights(tmp_path / "b").max() == pytest.approx(4.0, abs=5.0 / 1024)


def test_a_level_under_two_metres_is_no_ceiling(tmp_path):
    """The example room scaled to 1.8 m high: its top sheet lies under MIN_CEILING_HEIGHT_M (2 m)
    above the floor, so it is an obstacle like a table top, not the ceiling (the room then
    reaches the top vertex); at half scale (3 m) it is the ceiling."""
    from warehouse_gen.exchange.meshimport.levels import MIN_CEILING_HEIGHT_M

    for scale, found in ((0.3, False), (0.5, True)):
        v, f, ids = scan_mesh(scale=scale)
        assert (v[:, 2].max() < MIN_CEILING_HEIGHT_M) == (not found)
        _, report = import_mesh(write_ply(tmp_path / f"s{scale}.ply", v, f, ids),
                                tmp_path / f"ds{scale}", ImportConfig(resolution=20))  # fmt: skip
        assert report.placement.ceiling_found == found
        assert report.kinds.get("ceiling", 0) == (2 if found else 0)
        assert report.placement.size_m[2] == pytest.approx(v[:, 2].max())


def test_find_solids_rewinds_inside_out_boxes_and_keeps_touching_boxes_apart():
    a = trimesh.creation.box(bounds=[[0, 0, 0], [1, 1, 1]])
    b = trimesh.creation.box(bounds=[[1, 0, 0], [2, 1, 1]])  # shares the face x = 1 with a
    v = np.concatenate([a.vertices, b.vertices])
    f = np.concatenate([np.asarray(a.faces)[:, ::-1], np.asarray(b.faces) + 8])  # a inside out
    faces, solid = find_solids(v, f)
    assert sorted(np.unique(solid)) == [0, 1]
    tri = v[faces]
    signed = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])) / 6
    assert np.bincount(solid, weights=signed) == pytest.approx([1.0, 1.0])


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda p: p.with_suffix(".stl").write_text("solid x"), "unsupported mesh format"),
        (lambda p: p.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"),
         "cannot read as PLY"),
        (lambda p: write_ply(p, np.zeros((3, 3)), np.zeros((0, 3), int)), "no triangles"),
        (lambda p: write_ply(p, np.array([[0, 0, 0], [10, 0, 0], [0, np.nan, 3]]), np.array([[0, 1, 2]])),
         "NaN or infinite"),
        (lambda p: write_ply(p, *scan_mesh()[:2]) and None, "more than the limit of 10"),
        (lambda p: write_ply(p, np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0.2]]), np.array([[0, 1, 2]])),
         "spans only"),
        (lambda p: write_ply(p, np.array([[0, 0, 0], [0, 10, 0], [10, 0, 0]]), np.array([[0, 1, 2]])),
         "flat"),
    ],
)  # fmt: skip
def test_bad_meshes_are_refused_with_one_message(tmp_path, make, message):
    path = tmp_path / "bad.ply"
    make(path)
    target = path.with_suffix(".stl") if "unsupported" in message else path
    r = CliRunner().invoke(main, ["import", str(target), "--out", str(tmp_path / "out"),
                                  "--max-faces", "10"])  # fmt: skip
    assert_handled(r, 2)
    assert message in r.output
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("text", "message"),
    ids=["unknown", "thickness", "not-a-name", "list", "bad-json", "too-many", "too-deep"],
    argvalues=[
        ('{"0": "wod"}', "unknown material 'wod'"),
        ('{"1": {"material": "wood", "thickness_m": -1}}', "thickness_m: must be in (0, 5]"),
        ('{"1": 3}', "must be a material name"),
        ("[1, 2]", "must be a mapping"),
        ("{not json", "not valid JSON or YAML"),
        (
            "{" + ", ".join(f'"{i}": "concrete"' for i in range(10_001)) + "}",
            "more than 10000 material",
        ),
        ("a: [" + "[" * 2000 + "]" * 2000 + "]", "not valid JSON or YAML"),
    ],
)
def test_bad_material_files_name_the_key(scan_ply, tmp_path, text, message):
    mats = tmp_path / ("m.yaml" if text.startswith("a:") else "m.json")
    mats.write_text(text)
    r = CliRunner().invoke(main, ["import", str(scan_ply), "--out", str(tmp_path / "o"),
                                  "--materials", str(mats)])  # fmt: skip
    assert r.exit_code == 2 and message in r.output, r.output
    assert str(mats) in r.output and not (tmp_path / "o").exists()


def test_mesh_import_error_is_a_whgen_error(tmp_path):
    with pytest.raises(MeshImportError, match="no such file"):
        import_mesh(tmp_path / "missing.ply", tmp_path / "o")
    assert KINDS["scanned"] == 9 and MATERIAL_NAMES[10] == "ceiling_board"


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".glb"])
def test_truncated_and_corrupted_mesh_files_never_crash(tmp_path, suffix):
    """Valid files cut short or with flipped bytes: imported (exit 0) or refused with one
    message (exit 2), never a traceback."""
    v, f, ids = scan_mesh()
    good = tmp_path / f"good{suffix}"
    if suffix == ".ply":
        write_ply(good, v, f, ids)
    elif suffix == ".obj":
        good.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v)
                        + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f))  # fmt: skip
    else:
        good.write_bytes(trimesh.Trimesh(v, f, process=False).export(file_type="glb"))
    data = good.read_bytes()
    rng = np.random.default_rng(0)
    runner = CliRunner()
    for k in range(12):
        bad = bytearray(data[: int(rng.integers(1, len(data)))] if k % 2 else data)
        if not k % 2:
            for i in rng.integers(0, len(bad), 8):
                bad[i] = int(rng.integers(0, 256))
        path = tmp_path / f"case{k}{suffix}"
        path.write_bytes(bytes(bad))
        r = runner.invoke(main, ["import", str(path), "--out", str(tmp_path / f"o{k}")])
        assert_handled(r, 0 if r.exit_code == 0 else 2)


def test_a_damaged_surface_in_a_shard_is_named(scan_ply, tmp_path):
    from warehouse_gen.errors import ShardError
    from warehouse_gen.store import verify_dataset

    out = tmp_path / "ds"
    import_mesh(scan_ply, out, ImportConfig(resolution=16))
    shard = out / "train-00000-of-00001.h5"
    with h5py.File(shard, "r+") as f:
        faces = f["geometry/surface/faces"]
        data = faces[...]
        data[0, 0] = 10_000  # a vertex that does not exist
        del f["geometry/surface/faces"]
        f["geometry/surface"].create_dataset("faces", data=data)
    with pytest.raises(ShardError, match="invalid geometry/surface"):
        read_scenes(shard)
    problems = verify_dataset(out)["problems"]
    assert any("geometry/surface" in p for p in problems) and any("sha256" in p for p in problems)


def test_room_walls_stay_walls_whatever_the_float32_rounding(tmp_path):
    """Scans far from the origin: after placement the walls' float32 vertices can land a hair
    inside the room bounds. They must not become interior sheets (an obstacle column in the heat
    slice, a wall in every edge cell of the diffraction profile)."""
    from raytrace import GridSpec

    for k in range(20):
        v, f, ids = scan_mesh(scale=1 + 0.0137 * k)
        v = v + [123.4567 + k * 1.111, 7.891 + k * 0.37, 0.0]
        out = tmp_path / f"ds{k}"
        manifest, _ = import_mesh(write_ply(tmp_path / f"s{k}.ply", v, f, ids), out,
                                  ImportConfig(resolution=32))  # fmt: skip
        ls = label_scene(read_scenes(out / "train-00000-of-00001.h5")[0])
        grid = GridSpec.from_attrs(manifest["grid"])
        cells, tops = ls.sheet_cells(grid, 1.0), np.isfinite(ls.vertical_sheet_heights(grid))
        for a in (cells, tops):
            assert not (a[:, 0].any() or a[:, -1].any() or a[0].any() or a[-1].any()), k
        assert cells.any() and tops.any()  # the partition is still seen


@pytest.mark.parametrize(
    ("xml", "message"),
    [
        ('<scene version="2.1.0"><shape type="sphere" id="s"/></scene>', "of type 'sphere'"),
        ('<scene version="2.1.0"><shape type="ply" id="p">'
         '<string name="filename" value="meshes/none.ply"/></shape></scene>', "does not exist"),
        ('<scene version="2.1.0"><shape type="ply" id="p"><transform name="to_world"/>'
         '<string name="filename" value="a.ply"/></shape></scene>', "has a transform"),
        ("<scene><shape", "cannot read as a Mitsuba XML scene"),
        ("<mesh/>", "not a Mitsuba scene"),
    ],
)  # fmt: skip
def test_mitsuba_scenes_whgen_cannot_place_are_refused(tmp_path, xml, message):
    path = tmp_path / "scene.xml"
    path.write_text(xml)
    r = CliRunner().invoke(main, ["import", str(path), "--out", str(tmp_path / "x")])
    assert r.exit_code == 2 and message in r.output, r.output
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("slabs", ["material", "volume"])
def test_a_scan_exported_for_sionna_keeps_each_materials_own_thickness(scan_ply, tmp_path, slabs):
    """The Mitsuba export of an imported scan: every BSDF's thickness is the thickness its
    surfaces have in whgen (concrete sheets 0.2 m and metal 2 mm, the materials' typical
    thickness; the partition 0.04 m from the mapping), in either slab mode."""
    import xml.etree.ElementTree as ET

    from warehouse_gen.exchange import export_scene, read_sample_scene

    import_mesh(scan_ply, tmp_path / "ds", ImportConfig(materials=MAPPING, resolution=40))
    scene, _ = read_sample_scene(tmp_path / "ds", 0)
    xml = tmp_path / f"{slabs}.xml"
    export_scene(scene, xml, "mitsuba", slabs=slabs)
    got = {b.get("id"): float(b.find("float[@name='thickness']").get("value"))
           for b in ET.parse(xml).getroot().iter("bsdf")}  # fmt: skip
    assert got == {"mat-concrete-t200mm": 0.2, "mat-metal-t2mm": 0.002, "mat-wood-t40mm": 0.04}


def test_a_wall_a_few_centimetres_off_the_plan_bounds_is_flattened_onto_them(tmp_path):
    """A scanned wall is never perfectly flat: a vertex of the x = 0 wall 3 cm inside the room
    is put back on the wall's plane (x = 0), and the wall stays a wall."""
    v, f, ids = scan_mesh()
    on_x0 = (np.abs(v[f][:, :, 0]) < 1e-9).all(axis=1)
    only = [i for i in np.unique(f[on_x0]) if not np.isin(i, f[~on_x0]).any()]
    assert only, "the example scan has a vertex only the x = 0 wall uses"
    v = v.copy()
    v[only[0], 0] = 0.03
    out = tmp_path / "ds"
    manifest, report = import_mesh(write_ply(tmp_path / "s.ply", v, f, ids), out,
                                   ImportConfig(resolution=40))  # fmt: skip
    surface = read_scenes(out / "train-00000-of-00001.h5")[0].surface
    assert surface.vertices[only[0], 0] == pytest.approx(-manifest["import_offset_m"][0], abs=1e-6)
    assert report.kinds["wall"] == 8


def test_mapping_keys_the_mesh_does_not_use_are_reported(scan_ply, tmp_path):
    mapping = {**MAPPING, "9": MaterialEntry("glass")}
    _, report = import_mesh(
        scan_ply, tmp_path / "ds", ImportConfig(materials=mapping, resolution=40)
    )
    assert report.unused_keys == ["9"]
    (tmp_path / "m.yaml").write_text('"0": concrete\n"1": metal\n"2": wood\n"9": glass\n')
    r = CliRunner().invoke(main, ["import", str(scan_ply), "--out", str(tmp_path / "cli"),
                                  "--materials", str(tmp_path / "m.yaml")])  # fmt: skip
    assert r.exit_code == 0 and "mapping keys not in the mesh: '9'" in r.output, r.output
