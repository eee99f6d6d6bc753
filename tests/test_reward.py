"""The reward variants of `config.RewardConfig`, against their formulas computed here."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from test_regime import _tiny_periods  # a two-box period on random features

from racooper_sumo.config import ConfigError, RewardConfig, SimConfig
from racooper_sumo.perception.model import BevDetector


@pytest.fixture(scope="module")
def detector():
    torch.manual_seed(0)
    config = SimConfig()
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


def _efficiency_by_hand(sinr: float, rate_model: str) -> float:
    if rate_model == "shannon":
        return float(np.log2(1 + sinr))
    # TS 38.214 Table 5.2.2.1-3 at the 10% BLER thresholds of `phy.link`.
    thresholds_db = [-5.46, -0.46, 4.54, 9.05, 11.54, 14.04, 15.54, 18.04, 20.04, 22.43,
                     24.93, 25.43, 27.43, 30.43, 33.43]  # fmt: skip
    efficiency = [0.0, 0.1523, 0.3770, 0.8770, 1.4766, 1.9141, 2.4063, 2.7305, 3.3223,
                  3.9023, 4.5234, 5.1152, 5.5547, 6.2266, 6.9141, 7.4063]  # fmt: skip
    sinr_db = 10 * np.log10(sinr) if sinr > 0 else -np.inf
    return efficiency[sum(sinr_db >= t for t in thresholds_db)]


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
                    * _efficiency_by_hand(p_max * gains[e, ts, m, k] / periods.noise_w, rate_model)
                    for m in range(4)
                )
    best /= gains.shape[1]
    expected = result.rate_term * 1e6 / best / periods.steps + result.det_loss_drop / loss0
    np.testing.assert_allclose(result.reward, expected, rtol=1e-9)
    assert np.all(result.rate_term * 1e6 <= best * 1.0000001)


def test_unknown_reward_kind_is_refused_in_one_line():
    with pytest.raises(ConfigError, match="reward.kind='rate'.*known: paper, normalised"):
        RewardConfig(kind="rate")
