"""Inter-cell interference: a hand-made two-RSU city computed link by link in the test, the
reuse plan, and the cross channels' path loss toward the other RSU."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from racooper_sumo.config import ChannelConfig
from racooper_sumo.phy.interference import (
    CrossChannels,
    inter_cell_interference_w,
    interfering_links,
    reuse_bands,
)
from racooper_sumo.phy.link import LinkModel
from racooper_sumo.phy.rates import link_rates_bps, received_sinr

NOISE_W = 4e-15


def _two_rsu_city():
    """Two RSUs of two slots, two RBs: gains[l, r, k] of link l toward RSU r on RB k."""
    rng = np.random.default_rng(7)
    gains = rng.uniform(1e-12, 1e-9, size=(4, 2, 2))
    rb = np.array([0, 1, 0, -1])  # RSU 0: a on RB 0, b on RB 1; RSU 1: c on RB 0, d silent
    power_w = np.array([0.2, 0.011, 0.05, 0.2])
    return gains, rb, power_w


def _sinr_by_hand(gains, rb, power_w, cell, band):
    """SINR of every link at its own RSU, one link and one interferer at a time."""
    sinr = np.zeros(len(rb))
    for m in range(len(rb)):
        if rb[m] < 0:
            continue
        r, k = cell[m], rb[m]
        interference_w = 0.0
        for j in range(len(rb)):
            if j != m and rb[j] == k and band[cell[j]] == band[r]:
                interference_w += power_w[j] * gains[j, r, k]
        sinr[m] = power_w[m] * gains[m, r, k] / (interference_w + NOISE_W)
    return sinr


def _sinr_by_library(gains, rb, power_w, band):
    cell = np.array([0, 0, 1, 1])
    cross = np.transpose(gains, (1, 0, 2))  # [R, L, K]
    external_w = inter_cell_interference_w(cross, rb, power_w, interfering_links(cell, band))
    out = []
    for r in range(2):
        own = slice(2 * r, 2 * r + 2)
        out.append(received_sinr(gains[own, r, :], rb[own], power_w[own], NOISE_W, external_w[r]))
    return np.concatenate(out), external_w


def test_two_rsus_on_one_band_interfere_as_computed_by_hand():
    gains, rb, power_w = _two_rsu_city()
    cell, band = np.array([0, 0, 1, 1]), np.array([0, 0])
    sinr, external_w = _sinr_by_library(gains, rb, power_w, band)
    np.testing.assert_allclose(sinr, _sinr_by_hand(gains, rb, power_w, cell, band), rtol=1e-12)
    # RSU 0 hears c on RB 0 and nothing on RB 1 (d is silent); RSU 1 hears a on RB 0 and b
    # on RB 1, each with its own gain toward RSU 1.
    assert external_w[0, 0] == pytest.approx(power_w[2] * gains[2, 0, 0], rel=1e-12)
    assert external_w[1, 0] == pytest.approx(power_w[0] * gains[0, 1, 0], rel=1e-12)
    assert external_w[1, 1] == pytest.approx(power_w[1] * gains[1, 1, 1], rel=1e-12)
    assert external_w[0, 1] == 0.0
    alone = received_sinr(gains[:2, 0, :], rb[:2], power_w[:2], NOISE_W)
    assert sinr[0] < alone[0] and sinr[1] == alone[1]
    # Rates still go through the link abstraction, with the same interference.
    link = LinkModel("shannon")
    rates = link_rates_bps(
        gains[:2, 0, :], rb[:2], power_w[:2], NOISE_W, 1.5e6, link=link,
        external_interference_w=external_w[0],
    )  # fmt: skip
    np.testing.assert_allclose(rates, 1.5e6 * np.log2(1 + sinr[:2]), rtol=1e-12)


def test_two_bands_do_not_interfere():
    gains, rb, power_w = _two_rsu_city()
    cell, band = np.array([0, 0, 1, 1]), np.array([0, 1])
    sinr, external_w = _sinr_by_library(gains, rb, power_w, band)
    assert np.all(external_w == 0.0)
    np.testing.assert_array_equal(sinr, _sinr_by_hand(gains, rb, power_w, cell, band))
    for r in range(2):
        own = slice(2 * r, 2 * r + 2)
        alone = received_sinr(gains[own, r, :], rb[own], power_w[own], NOISE_W)
        np.testing.assert_array_equal(sinr[own], alone)  # bit for bit


def test_zero_external_interference_is_bit_for_bit_the_single_rsu_sinr():
    rng = np.random.default_rng(3)
    gains = rng.uniform(1e-12, 1e-9, size=(5, 7, 4, 2))
    rb = rng.integers(-1, 2, size=(5, 7, 4))
    power_w = rng.choice([0.2, 0.011, 1e-13], size=(5, 7, 4))
    plain = received_sinr(gains, rb, power_w, NOISE_W)
    with_zero = received_sinr(gains, rb, power_w, NOISE_W, np.zeros((5, 7, 2)))
    np.testing.assert_array_equal(plain, with_zero)
    with pytest.raises(ValueError, match="external_interference_w >= 0"):
        received_sinr(gains, rb, power_w, NOISE_W, np.zeros(3))


def test_reuse_plan_spreads_co_band_rsus():
    xy = np.array([(x, y) for x in (-200.0, 0.0, 200.0) for y in (-200.0, 0.0, 200.0)])
    assert np.all(reuse_bands(xy, 1) == 0)
    assert sorted(reuse_bands(xy, 9)) == list(range(9))
    for n in (2, 3, 4):
        bands = reuse_bands(xy, n)
        assert set(bands) == set(range(n))
        # No two co-band RSUs are neighbours (200 m) while there are bands to spare.
        for a in range(9):
            for b in range(a + 1, 9):
                if bands[a] == bands[b]:
                    assert np.hypot(*(xy[a] - xy[b])) > 200.0 + 1e-9
    with pytest.raises(ValueError, match="reuse_factor=0 must be >= 1"):
        reuse_bands(xy, 0)


def test_cross_channel_path_loss_is_toward_the_other_rsu():
    config = dataclasses.replace(ChannelConfig(), num_links=2, shadowing_std_db=0.0)
    rngs = [np.random.default_rng(s) for s in (1, 2)]
    cross = CrossChannels(config, 2, np.array([0, 0]), 1e-3, rngs)
    rsu_xy_m = np.array([[0.0, 0.0], [200.0, 0.0]])
    x_m = np.array([30.0, 0.0, 150.0, 0.0])
    y_m = np.array([40.0, 0.0, 0.0, 0.0])
    mask = np.array([True, False, True, False])
    cross.begin_period(["a", "", "c", ""], x_m, y_m, np.full(4, 5.0), mask, rsu_xy_m)
    gains = cross.draw_period(steps=2, substeps=3)
    assert gains.shape == (2, 3, 2, 4, 2)

    def expected_db(d_2d_m):  # TR 36.885 V2I, antennas 25 m / 1.5 m, Table I gains and NF
        d_3d_km = np.hypot(d_2d_m, 25.0 - 1.5) / 1e3
        return -(128.1 + 37.6 * np.log10(d_3d_km)) + 3.0 + 8.0 - 5.0

    a_to_rsu1 = cross.channels[1].large_scale_gain_db[0]
    c_to_rsu0 = cross.channels[0].large_scale_gain_db[2]
    assert a_to_rsu1 == pytest.approx(expected_db(np.hypot(170.0, 40.0)), abs=1e-9)
    assert c_to_rsu0 == pytest.approx(expected_db(150.0), abs=1e-9)
    # Only the other RSU's links are drawn toward each RSU; padded and own links read 0.
    assert np.all(gains[:, :, 0, [0, 1, 3]] == 0) and np.all(gains[:, :, 0, 2] > 0)
    assert np.all(gains[:, :, 1, [1, 2, 3]] == 0) and np.all(gains[:, :, 1, 0] > 0)
