"""The geometry-free baselines: position prior, free-space prior, unexplained variance."""

from __future__ import annotations

import numpy as np
import pytest

from warehouse_gen.train.metrics import psnr
from warehouse_gen.train.priors import (
    fit_line,
    friis_rqmap,
    position_prior,
    read_targets,
    score_priors,
    stage2_view,
    unexplained_fraction,
)

from .conftest import tiny_labelled_dataset

#: Its module fixture labels a dataset: with `-n N --dist loadgroup` one worker runs this module.
pytestmark = pytest.mark.xdist_group("priors")


def test_position_prior_skips_invalid_cells_by_hand():
    y = np.array([[[0.2, 0.4]], [[0.6, 0.9]], [[1.0, 0.1]]])  # 3 maps of 1 x 2
    v = np.array([[[True, True]], [[True, False]], [[False, False]]])
    prior = position_prior(y, v)
    assert prior == pytest.approx(np.array([[0.4, 0.4]]))  # (0.2 + 0.6) / 2; 0.4 alone
    # a cell never valid gets the mean of all valid cells: (0.2 + 0.4 + 0.6) / 3
    v2 = v.copy()
    v2[:, 0, 1] = False
    assert position_prior(y, v2)[0, 1] == pytest.approx(0.4)


def test_unexplained_fraction_by_hand():
    # cell 0: 0, 1 (mean 0.5), cell 1: 2, 2 (mean 2); pooled mean 1.25
    y = np.array([[[0.0, 2.0]], [[1.0, 2.0]]])
    v = np.ones(y.shape, bool)
    total = 1.25**2 + 0.25**2 + 0.75**2 + 0.75**2
    assert unexplained_fraction(y, v) == pytest.approx(0.5 / total)
    # a map that is a function of position alone: nothing left
    assert unexplained_fraction(np.stack([y[1], y[1]]), v) == pytest.approx(0.0)
    # invalid cells are left out: only cell 1 remains, constant: no variance at all
    v[:, 0, 0] = False
    assert np.isnan(unexplained_fraction(y, v))


def test_fit_line_recovers_a_line_on_valid_cells():
    f = np.linspace(0, 1, 12).reshape(3, 4)
    y = np.stack([0.5 * f + 0.1, 0.5 * f + 0.1])
    v = np.ones(y.shape, bool)
    y[0, 0, 0], v[0, 0, 0] = 9.0, False  # an outlier on an invalid cell does not count
    assert fit_line(f, y, v) == pytest.approx((0.5, 0.1))


def test_friis_against_a_hand_computation():
    grid = {"nx": 2, "ny": 1, "x_min_m": 0.0, "y_min_m": 0.0, "cell_size_m": 10.0}
    # receivers at (5, 5) and (15, 5), 1.5 m high; transmitter at (5, 5, 1.5): 0 m and 10 m
    q = friis_rqmap(grid, [(5.0, 5.0, 1.5)], [0.0], 3e9, 1.5, -120.0, -40.0)
    lam = 299_792_458.0 / 3e9
    p10 = 20 * np.log10(lam / (4 * np.pi * 10.0))  # dBm at 10 m
    assert q[0, 1] == pytest.approx((p10 + 120.0) / 80.0)
    assert q[0, 0] == 1.0  # clipped at the transmitter


@pytest.fixture(scope="module")
def labelled(tmp_path_factory):
    return tiny_labelled_dataset(
        tmp_path_factory.mktemp("priors") / "ds", 1000,
        sequences={"scenes": 4, "frames": 2, "test_fraction": 0.25},
        augment={"variants": 0}, storage={"samples_per_shard": 4})  # fmt: skip


def test_score_priors_on_a_dataset(labelled):
    r = score_priors(labelled, "radio")
    train_y, train_v = read_targets(stage2_view(labelled, "radio", "train"), "radio")
    test_y, test_v = read_targets(stage2_view(labelled, "radio", "test"), "radio")
    assert len(train_y) == 6 and len(test_y) == 2
    # the position prior's score, by hand: per-cell mean of the 6 training maps
    mean = np.where(train_v, train_y, 0).sum(0) / np.maximum(train_v.sum(0), 1)
    mean = np.where(train_v.sum(0) > 0, mean, train_y[train_v].mean())
    mse = ((test_y - mean) ** 2)[test_v].mean()
    assert r["position"]["global"]["psnr_db"] == pytest.approx(psnr(mse))
    assert set(r["position"]) >= {"global", "area1", "area5"}
    assert 0 < r["unexplained_fraction"] < 1
    # the free-space prior is a rescaled distance law: worse than nothing it cannot be
    # (b alone is the mean fit), and it beats predicting 0 everywhere
    zero = psnr(float((test_y**2)[test_v].mean()))
    assert r["free_space"]["global"]["psnr_db"] > zero
