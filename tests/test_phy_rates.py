"""Uplink SINR and rates (paper Eq. 11-12) and feature counts (Eq. 13-14) against hand values."""

import itertools

import numpy as np
import pytest

from racooper_sumo.config import LinkModel
from racooper_sumo.phy.features import features_per_step, features_per_substep
from racooper_sumo.phy.rates import link_rates_bps, received_sinr

SHANNON = LinkModel("shannon")  # Eq. (12) as written: these tests hold the SINR algebra

REL_TOL = 1e-12
NOISE_W = 1e-13
RB_BANDWIDTH_HZ = 1.5e6


def reference_sinr(gain, rb, power, noise):
    """Eq. (11)-(12) for one allocation, written as loops over links."""
    num_links = len(rb)
    sinr = np.zeros(num_links)
    for m in range(num_links):
        if rb[m] < 0:
            continue
        k = rb[m]
        interference = sum(power[j] * gain[j, k] for j in range(num_links) if j != m and rb[j] == k)
        sinr[m] = power[m] * gain[m, k] / (interference + noise)
    return sinr


def test_two_links_sharing_one_rb_by_hand():
    # Link 1 at 0.2 W with gain 1e-10 on RB 0; link 2 at 0.01 W with gain 4e-11 on RB 0.
    gain = np.array([[1e-10, 7e-11], [4e-11, 9e-11]])
    power_w = np.array([0.2, 0.01])
    rb = np.array([0, 0])
    sinr = received_sinr(gain, rb, power_w, NOISE_W)
    sinr_1 = 0.2 * 1e-10 / (0.01 * 4e-11 + 1e-13)  # 2e-11 / 5e-13 = 40
    sinr_2 = 0.01 * 4e-11 / (0.2 * 1e-10 + 1e-13)  # 4e-13 / 2.01e-11
    assert sinr_1 == pytest.approx(40.0)
    np.testing.assert_allclose(sinr, [sinr_1, sinr_2], rtol=REL_TOL)
    rate = link_rates_bps(gain, rb, power_w, NOISE_W, RB_BANDWIDTH_HZ, link=SHANNON)
    np.testing.assert_allclose(
        rate, RB_BANDWIDTH_HZ * np.log2(1 + np.array([sinr_1, sinr_2])), rtol=REL_TOL
    )
    assert rate[0] == pytest.approx(1.5e6 * np.log2(41.0))


def test_interferer_uses_its_gain_on_the_victims_rb():
    # Both on RB 1: link 2's interference into link 1 is P2 * g_2^1 (0.01 * 9e-11), not g_2^0.
    gain = np.array([[1e-10, 7e-11], [4e-11, 9e-11]])
    sinr = received_sinr(gain, np.array([1, 1]), np.array([0.2, 0.01]), NOISE_W)
    assert sinr[0] == pytest.approx(0.2 * 7e-11 / (0.01 * 9e-11 + NOISE_W), rel=REL_TOL)


def test_links_on_different_rbs_do_not_interfere():
    gain = np.array([[1e-10, 7e-11], [4e-11, 9e-11]])
    sinr = received_sinr(gain, np.array([0, 1]), np.array([0.2, 0.01]), NOISE_W)
    np.testing.assert_allclose(sinr, [0.2 * 1e-10 / NOISE_W, 0.01 * 9e-11 / NOISE_W], rtol=REL_TOL)


def test_silent_link_has_zero_rate_and_causes_no_interference():
    gain = np.array([[1e-10, 7e-11], [4e-11, 9e-11], [5e-10, 5e-10]])
    power_w = np.array([0.2, 0.01, 0.2])
    rate = link_rates_bps(
        gain, np.array([0, -1, -1]), power_w, NOISE_W, RB_BANDWIDTH_HZ, link=SHANNON
    )
    assert rate[1] == 0.0 and rate[2] == 0.0
    assert rate[0] == pytest.approx(RB_BANDWIDTH_HZ * np.log2(1 + 0.2 * 1e-10 / NOISE_W))


