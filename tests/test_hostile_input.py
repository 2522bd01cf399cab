"""Hostile input: fuzzed configs and overrides, files from strangers, corrupted shards.

Every malformed config must give exit code 2, an ``Error:`` message naming what is wrong, no
traceback, and write nothing. Every corrupted or truncated shard must be reported by
``whgen verify`` with its file name.
"""

from __future__ import annotations

import json
import os

import h5py
import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from warehouse_gen.cli import main
from warehouse_gen.config import ConfigError, resolve_preset
from warehouse_gen.loader import DatasetError, WhgenDataset
from warehouse_gen.pipeline import generate_dataset

from .conftest import FIXTURE_GATHER_RAYS, TINY, assert_handled, tiny_config

#: Few rays, no diffraction: labelling here only has to succeed or fail.
FAST = ["sbr_rays=1000", f"gather_rays={FIXTURE_GATHER_RAYS}", "diffraction=false"]

#: Examples per fuzz test (derandomised: the same cases every run).
FUZZ_EXAMPLES = int(os.environ.get("WHGEN_FUZZ_EXAMPLES", "150"))
#: Corruption cases per shard kind in the verify test.
FLIPS, TRUNCATIONS = 12, 4

KEYS = ["seed", "room", "racks", "goods", "obstacles", "areas", "augment", "ood", "sequences",
        "render", "storage", "labels", "size_x_m", "rows", "bays", "resolution", "dtype", "kind",
        "people", "count", "materials", "variants", "frames", "junk", "../x", ""]  # fmt: skip
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["float16", "gzip", "area1", "corner", "metal", "nan", "1e400"]),
)  # fmt: skip
junk = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(KEYS), inner, max_size=4)
    ),
    max_leaves=25,
)


def run(*args, stdin=None):
    return CliRunner().invoke(main, [str(a) for a in args], input=stdin, catch_exceptions=True)


def assert_refused(result, out):
    assert_handled(result, 2)
    assert "Error:" in result.output
    assert not out.exists()


def valid(body) -> bool:
    try:
        from warehouse_gen.config import DatasetConfig, from_dict

        from_dict(DatasetConfig, body, "p")
        return True
    except ConfigError:
        return False


@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=os.environ.get("WHGEN_FUZZ_RANDOM") is None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])  # fmt: skip
@given(body=st.dictionaries(st.sampled_from(KEYS), junk, max_size=5))
def test_fuzzed_presets_are_refused_cleanly(tmp_path_factory, body):
    d = tmp_path_factory.mktemp("fuzz")
    path = d / "p.yaml"
    try:
        text = yaml.safe_dump({"presets": {"p": {**TINY, **body}}})
    except (ValueError, yaml.YAMLError):
        return
    path.write_text(text)
    out = d / "out"
    if valid(yaml.safe_load(text)["presets"]["p"]):
        return  # an accidentally valid config is not the subject here
    assert_refused(run("scenes", "--preset", "p", "--presets", path, "--out", out), out)


@pytest.mark.slow
@settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=os.environ.get("WHGEN_FUZZ_RANDOM") is None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])  # fmt: skip
@given(key=st.one_of(st.sampled_from(["racks.rows", "render.resolution", "room.size_x_m", "seed",
                                      "goods.materials.wood", "labels.x.kind", "a..b", "", "racks"]),
                     st.text(max_size=10)),
       value=st.one_of(st.sampled_from(["-1", "0", "nan", "1e999", "[1, [2, [3]]]", "{a: {b: c}}",
                                        "!!python/object/apply:os.system [echo]", "lots", "~", "1e400",
                                        "9" * 40, "1" + "0" * 400, "\x00\x01"]), st.text(max_size=10)))  # fmt: skip
