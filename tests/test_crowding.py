"""The rule that chooses task ``crowded`` from the crowding sweep, on hand-made tables."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from racooper_sumo import crowding
from racooper_sumo.crowding import YARDSTICKS, CrowdingPoint

SEEDS = (600, 601, 602, 603, 604)


def _rows(point: CrowdingPoint, method: str, ap50) -> list[dict]:
    values = np.broadcast_to(np.asarray(ap50, dtype=float), (len(SEEDS),))
    return [
        {"x": point.name, "seed": s, "method": method, "ap50": v, "ap70": v / 2}
        for s, v in zip(SEEDS, values, strict=True)
    ]


def _point(point: CrowdingPoint, heuristic: float, oracle, lookahead=None) -> list[dict]:
    """A point where max_value reaches ``heuristic``, the others less, and the oracle (and the
    look-ahead, if given) its values per seed."""
    rows = _rows(point, "random", heuristic - 0.05)
    rows += _rows(point, "max_rate", heuristic - 0.10)
    rows += _rows(point, "weighted_max_rate", heuristic - 0.01)
    rows += _rows(point, "max_features", heuristic - 0.02)
    rows += _rows(point, "max_value", heuristic)
    rows += _rows(point, "oracle", oracle)
    if lookahead is not None:
        rows += _rows(point, "oracle_lookahead", lookahead)
    rows += _rows(point, "rsu_alone", 0.5) + _rows(point, "all_features", 0.99)
    return rows


SPREAD = np.array([-0.01, 0.0, 0.01, 0.0, 0.0])
"""Per-seed deviations of a lead: mean 0, so a lead's mean is what the test sets."""


def test_the_lead_is_the_yardstick_minus_the_best_heuristic_with_a_t_interval():
    point = CrowdingPoint(8, 3.0, 200)
    oracle = 0.80 + 0.03 + SPREAD
    lookahead = 0.80 + 0.04 + 2 * SPREAD  # the better yardstick by mean
    table = crowding.leads(pd.DataFrame(_point(point, 0.80, oracle, lookahead)))
    row = table.iloc[0]
    assert row["yardstick"] == "oracle_lookahead" and row["best_heuristic"] == "max_value"
    diff = lookahead - 0.80
    half = stats.t.ppf(0.975, 4) * diff.std(ddof=1) / np.sqrt(5)
    assert row["lead_ap50"] == pytest.approx(diff.mean())
    assert row["lead_ap50_ci95"] == pytest.approx(half)
    assert row["above_zero"] and row["seeds"] == 5
    text = crowding.leads_markdown(table)
    assert "| 8 | 3 MHz | 200 ms | oracle_lookahead 84.00 | max_value 80.00 |" in text
    assert f"**{100 * diff.mean():+.2f} ± {100 * half:.2f}**" in text  # bold: above 0
    assert (row["num_links"], row["bandwidth_mhz"], row["period_ms"]) == (8, 3.0, 200)


def test_a_point_whose_interval_is_above_zero_beats_a_larger_lead_that_is_not():
    sure = CrowdingPoint(8, 1.0, 100)
    noisy = CrowdingPoint(16, 5.0, 200)
    rows = _point(sure, 0.80, 0.80 + 0.01 + SPREAD / 10)
    rows += _point(noisy, 0.80, 0.80 + 0.05 + np.array([-0.2, 0.2, -0.1, 0.1, 0.0]))
    table = crowding.leads(pd.DataFrame(rows))
    assert list(table["above_zero"]) == [True, False]
    choice = crowding.choose(table)
    assert choice.point == sure and choice.above_zero
    assert choice.lead_ap50 == pytest.approx(0.01) and not choice.target_met


def test_ties_go_to_3_mhz_then_200_ms_then_the_smaller_m():
    lead = 0.03 + SPREAD / 10
    within = 0.0305 + SPREAD / 10  # 0.05 point above: a tie (within 0.1 point)
    base = [
        *_point(CrowdingPoint(16, 5.0, 200), 0.8, 0.8 + within),
        *_point(CrowdingPoint(12, 3.0, 100), 0.8, 0.8 + lead),
        *_point(CrowdingPoint(16, 3.0, 200), 0.8, 0.8 + lead),
        *_point(CrowdingPoint(8, 3.0, 200), 0.8, 0.8 + lead),
    ]
    choice = crowding.choose(crowding.leads(pd.DataFrame(base)))
    assert choice.point == CrowdingPoint(8, 3.0, 200)  # 3 MHz, 200 ms, then the smaller M
    assert choice.target_met  # 3 points of AP@0.5
    no_paper_period = [r for r in base if not r["x"].endswith("_200ms") or "5MHz" in r["x"]]
    choice = crowding.choose(crowding.leads(pd.DataFrame(no_paper_period)))
    assert choice.point == CrowdingPoint(12, 3.0, 100)  # the paper's bandwidth before its period
    # Out of the tie (0.2 point above): the larger lead wins whatever its bandwidth.
    clear = [
        *_point(CrowdingPoint(16, 5.0, 100), 0.8, 0.8 + 0.032 + SPREAD / 10),
        *_point(CrowdingPoint(8, 3.0, 200), 0.8, 0.8 + lead),
    ]
    assert crowding.choose(crowding.leads(pd.DataFrame(clear))).point == CrowdingPoint(16, 5.0, 100)


