"""The regime map: its scenes and conditions, its tables against hand cases, the rule's choice,
and its replay of one perceived period against `run`'s own loop."""

import numpy as np
import pandas as pd
import pytest

from racooper_sumo import regime_map as rm
from racooper_sumo.config import SimConfig, with_overrides


def test_scenes_in_the_rules_order():
    names = [name for name, _ in rm.scenes()]
    assert len(names) == len(set(names)) == 8
    assert names[0] == "32m/v2x_sim/centre_2.2m"  # the paper's / V2X-Sim's setting
    # One lever moved: the mount, then the bodies, then the range; all three last.
    assert names[1:4] == ["32m/v2x_sim/corner_5m", "32m/tr37885/centre_2.2m",
                          "64m/v2x_sim/centre_2.2m"]  # fmt: skip
    assert names[-1] == "64m/tr37885/corner_5m"
    for name, overrides in rm.scenes():
        config = with_overrides(SimConfig(), overrides)
        range_name, bodies, mount = name.split("/")
        assert config.perception.grid_half_extent_m == float(range_name.removesuffix("m"))
        assert 2 * config.perception.grid_half_extent_m / config.features.grid_cells_x == 2.0
        assert config.traffic.vehicle_types == bodies
        assert config.perception.rsu_lidar_height_m == (2.2 if mount == "centre_2.2m" else 5.0)


def test_conditions_cover_the_map():
    conditions = rm.conditions()
    for model in ("nr_cqi", "truncated_shannon"):
        mine = [c for c in conditions if c.rate_model == model and c.period_ms == 200]
        assert sorted(c.bandwidth_mhz for c in mine) == [1.0, 2.0, 2.5, 3.0, 3.5, 5.0]
        for c in mine:
            assert {"oracle", "max_rate"} <= set(c.methods)
            if 2.5 <= c.bandwidth_mhz <= 3.5:
                assert set(rm.BASELINES) <= set(c.methods)
        assert any(c.rate_model == model and c.period_ms == 100 for c in conditions)
    assert [c.bandwidth_mhz for c in conditions if c.rate_model == "shannon"] == [3.0]


def _rows(scene, model, mhz, values, period_ms=200):
    """Rows of ``values``: method -> (ap50 per seed), wanted_delivered_fraction fixed."""
    rows = []
    for method, per_seed in values.items():
        for seed, ap in enumerate(per_seed):
            rows.append({
                "scene": scene, "seed": seed, "rate_model": model, "bandwidth_mhz": mhz,
                "period_ms": period_ms, "method": method, "ap50": ap, "ap70": ap / 2,
                "wanted_delivered_fraction": 0.5 if method == "oracle" else 0.3,
                "sum_rate_mbps": 20.0, "movable_bits": 4e6, "wanted_bits": 8e6, "num_gt": 10,
            })  # fmt: skip
    return rows


def test_tables_subtract_the_right_way_round():
    bounds = _rows("s", "", np.nan, {"rsu_alone": [0.5, 0.6, 0.7],
                                     "all_features": [0.7, 0.75, 0.95],
                                     "sparse_all": [0.6, 0.6, 0.8]})  # fmt: skip
    at = _rows("s", "nr_cqi", 3.0, {"oracle": [0.8, 0.9, 0.7], "max_rate": [0.7, 0.8, 0.7]})
    low = _rows("s", "nr_cqi", 2.5, {"max_rate": [0.6, 0.6, 0.6]})
    high = _rows("s", "nr_cqi", 3.5, {"max_rate": [0.7, 0.8, 0.6]})
    rows = pd.DataFrame(bounds + at + low + high)
    rows.loc[rows["rate_model"] == "", ["bandwidth_mhz", "period_ms"]] = np.nan
    b = rm.bounds_table(rows).iloc[0]
    assert b["all_features_minus_rsu_ap50"] == pytest.approx(100 * np.mean([0.2, 0.15, 0.25]))
    assert b["sparse_all_minus_rsu_ap50"] == pytest.approx(100 * np.mean([0.1, 0.0, 0.1]))
    # t_{0.975, 2} = 4.3027: half-width of (20, 15, 25) points = 4.3027 x 5 / sqrt(3).
    assert b["all_features_minus_rsu_ap50_ci95"] == pytest.approx(4.3027 * 5 / np.sqrt(3), 1e-4)
    c = rm.condition_table(rows)
    c3 = c[c["bandwidth_mhz"] == 3.0].iloc[0]
    assert c3["oracle_minus_max_rate_ap50"] == pytest.approx(100 * np.mean([0.1, 0.1, 0.0]))
    assert c3["capacity_ratio"] == pytest.approx(0.5)
    assert c3["oracle_wanted_delivered"] == 0.5
    rise = rm.bandwidth_rise(rows).set_index("method")
    assert rise.loc["max_rate", "ap50"] == pytest.approx(100 * np.mean([0.1, 0.2, 0.0]))


