"""Training on real hardware: --device, DataLoader workers, a validation split, --resume, AMP."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from click.testing import CliRunner  # noqa: E402

from warehouse_gen.cli import main  # noqa: E402
from warehouse_gen.pipeline import generate_dataset  # noqa: E402
from warehouse_gen.train.checkpoint import (  # noqa: E402
    load_checkpoint,
    load_training_state,
    read_history,
    save_checkpoint,
)
from warehouse_gen.train.hardware import amp_enabled, resolve_device  # noqa: E402
from warehouse_gen.train.loop import carve_validation, sequence_ids, task_dataset, train  # noqa: E402

from .conftest import tiny_config  # noqa: E402


@pytest.fixture(scope="module")
def depth(tmp_path_factory):
    """6 sequences (5 train, 1 test) of 5 frames at 32 px: no labels, stage 1 only."""
    out = tmp_path_factory.mktemp("opts") / "ds"
    config = tiny_config(sequences={"scenes": 6, "frames": 5, "test_fraction": 0.17},
                         augment={"variants": 0}, storage={"samples_per_shard": 10})  # fmt: skip
    generate_dataset(config, out)
    return out


def _weights(model):
    return {k: v.detach().clone() for k, v in model.state_dict().items()}


def _same(a, b):
    return all(torch.equal(a[k], b[k]) for k in a)


def test_resume_continues_the_same_run(depth):
    kw = dict(window=2, batch_size=4, seed=3, device="cpu")
    straight, _ = train("mlp", depth, "stage1", epochs=2, **kw)
    saved = []
    first, cfg = train("mlp", depth, "stage1", epochs=1, **kw,
                       on_checkpoint=lambda m, c, s: saved.append((_weights(m), c, s)))  # fmt: skip
    assert [s["epoch"] for _, _, s in saved] == [1]
    model, _ = train("mlp", depth, "stage1", epochs=2, **kw, resume=(first, cfg, saved[0][2]))
    assert _same(_weights(model), _weights(straight))
    # without the optimizer state the second epoch is another one: the test can fail
    fresh = torch.optim.Adam(first.parameters()).state_dict()
    other, _ = train("mlp", depth, "stage1", epochs=2, **kw,
                     resume=(load_mlp(saved[0]), cfg, {**saved[0][2], "optimizer": fresh}))  # fmt: skip
    assert not _same(_weights(other), _weights(straight))


def load_mlp(saved):
    from warehouse_gen.train.models import build_model

    weights, cfg, _ = saved
    model = build_model("mlp", cfg["in_channels"], cfg["size"])
    model.load_state_dict(weights)
    return model


def test_resume_refuses_another_run(depth):
    saved = []
    model, cfg = train("mlp", depth, "stage1", window=2, epochs=1, batch_size=4, device="cpu",
                       on_checkpoint=lambda m, c, s: saved.append(s))  # fmt: skip
    with pytest.raises(ValueError, match="lr=0.001.*lr=0.01"):
        train("mlp", depth, "stage1", window=2, epochs=2, batch_size=4, lr=0.01,
              resume=(model, cfg, saved[0]))  # fmt: skip
    with pytest.raises(ValueError, match="trained 1 epochs already"):
        train("mlp", depth, "stage1", window=2, epochs=1, batch_size=4,
              resume=(model, cfg, saved[0]))  # fmt: skip


def test_validation_split_is_carved_by_sequence_and_deterministic(depth):
    ds = task_dataset(depth, "stage1", "train", 2)
    tr, val = carve_validation(ds, 0.4)
    a, b = sequence_ids(tr), sequence_ids(val)
    assert len(tr) + len(val) == len(ds)
    assert not set(a) & set(b)  # disjoint by sequence
    assert sorted(set(b)) == [3, 4]  # the last ceil(0.4 * 5) = 2 training sequences
    tr2, val2 = carve_validation(task_dataset(depth, "stage1", "train", 2), 0.4)
    assert np.array_equal(sequence_ids(val2), b) and np.array_equal(sequence_ids(tr2), a)
    assert carve_validation(ds, 0.0) == (ds, None)
    with pytest.raises(ValueError, match="leaves no training sequence"):
        carve_validation(ds, 0.9)


def test_training_with_a_validation_split_reports_it(depth):
    rows = []
    _, cfg = train("mlp", depth, "stage1", window=2, epochs=1, batch_size=4, val_fraction=0.2,
                   on_epoch=rows.append)  # fmt: skip
    ds = task_dataset(depth, "stage1", "train", 2)
    assert cfg["val_samples"] == len(carve_validation(ds, 0.2)[1]) > 0
    assert cfg["train_samples"] + cfg["val_samples"] == len(ds)
    assert rows[0]["val_psnr_db"] > 0 and rows[0]["test_psnr_db"] > 0


def test_devices():
    assert resolve_device("cpu").type == "cpu"
    assert resolve_device("auto").type in ("cpu", "cuda", "mps")
    with pytest.raises(ValueError, match="device must be one of"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="CUDA is not available"):
            resolve_device("cuda")
        with pytest.raises(ValueError, match="mixed precision needs a CUDA device"):
            amp_enabled(torch.device("cpu"), True)
    assert amp_enabled(torch.device("cpu"), None) is False
    assert amp_enabled(torch.device("cuda"), None) is True


def test_dataloader_workers_give_the_same_weights(depth):
    kw = dict(window=2, epochs=1, batch_size=4, seed=1, device="cpu")
    a, _ = train("mlp", depth, "stage1", **kw, workers=0)
    b, _ = train("mlp", depth, "stage1", **kw, workers=1)
    assert _same(_weights(a), _weights(b))


def test_cli_resume_and_options(depth, tmp_path):
    runner = CliRunner()
    base = ["train", str(depth), "--task", "stage1", "--model", "mlp", "--window", "2",
            "--batch-size", "4", "--device", "cpu"]  # fmt: skip
    two = tmp_path / "two.pt"
    r = runner.invoke(main, base + ["--epochs", "2", "--out", str(two), "--val-fraction", "0.2"])
    assert r.exit_code == 0, r.output
    assert "val MSE" in r.output
    one = tmp_path / "one.pt"
    r = runner.invoke(main, base + ["--epochs", "1", "--out", str(one), "--val-fraction", "0.2"])
    assert r.exit_code == 0, r.output
    assert load_training_state(one)["epoch"] == 1
    r = runner.invoke(main, base + ["--epochs", "2", "--out", str(one), "--resume", str(one),
                                    "--val-fraction", "0.2"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert _same(load_checkpoint(one)[0].state_dict(), load_checkpoint(two)[0].state_dict())
    assert [row["epoch"] for row in read_history(one.with_suffix(".csv"))] == [1, 2]
    # a checkpoint without a training state cannot be resumed
    plain = tmp_path / "plain.pt"
    save_checkpoint(plain, *load_checkpoint(two))
    r = runner.invoke(main, base + ["--epochs", "3", "--out", str(tmp_path / "x.pt"),
                                    "--resume", str(plain)])  # fmt: skip
    assert r.exit_code == 2 and "without a training state" in r.output
    if not torch.cuda.is_available():
        r = runner.invoke(main, base + ["--device", "cuda", "--out", str(tmp_path / "c.pt")])
        assert r.exit_code == 2 and "CUDA is not available" in r.output