def test_without_an_interval_above_zero_the_largest_mean_lead_is_chosen():
    noise = np.array([-0.2, 0.2, -0.1, 0.1, 0.0])
    rows = [
        *_point(CrowdingPoint(4, 3.0, 200), 0.8, 0.8 + 0.002 + noise),
        *_point(CrowdingPoint(12, 1.0, 100), 0.8, 0.8 + 0.015 + noise),
        *_point(CrowdingPoint(16, 3.0, 100), 0.8, 0.8 - 0.01 + noise),
    ]
    table = crowding.leads(pd.DataFrame(rows))
    assert not table["above_zero"].any()
    choice = crowding.choose(table)
    assert choice.point == CrowdingPoint(12, 1.0, 100)
    assert not choice.above_zero and not choice.target_met


def test_the_best_heuristic_is_the_best_by_mean_and_never_a_bound_or_a_yardstick():
    point = CrowdingPoint(4, 3.0, 200)
    rows = _point(point, 0.7, 0.75 + SPREAD)
    for row in rows:  # weighted Max Rate now the best heuristic; all features far above all
        if row["method"] == "weighted_max_rate":
            row["ap50"] = 0.72
    table = crowding.leads(pd.DataFrame(rows))
    assert table.iloc[0]["best_heuristic"] == "weighted_max_rate"
    assert table.iloc[0]["yardstick"] == "oracle"
    assert table.iloc[0]["lead_ap50"] == pytest.approx(0.03)
    paired = crowding.paired_against_best(pd.DataFrame(rows))
    oracle = paired[paired["method"] == "oracle"].iloc[0]
    assert oracle["reference"] == "weighted_max_rate" and oracle["ap50"] == pytest.approx(0.03)


def test_points_follow_the_rule_and_name_their_overrides():
    grid = crowding.points()
    assert len(grid) == 4 * 3 * 2
    assert {p.num_links for p in grid} == {4, 8, 12, 16}
    point = CrowdingPoint(12, 5.0, 100)
    assert crowding.parse_point(point.name) == point
    assert point.overrides() == {
        "channel": {"num_links": 12, "num_rbs": 2, "bandwidth_hz": 5_000_000},
        "traffic": {"cav_penetration": pytest.approx(0.45)},
        "timing": {"period_ms": 100},
    }
    assert [crowding.penetration(m) for m in (4, 8, 16, 40)] == pytest.approx([0.15, 0.3, 0.6, 1])
    with pytest.raises(ValueError, match="M16_3MHz_200ms"):
        crowding.parse_point("sixteen")