def test_fuzzed_overrides_are_refused_cleanly(tmp_path_factory, key, value):
    d = tmp_path_factory.mktemp("fuzz")
    out = d / "out"
    override = f"{key}={value}"
    try:
        resolve_preset("quickstart", [override])
        return  # valid
    except ConfigError:
        pass
    assert_refused(run("scenes", "--preset", "quickstart", "--out", out, override), out)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (b"presets:\n  p: !!python/object/apply:os.system ['echo pwned']\n", "invalid YAML"),
        (b"presets:\n  p: !!binary aGVsbG8=\n", "must be a mapping"),
        (b"\xff\xfe\x00presets", "not UTF-8"),
        (b"presets: {p: " + b"[" * 5000 + b"]" * 5000 + b"}\n", "nested too deeply"),
        (
            b"presets:\n  p:\n    description: &a [x, x, x, x, x, x, x, x, x]\n"
            b"    areas: {b: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]}\n"
            b"    ood: {remove_racks_in: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b, *b, *b, *b]}\n"
            b"    labels: {x: {tx: [*c, *c, *c, *c, *c, *c, *c, *c, *c, *c, *c, *c, *c, *c]}}\n",
            "more problems",
        ),  # an alias bomb: small file, huge document
    ],
)
def test_hostile_yaml_documents(tmp_path, text, fragment):
    path = tmp_path / "p.yaml"
    path.write_bytes(text)
    out = tmp_path / "out"
    result = run("scenes", "--preset", "p", "--presets", path, "--out", out)
    assert_refused(result, out)
    assert fragment in result.output


@pytest.fixture
def dataset(tmp_path):
    out = tmp_path / "ds"
    generate_dataset(tiny_config(sequences={"scenes": 2, "frames": 2, "test_fraction": 0.5}), out)
    return out


@pytest.mark.parametrize(
    "name", ["../evil.h5", "/etc/passwd", "sub/x.h5", ".hidden.h5", "x.txt", 7]
)
def test_manifests_pointing_outside_the_dataset_are_refused(dataset, name):
    m = json.loads((dataset / "manifest.json").read_text())
    m["shards"][0]["file"] = name
    (dataset / "manifest.json").write_text(json.dumps(m))
    for cmd in (["info", dataset], ["verify", dataset], ["label", dataset]):
        result = run(*cmd)
        assert result.exit_code == 1 and "not a plain file name" in result.output, result.output
    split = m["shards"][0]["split"]
    with pytest.raises(DatasetError, match="not a file of the dataset"):  # nor does the loader
        WhgenDataset(dataset, split)


def test_label_entries_pointing_outside_are_refused(dataset):
    m = json.loads((dataset / "manifest.json").read_text())
    m["labels"] = {
        "x": {
            "kind": "radio",
            "shards": [{"file": "../../etc/passwd", "scene_file": m["shards"][0]["file"]}],
        }
    }
    (dataset / "manifest.json").write_text(json.dumps(m))
    result = run("verify", dataset)
    assert result.exit_code == 1 and "is not labels/x/" in result.output
    with pytest.raises(DatasetError, match="not a file of the dataset"):  # nor does the loader
        WhgenDataset(dataset, m["shards"][0]["split"], "stage2", label="x")


def rewrite_shard(dataset, edit):
    """Apply ``edit(h5 file)`` to the first scene shard and make the manifest agree again, so
    that only the content checks can catch it (a stranger's self-consistent file)."""
    from warehouse_gen.store import sha256_file

    m = json.loads((dataset / "manifest.json").read_text())
    rec = m["shards"][0]
    path = dataset / rec["file"]
    with h5py.File(path, "a") as f:
        edit(f)
    rec["bytes"], rec["sha256"] = path.stat().st_size, sha256_file(path)
    (dataset / "manifest.json").write_text(json.dumps(m))
    return path


def _set_attr(f):
    f.attrs["room_size_m"] = "x" * (2 << 20)


def _replace(name, data):
    def edit(f):
        del f[name]
        f.create_dataset(name, data=data)

    return edit


@pytest.mark.parametrize(
    ("edit", "fragment", "labelling_needs_it"),
    [
        (_set_attr, "attribute", True),
        (_replace("geometry/boxes", np.zeros((5, 3), np.float32)), "geometry", True),
        (_replace("depth", np.zeros((2, 8, 8), np.float64)), "depth is float64", False),
        (_replace("box_count", np.full(2, 10**9)), "box", True),
    ],
)
def test_self_consistent_stranger_shards_are_refused(dataset, edit, fragment, labelling_needs_it):
    path = rewrite_shard(dataset, edit)
    result = run("verify", dataset)
    assert result.exit_code == 1 and path.name in result.output, result.output
    assert fragment in result.output, result.output
    if labelling_needs_it:  # the labeller reads only the geometry; verify checks the rest
        result = run("label", dataset, *FAST)
        assert_handled(result, 1)
        assert path.name in result.output


