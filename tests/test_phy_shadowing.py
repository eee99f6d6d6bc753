"""Gudmundson shadowing tested by its statistics (fixed seeds, named tolerances)."""

import numpy as np
import pytest

from racooper_sumo.phy.shadowing import initial_shadowing_db, update_shadowing_db

NUM_SAMPLES = 200_000
STD_TOL_DB = 0.05  # std error of a 200k-sample std at 8 dB is ~0.013 dB
CORR_TOL = 0.02  # std error of a 200k-sample correlation is < 0.003


def test_initial_shadowing_has_the_configured_std():
    rng = np.random.default_rng(1)
    s = initial_shadowing_db(NUM_SAMPLES, rng, std_db=8.0)
    assert s.shape == (NUM_SAMPLES,)
    assert abs(np.mean(s)) < 4 * 8.0 / np.sqrt(NUM_SAMPLES)
    assert np.std(s) == pytest.approx(8.0, abs=STD_TOL_DB)


@pytest.mark.parametrize("displacement_m", [10.0, 50.0, 100.0])
def test_update_keeps_std_and_has_exponential_correlation(displacement_m):
    rng = np.random.default_rng(2)
    s0 = initial_shadowing_db(NUM_SAMPLES, rng)
    s1 = update_shadowing_db(s0, displacement_m, rng, std_db=8.0, decorrelation_m=50.0)
    assert np.std(s1) == pytest.approx(8.0, abs=STD_TOL_DB)
    assert np.corrcoef(s0, s1)[0, 1] == pytest.approx(np.exp(-displacement_m / 50.0), abs=CORR_TOL)


def test_stationary_along_a_track_of_varying_steps():
    rng = np.random.default_rng(3)
    s = initial_shadowing_db(NUM_SAMPLES, rng)
    for _ in range(10):
        s = update_shadowing_db(s, rng.uniform(0.0, 20.0, NUM_SAMPLES), rng)
    assert np.std(s) == pytest.approx(8.0, abs=STD_TOL_DB)


def test_zero_displacement_keeps_the_value_exactly():
    rng = np.random.default_rng(4)
    s0 = initial_shadowing_db((3, 4), rng)
    s1 = update_shadowing_db(s0, np.zeros((3, 4)), rng)
    np.testing.assert_array_equal(s1, s0)


def test_per_element_displacement_broadcasts():
    rng = np.random.default_rng(5)
    s0 = initial_shadowing_db((2, 3), rng)
    s1 = update_shadowing_db(s0, np.array([0.0, 1e6, 0.0]), rng)
    np.testing.assert_array_equal(s1[:, [0, 2]], s0[:, [0, 2]])
    assert np.all(s1[:, 1] != s0[:, 1])


def test_std_zero_switches_shadowing_off():
    rng = np.random.default_rng(6)
    s = initial_shadowing_db(5, rng, std_db=0.0)
    np.testing.assert_array_equal(update_shadowing_db(s, 30.0, rng, std_db=0.0), np.zeros(5))


def test_bad_inputs_raise_value_error():
    rng = np.random.default_rng(7)
    with pytest.raises(ValueError, match="displacement_m >= 0"):
        update_shadowing_db(np.zeros(2), np.array([1.0, -1.0]), rng)
    with pytest.raises(ValueError, match="decorrelation_m > 0"):
        update_shadowing_db(np.zeros(2), 1.0, rng, decorrelation_m=0.0)
    with pytest.raises(ValueError, match="std_db >= 0"):
        initial_shadowing_db(2, rng, std_db=-1.0)
