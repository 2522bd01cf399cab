"""The slim training module: backbones, losses going down, PSNR, checkpoints, fine-tuning."""

from __future__ import annotations

import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from click.testing import CliRunner  # noqa: E402

from warehouse_gen.cli import main  # noqa: E402
from warehouse_gen.pipeline import (  # noqa: E402
    generate_dataset,  # noqa: E402
    label_dataset,
    resolve_label_sets,
)
from warehouse_gen.store import read_manifest  # noqa: E402
from warehouse_gen.torchdata import TorchDataset  # noqa: E402
from warehouse_gen.train.checkpoint import load_checkpoint, save_checkpoint  # noqa: E402
from warehouse_gen.train.loop import evaluate, learned_target, task_dataset, train  # noqa: E402
from warehouse_gen.train.metrics import evaluate_maps, psnr  # noqa: E402
from warehouse_gen.train.models import MODELS, build_model, n_params, output_layer  # noqa: E402

from .conftest import tiny_config  # noqa: E402

#: Backbones must have about 0.6 M trainable parameters (the paper's budget).
PARAM_RANGE = (450_000, 750_000)


@pytest.fixture(scope="module")
def dataset(shared_labelled):
    return shared_labelled


@pytest.mark.parametrize("name", MODELS)
def test_backbones_have_the_papers_size_and_shapes(name):
    for size in (64, 128):
        m = build_model(name, 4, size)
        assert PARAM_RANGE[0] < n_params(m) < PARAM_RANGE[1], (name, size, n_params(m))
    with torch.no_grad():
        y = build_model(name, 4, 32)(torch.rand(2, 4, 32, 32))
    assert y.shape == (2, 1, 32, 32) and 0 <= float(y.min()) and float(y.max()) <= 1


