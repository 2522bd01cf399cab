"""Tier 4: `whgen label` end to end on a tiny dataset, read back from disk."""

from __future__ import annotations

import json
import re

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from warehouse_gen.cli import main
from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.store import read_manifest, sha256_file

from .conftest import FIXTURE_GATHER_RAYS, assert_handled, files_of, tiny_config

#: Few rays and no diffraction (a third of a tiny map's cost): these tests check the pipeline,
#: not converged maps; the radio tiers check the physics on their own scenes.
FAST = ["sbr_rays=5000", f"gather_rays={FIXTURE_GATHER_RAYS}", "diffraction=false"]


@pytest.fixture
def dataset(tmp_path):
    out = tmp_path / "ds"
    generate_dataset(tiny_config(sequences={"scenes": 2, "frames": 3, "test_fraction": 0.5}), out)
    return out


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def label_arrays(directory, name):
    out = {}
    for path in sorted((directory / "labels" / name).glob("*.h5")):
        with h5py.File(path, "r") as f:
            for k in ("rss_dbm", "path_gain_db", "rqmap", "los", "valid", "sample_index"):
                out[(path.name, k)] = f[k][...]
    return out


def test_label_writes_label_shards_and_manifest_entries(dataset):
    scene_bytes = {p.name: p.read_bytes() for p in dataset.glob("*.h5")}
    result = run("label", dataset, "--name", "tx-corner", "--tx", "corner", *FAST)
    assert result.exit_code == 0, result.output
    m = read_manifest(dataset)
    entry = m["labels"]["tx-corner"]
    assert entry["kind"] == "radio" and entry["transmitters"][0]["position_m"] == [
        1.0,
        1.0,
        5.5,
    ]  # 0.5 m under the 6 m ceiling
    assert (
        entry["label_config"]["frequency_hz"] == 3.5e9 and entry["radio_config"]["sbr_rays"] == 5000
    )
    assert [r["scene_file"] for r in entry["shards"]] == [r["file"] for r in m["shards"]]
    for rec in entry["shards"]:
        path = dataset / rec["file"]
        assert sha256_file(path) == rec["sha256"] and path.stat().st_size == rec["bytes"]
        with h5py.File(path, "r") as f, h5py.File(dataset / rec["scene_file"], "r") as s:
            assert f["rss_dbm"].shape == s["depth"].shape and f["rss_dbm"].dtype == np.float32
            np.testing.assert_array_equal(f["sample_index"][...], s["sample_index"][...])
            valid = f["valid"][...].astype(bool)
            rss = f["rss_dbm"][...]
            assert np.isfinite(rss[valid]).all() and np.isnan(rss[~valid]).all()
            q = f["rqmap"][...]
            assert q.min() >= 0 and q.max() <= 1
            assert f.attrs["rss_floor_dbm"] == -120.0 and f.attrs["rss_max_dbm"] == -40.0
            assert f.attrs["scene_file"] == rec["scene_file"]
            settings = json.loads(f.attrs["label_settings_json"])
            assert settings["transmitters"][0]["power_dbm"] == 5.0
    assert {p.name: p.read_bytes() for p in dataset.glob("*.h5")} == scene_bytes  # untouched
    info = json.loads(run("info", dataset, "--json").output)
    assert info["labels"]["tx-corner"]["samples"] == 12  # 2 scenes x 2 variants x 3 frames


