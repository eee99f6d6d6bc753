"""Sweeps: results append per finished point, an interrupted sweep resumes, the Ray backend
gives the same rows as local processes, intervals are t-intervals over seeds."""

import numpy as np
import pandas as pd
import pytest

from racooper_sumo import experiments as ex
from racooper_sumo.scenario import BUNDLED_NET

METHODS = ["random", "max_rate"]


def _experiment(points):
    return ex.Experiment(
        "toy",
        "bandwidth [MHz]",
        [ex.Point(b, {"channel": {"bandwidth_hz": b * 1e6}}) for b in points],
        ("ap50", "sum_rate_mbps"),
        "toy sweep",
    )


def test_sweep_appends_per_point_and_resumes_without_redoing(tmp_path):
    messages = []
    kwargs = dict(
        seeds=[0],
        episodes=1,
        methods=METHODS,
        net=BUNDLED_NET,
        workers=2,
        quick_warmup=True,
        on_point=messages.append,
    )
    path = ex.run_sweep(_experiment([2.5]), tmp_path, **kwargs)
    first = pd.read_csv(path)
    assert sorted(first["method"]) == sorted(METHODS) and set(first["x"]) == {2.5}
    messages.clear()
    ex.run_sweep(_experiment([2.5, 3.5]), tmp_path, **kwargs)
    assert messages == ["toy: x=3.5 seed=0 done"]  # 2.5 was not run again
    both = pd.read_csv(path)
    assert len(both) == 2 * len(METHODS)
    pd.testing.assert_frame_equal(both.iloc[: len(first)], first)
    rate = both.set_index(["x", "method"])["sum_rate_mbps"]
    assert rate[(3.5, "max_rate")] > rate[(2.5, "max_rate")]  # more bandwidth, more rate
    # A method added later runs alone, for every point and seed, and nothing else reruns.
    messages.clear()
    ex.run_sweep(
        _experiment([2.5, 3.5]), tmp_path, **{**kwargs, "methods": [*METHODS, "max_features"]}
    )
    assert sorted(messages) == ["toy: x=2.5 seed=0 done", "toy: x=3.5 seed=0 done"]
    three = pd.read_csv(path)
    pd.testing.assert_frame_equal(three.iloc[: len(both)], both)
    assert sorted(three["method"].iloc[len(both) :]) == ["max_features", "max_features"]


def test_a_config_file_applies_under_every_point_and_a_resume_keeps_it(tmp_path):
    kwargs = dict(
        seeds=[0], episodes=1, methods=["max_rate"], net=BUNDLED_NET, workers=1,
        quick_warmup=True, on_point=lambda _: None,
    )  # fmt: skip
    shannon = {"channel": {"rate_model": "shannon"}}
    path = ex.run_sweep(_experiment([3.0]), tmp_path, base_overrides=shannon, **kwargs)
    rate = pd.read_csv(path)["sum_rate_mbps"].item()
    # nr_cqi tops out at 7.4063 bit/s/Hz on the 3 MHz; only Eq. 12's Shannon goes beyond.
    assert rate > 7.4063 * 3.0
    with pytest.raises(ValueError, match="under another --config"):
        ex.run_sweep(_experiment([3.0, 3.5]), tmp_path, **kwargs)
    assert len(pd.read_csv(path)) == 1


def test_ray_backend_matches_local_processes(tmp_path):
    pytest.importorskip("ray")
    kwargs = dict(
        seeds=[1],
        episodes=1,
        methods=METHODS,
        net=BUNDLED_NET,
        workers=1,
        quick_warmup=True,
        on_point=lambda _: None,
    )
    local = pd.read_csv(ex.run_sweep(_experiment([3.0]), tmp_path / "local", **kwargs))
    ray_rows = pd.read_csv(
        ex.run_sweep(_experiment([3.0]), tmp_path / "ray", backend="ray", **kwargs)
    )
    pd.testing.assert_frame_equal(local, ray_rows)


def test_a_ray_address_joins_that_cluster(tmp_path, monkeypatch):
    ray = pytest.importorskip("ray")
    ray.shutdown()
    joined = []
    real_init = ray.init

    def init(**kwargs):  # the cluster at the address is a local one started here
        joined.append(kwargs.get("address"))
        return real_init(num_cpus=1, include_dashboard=False, log_to_driver=False)

    monkeypatch.setattr(ray, "init", init)
    kwargs = dict(
        seeds=[1], episodes=1, methods=["max_rate"], net=BUNDLED_NET, quick_warmup=True,
        on_point=lambda _: None,
    )  # fmt: skip
    path = ex.run_sweep(
        _experiment([3.0]), tmp_path, backend="ray", ray_address="10.0.0.5:6379", **kwargs
    )
    assert joined == ["10.0.0.5:6379"] and len(pd.read_csv(path)) == 1
    ray.shutdown()
    with pytest.raises(ValueError, match="needs backend='ray'"):
        ex.run_sweep(_experiment([3.5]), tmp_path, ray_address="auto", **kwargs)


def test_confidence_table_is_a_t_interval_over_seeds(tmp_path):
    path = tmp_path / "s.csv"
    pd.DataFrame(
        {
            "x": [1, 1, 1],
            "seed": [0, 1, 2],
            "method": ["a"] * 3,
            "ap50": [0.5, 0.6, 0.7],
            "ap50_ci95": [9.0, 9.0, 9.0],  # a run's own interval: not the one over seeds
        }
    ).to_csv(path, index=False)
    table = ex.confidence_table(path)
    # mean 0.6, s = 0.1, t_{0.975, 2} = 4.302653 -> half-width 4.302653 * 0.1 / sqrt(3)
    assert table.loc[0, "ap50"] == pytest.approx(0.6)
    assert table.loc[0, "ap50_ci95"] == pytest.approx(4.302653 * 0.1 / np.sqrt(3), rel=1e-5)


