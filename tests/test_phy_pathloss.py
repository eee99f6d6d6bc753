"""V2I path loss and unit conversions against independent re-implementations."""

import numpy as np
import pytest

from racooper_sumo.phy.pathloss import v2i_pathloss_db
from racooper_sumo.phy.units import db_to_lin, dbm_to_w, lin_to_db, w_to_dbm

EXACT_DB = 1e-9


def reference_pathloss_db(d_2d_m, h_rsu_m=25.0, h_veh_m=1.5):
    d_3d_km = np.sqrt(np.asarray(d_2d_m, float) ** 2 + (h_rsu_m - h_veh_m) ** 2) / 1000.0
    return 128.1 + 37.6 * np.log10(d_3d_km)


@pytest.mark.parametrize("d_2d_m", [0.0, 1.0, 10.0, 23.5, 50.0, 100.0, 250.0, 1000.0])
def test_pathloss_matches_formula_at_scalar_distances(d_2d_m):
    pl = v2i_pathloss_db(d_2d_m)
    assert np.shape(pl) == ()
    assert pl == pytest.approx(reference_pathloss_db(d_2d_m), abs=EXACT_DB)


def test_pathloss_array_in_array_out_same_shape():
    d_2d_m = np.array([[0.0, 5.0, 40.0], [80.0, 120.0, 300.0]])
    pl = v2i_pathloss_db(d_2d_m)
    assert isinstance(pl, np.ndarray) and pl.shape == d_2d_m.shape
    np.testing.assert_allclose(pl, reference_pathloss_db(d_2d_m), atol=EXACT_DB)


def test_antenna_height_sets_the_loss_under_the_rsu():
    assert v2i_pathloss_db(0.0) == pytest.approx(128.1 + 37.6 * np.log10(0.0235), abs=EXACT_DB)
    lower_rsu = v2i_pathloss_db(0.0, rsu_height_m=10.0, vehicle_height_m=1.5)
    assert lower_rsu == pytest.approx(128.1 + 37.6 * np.log10(0.0085), abs=EXACT_DB)
    d_2d_m = np.array([0.0, 30.0, 200.0])
    np.testing.assert_allclose(
        v2i_pathloss_db(d_2d_m, rsu_height_m=12.0, vehicle_height_m=2.0),
        reference_pathloss_db(d_2d_m, 12.0, 2.0),
        atol=EXACT_DB,
    )


def test_pathloss_is_monotone_in_distance():
    pl = v2i_pathloss_db(np.linspace(0.0, 2000.0, 4001))
    assert np.all(np.diff(pl) > 0)


def test_pathloss_rejects_negative_distance():
    with pytest.raises(ValueError, match="distance_2d_m >= 0"):
        v2i_pathloss_db(np.array([10.0, -1.0]))


def test_unit_conversions_round_trip_and_known_values():
    assert dbm_to_w(23.0) == pytest.approx(0.19952623, rel=1e-7)
    assert dbm_to_w(-114.0) == pytest.approx(3.98107e-15, rel=1e-5)
    assert db_to_lin(-np.inf) == 0.0
    assert lin_to_db(0.0) == -np.inf
    x_db = np.array([-100.0, -3.0, 0.0, 10.5, 30.0])
    np.testing.assert_allclose(lin_to_db(db_to_lin(x_db)), x_db, atol=1e-12)
    np.testing.assert_allclose(w_to_dbm(dbm_to_w(x_db)), x_db, atol=1e-12)
    with pytest.raises(ValueError, match="power ratio >= 0"):
        lin_to_db(-1.0)