@pytest.mark.parametrize("name", MODELS)
def test_one_tiny_run_lowers_the_loss(dataset, name):
    losses = []
    train(name, dataset, "stage1", window=2, epochs=4, batch_size=4, seed=0,
          on_step=lambda step, total, loss: losses.append(loss))  # fmt: skip
    k = max(1, len(losses) // 4)
    assert np.mean(losses[-k:]) < np.mean(losses[:k])


def test_psnr_against_a_hand_computation():
    pred = np.zeros((1, 2, 2))
    target = np.array([[[0.1, 0.2], [0.3, 0.4]]])
    valid = np.array([[[True, True], [True, False]]])
    mse = (0.01 + 0.04 + 0.09) / 3
    r = evaluate_maps(pred, target, valid, {"left": np.array([[True, False], [True, False]])})
    assert r["global"]["mse"] == pytest.approx(mse)
    assert r["global"]["psnr_db"] == pytest.approx(10 * np.log10(1 / mse))
    assert r["left"]["mse"] == pytest.approx((0.01 + 0.09) / 2)
    assert psnr(0.0) == float("inf")


def test_checkpoint_round_trip_and_weights_only(dataset, tmp_path):
    model, config = train("cnn", dataset, "stage1", window=2, epochs=1, batch_size=8)
    path = tmp_path / "m.pt"
    save_checkpoint(path, model, config)
    again, cfg = load_checkpoint(path)
    assert cfg == json.loads(json.dumps(config))
    x = torch.rand(1, 2, 32, 32)
    model.eval()
    again.eval()
    torch.testing.assert_close(model(x), again(x))
    evil = tmp_path / "evil.pt"
    torch.save({"state_dict": {}, "config_json": "{}", "x": _Evil()}, evil)
    with pytest.raises(ValueError, match="holding Python objects besides tensors"):
        load_checkpoint(evil)


class _Evil:
    def __reduce__(self):
        return (print, ("this must never run",))


def test_fine_tuning_starts_from_the_pretrained_weights(dataset):
    pre = train("vit", dataset, "stage1", window=2, epochs=1, batch_size=8, seed=1)
    tuned, cfg = train("vit", dataset, "radio", epochs=1, batch_size=8, lr=1e-12, init=pre)
    scratch, _ = train("vit", dataset, "radio", window=2, epochs=1, batch_size=8, lr=1e-12, seed=5)
    a, b, c = (dict(m.named_parameters()) for m in (pre[0], tuned, scratch))
    for name in a:
        torch.testing.assert_close(a[name], b[name], atol=1e-6, rtol=0)
    assert any(not torch.allclose(a[n], c[n]) for n in a)
    assert cfg["init"] == "stage1" and cfg["in_channels"] == 2
    result = evaluate(tuned, cfg, dataset)
    assert {"global", "area1", "area5", "inference_ms_per_map"} <= set(result)


@pytest.mark.parametrize("name", MODELS)
def test_a_fresh_head_replaces_the_output_layer_only(dataset, name):
    """--fresh-head: every weight of the pre-trained model is kept except the output layer's,
    which is drawn afresh (lr 1e-12: the weights are those training starts from)."""
    pre = train(name, dataset, "stage1", window=2, epochs=1, batch_size=8, seed=1, limit=4)
    tuned, cfg = train(name, dataset, "radio", epochs=1, batch_size=8, lr=1e-12, init=pre,
                       fresh_head=True, limit=4)  # fmt: skip
    head = {f"{n}" for n, _ in output_layer(pre[0]).named_parameters()}
    prefix = next(n for n, m in pre[0].named_modules() if m is output_layer(pre[0]))
    head = {f"{prefix}.{n}" for n in head}
    a, b = dict(pre[0].named_parameters()), dict(tuned.named_parameters())
    assert head and head < set(a)
    for n in a:
        if n in head:
            assert not torch.allclose(a[n], b[n], atol=1e-3), n
        else:
            torch.testing.assert_close(a[n], b[n], atol=1e-6, rtol=0)
    assert cfg["fresh_head"] is True
    with pytest.raises(ValueError, match="--fresh-head needs --init"):
        train(name, dataset, "radio", window=2, epochs=1, fresh_head=True)


def test_a_fresh_head_run_resumes_as_itself(dataset):
    """Resuming a --fresh-head fine-tuning takes --fresh-head again, as every other key of the
    run; without it the resume is refused naming the key."""
    pre = train("mlp", dataset, "stage1", window=2, epochs=1, batch_size=8, seed=1, limit=4)
    saved = []
    kw = dict(batch_size=8, limit=4, device="cpu")
    model, cfg = train("mlp", dataset, "radio", epochs=1, init=pre, fresh_head=True, **kw,
                       on_checkpoint=lambda m, c, s: saved.append(s))  # fmt: skip
    resumed, rcfg = train("mlp", dataset, "radio", epochs=2, fresh_head=True, **kw,
                          resume=(model, cfg, saved[0]))  # fmt: skip
    assert rcfg["fresh_head"] is True and rcfg["init"] == "stage1"
    with pytest.raises(ValueError, match="fresh_head=True, this run has fresh_head=False"):
        train("mlp", dataset, "radio", epochs=2, **kw, resume=(model, cfg, saved[0]))


def test_fine_tuning_leaves_the_pretrained_model_as_it_was(dataset):
    """Several fine-tunings start from one stage-1 model (bench/reproduce.py): each must
    start from the stage-1 weights, not from the previous fine-tuning's."""
    pre = train("mlp", dataset, "stage1", window=2, epochs=1, batch_size=8, seed=1)
    before = {k: v.clone() for k, v in pre[0].state_dict().items()}
    first, _ = train("mlp", dataset, "radio", epochs=1, batch_size=8, init=pre)
    for k, v in pre[0].state_dict().items():
        assert torch.equal(v, before[k]), k
    assert first is not pre[0]
    second, _ = train("mlp", dataset, "radio", epochs=1, batch_size=8, init=pre)
    for k, v in first.state_dict().items():
        assert torch.equal(v, second.state_dict()[k]), k


def test_train_and_evaluate_commands(dataset, tmp_path):
    r = CliRunner()
    ck = tmp_path / "s1.pt"
    res = r.invoke(main, ["train", str(dataset), "--task", "stage1", "--model", "mlp", "--out", str(ck),
                          "--epochs", "1", "--window", "2"], catch_exceptions=False)  # fmt: skip
    assert res.exit_code == 0, res.output
    res = r.invoke(
        main, ["train", str(dataset), "--task", "stage1", "--model", "mlp", "--out", str(ck)]
    )
    assert res.exit_code == 1 and "--overwrite" in res.output
    ft = tmp_path / "radio.pt"
    res = r.invoke(main, ["train", str(dataset), "--task", "radio", "--model", "mlp", "--out", str(ft),
                          "--init", str(ck), "--epochs", "1", "--limit", "4"])  # fmt: skip
    assert res.exit_code == 0, res.output
    res = r.invoke(main, ["evaluate", str(ft), str(dataset), "--json"])
    out = json.loads(res.output)
    assert out["task"] == "radio" and np.isfinite(out["global"]["psnr_db"])
    table = r.invoke(main, ["evaluate", str(ft), str(dataset)]).output
    assert "area5" in table and "PSNR" in table
    bad = r.invoke(main, ["train", str(dataset), "--task", "radio", "--model", "cnn", "--out",
                          str(tmp_path / "x.pt"), "--init", str(ck)])  # fmt: skip
    assert bad.exit_code == 2 and "mlp checkpoint" in bad.output
    bad = r.invoke(
        main,
        [
            "train",
            str(dataset),
            "--task",
            "heat",
            "--model",
            "cnn",
            "--out",
            str(tmp_path / "y.pt"),
        ],
    )
    assert bad.exit_code == 2 and "no heat label set" in bad.output


def test_delay_spread_is_a_fourth_task(dataset, tmp_path):
    r = CliRunner()
    ck = tmp_path / "spread.pt"
    res = r.invoke(main, ["train", str(dataset), "--task", "delay_spread", "--model", "cnn",
                          "--out", str(ck), "--epochs", "1"], catch_exceptions=False)  # fmt: skip
    assert res.exit_code == 0, res.output
    out = json.loads(r.invoke(main, ["evaluate", str(ck), str(dataset), "--json"]).output)
    assert out["task"] == "delay_spread" and np.isfinite(out["global"]["psnr_db"])
    # the learned map is the spread over 100 ns, masked where no power arrives
    batch = next(iter(torch.utils.data.DataLoader(
        TorchDataset(task_dataset(dataset, "delay_spread", "test", 0)), batch_size=4)))  # fmt: skip
    y = learned_target(batch, "delay_spread")
    assert 0 <= float(y.min()) and float(y.max()) <= 1 and float(y.max()) > 0.01
    torch.testing.assert_close(y, (batch["target"] / 100e-9).clamp(0, 1))
    plain = tmp_path / "plain"
    generate_dataset(tiny_config(sequences={"scenes": 2, "frames": 2, "test_fraction": 0.5},
                                 render={"resolution": 32}), plain)  # fmt: skip
    label_dataset(plain, resolve_label_sets(read_manifest(plain), name="radio",
                                            overrides=["sbr_rays=1000", "channel=false",
                                                       "diffraction=false"]))  # fmt: skip
    bad = r.invoke(main, ["train", str(plain), "--task", "delay_spread", "--model", "cnn",
                          "--out", str(tmp_path / "x.pt")])  # fmt: skip
    assert bad.exit_code == 2 and "with delay_spread_s maps (channel=true)" in bad.output
