"""Doppler-correlated Rayleigh fading tested by its statistics (fixed seeds, named tolerances)."""

import numpy as np
import pytest
from scipy import special, stats

from racooper_sumo.phy.fading import (
    advance_fading,
    doppler_correlation,
    fading_sequence,
    initial_fading,
)

CARRIER_HZ = 5.9e9
SUBSTEP_S = 1e-3
C_MPS = 299_792_458.0
NUM_CHAINS = 20_000
NUM_STEPS = 50
POWER_TOL = 0.03  # E|h|^2 estimate over 1e6 time-correlated samples: std error < 0.01
CORR_TOL = 0.005  # normalised lag-1 estimator: std error ~ (1 - rho^2) / sqrt(N_eff) << 0.005
IID_CORR_TOL = 0.01  # |lag-1| estimate of an iid sequence: std error ~ 1e-3
KS_P_MIN = 0.01


def reference_rho(speed_kmh):
    doppler_hz = (speed_kmh / 3.6) * CARRIER_HZ / C_MPS
    return special.j0(2 * np.pi * doppler_hz * SUBSTEP_S)


def simulate(speed_kmh, seed):
    """[NUM_STEPS + 1, NUM_CHAINS, 1 RB] path of stationary chains, h0 included."""
    rng = np.random.default_rng(seed)
    h0 = initial_fading((NUM_CHAINS, 1), rng)
    rho = doppler_correlation(np.full(NUM_CHAINS, speed_kmh / 3.6), CARRIER_HZ, SUBSTEP_S)
    return np.concatenate([h0[None], fading_sequence(h0, rho, NUM_STEPS, rng)])


def lag1_correlation(path):
    now, before = path[1:], path[:-1]
    return np.real(
        np.sum(now * np.conj(before))
        / np.sqrt(np.sum(np.abs(now) ** 2) * np.sum(np.abs(before) ** 2))
    )


@pytest.mark.parametrize("speed_kmh", [0.0, 10.0, 25.0])
def test_doppler_correlation_matches_j0_formula(speed_kmh):
    rho = doppler_correlation(speed_kmh / 3.6, carrier_hz=CARRIER_HZ, interval_s=SUBSTEP_S)
    assert rho == pytest.approx(reference_rho(speed_kmh), abs=1e-12)


def test_doppler_correlation_values_and_shape():
    assert doppler_correlation(0.0) == 1.0
    rho = doppler_correlation(np.array([[0.0, 10 / 3.6], [25 / 3.6, 50 / 3.6]]))
    assert rho.shape == (2, 2)
    assert np.all(np.diff(rho.ravel()) < 0)
    with pytest.raises(ValueError, match="speed_mps >= 0"):
        doppler_correlation(-1.0)


def test_initial_fading_is_unit_power_circular_gaussian():
    rng = np.random.default_rng(10)
    h = initial_fading((NUM_CHAINS, 4), rng)
    assert h.shape == (NUM_CHAINS, 4) and np.iscomplexobj(h)
    assert np.mean(np.abs(h) ** 2) == pytest.approx(1.0, abs=POWER_TOL)
    assert np.var(h.real) == pytest.approx(0.5, abs=POWER_TOL)
    assert np.var(h.imag) == pytest.approx(0.5, abs=POWER_TOL)


def test_standing_vehicle_keeps_its_fading():
    path = simulate(0.0, seed=11)
    np.testing.assert_array_equal(path[-1], path[0])


@pytest.mark.parametrize(("speed_kmh", "seed"), [(10.0, 12), (25.0, 13)])
def test_moving_vehicle_sequence_has_unit_power_and_j0_lag1_correlation(speed_kmh, seed):
    path = simulate(speed_kmh, seed)
    assert np.mean(np.abs(path) ** 2) == pytest.approx(1.0, abs=POWER_TOL)
    assert lag1_correlation(path) == pytest.approx(reference_rho(speed_kmh), abs=CORR_TOL)
    # The marginal stays Rayleigh: |h|^2 ~ Exp(1) at the last step (independent chains).
    assert stats.kstest(np.abs(path[-1, :, 0]) ** 2, "expon").pvalue > KS_P_MIN


def test_iid_mode_is_uncorrelated_and_rayleigh():
    rng = np.random.default_rng(14)
    h0 = initial_fading((NUM_CHAINS, 1), rng)
    path = np.concatenate([h0[None], fading_sequence(h0, 0.0, NUM_STEPS, rng)])
    assert abs(lag1_correlation(path)) < IID_CORR_TOL
    assert np.mean(np.abs(path) ** 2) == pytest.approx(1.0, abs=POWER_TOL)
    assert stats.kstest(np.abs(path[-1, :, 0]) ** 2, "expon").pvalue > KS_P_MIN


@pytest.mark.parametrize(("num_links", "num_rbs"), [(4, 2), (3, 5), (2, 2)])
def test_rho_applies_per_link_across_all_its_rbs(num_links, num_rbs):
    # Alternate frozen (rho 1) and redrawn (rho 0) links: a link/RB axis mix-up would freeze
    # the wrong entries (or fail to broadcast).
    rng = np.random.default_rng(15)
    h = initial_fading((num_links, num_rbs), rng)
    rho = np.arange(num_links) % 2 == 0
    h_next = advance_fading(h, rho.astype(float), rng)
    assert h_next.shape == (num_links, num_rbs)
    np.testing.assert_array_equal(h_next[rho], h[rho])
    assert np.all(h_next[~rho] != h[~rho])


def test_per_link_correlation_statistics_with_batch_axis():
    rng = np.random.default_rng(16)
    rho = np.array([0.9, 0.5, 0.0])  # M = 3 links, K = 5 RBs
    h = initial_fading((NUM_CHAINS, 3, 5), rng)
    h_next = advance_fading(h, np.broadcast_to(rho, (NUM_CHAINS, 3)), rng)
    empirical = np.real(np.mean(h_next * np.conj(h), axis=(0, 2)))
    np.testing.assert_allclose(empirical, rho, atol=0.02)


def test_sequence_equals_repeated_advance_with_same_seed():
    rho = np.array([0.99, 0.7, 0.0, 1.0])
    h0 = initial_fading((4, 2), np.random.default_rng(17))
    sequence = fading_sequence(h0, rho, 5, np.random.default_rng(18))
    rng, h, expected = np.random.default_rng(18), h0, []
    for _ in range(5):
        h = advance_fading(h, rho, rng)
        expected.append(h)
    assert sequence.shape == (5, 4, 2)
    np.testing.assert_array_equal(sequence, np.stack(expected))


def test_bad_rho_raises_value_error():
    rng = np.random.default_rng(19)
    h = initial_fading((4, 2), rng)
    with pytest.raises(ValueError, match="one\\s+value per link"):
        advance_fading(h, np.zeros(2), rng)
    with pytest.raises(ValueError, match="rho\\| <= 1"):
        advance_fading(h, np.full(4, 1.5), rng)
    with pytest.raises(ValueError, match="num_substeps >= 0"):
        fading_sequence(h, np.zeros(4), -1, rng)
