"""The reward variants of `config.RewardConfig`, against their formulas computed here."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from grid32 import config_32m
from link_by_hand import efficiency_by_hand
from test_regime import _tiny_periods  # a two-box period on random features

from racooper_sumo.config import ConfigError, RewardConfig
from racooper_sumo.perception.model import BevDetector


@pytest.fixture(scope="module")
def detector():
    torch.manual_seed(0)
    config = config_32m()
    return BevDetector(config.perception, config.features).eval()


def _step(detector, kind: str, rate_model: str = "nr_cqi"):
    # Every cell sendable (threshold 0): the untrained detector's confidences are small.
    reward = {"lambda_rate": 0.5, "lambda_det": 3.0, "kind": kind}
    overrides = {
        "perception": {"sparse_confidence_threshold": 0.0},
        "reward": reward,
        "channel": {"rate_model": rate_model},
    }
    periods, _ = _tiny_periods(detector, num_envs=2, overrides=overrides)
    value_before = periods.remaining_value().copy()
    initial_value = periods.initial_gain.sum(dim=(1, 2, 3)).numpy()
    initial_loss = periods.det_loss.copy()
    rb = np.array([[0, 1, 0, 1], [1, 1, 0, 0]])
    power = np.array([[0, 0, 1, 2], [0, 1, 0, 0]])
    gains = np.stack([periods.channels[e].gain_lin[0] for e in range(2)])
    result = periods.step(rb, power)
    return result, value_before, initial_value, initial_loss, gains, periods


def test_paper_reward_is_eq_21(detector):
    result, *_ = _step(detector, "paper")
    expected = 0.5 * result.rate_term + 3.0 * result.det_loss_drop
    np.testing.assert_allclose(result.reward, expected)
    assert np.all(result.rate_term > 0)


def test_det_drop_reward_is_the_loss_drop_alone(detector):
    result, *_ = _step(detector, "det_drop")
    np.testing.assert_allclose(result.reward, 3.0 * result.det_loss_drop)


def test_value_rate_weights_each_link_by_what_it_has_left(detector):
    result, value, initial, _, _, _ = _step(detector, "value_rate")
    weights = 4 * value / initial[:, None]
    rates = result.rates_bps.mean(axis=1)  # [E, M], mean over sub-steps
    expected = 0.5 * (weights * rates).sum(axis=1) / 1e6 + 3.0 * result.det_loss_drop
    np.testing.assert_allclose(result.reward, expected)
    assert np.all(initial > 0)


@pytest.mark.parametrize("rate_model", ["nr_cqi", "shannon"])
def test_normalised_reward_against_the_best_single_link_rates(detector, rate_model):
    result, _, _, loss0, gains, periods = _step(detector, "normalised", rate_model)
    p_max = periods.power_levels_w.max()
    width = periods.config.channel.rb_bandwidth_hz
    best = np.zeros(2)
    for e in range(2):
        for ts in range(gains.shape[1]):
            for k in range(gains.shape[3]):
                best[e] += max(
                    width
                    * efficiency_by_hand(p_max * gains[e, ts, m, k] / periods.noise_w, rate_model)
                    for m in range(4)
                )
    best /= gains.shape[1]
    expected = result.rate_term * 1e6 / best / periods.steps + result.det_loss_drop / loss0
    np.testing.assert_allclose(result.reward, expected, rtol=1e-9)
    assert np.all(result.rate_term * 1e6 <= best * 1.0000001)


def test_unknown_reward_kind_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="reward.kind='rate'.*known: paper, normalised"):
        RewardConfig(kind="rate")