def _candidate_tables(passing: dict[str, tuple[float, float, tuple[float, float, float]]]):
    """bounds / conditions / rise tables where scene -> (bound, oracle delivery, rises)."""
    bounds, conditions, rise = [], [], []
    for scene, (bound, delivered, rises) in passing.items():
        bounds.append({"scene": scene, "all_features_minus_rsu_ap50": bound,
                       "all_features_minus_rsu_ap50_ci95": 1.0,
                       "sparse_all_minus_rsu_ap50": bound - 5,
                       "sparse_all_minus_rsu_ap50_ci95": 1.0})  # fmt: skip
        for model in rm.REALISABLE:
            conditions.append({"scene": scene, "rate_model": model, "bandwidth_mhz": 3.0,
                               "period_ms": 200, "oracle_wanted_delivered": delivered})  # fmt: skip
            for method, value in zip(rm.BASELINES, rises, strict=True):
                rise.append({"scene": scene, "rate_model": model, "method": method,
                             "ap50": value})  # fmt: skip
    return pd.DataFrame(bounds), pd.DataFrame(conditions), pd.DataFrame(rise)


def test_the_rule_picks_the_first_candidate_meeting_all_four():
    names = [name for name, _ in rm.scenes()]
    tables = _candidate_tables({
        names[0]: (3.0, 0.5, (1, 1, 1)),     # the CAVs add too little
        names[1]: (20.0, 0.95, (1, 1, 1)),   # not capacity-bound
        names[2]: (20.0, 0.6, (1, -1, 1)),   # Random does not rise
        names[3]: (20.0, 0.6, (1, 1, 1)),    # all four: the default
        names[4]: (30.0, 0.4, (2, 2, 2)),    # better margins, but later in the order
    })  # fmt: skip
    rule = rm.evaluate_rule(*tables)
    chosen = rule[rule["chosen"]]
    assert len(chosen) == 1
    assert (chosen.iloc[0]["scene"], chosen.iloc[0]["rate_model"]) == (names[3], "nr_cqi")
    met = rule.set_index(["scene", "rate_model"])["criteria_met"]
    assert met[(names[0], "nr_cqi")] == 3 and met[(names[1], "nr_cqi")] == 3
    assert met[(names[3], "truncated_shannon")] == 4  # meets it too, but nr_cqi comes first
    assert met[(names[5], "nr_cqi")] == 1  # not measured: only the realisable links count


def test_no_candidate_names_the_closest():
    names = [name for name, _ in rm.scenes()]
    tables = _candidate_tables({names[0]: (3.0, 0.5, (1, 1, 1)), names[2]: (20.0, 0.6, (-1, 1, 1))})
    result = {"rule": rm.evaluate_rule(*tables)}
    assert not result["rule"]["chosen"].any()
    line = rm.summary_lines(result)[-1]
    assert line == f"no candidate meets the rule; closest: {names[0]} with nr_cqi (3/4)"


def test_a_replayed_period_is_the_period_run_plays(bundled_net):
    """`_scene_seed`'s replay under one condition gives `run_episodes`' numbers for the same
    configuration and seed (same SUMO run, channel and method streams)."""
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.evaluate import run_episodes, summarize

    overrides = {"traffic": {"warmup_s": 45.0}}
    condition = rm.Condition("nr_cqi", 2.0, 200, ("max_rate", "random"))
    rows = rm._scene_seed("quick", overrides, str(bundled_net), None, 3, 2, [condition], 2.0)
    mine = rows[rows["rate_model"] == "nr_cqi"].set_index("method")
    config = with_overrides(
        SimConfig(seed=3), {**overrides, "channel": {"bandwidth_hz": 2e6}}
    )  # fmt: skip
    detector = load_detector(None, config.perception, config.features)
    result = run_episodes(config, bundled_net, ["max_rate", "random"], 2, detector, gap_s=2.0)
    reference = summarize(result).set_index("method")
    for column in ("ap50", "ap70", "sum_rate_mbps", "delivered_cells", "det_loss"):
        np.testing.assert_allclose(mine[column], reference.loc[mine.index, column], rtol=1e-9)
    assert set(rows[rows["rate_model"] == ""]["method"]) == {"rsu_alone", "all_features",
                                                              "sparse_all"}  # fmt: skip
