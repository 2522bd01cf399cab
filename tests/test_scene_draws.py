"""Per-scene draws (the ``draws`` section): deterministic, in free space, in the validated
ranges, stored and read back, used by the label sets and offered to the models; datasets
without them unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from tests.conftest import shard_arrays, tiny_config
from warehouse_gen.config import resolve_preset
from warehouse_gen.errors import ConfigError
from warehouse_gen.generation import sequence_spec
from warehouse_gen.generation.draws import draw_rows, scene_draws
from warehouse_gen.loader import WhgenDataset
from warehouse_gen.pipeline import generate_dataset, label_dataset, resolve_label_sets
from warehouse_gen.scene import KINDS
from warehouse_gen.store import config_digest, read_draws, read_manifest, verify_dataset
from warehouse_gen.train.channels import HEAT_LENGTH_M, channel_context, scene_channels

#: Its module fixture labels a dataset: with `-n N --dist loadgroup` one worker runs this module.
pytestmark = pytest.mark.xdist_group("scene_draws")

#: A drawn point's floor distance to a rack or pallet may fall short of the clearance by this
#: much (float32 box corners) [m].
FREE_TOL_M = 1e-4
#: The strongest radio cell, brightest light cell and hottest heat cell lie this close (x, y)
#: to the scene's transmitter, one of its lamps, one of its sources [m] (32 px over 20 m:
#: 0.625 m cells; two cells and a half).
NEAR_M = 1.6
#: What a drawn point must keep clear of on the floor, spelled out here (not the module's own
#: list, so a kind it forgets fails the test).
SOLID_FLOOR_KINDS = tuple(KINDS[k] for k in ("rack_upright", "rack_beam", "goods"))
#: Channel values against the closed-form distance (float32 maps).
CHANNEL_TOL = 1e-5

DRAWS = {
    "tx": {"height_m": [3.0, 5.0]},
    "lamps": {"count": [1, 3], "below_ceiling_m": 0.5},
    "heat_sources": {"count": [1, 3], "power_w_per_m": [20.0, 100.0]},
}
LABELS = {
    "tx": {"tx": ["scene"], "antenna": "isotropic", "sbr_rays": 0, "diffraction": False},
    "light": {"kind": "light", "lights": "scene"},
    "heat": {"kind": "heat", "sources": "scene"},
}
SINGLE_FRAMES = {"scenes": 3, "frames": 1, "test_fraction": 0.34}

#: Settings digests of the preset label sets as whgen stored them before the draws existed
#: (d719fa7): label shards of existing presets keep every byte.
LABEL_DIGESTS_BEFORE = {
    "tx-corner": "703fbd0a051bfcb3bbdcd6e2afd4c0180d330bf1aaeb383a613dd9745eb948ef",
    "tx-center": "9ab6d483d9a001951b43e58fcc3309e3798c2b90aa1502d849aa513af30a2f79",
    "light": "1e28a9ac7497832a7302739b296ecb0e3cd57813c550696c45a2085907e414fc",
    "heat": "9bdddc752ca91e6f0ffb75df6eec623826d17bdf4585212c8563f644e2bb3f31",
}


def _all_draws(cfg):
    out = {}
    for base in range(cfg.sequences.scenes):
        for variant in range(cfg.sequences_per_scene):
            spec = sequence_spec(cfg, base, variant)
            out[(base, variant)] = (spec, scene_draws(cfg, spec, base, variant))
    return out


def _floor_gap_m(xy, scene) -> float:
    """Chebyshev floor distance [m] from ``xy`` to the nearest rack or pallet footprint."""
    boxes = scene.boxes[np.isin(scene.kind, SOLID_FLOOR_KINDS)].astype(np.float64)
    lo, hi = boxes[:, 0, :2], boxes[:, 1, :2]
    gap = np.maximum(np.maximum(lo - xy, xy - hi), 0.0).max(axis=1)
    return float(gap.min())


def test_draws_are_deterministic_free_and_in_range():
    cfg = tiny_config(draws=DRAWS)
    d = cfg.draws
    first, again = _all_draws(cfg), _all_draws(cfg)
    sx, sy, sz = cfg.room.size_x_m, cfg.room.size_y_m, cfg.room.height_m
    for key, (spec, dr) in first.items():
        for name in ("tx_m", "lamps_m", "heat_sources_m", "heat_power_w_per_m"):
            assert np.array_equal(getattr(dr, name), getattr(again[key][1], name)), (key, name)
        scene = spec.scene_at(spec.time_s(0))
        assert np.isin(scene.kind, SOLID_FLOOR_KINDS).any()
        points = np.vstack([dr.tx_m[None, :2], dr.lamps_m[:, :2], dr.heat_sources_m])
        for p in points:
            assert d.clearance_m <= p[0] <= sx - d.clearance_m
            assert d.clearance_m <= p[1] <= sy - d.clearance_m
            assert _floor_gap_m(p, scene) >= d.clearance_m - FREE_TOL_M, (key, p)
        assert d.tx.height_m[0] <= dr.tx_m[2] <= d.tx.height_m[1]
        assert d.lamps.count[0] <= len(dr.lamps_m) <= d.lamps.count[1]
        assert np.all(dr.lamps_m[:, 2] == sz - d.lamps.below_ceiling_m)
        h = d.heat_sources
        assert h.count[0] <= len(dr.heat_sources_m) <= h.count[1]
        assert len(dr.heat_power_w_per_m) == len(dr.heat_sources_m)
        assert np.all((h.power_w_per_m[0] <= dr.heat_power_w_per_m)
                      & (dr.heat_power_w_per_m <= h.power_w_per_m[1]))  # fmt: skip
    # scenes draw their own: not one transmitter for all
    assert len({tuple(dr.tx_m) for _, dr in first.values()}) == len(first)


def test_each_kind_has_its_own_stream():
    """Switching one kind off leaves the draws of the others as they were."""
    both = _all_draws(tiny_config(draws=DRAWS))
    tx_only = _all_draws(tiny_config(draws={"tx": DRAWS["tx"]}))
    heat_only = _all_draws(tiny_config(draws={"heat_sources": DRAWS["heat_sources"]}))
    for key, (_, dr) in tx_only.items():
        assert np.array_equal(dr.tx_m, both[key][1].tx_m)
        assert dr.lamps_m is None and dr.heat_sources_m is None
        h = heat_only[key][1]
        assert np.array_equal(h.heat_sources_m, both[key][1].heat_sources_m)
        assert np.array_equal(h.heat_power_w_per_m, both[key][1].heat_power_w_per_m)


@pytest.mark.parametrize(
    "draws, key",
    [
        ({"tx": {"height_m": [5.0, 3.0]}}, "draws.tx.height_m"),
        ({"tx": {"height_m": [3.0, 6.5]}}, "draws.tx.height_m"),  # above the 6 m ceiling
        ({"tx": {"height_m": [1.0, 4.0]}}, "draws.tx.height_m"),  # a forklift is 2.2 m tall
        ({"lamps": {"count": [0, 3]}}, "draws.lamps.count"),
        ({"lamps": {"count": [1, 99]}}, "draws.lamps.count"),
        ({"lamps": {"count": [1, 2], "below_ceiling_m": 5.0}}, "draws.lamps.below_ceiling_m"),
        (
            {"heat_sources": {"count": [1, 2], "power_w_per_m": [-5.0, 10.0]}},
            "draws.heat_sources.power_w_per_m",
        ),  # fmt: skip
        ({"heat_sources": {"count": [3]}}, "draws.heat_sources.count"),
        ({"tx": {"height_m": [3.0, 4.0]}, "clearance_m": 10.0}, "draws.clearance_m"),
    ],
)
def test_bad_values_give_one_message_naming_the_key(draws, key):
    with pytest.raises(ConfigError) as err:
        tiny_config(draws=draws)
    assert [k for k, _ in err.value.problems] == [f"tiny.{key}"], str(err.value)


def test_bad_label_set_values_name_the_key():
    with pytest.raises(ConfigError, match=r"labels.tx.tx\[1\]: scene may be listed once"):
        tiny_config(labels={"tx": {"tx": ["scene", "scene"]}})
    with pytest.raises(ConfigError, match=r"labels.l.lights: expected one of 'fixed', 'scene'"):
        tiny_config(labels={"l": {"kind": "light", "lights": "drawn"}})


def test_existing_presets_unchanged():
    """No preset but the diverse ones draws; their configs and label-set settings are what
    they were (the dataset digests are checked in test_diverse_layouts)."""
    for name in ("quickstart", "mapvit-stage1", "mapvit-stage2", "mapvit-ood", "fewshot"):
        cfg = resolve_preset(name)
        assert not cfg.draws.enabled and "draws" not in cfg.to_dict()
        room = [cfg.room.size_x_m, cfg.room.size_y_m, cfg.room.height_m]
        for set_name, ls in cfg.labels.items():
            assert config_digest(ls.settings(room)) == LABEL_DIGESTS_BEFORE[set_name], set_name
    for name in ("mapvit-stage2-diverse", "mapvit-stage1-diverse"):
        assert resolve_preset(name).draws.kinds() == ("tx", "lamps", "heat_sources")


def test_scene_shards_without_draws_keep_their_arrays(tmp_path):
    """Switching the draws on adds draws/ and changes nothing else a shard holds."""
    generate_dataset(tiny_config(), tmp_path / "off")
    generate_dataset(tiny_config(draws=DRAWS), tmp_path / "on")
    off, on = shard_arrays(tmp_path / "off"), shard_arrays(tmp_path / "on")
    assert not any(n.startswith("draws/") for _, n in off)
    assert {k: v for k, v in on.items() if not k[1].startswith("draws/")}.keys() == off.keys()
    for k, v in off.items():
        assert np.array_equal(v, on[k]), k


@pytest.fixture(scope="module")
def labelled(tmp_path_factory):
    """A tiny dataset with draws and the three label sets placed per scene."""
    out = tmp_path_factory.mktemp("draws") / "ds"
    cfg = tiny_config(draws=DRAWS, labels=LABELS, sequences=SINGLE_FRAMES)
    generate_dataset(cfg, out)
    label_dataset(out, resolve_label_sets(read_manifest(out)))
    return cfg, out


def test_draws_round_trip_through_the_store_loader_and_verify(labelled):
    cfg, out = labelled
    m = read_manifest(out)
    assert verify_dataset(out)["ok"], verify_dataset(out)["problems"]
    ds = WhgenDataset(out, "train", "stage2", label="light")
    assert ds.draws == ("tx_m", "lamps_m", "heat_sources_m", "heat_power_w_per_m")
    batch = ds.get_batch(range(len(ds)))
    for rec in (r for r in m["shards"] if r["split"] == "train"):
        stored = read_draws(out / rec["file"])
        for j in range(rec["samples"]):
            g = rec["first_sample"] + j
            base, variant = divmod(g, cfg.sequences_per_scene)
            want = draw_rows(cfg, scene_draws(cfg, sequence_spec(cfg, base, variant),
                                              base, variant))  # fmt: skip
            item = ds[int(np.flatnonzero(ds.sample_indices == g)[0])]
            for name, row in want.items():
                assert np.array_equal(stored[name][j], row, equal_nan=True)
                assert np.array_equal(item[name], row, equal_nan=True)
                k = int(np.flatnonzero(batch["sample_index"] == g)[0])
                assert np.array_equal(batch[name][k], row, equal_nan=True)


def test_draws_follow_their_sequence_across_frames_and_shards(tmp_path):
    """Sequences of 4 frames in shards of 3 samples (sequences cross shard boundaries): every
    frame holds its sequence's draw, items and (reversed, cross-shard) batches agree, an
    empty batch keeps the rows' shapes, and units_json lists exactly the stored draws."""
    import json

    import h5py

    seq = {"scenes": 2, "frames": 4, "test_fraction": 0.5}
    cfg = tiny_config(draws={"tx": DRAWS["tx"], "lamps": DRAWS["lamps"]}, sequences=seq,
                      storage={"samples_per_shard": 3})  # fmt: skip
    out = tmp_path / "ds"
    generate_dataset(cfg, out)
    frames = cfg.sequences.frames
    for split in ("train", "test"):
        ds = WhgenDataset(out, split, "depth")
        assert ds.draws == ("tx_m", "lamps_m")
        order = list(range(len(ds)))[::-1]
        batch = ds.get_batch(order)
        for k, i in enumerate(order):
            g = int(ds.sample_indices[i])
            base, variant = divmod(g // frames, cfg.sequences_per_scene)
            want = draw_rows(cfg, scene_draws(cfg, sequence_spec(cfg, base, variant),
                                              base, variant))  # fmt: skip
            for name, row in want.items():
                assert np.array_equal(ds[i][name], row, equal_nan=True), (split, g, name)
                assert np.array_equal(batch[name][k], row, equal_nan=True), (split, g, name)
        empty = ds.get_batch([])
        assert empty["tx_m"].shape == (0, 3) and empty["lamps_m"].shape == (0, 3, 3)
    with h5py.File(next(out.glob("*.h5")), "r") as f:
        units = json.loads(f.attrs["units_json"])
    assert {k for k in units if k.startswith("draws/")} == {"draws/tx_m", "draws/lamps_m"}


def test_verify_reports_missing_draws(labelled, tmp_path):
    import shutil

    import h5py

    _, out = labelled
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    shard = copy / read_manifest(copy)["shards"][0]["file"]
    with h5py.File(shard, "a") as f:
        del f["draws/tx_m"]
    problems = " ".join(verify_dataset(copy)["problems"])
    assert "dataset 'draws/tx_m' is missing" in problems


def _near(ds, points_of):
    """Per item: floor distance [m] from the argmax cell of the target to the nearest point."""
    g = ds.grid
    out = []
    for i in range(len(ds)):
        item = ds[i]
        m = np.where(item["valid"], item["target"], -np.inf)
        iy, ix = np.unravel_index(np.argmax(m), m.shape)
        cell = np.array([g["x_min_m"] + (ix + 0.5) * g["cell_size_m"],
                         g["y_min_m"] + (iy + 0.5) * g["cell_size_m"]])  # fmt: skip
        pts = np.atleast_2d(points_of(item))[:, :2]
        pts = pts[np.isfinite(pts).all(axis=1)]
        out.append(float(np.linalg.norm(pts - cell, axis=1).min()))
    return np.array(out)


def test_label_sets_place_each_scene_at_its_own_draws(labelled):
    """The strongest radio cell lies under the scene's own transmitter, the brightest cell
    under one of its lamps, the hottest at one of its sources (not the preset positions)."""
    _, out = labelled
    for label, field, points in (
        ("tx", "rss_dbm", lambda it: it["tx_m"]),
        ("light", "illuminance_lux", lambda it: it["lamps_m"]),
        ("heat", "temperature_c", lambda it: it["heat_sources_m"]),
    ):
        for split in ("train", "test"):
            ds = WhgenDataset(out, split, "stage2", label=label, target_field=field)
            d = _near(ds, points)
            assert (d <= NEAR_M).all(), (label, split, d)
    entry = read_manifest(out)["labels"]["tx"]
    assert entry["transmitters"] == [] and entry["scene_transmitter"]["position_m"] == "draws/tx_m"


def test_label_set_placed_per_scene_needs_draws(tmp_path):
    from warehouse_gen.errors import WhgenError

    generate_dataset(tiny_config(labels=LABELS, sequences=SINGLE_FRAMES), tmp_path)
    with pytest.raises(WhgenError, match="hold no draws/lamps_m"):
        label_dataset(tmp_path, {"light": resolve_label_sets(read_manifest(tmp_path))["light"]})


def test_input_channels_have_the_right_shape_and_values(labelled):
    _, out = labelled
    m = read_manifest(out)
    ny, nx = m["grid"]["ny"], m["grid"]["nx"]
    diag = float(np.linalg.norm(m["room_size_m"]))
    item = WhgenDataset(out, "train", "stage2", label="tx")[0]
    for label, name in (("tx", "tx_distance"), ("light", "lamp_distance"),
                        ("heat", "heat_sources")):  # fmt: skip
        ctx = channel_context(m, label)
        assert ctx.names == (name,)
        ch = scene_channels(ctx, item)
        assert ch.shape == (1, ny, nx) and ch.dtype == np.float32
        assert np.all((ch >= 0) & (ch <= 1))
    x, y = channel_context(m, "tx").x_m, channel_context(m, "tx").y_m
    tx = item["tx_m"]
    want = np.sqrt((x - tx[0]) ** 2 + (y - tx[1]) ** 2 + (1.5 - tx[2]) ** 2) / diag
    assert np.allclose(scene_channels(channel_context(m, "tx"), item)[0], want, atol=CHANNEL_TOL)
    lamps = item["lamps_m"][np.isfinite(item["lamps_m"]).all(axis=1)]
    d = np.min([np.sqrt((x - p[0]) ** 2 + (y - p[1]) ** 2 + (0.85 - p[2]) ** 2) for p in lamps], 0)
    assert np.allclose(scene_channels(channel_context(m, "light"), item)[0], d / diag,
                       atol=CHANNEL_TOL)  # fmt: skip
    heat = scene_channels(channel_context(m, "heat"), item)[0]
    keep = np.isfinite(item["heat_sources_m"]).all(axis=1)
    src, power = item["heat_sources_m"][keep], item["heat_power_w_per_m"][keep]
    p_max = DRAWS["heat_sources"]["power_w_per_m"][1]
    field = sum(w / p_max * np.exp(-np.hypot(x - s[0], y - s[1]) / HEAT_LENGTH_M)
                for s, w in zip(src, power))  # fmt: skip
    assert np.allclose(heat, np.clip(field, 0, 1), atol=CHANNEL_TOL)  # power-weighted


def test_trainer_inputs_end_with_the_draw_channels(labelled):
    torch = pytest.importorskip("torch")
    from warehouse_gen.torchdata import TorchDataset
    from warehouse_gen.train import evaluate, input_context, model_inputs, train

    _, out = labelled
    ds = WhgenDataset(out, "train", "stage2", label="heat")
    ctx = input_context(ds)
    batch = next(iter(torch.utils.data.DataLoader(TorchDataset(ds), batch_size=2)))
    x = model_inputs(batch, 4, ctx)
    assert x.shape == (2, 4, ds.grid["ny"], ds.grid["nx"])
    for c in range(3):
        assert torch.equal(x[:, c], batch["depth"])
    for j in range(2):
        want = scene_channels(ctx, {k: v[j].numpy() for k, v in batch.items()})[0]
        assert np.allclose(x[j, 3].numpy(), want)
    model, config = train("cnn", out, "heat", epochs=1, batch_size=2, window=1, label="heat")
    assert config["in_channels"] == 2 and config["draw_channels"] == ["heat_sources"]
    assert np.isfinite(evaluate(model, config, out, "train")["global"]["psnr_db"])
    with pytest.raises(ValueError, match="trained with depth only"):  # inputs the model never saw
        evaluate(model, {**config, "draw_channels": []}, out, "train")


def test_free_space_prior_uses_each_scenes_transmitter(labelled):
    from warehouse_gen.train.priors import free_space_feature, read_draw, score_priors

    _, out = labelled
    ds = WhgenDataset(out, "train", "stage2", label="tx")
    entry = ds.manifest["labels"]["tx"]
    tx = read_draw(ds, "tx_m")
    f = free_space_feature(entry, ds.grid, tx)
    assert f.shape == (len(ds), ds.grid["ny"], ds.grid["nx"])
    x, y = channel_context(ds.manifest, "tx").x_m, channel_context(ds.manifest, "tx").y_m
    for fj, t in zip(f, tx):
        iy, ix = np.unravel_index(np.argmax(fj), fj.shape)
        assert np.hypot(x[iy, ix] - t[0], y[iy, ix] - t[1]) <= NEAR_M
    assert score_priors(out, "radio", "tx")["free_space"] is not None


def test_info_preview_and_plots_show_the_places_drawn_per_scene(labelled, tmp_path):
    """whgen info names the per-scene placements (no coordinates to print), the pictures' places
    (the preview's markers, the path-loss panel's distances) are each sample's own
    transmitter, lamps and sources, and info --plots draws its panels."""
    from click.testing import CliRunner

    from tests.conftest import assert_handled
    from warehouse_gen.cli import main
    from warehouse_gen.report import PictureData

    _, out = labelled
    r = CliRunner().invoke(main, ["info", str(out)])
    assert_handled(r, 0)
    for text in ("tx drawn per scene (draws/tx_m)", "lights drawn per scene (draws/lamps_m)",
                 "sources drawn per scene (draws/heat_sources_m)"):  # fmt: skip
        assert text in r.output, r.output
    pics, ds = PictureData(out), WhgenDataset(out, "train", "depth")
    for i in range(len(ds)):
        item, g = ds[i], int(ds.sample_indices[i])
        np.testing.assert_array_equal(pics.places_m("tx", g), [item["tx_m"]])
        lamps = item["lamps_m"][np.isfinite(item["lamps_m"]).all(axis=1)]
        np.testing.assert_array_equal(pics.places_m("light", g), lamps)
        src = item["heat_sources_m"][np.isfinite(item["heat_sources_m"]).all(axis=1)]
        np.testing.assert_array_equal(pics.places_m("heat", g)[:, :2], src)
    pytest.importorskip("matplotlib")  # the path-loss panel raised IndexError on tx: [scene]
    assert_handled(CliRunner().invoke(main, ["info", str(out), "--plots", str(tmp_path / "s.png")]), 0)  # fmt: skip


def test_fine_tuning_and_evaluation_refuse_inputs_the_model_never_saw(labelled):
    """A stage-2 model fine-tuned on a set with other draw channels, a stage-1 model without a
    channel to spare, and draw channels scaled otherwise (another room) are refused."""
    pytest.importorskip("torch")
    from warehouse_gen.train.loop import evaluate, train

    _, out = labelled
    model, config = train("cnn", out, "heat", epochs=1, batch_size=2, window=1, label="heat")
    assert config["draw_scales"]["power_max_w_per_m"] == DRAWS["heat_sources"]["power_w_per_m"][1]
    with pytest.raises(ValueError, match="--init: the checkpoint was trained with the input channels heat_sources; label set 'light' gives lamp_distance"):  # fmt: skip
        train("cnn", out, "light", epochs=1, batch_size=2, init=(model, config), label="light")
    stage1 = {**config, "task": "stage1", "in_channels": 1, "draw_channels": []}
    with pytest.raises(ValueError, match="takes 1 input channels.*--window 2"):
        train("cnn", out, "heat", epochs=1, batch_size=2, init=(model, stage1), label="heat")
    other_room = {**config, "draw_scales": {**config["draw_scales"], "diagonal_m": 70.7}}
    with pytest.raises(ValueError, match="diagonal_m=28.91.*trained with diagonal_m=70.7"):
        evaluate(model, other_room, out, "train")
    with pytest.raises(ValueError, match="--init: the draw channels are scaled by diagonal_m"):
        train("cnn", out, "heat", epochs=1, batch_size=2, init=(model, other_room), label="heat")


def test_verify_checks_the_draws_values(labelled, tmp_path):
    """Each kind of bad value in a shard's draws is named (checked on the stored draws, damaged
    one way at a time), and `whgen verify` reports it from a damaged file."""
    import shutil

    import h5py

    from warehouse_gen.store.verify import draw_problems

    _, out = labelled
    m = read_manifest(out)
    config, room = m["config"]["draws"], m["room_size_m"]
    stored = read_draws(out / m["shards"][0]["file"])
    assert draw_problems(stored, config, room) == []

    def problems(name, change):
        values = {k: v.copy() for k, v in stored.items()}
        change(values[name])
        return draw_problems(values, config, room)

    def nan_row_first(a):  # sample 0's first lamp row NaN, a finite one after it
        a[0, -1] = a[0, 0]
        a[0, 0] = np.nan

    high = config["tx"]["height_m"][1]
    cases = {
        "tx_m is not finite": problems("tx_m", lambda a: a.__setitem__((0, 0), np.nan)),
        "tx_m: height outside": problems("tx_m", lambda a: a.__setitem__((0, 2), high + 1)),
        "tx_m: 1 point(s) outside the room": problems("tx_m", lambda a: a.__setitem__((0, 0), -1.0)),
        "lamps_m has rows that are neither": problems("lamps_m", lambda a: a.__setitem__((0, 0, 1), np.nan)),
        "lamps_m has NaN rows before finite ones": problems("lamps_m", nan_row_first),
        "heat_power_w_per_m is not finite exactly": problems(
            "heat_power_w_per_m", lambda a: a.__setitem__((0, 0), np.nan)),
        "heat_power_w_per_m: outside the configured": problems(
            "heat_power_w_per_m", lambda a: a.__setitem__((0, 0), 1e6)),
        "lamps_m: 0-": problems("lamps_m", lambda a: a.__setitem__(0, np.nan)),
        "lamps_m: 1 point(s) outside the room": problems(
            "lamps_m", lambda a: a.__setitem__((0, 0, 2), room[2] + 1)),
        "heat_sources_m: 1 point(s) outside the room": problems(
            "heat_sources_m", lambda a: a.__setitem__((0, 0, 1), -2.0)),
    }  # fmt: skip
    for text, found in cases.items():
        assert any(text in p for p in found), (text, found)
    copy = tmp_path / "ds"
    shutil.copytree(out, copy)
    with h5py.File(copy / m["shards"][0]["file"], "r+") as f:
        f["draws/tx_m"][0, 0] = -5.0
    result = verify_dataset(copy)
    assert not result["ok"]
    assert (
        f"{m['shards'][0]['file']}: draws/tx_m: 1 point(s) outside the room" in result["problems"]
    )