@pytest.mark.slow
def test_label_sets_coexist_and_are_deterministic_across_workers(dataset, tmp_path):
    assert run("label", dataset, "--name", "a", "--tx", "corner", *FAST).exit_code == 0
    assert (
        run("label", dataset, "--name", "b", "--tx", "center", "--workers", 2, *FAST).exit_code == 0
    )
    m = read_manifest(dataset)
    assert set(m["labels"]) == {"a", "b"}
    # the same set again with two workers into a copy: identical bytes
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    shutil.rmtree(copy / "labels" / "a")
    del_m = read_manifest(copy)
    del del_m["labels"]["a"]
    (copy / "manifest.json").write_text(json.dumps(del_m))
    assert run("label", copy, "--name", "a", "--tx", "corner", "--workers", 2, *FAST).exit_code == 0
    ra, rb = label_arrays(dataset, "a"), label_arrays(copy, "a")
    assert ra.keys() == rb.keys()
    for k in ra:
        np.testing.assert_array_equal(ra[k], rb[k])
    assert [r["sha256"] for r in read_manifest(copy)["labels"]["a"]["shards"]] == [
        r["sha256"] for r in m["labels"]["a"]["shards"]
    ]


@pytest.mark.slow
def test_label_resumes_and_refuses_other_settings(dataset):
    sets = resolve_label_sets(read_manifest(dataset), name="radio", overrides=FAST)
    first = label_dataset(dataset, sets)
    victim = dataset / first["labels"]["radio"]["shards"][1]["file"]
    victim.unlink()
    leftover = victim.with_name(victim.name + ".tmp-123-abcd")  # a killed writer's half shard
    leftover.write_bytes(b"half a label shard")
    plan = {}
    again = label_dataset(
        dataset, sets, on_plan=lambda n, shards, todo: plan.update(todo=len(todo))
    )
    assert plan["todo"] == 1 and again["labels"] == first["labels"]
    assert not leftover.exists()
    refused = run("label", dataset, "--name", "radio", "sbr_rays=6000", *FAST[1:])
    assert refused.exit_code == 1 and "--overwrite" in refused.output
    ok = run("label", dataset, "--name", "radio", "sbr_rays=6000", *FAST[1:], "--overwrite")
    assert ok.exit_code == 0
    assert read_manifest(dataset)["labels"]["radio"]["radio_config"]["sbr_rays"] == 6000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--tx", "500,1,2"], "outside the room"),
        (["--tx", "nowhere"], "labels.radio.tx[0]"),
        (["--frequency-hz", "2e11"], "outside the valid range"),
        (["--labels", "sonar"], "unknown label kind"),
        (["rx_height_m=-1"], "labels.radio.rx_height_m: must be > 0"),
        (["--name", "../evil"], "labels.../evil"),
    ],
)
def test_bad_label_input_exits_2_and_writes_nothing(dataset, args, message):
    before = files_of(dataset)
    result = run("label", dataset, *args)
    assert_handled(result, 2)
    assert message in result.output
    assert files_of(dataset) == before  # nothing written, not even an empty labels/ folder


def test_tx_inside_an_obstacle_is_refused(dataset):
    m = read_manifest(dataset)
    from warehouse_gen.store import read_scenes

    scene = read_scenes(dataset / m["shards"][0]["file"], [0])[0]
    goods = scene.boxes[scene.kind == 5][0]
    x, y, z = goods.mean(axis=0)
    result = run("label", dataset, "--tx", f"{x},{y},{z}", *FAST)
    assert result.exit_code == 2 and "inside an obstacle" in result.output


def test_corrupted_scene_shard_and_missing_dataset(dataset, tmp_path):
    path = dataset / read_manifest(dataset)["shards"][0]["file"]
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    result = run("label", dataset, *FAST)
    assert result.exit_code == 1 and path.name in result.output
    assert "radio" not in read_manifest(dataset)["labels"]
    result = run("label", tmp_path / "nothing-here")
    assert result.exit_code == 2 and "nothing-here: no such directory" in result.output