def test_verify_refuses_a_self_consistent_label_shard_of_other_samples(tmp_path, shared_labelled):
    """A label shard whose ``sample_index`` is not its scene shard's (the manifest made to agree
    with its bytes): labels of other samples, which only the index comparison can catch."""
    import shutil

    from warehouse_gen.store import sha256_file

    ds = tmp_path / "ds"
    shutil.copytree(shared_labelled, ds)
    m = json.loads((ds / "manifest.json").read_text())
    rec = m["labels"]["radio"]["shards"][1]
    path = ds / rec["file"]
    with h5py.File(path, "a") as f:
        f["sample_index"][0] = f["sample_index"][0] + 1000
    rec["bytes"], rec["sha256"] = path.stat().st_size, sha256_file(path)
    (ds / "manifest.json").write_text(json.dumps(m))
    result = run("verify", ds)
    assert_handled(result, 1)
    assert f"{rec['file']}: sample_index does not match its scene shard" in result.output


@pytest.mark.parametrize("leftover", ["temp", "journal"])
def test_verify_counts_what_an_unfinished_run_left_as_a_problem(dataset, leftover):
    from warehouse_gen.store import JOURNAL, TMP_NAME

    name = JOURNAL if leftover == "journal" else "train-00000-of-00001.h5.tmp-4242-0a1b2c3d"
    assert leftover == "journal" or TMP_NAME.search(name)
    (dataset / name).write_bytes(b"half a shard")
    result = run("verify", dataset)
    assert_handled(result, 1)
    assert f"{name}: left over by an unfinished run" in result.output, result.output


def test_verify_reads_every_chunk(dataset):
    """A damaged chunk in a file whose size and sha256 the manifest agrees with: only reading
    the chunk back (HDF5 checks its fletcher32) finds it."""

    def damage_a_chunk(f):
        info = f["depth"].id.get_chunk_info(1)
        f.flush()
        with open(f.filename, "r+b") as raw:
            raw.seek(info.byte_offset + info.size // 2)
            byte = raw.read(1)
            raw.seek(-1, 1)
            raw.write(bytes([byte[0] ^ 0x5A]))

    path = rewrite_shard(dataset, damage_a_chunk)
    result = run("verify", dataset)
    assert_handled(result, 1)
    assert f"{path.name}: dataset depth fails its chunk checksums" in result.output, result.output


def test_verify_detects_every_flipped_byte_and_truncation(dataset):
    assert run("label", dataset, *FAST).exit_code == 0
    assert run("verify", dataset).exit_code == 0
    targets = [
        dataset / "train-00000-of-00001.h5",
        dataset / "labels/radio/train-00000-of-00001.h5",
    ]
    rng = np.random.default_rng(0)
    tried = detected = 0
    for target in targets:
        size = target.stat().st_size
        cases = [("flip", int(p)) for p in rng.integers(0, size, FLIPS)]
        cases += [("cut", int(p)) for p in rng.integers(1, size, TRUNCATIONS)]
        original = target.read_bytes()
        for kind, pos in cases:  # each case on the original bytes, restored after it
            data = bytearray(original)
            if kind == "flip":
                data[pos] ^= 0x5A
            else:
                data = data[:pos]
            target.write_bytes(bytes(data))
            result = run("verify", dataset)
            tried += 1
            detected += result.exit_code == 1 and str(target.relative_to(dataset)) in result.output
            target.write_bytes(original)
    assert run("verify", dataset).exit_code == 0  # restored: every case was its own damage
    assert detected == tried == 2 * (FLIPS + TRUNCATIONS)


@pytest.mark.parametrize("key", ["room.size_x_m", "labels.tx-corner.frequency_hz",
                                 "labels.tx-corner.power_dbm", "labels.heat.power_w_per_m"])  # fmt: skip
def test_an_integer_too_large_for_a_float_is_bad_input_naming_the_key(tmp_path, key):
    """Python holds 10**400 exactly, but math.isfinite cannot convert it (OverflowError)."""
    huge = "1" + "0" * 400
    result = run("scenes", "--preset", "quickstart", "--out", tmp_path / "out", f"{key}={huge}")
    assert_refused(result, tmp_path / "out")
    assert f"presets.quickstart.{key}" in result.output