@pytest.mark.slow
def test_points_sharing_a_sumo_run_across_bandwidths_equal_their_own_runs(tmp_path):
    from racooper_sumo.experiments import Experiment, Point, run_sweep
    from racooper_sumo.scenario import BUNDLED_NET

    grid = [CrowdingPoint(4, b, 200) for b in (1.0, 3.0)]
    points = [Point(p.name, p.overrides()) for p in grid]
    runs = {}
    for shares in (True, False):
        experiment = Experiment("crowding", "M", points, ("ap50",), "", shares_scenes=shares)
        path = run_sweep(
            experiment, tmp_path / str(shares), [600], 2, ["random", "max_value", "rsu_alone"],
            BUNDLED_NET, workers=1, quick_warmup=True, on_point=lambda _: None,
        )  # fmt: skip
        runs[shares] = pd.read_csv(path).sort_values(["x", "method"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(runs[True], runs[False])
    assert runs[True]["x"].nunique() == 2
    by_x = runs[True][runs[True]["method"] == "random"].set_index("x")["sum_rate_mbps"]
    assert by_x["M4_1MHz_200ms"] < by_x["M4_3MHz_200ms"]  # the bandwidth did change the rates


@pytest.mark.slow
def test_experiment_crowding_end_to_end_writes_the_sweep_the_leads_and_the_choice(tmp_path, capsys):
    from racooper_sumo.cli import main

    out = tmp_path / "crowding"
    methods = ["random", "max_value", "oracle", "oracle_lookahead", "rsu_alone", "all_features"]
    argv = ["experiment", "crowding", "--quick", "--x", "M4_3MHz_200ms,M8_1MHz_200ms",
            "--episodes", "1", "--methods", ",".join(methods), "--out", str(out),
            "--workers", "1"]  # fmt: skip
    assert main(argv) == 0
    frame = pd.read_csv(out / "crowding.csv")
    assert set(frame["seed"]) == {600}
    ran = frame.groupby("x")["method"].apply(set)
    assert ran["M4_3MHz_200ms"] == set(methods)  # the look-ahead only where affordable
    assert ran["M8_1MHz_200ms"] == set(methods) - {"oracle_lookahead"}
    leads = pd.read_csv(out / "crowding_leads.csv").set_index("x")
    for x, yardsticks in (("M4_3MHz_200ms", YARDSTICKS), ("M8_1MHz_200ms", ("oracle",))):
        ap = frame[frame["x"] == x].set_index("method")["ap50"]
        best = max(("random", "max_value"), key=lambda m: ap[m])
        top = max(yardsticks, key=lambda m: ap[m])
        assert leads.loc[x, "best_heuristic"] == best and leads.loc[x, "yardstick"] == top
        assert leads.loc[x, "lead_ap50"] == pytest.approx(ap[top] - ap[best])
    paired = pd.read_csv(out / "crowding_paired.csv")
    assert set(paired["method"]) >= {"oracle", "rsu_alone", "all_features"}
    assert (out / "crowding.png").stat().st_size > 0
    assert (out / "crowding_leads.md").read_text() == crowding.leads_markdown(leads.reset_index())
    choice = (out / "crowding_choice.txt").read_text()
    assert "the rule chooses M" in choice
    chosen = crowding.choose(leads.reset_index())
    assert (out / "crowding_task.toml").read_text() == crowding.task_toml(chosen)
    assert "the rule chooses" in capsys.readouterr().out


def test_experiment_crowding_refuses_recorded_frames_and_another_reference(tmp_path, capsys):
    from racooper_sumo.cli import main

    for extra, word in (
        (["--data", str(tmp_path)], "--data"),
        (["--reference", "oracle"], "--reference"),
    ):
        argv = ["experiment", "crowding", "--quick", "--out", str(tmp_path / "o"), *extra]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("racooper-sumo: error:") and word in err and "Traceback" not in err
    assert not (tmp_path / "o" / "crowding.csv").exists()


@pytest.mark.parametrize("point", [CrowdingPoint(16, 3.0, 200), CrowdingPoint(4, 1.0, 100)])
def test_the_task_file_of_a_choice_is_a_task_with_the_points_configuration(point, tmp_path):
    from racooper_sumo.config import SimConfig, with_overrides
    from racooper_sumo.tasks import parse_task

    choice = crowding.Choice(point, 0.021, 0.004, "oracle", "max_value", True, True)
    path = tmp_path / "crowded.toml"
    path.write_text(crowding.task_toml(choice))
    task = parse_task("crowded", path.read_text(), path)
    assert task.config() == with_overrides(SimConfig(), point.overrides())
    assert task.rsu_junction is None and task.net.name == "intersection.net.xml"
    assert set(task.reference_methods) == set(crowding.METHODS) - (
        set() if point.num_links <= crowding.LOOKAHEAD_MAX_LINKS else {"oracle_lookahead"}
    )
    assert task.protocol.seed_list == list(range(10))
    assert task.protocol.episodes == (60 if point.num_links <= 8 else 20)
    assert "+2.10 +- 0.40 AP@0.5" in task.notes and "meets the target" in task.notes


def test_the_shipped_task_crowded_is_the_rules_choice_on_the_shipped_sweep():
    """racooper_sumo/tasks/crowded.toml holds the point that `crowding.choose` takes from the
    sweep's rows in docs/figures/crowding.csv, with that point's configuration and protocol:
    editing either without the other fails here."""
    from pathlib import Path

    from racooper_sumo.config import SimConfig, with_overrides
    from racooper_sumo.tasks import load_task

    rows = pd.read_csv(Path(__file__).parents[1] / "docs" / "figures" / "crowding.csv")
    assert set(rows["x"]) == {p.name for p in crowding.points()}
    assert set(rows["seed"]) == set(SEEDS)
    choice = crowding.choose(crowding.leads(rows))
    task = load_task("crowded")
    assert task.config() == with_overrides(SimConfig(), choice.point.overrides())
    assert task.protocol.episodes == crowding.task_episodes(choice.point)
    assert f"{100 * choice.lead_ap50:+.2f} +- {100 * choice.lead_ap50_ci95:.2f}" in task.notes
    assert set(crowding.METHODS) - {"oracle_lookahead"} <= set(task.reference_methods)