def card_rows(section: str) -> dict:
    """``{dataset: (dtype, units column, [(attribute, value), ...])}`` of the first table under the
    dataset card's heading that starts with ``section`` (attributes named as ``attributes
    `a` (1), `b` (2)`` in the meaning column)."""
    from pathlib import Path

    card = (Path(__file__).resolve().parent.parent / "docs" / "dataset-card.md").read_text()
    text = card.split(f"## {section}", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for name, dtype, units, meaning in re.findall(
        r"^\| `(\w+)` \| [^|]+ \| (\w+) \| ([^|]+) \| (.+) \|$", text, re.MULTILINE
    ):
        attrs = re.findall(r"`(\w+)` \(([-\d.]+)\)", meaning.split("attributes", 1)[-1])
        rows[name] = (dtype, units.strip(), attrs if "attributes" in meaning else [])
    assert rows, f"no table under {section!r} in docs/dataset-card.md"
    return rows


def test_light_and_heat_labels_end_to_end(dataset):
    result = run("label", dataset, "--labels", "light,heat")
    assert result.exit_code == 0, result.output
    m = read_manifest(dataset)
    assert m["labels"]["light"]["kind"] == "light" and len(m["labels"]["light"]["lights"]) == 4
    assert len(m["labels"]["heat"]["sources"]) == 3
    rec = m["labels"]["heat"]["shards"][0]
    with h5py.File(dataset / rec["file"], "r") as f:
        t = f["temperature_c"][...]
        valid = f["valid"][...].astype(bool)
        assert np.nanmin(t) >= 20.0 - 1e-4 and np.isnan(t[~valid]).all()
        assert f.attrs["temperature_min_c"] == 20.0
        assert 0 <= f["temperature_norm"][...].min() and f["temperature_norm"][...].max() <= 1
    rec = m["labels"]["light"]["shards"][0]
    with h5py.File(dataset / rec["file"], "r") as f:
        e = f["illuminance_lux"][...]
        assert np.nanmax(e) > 10 and np.nanmin(e) >= 0
        assert json.loads(f.attrs["units_json"])["illuminance_lux"] == "lx"
    card = card_rows("Illumination and temperature")
    for kind in ("light", "heat"):  # every map's unit and range attribute as the card has them
        with h5py.File(dataset / m["labels"][kind]["shards"][0]["file"], "r") as f:
            units = json.loads(f.attrs["units_json"])
            for name, (dtype, unit, attrs) in card.items():
                if name in units and dtype.startswith("float"):  # (masks: "0/1", "bool (uint8)")
                    assert f[name].dtype == dtype and unit.split(",")[0] in units[name], name
                    for attr, value in attrs:
                        assert f.attrs[attr] == float(value), (name, attr)
            assert set(units) <= set(card), units
    bad = run("label", dataset, "--labels", "light", "--tx", "corner")
    assert bad.exit_code == 2 and "--tx: applies to radio labels" in bad.output
    bad = run("label", dataset, "--labels", "heat", "--name", "h2", "sources_frac=[[1.5, 0.5]]")
    assert bad.exit_code == 2 and "labels.h2.sources_frac[0]" in bad.output
    bad = run("label", dataset, "--labels", "sonar")
    assert bad.exit_code == 2 and "unknown label kind" in bad.output


def test_preset_label_sets_are_built_by_default(tmp_path, presets_file):
    text = (
        presets_file.read_text()
        + "    labels:\n      l1: {kind: light}\n      h1: {kind: heat, power_w_per_m: 10}\n"
    )
    presets_file.write_text(text)
    out = tmp_path / "ds"
    assert (
        run(
            "scenes",
            "--preset",
            "tiny",
            "--presets",
            presets_file,
            "--out",
            out,
            "sequences.frames=1",
        ).exit_code
        == 0
    )
    result = run("label", out)
    assert result.exit_code == 0, result.output
    assert set(read_manifest(out)["labels"]) == {"l1", "h1"}


def test_a_dataset_without_scene_geometry_is_refused(dataset):
    """A shard whose geometry is gone (manifest checksum updated to match): a clear error."""
    m = read_manifest(dataset)
    rec = m["shards"][0]
    path = dataset / rec["file"]
    with h5py.File(path, "a") as f:
        del f["geometry"]
    rec["bytes"], rec["sha256"] = path.stat().st_size, sha256_file(path)
    (dataset / "manifest.json").write_text(json.dumps(m))
    result = run("label", dataset, *FAST)
    assert result.exit_code == 1 and "cannot read scene geometry" in result.output
    assert path.name in result.output


def test_radio_sets_write_channel_maps_with_units_and_verify_checks_them(dataset):
    from labels.radio import CHANNEL_FIELDS

    assert run("label", dataset, "--name", "ch", *FAST).exit_code == 0
    assert run("label", dataset, "--name", "plain", "channel=false", *FAST).exit_code == 0
    m = read_manifest(dataset)
    assert m["labels"]["ch"]["maps"]["delay_spread_s"] == "s"
    assert set(CHANNEL_FIELDS) <= set(m["labels"]["ch"]["maps"])
    assert not set(CHANNEL_FIELDS) & set(m["labels"]["plain"]["maps"])
    path = dataset / m["labels"]["ch"]["shards"][0]["file"]
    with h5py.File(path, "r") as f:
        units = json.loads(f.attrs["units_json"])
        assert {k: units[k] for k in CHANNEL_FIELDS} == CHANNEL_FIELDS
        assert units["delay_spread_s"] == "s" and f["toa_s"].dtype == np.float32
        valid, toa = f["valid"][...].astype(bool), f["toa_s"][...]
        assert np.isfinite(toa[valid]).mean() > 0.9 and np.nanmin(toa) > 0
    with h5py.File(dataset / m["labels"]["plain"]["shards"][0]["file"], "r") as f:
        assert "toa_s" not in f
    ok = run("verify", dataset)
    n_label = sum(len(e["shards"]) for e in m["labels"].values())
    assert ok.exit_code == 0 and n_label > len(m["shards"]) > 1
    assert f"OK: {len(m['shards'])} scene shards and {n_label} label shards match" in ok.output
    with h5py.File(path, "r+") as f:  # a valid cell without finite power: verify names it
        cell = tuple(np.argwhere(f["valid"][...].astype(bool))[0])
        f["rss_dbm"][cell] = np.nan
    result = run("verify", dataset)
    assert_handled(result, 1)
    assert (
        f"{path.relative_to(dataset)}: rss_dbm is NaN or +inf in 1 valid cell(s)" in result.output
    )
    with h5py.File(path, "r+") as f:  # a channel map lost: verify names it
        del f["delay_spread_s"]
    result = run("verify", dataset)
    assert_handled(result, 1)
    assert f"{path.relative_to(dataset)}: dataset 'delay_spread_s' is missing" in result.output


def test_a_label_map_is_drawn_from_its_sample_index_not_its_place_in_the_shard(shared_labelled):
    """The Monte-Carlo draws of sample ``i`` come from ``label_rng(root_seed, i)``: the first
    sample of a later shard (row 0 of its file, sample 4 or more), labelled here with the
    shared fixture's settings and that generator, is the stored map bit for bit."""
    from raytrace import GridSpec
    from warehouse_gen.labelscene import label_scene
    from warehouse_gen.seeding import label_rng
    from warehouse_gen.store import read_scenes

    m = read_manifest(shared_labelled)
    fixture = ["sbr_rays=2000", f"gather_rays={FIXTURE_GATHER_RAYS}", "diffraction=false"]
    cfg = resolve_label_sets(m, name="radio", overrides=fixture)["radio"]
    rec = next(r for r in m["shards"] if r["first_sample"] > 0)
    lrec = next(r for r in m["labels"]["radio"]["shards"] if r["scene_file"] == rec["file"])
    scene = read_scenes(shared_labelled / rec["file"])[0]
    index = int(rec["first_sample"])
    got = cfg.compute(label_scene(scene), GridSpec.from_attrs(m["grid"]), scene.room_size_m,
                      label_rng(m["root_seed"], index))  # fmt: skip
    with h5py.File(shared_labelled / lrec["file"], "r") as f:
        assert int(f["sample_index"][0]) == index
        for name in ("rss_dbm", "path_gain_db", "delay_spread_s"):
            np.testing.assert_array_equal(f[name][0], got[name], err_msg=name)