def test_slow_speed_points_warm_up_until_vehicles_reach_the_grid():
    """At 5 km/h a 25 km/h warm-up leaves the junction's grid near empty; the configured
    warm-up (lengthened as sqrt(25 km/h / speed)) fills it."""
    from racooper_sumo.config import SimConfig, with_overrides
    from racooper_sumo.mobility import SumoMobility

    points = {p.x: p.overrides for p in ex.experiments()["speed"].points}
    slow = with_overrides(SimConfig(), points[5]).traffic
    assert slow.effective_warmup_s == pytest.approx(SimConfig().traffic.warmup_s * 5**0.5)
    half = SimConfig().perception.grid_half_extent_m

    def vehicles_in_grid(overrides) -> int:
        config = with_overrides(SimConfig(), overrides)
        with SumoMobility(BUNDLED_NET, config.traffic, config.timing.period_s, seed=0) as sim:
            snap = sim.snapshot()
        inside = (np.abs(snap.x_m) < half) & (np.abs(snap.y_m) < half)
        return int(inside.sum())

    short = {"traffic": {"max_speed_kmh": 5.0, "warmup_s": 60.0 / 5**0.5}}  # 60 s at 5 km/h
    assert vehicles_in_grid(short) == 0
    assert vehicles_in_grid(points[5]) >= 4


def test_period_points_share_a_sumo_step_dividing_every_period():
    for point in ex.experiments()["period"].points:
        step = point.overrides["traffic"]["sumo_step_ms"]
        assert point.x % step == 0


def test_paired_table_differences_within_seeds(tmp_path):
    """racooper minus max_rate per seed: (0.90-0.80, 0.70-0.65, 0.50-0.50) = (0.10, 0.05, 0.00);
    mean 0.05, s = 0.05, half-width t_{0.975,2} * 0.05 / sqrt(3). A seed only one method ran is
    left out."""
    path = tmp_path / "s.csv"
    pd.DataFrame(
        {
            "x": [3.0] * 7,
            "seed": [0, 1, 2, 0, 1, 2, 3],
            "method": ["racooper"] * 3 + ["max_rate"] * 4,
            "ap50": [0.90, 0.70, 0.50, 0.80, 0.65, 0.50, 0.10],
        }
    ).to_csv(path, index=False)
    table = ex.paired_table(path)
    assert table["method"].tolist() == ["max_rate"]
    row = table.iloc[0]
    assert row["seeds"] == 3
    assert row["ap50"] == pytest.approx(0.05)
    assert row["ap50_ci95"] == pytest.approx(4.302653 * 0.05 / np.sqrt(3), rel=1e-5)
    assert ex.paired_table(path, reference="absent").empty


def test_paired_interval_counts_only_the_seeds_both_ran(tmp_path):
    """The reference ran seeds 0-3, the other 0-2: the interval is over those 3 common seeds,
    t_{0.975,2} s / sqrt(3), whatever the reference's own row count."""
    path = tmp_path / "s.csv"
    pd.DataFrame(
        {
            "x": [3.0] * 7,
            "seed": [0, 1, 2, 3, 0, 1, 2],
            "method": ["racooper"] * 4 + ["max_rate"] * 3,
            "ap50": [0.90, 0.70, 0.50, 0.99, 0.80, 0.65, 0.50],
        }
    ).to_csv(path, index=False)
    row = ex.paired_table(path).iloc[0]
    diffs = np.array([0.10, 0.05, 0.00])
    assert row["seeds"] == 3
    assert row["ap50"] == pytest.approx(diffs.mean())
    assert row["ap50_ci95"] == pytest.approx(4.302653 * diffs.std(ddof=1) / np.sqrt(3), rel=1e-5)


def test_convergence_plots_one_curve_per_training_log(tmp_path):
    for run, returns in (("paper", [10.0, 70.0]), ("large_batch", [40.0, 75.0])):
        (tmp_path / run).mkdir()
        pd.DataFrame(
            {"episodes": [100, 200], "racooper_return": returns, "random_return": [35.0, 35.0]}
        ).to_csv(tmp_path / run / "validation.csv", index=False)
    logs = [tmp_path / "paper" / "validation.csv", tmp_path / "large_batch" / "validation.csv"]
    png = ex.plot_convergence(logs, tmp_path / "out")
    assert png.is_file()
    table = pd.read_csv(tmp_path / "out" / "convergence.csv")
    assert table.groupby("run")["racooper_return"].last().to_dict() == {
        "large_batch": 75.0,
        "paper": 70.0,
    }
    with pytest.raises(ValueError, match="missing.*racooper-sumo train --log-dir"):
        ex.plot_convergence(tmp_path / "missing" / "validation.csv", tmp_path / "out")


@pytest.mark.parametrize("other_random", [35.0, 2.0])
def test_convergence_draws_each_runs_random_where_they_differ(other_random):
    """Runs trained on different rewards have different Random returns: each is drawn (one
    dashed line a run); runs sharing one get a single Random line."""
    import matplotlib.pyplot as plt

    frame = pd.DataFrame(
        {
            "episodes": [100, 200] * 2,
            "racooper_return": [10.0, 70.0, 1.0, 3.0],
            "random_return": [35.0, 35.0, other_random, other_random],
            "run": ["paper", "paper", "det_drop", "det_drop"],
        }
    )
    fig = ex.convergence_figure(frame)
    labels = [line.get_label() for line in fig.axes[0].get_lines()]
    plt.close(fig)
    if other_random == 35.0:
        assert labels.count("Random") == 1 and len(labels) == 3
    else:
        assert "Random (paper)" in labels and "Random (det_drop)" in labels
        assert len(labels) == 4