def test_batches_match_a_loop_over_elements():
    rng = np.random.default_rng(20)
    num_substeps, batch, num_links, num_rbs = 5, 7, 4, 2
    gain = rng.exponential(1e-10, (num_substeps, batch, num_links, num_rbs))
    rb = rng.integers(-1, num_rbs, (batch, num_links))
    power_w = rng.choice([0.2, 0.0112, 1e-13], (batch, num_links))

    sinr_b = received_sinr(gain[0], rb, power_w, NOISE_W)
    assert sinr_b.shape == (batch, num_links)
    for b in range(batch):
        np.testing.assert_allclose(
            sinr_b[b], reference_sinr(gain[0, b], rb[b], power_w[b], NOISE_W), rtol=REL_TOL
        )

    rate_tb = link_rates_bps(gain, rb, power_w, NOISE_W, RB_BANDWIDTH_HZ, link=SHANNON)
    assert rate_tb.shape == (num_substeps, batch, num_links)
    for t, b in itertools.product(range(num_substeps), range(batch)):
        expected = RB_BANDWIDTH_HZ * np.log2(
            1 + reference_sinr(gain[t, b], rb[b], power_w[b], NOISE_W)
        )
        np.testing.assert_allclose(rate_tb[t, b], expected, rtol=REL_TOL)


def test_exhaustive_allocations_broadcast_against_one_channel():
    # The Max Rate search: all (K * levels)^M = 1296 RB/power choices against one CSI [1, M, K].
    rng = np.random.default_rng(21)
    num_links, num_rbs, levels_w = 4, 2, np.array([0.2, 0.0112, 1e-13])
    gain = rng.exponential(1e-10, (1, num_links, num_rbs))
    choices = np.array(
        list(itertools.product(range(num_rbs * len(levels_w)), repeat=num_links))
    )  # [1296, M]
    rb, power_w = choices // len(levels_w), levels_w[choices % len(levels_w)]
    rate = link_rates_bps(gain, rb, power_w, NOISE_W, RB_BANDWIDTH_HZ, link=SHANNON)
    assert rate.shape == (1296, num_links)
    for c in rng.choice(1296, 20, replace=False):
        expected = RB_BANDWIDTH_HZ * np.log2(
            1 + reference_sinr(gain[0], rb[c], power_w[c], NOISE_W)
        )
        np.testing.assert_allclose(rate[c], expected, rtol=REL_TOL)
    # With time axes too: [Ts, 1, M, K] gains against [1296, M] choices.
    gain_t = rng.exponential(1e-10, (5, 1, num_links, num_rbs))
    assert link_rates_bps(gain_t, rb, power_w, NOISE_W, RB_BANDWIDTH_HZ, link=SHANNON).shape == (
        5,
        1296,
        4,
    )


def test_bad_inputs_raise_value_error():
    gain = np.ones((3, 2)) * 1e-10
    power_w = np.full(3, 0.2)
    with pytest.raises(ValueError, match="rb_index in \\[0, 2\\) or -1"):
        received_sinr(gain, np.array([0, 2, 1]), power_w, NOISE_W)
    with pytest.raises(ValueError, match="integer rb_index"):
        received_sinr(gain, np.array([0.0, 1.0, 1.0]), power_w, NOISE_W)
    with pytest.raises(ValueError, match="shape \\[..., 3\\]"):
        received_sinr(gain, np.array([0, 1]), power_w, NOISE_W)
    with pytest.raises(ValueError, match="noise_w > 0"):
        received_sinr(gain, np.array([0, 1, 1]), power_w, 0.0)
    with pytest.raises(ValueError, match="rb_bandwidth_hz > 0"):
        link_rates_bps(gain, np.array([0, 1, 1]), power_w, NOISE_W, 0.0, link=SHANNON)


def test_features_per_substep_and_step():
    # 3 Mbit/s for 1 ms carries 3000 bits; a cell of 256 channels x 32 bits is 8192 bits.
    assert features_per_substep(3e6, 1e-3, 256, 32) == pytest.approx(3000 / 8192)
    rates = np.array([[1e6, 2e6], [3e6, 0.0], [5e6, 1e6]])  # [Ts = 3, M = 2]
    per_step = features_per_step(rates, 1e-3, 256, 32)
    np.testing.assert_allclose(per_step, rates.sum(axis=0) * 1e-3 / 8192, rtol=REL_TOL)
    np.testing.assert_allclose(
        features_per_step(rates.T, 1e-3, 256, 32, axis=1), per_step, rtol=REL_TOL
    )
    with pytest.raises(ValueError, match="substep_s > 0"):
        features_per_substep(1e6, 0.0, 256, 32)
