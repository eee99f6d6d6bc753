"""A city of RSUs on one SUMO run: one RSU is the single-RSU run bit for bit, interference
only takes rate away, handovers follow the association rule, and outputs carry the RSU."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from racooper_sumo.config import load_config, with_overrides
from racooper_sumo.perception.detector import load_detector
from racooper_sumo.phy.association import Association
from racooper_sumo.rl.city_evaluate import run_city_episodes, summarize_city
from racooper_sumo.rl.evaluate import run_episodes
from racooper_sumo.scenario import BUNDLED_NET

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"
METHODS = ["max_rate", "random", "rsu_alone"]


@pytest.fixture(scope="module")
def detector():
    config = load_config(None)
    return load_detector(None, config.perception, config.features)


def _config(**channel):
    # Short warm-up and 50 ms periods (10 decision steps) keep a run to a few seconds.
    overrides = {"traffic": {"warmup_s": 60.0}, "timing": {"period_ms": 50}, "seed": 3}
    if channel:
        overrides["channel"] = channel
    return with_overrides(load_config(None), overrides)


def test_a_city_of_one_rsu_is_the_single_rsu_run_bit_for_bit(detector):
    config = _config()
    single = run_episodes(config, BUNDLED_NET, METHODS, 2, detector)
    city = run_city_episodes(config, BUNDLED_NET, ("C",), METHODS, 2, detector)
    rows = city.episodes
    assert set(rows["rsu"]) == {"C"} and (rows["handovers"] == 0).all()
    pd.testing.assert_frame_equal(
        rows[single.episodes.columns].reset_index(drop=True), single.episodes, check_exact=True
    )
    for method in METHODS:
        for a, b in zip(
            city.per_rsu["C"].detections[method], single.detections[method], strict=True
        ):
            np.testing.assert_array_equal(a, b)


def test_interference_only_takes_away_what_max_rate_delivers(detector):
    junctions = ("N", "NE")  # neighbours, 200 m apart, both with CAVs in this traffic
    on = run_city_episodes(_config(), GRID_NET, junctions, ["max_rate"], 1, detector)
    off = run_city_episodes(
        _config(inter_cell_interference=False), GRID_NET, junctions, ["max_rate"], 1, detector
    )
    again = run_city_episodes(_config(), GRID_NET, junctions, ["max_rate"], 1, detector)
    pd.testing.assert_frame_equal(again.episodes, on.episodes, check_exact=True)  # same seed
    keys = ["rsu", "episode"]
    a, b = on.episodes.set_index(keys), off.episodes.set_index(keys)
    # Same traffic, CAVs and serving channels; Max Rate sees the same CSI either way, so it
    # makes the same choices, and the other cell's CAVs can only lower each SINR: each RSU
    # delivers no more cells in its steps, and its rate falls.
    pd.testing.assert_series_equal(a["num_cavs"], b["num_cavs"])
    assert a["num_cavs"].sum() > 0
    assert (a["delivered_cells"] <= b["delivered_cells"]).all()
    assert (a["steps_run"] >= b["steps_run"]).all()
    assert (a["sum_rate_mbps"] < b["sum_rate_mbps"]).all()
    # Two bands: no co-band neighbour, so the numbers are the interference-free ones.
    apart = run_city_episodes(
        _config(reuse_factor=2), GRID_NET, junctions, ["max_rate"], 1, detector
    )
    assert apart.reuse_band == {"N": 0, "NE": 1}
    pd.testing.assert_frame_equal(
        apart.episodes.drop(columns="reuse_band"), off.episodes.drop(columns="reuse_band")
    )
    summary = summarize_city(on)
    assert summary["rsu"].tolist() == ["N", "NE", "city"]


def test_association_hands_over_past_the_margin_only():
    rsus = np.array([[0.0, 0.0], [200.0, 0.0]])
    association = Association(rsus, margin_db=3.0)
    serving, handovers = association.update(["v"], [90.0], [0.0])
    assert serving.tolist() == [0] and handovers.tolist() == [0, 0]
    # Just past the midpoint the other RSU is stronger, but by less than 3 dB: stay.
    serving, handovers = association.update(["v"], [105.0], [0.0])
    assert serving.tolist() == [0] and handovers.tolist() == [0, 0]

    def gain_db(d_m):  # TR 36.885 V2I with 25 m / 1.5 m antennas
        return -(128.1 + 37.6 * np.log10(np.hypot(d_m, 23.5) / 1e3))

    # Find the first position where RSU 1 beats RSU 0 by the margin, independently.
    x = next(x for x in np.arange(100.0, 200.0, 0.5) if gain_db(200 - x) >= gain_db(x) + 3.0)
    serving, _ = association.update(["v"], [x - 0.5], [0.0])
    assert serving.tolist() == [0]
    serving, handovers = association.update(["v"], [x], [0.0])
    assert serving.tolist() == [1] and handovers.tolist() == [0, 1]
    assert association.handovers_total == 1
    # A vehicle first seen there joins the stronger RSU at once; uncounted ones are not counted.
    serving, handovers = association.update(["v", "w"], [10.0, 150.0], [0.0, 0.0], [False, True])
    assert serving.tolist() == [0, 1] and handovers.tolist() == [0, 0]
