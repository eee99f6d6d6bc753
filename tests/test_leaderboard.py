"""Leaderboards: the statistics against hand-computed numbers, the merge with the reference
rows, the pairing to the bit on live runs, and the command end to end."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from racooper_sumo import leaderboard as lb

ROOT = Path(__file__).resolve().parents[1]

T_975_2 = 4.302652729749  # Student's t, 0.975 quantile, 2 degrees of freedom (3 seeds)
T_975_3 = 3.182446305284  # 3 degrees of freedom (4 seeds)


def _rows(values: dict[str, list[float]], ap70_offset: float = -0.05) -> pd.DataFrame:
    """Per-seed rows: AP@0.5 per seed as given, AP@0.7 that minus 0.05, the rest constants."""
    rows = []
    for method, aps in values.items():
        for seed, ap in enumerate(aps):
            rows.append({
                "seed": seed, "method": method, "episodes": 2, "ap50": ap,
                "ap70": ap + ap70_offset, "sum_rate_mbps": 10.0 + seed, "delivered_cells": 5.0,
                "wanted_delivered_fraction": 0.5, "det_loss": 1.0 + seed,
            })  # fmt: skip
    return pd.DataFrame(rows)


def test_paired_difference_is_a_t_interval_over_the_seeds_by_hand():
    rows = _rows({"mine": [0.90, 0.80, 0.75], "max_rate": [0.80, 0.60, 0.45]})
    paired = lb.paired_difference(rows, "mine", "max_rate", "ap50")
    # differences 0.1, 0.2, 0.3: mean 0.2, sample sd 0.1
    assert paired.seeds == 3
    assert paired.mean == pytest.approx(0.2, abs=1e-12)
    assert paired.ci95 == pytest.approx(T_975_2 * 0.1 / math.sqrt(3), rel=1e-9)


def test_paired_difference_uses_only_the_seeds_both_ran():
    rows = _rows({"mine": [0.9, 0.8, 0.7, 0.1], "max_rate": [0.8, 0.8, 0.8]})
    paired = lb.paired_difference(rows, "mine", "max_rate", "ap50")
    # seeds 0-2 only: differences 0.1, 0.0, -0.1
    assert paired.seeds == 3
    assert paired.mean == pytest.approx(0.0, abs=1e-12)
    assert paired.ci95 == pytest.approx(T_975_2 * 0.1 / math.sqrt(3), rel=1e-9)
    assert math.isnan(lb.paired_difference(rows, "mine", "nobody", "ap50").mean)


def test_table_ranks_by_mean_ap50_and_pairs_against_the_best_heuristic():
    rows = _rows({
        "random": [0.80, 0.80, 0.80, 0.80],
        "max_rate": [0.84, 0.86, 0.84, 0.86],
        "weighted_max_rate": [0.86, 0.88, 0.85, 0.85],
        "oracle": [0.95, 0.95, 0.95, 0.95],
        "rsu_alone": [0.70, 0.70, 0.70, 0.70],
        "all_features": [0.99, 0.99, 0.99, 0.99],
        "mine": [0.88, 0.90, 0.85, 0.89],
    })  # fmt: skip
    table = lb.leaderboard_table(rows).set_index("method")
    # The oracle's AP is above every heuristic's, but a yardstick is never the best heuristic.
    assert set(table["best_heuristic"]) == {"weighted_max_rate"}
    assert table["rank"].to_dict() == {
        "all_features": 1, "oracle": 2, "mine": 3, "weighted_max_rate": 4, "max_rate": 5,
        "random": 6, "rsu_alone": 7,
    }  # fmt: skip
    assert table["kind"].to_dict() == {
        "all_features": "bound", "oracle": "yardstick", "mine": "plugin",
        "weighted_max_rate": "heuristic", "max_rate": "heuristic", "random": "heuristic",
        "rsu_alone": "bound",
    }  # fmt: skip
    # mine - weighted_max_rate seed by seed: 0.02, 0.02, 0.00, 0.04 -> mean 0.02, sd sqrt(8e-4/3)
    sd = math.sqrt((0.0**2 + 0.0**2 + 0.02**2 + 0.02**2) / 3)
    assert table.loc["mine", "ap50_vs_best_heuristic"] == pytest.approx(0.02, abs=1e-12)
    assert table.loc["mine", "ap50_vs_best_heuristic_ci95"] == pytest.approx(
        T_975_3 * sd / 2.0, rel=1e-9
    )
    # AP@0.7 is AP@0.5 - 0.05 for every method here, so its differences are the same.
    assert table.loc["mine", "ap70_vs_best_heuristic"] == pytest.approx(0.02, abs=1e-12)
    # mine - max_rate: 0.04, 0.04, 0.01, 0.03 -> mean 0.03, sd sqrt(6e-4/3)
    assert table.loc["mine", "ap50_vs_max_rate"] == pytest.approx(0.03, abs=1e-12)
    sd = math.sqrt((0.01**2 + 0.01**2 + 0.02**2 + 0.0**2) / 3)
    assert table.loc["mine", "ap50_vs_max_rate_ci95"] == pytest.approx(T_975_3 * sd / 2, rel=1e-9)
    # The best heuristic against itself: exactly zero, no interval.
    assert table.loc["weighted_max_rate", "ap50_vs_best_heuristic"] == 0.0
    assert table.loc["weighted_max_rate", "ap50_vs_best_heuristic_ci95"] == 0.0
    # Means and intervals over seeds: random's AP@0.5 has no spread; mine's is a t-interval.
    assert table.loc["random", "ap50_ci95"] == 0.0
    aps = np.array([0.88, 0.90, 0.85, 0.89])
    assert table.loc["mine", "ap50"] == pytest.approx(aps.mean(), abs=1e-12)
    assert table.loc["mine", "ap50_ci95"] == pytest.approx(
        T_975_3 * aps.std(ddof=1) / 2.0, rel=1e-9
    )
    assert table.loc["mine", "det_loss"] == pytest.approx(2.5, abs=1e-12)  # 1, 2, 3, 4


def test_ties_share_the_better_rank_and_the_best_heuristic_is_the_first_listed():
    rows = _rows({"max_rate": [0.8, 0.9], "random": [0.8, 0.9], "mine": [0.7, 0.7]})
    table = lb.leaderboard_table(rows).set_index("method")
    assert table["rank"].to_dict() == {"max_rate": 1, "random": 1, "mine": 3}
    assert set(table["best_heuristic"]) == {"random"}  # lb.HEURISTICS lists random first
    assert lb.best_heuristic({"oracle": 0.9, "mine": 0.8}) is None


def test_a_run_takes_the_methods_it_did_not_run_from_the_reference():
    reference = _rows({"random": [0.8, 0.7], "max_rate": [0.85, 0.75], "racooper": [0.9, 0.8]})
    run = _rows({"max_rate": [0.85, 0.75], "racooper": [0.9, 0.81], "mine": [0.95, 0.9]})
    merged = lb.merge_with_reference(run, reference)
    sources = merged.rows.groupby("method")["source"].first().to_dict()
    assert sources == {"random": "reference", "max_rate": "run", "racooper": "run", "mine": "run"}
    assert len(merged.rows) == 8
    assert any(n.startswith("max_rate: the run's rows equal") for n in merged.notes)
    assert any(n.startswith("racooper: the run's rows differ") for n in merged.notes)
    kept = merged.rows[merged.rows["method"] == "racooper"]["ap50"].tolist()
    assert kept == [0.9, 0.81]  # the run's rows stand


def test_reference_rows_are_used_only_under_the_same_protocol_and_configuration():
    reference = pd.concat([
        _rows({"random": [0.8, 0.7], "max_rate": [0.8, 0.7]}).assign(config_digest="abc"),
        _rows({"oracle": [0.9]}).assign(config_digest="abc"),  # seed 0 only
    ])  # fmt: skip
    assert set(lb.matching_reference(reference, [0, 1], 2, "abc")["method"]) == {
        "random", "max_rate"
    }  # fmt: skip
    assert lb.matching_reference(reference, [0, 1], 2, "other").empty
    assert lb.matching_reference(reference, [0, 1], 60, "abc").empty
    assert set(lb.matching_reference(reference, [0], 2, "abc")["method"]) == {"oracle"}
    # A city's row pools its RSUs' episodes (9 RSUs x 10 periods): its periods say the protocol.
    city = _rows({"random": [0.8, 0.7]}).assign(episodes=90, periods=10, config_digest="abc")
    assert len(lb.matching_reference(city, [0, 1], 10, "abc")) == 2
    assert lb.matching_reference(city, [0, 1], 90, "abc").empty


def test_write_reference_replaces_only_the_written_methods_rows(tmp_path):
    path = tmp_path / "task.csv"
    lb.write_reference(_rows({"random": [0.8, 0.7], "max_rate": [0.8, 0.7]}), "abc", path,
                       made="2026-01-01", code="c1")  # fmt: skip
    small = _rows({"random": [0.5]}).assign(episodes=1)
    lb.write_reference(small, "abc", path, made="2026-01-02", code="c2")
    lb.write_reference(_rows({"random": [0.6, 0.6]}), "abc", path, made="2026-01-03", code="c3")
    rows = lb.read_rows(path)
    got = {
        (m, e): (list(g["ap50"]), set(g["made"]), set(g["code_digest"]))
        for (m, e), g in rows.groupby(["method", "episodes"])
    }  # fmt: skip
    assert got == {
        ("max_rate", 2): ([0.8, 0.7], {"2026-01-01"}, {"c1"}),
        ("random", 1): ([0.5], {"2026-01-02"}, {"c2"}),
        ("random", 2): ([0.6, 0.6], {"2026-01-03"}, {"c3"}),
    }
    assert set(rows["config_digest"]) == {"abc"}
    # A city's rows (episodes: RSUs x periods) are replaced by their periods, not their episodes.
    city = _rows({"max_rate": [0.1, 0.2]}).assign(episodes=18, periods=2)
    lb.write_reference(city, "abc", path, made="2026-01-04", code="c4")
    rows = lb.load_reference("", path)
    assert rows.loc[rows["method"] == "max_rate", "ap50"].tolist() == [0.1, 0.2]
    assert rows.loc[rows["method"] == "max_rate", "episodes"].tolist() == [18, 18]


def test_config_digest_ignores_the_seed_and_sees_every_value_and_the_net():
    import dataclasses

    from racooper_sumo.config import with_overrides
    from racooper_sumo.tasks import load_task

    task = load_task("default")
    config = task.config()
    digest = lb.config_digest(config, task.net)
    assert lb.config_digest(dataclasses.replace(config, seed=7), task.net) == digest
    wider = with_overrides(config, {"channel": {"bandwidth_hz": 3.5e6}})
    assert lb.config_digest(wider, task.net) != digest
    assert lb.config_digest(config, load_task("city").net) != digest
    assert lb.config_digest(load_task("paper").config(), task.net) != digest


def test_csv_rows_read_back_to_the_bit(tmp_path):
    values = np.random.default_rng(3).random(200)
    frame = pd.DataFrame({"seed": range(200), "method": "m", "episodes": 1, "ap50": values})
    frame.to_csv(tmp_path / "rows.csv", index=False)
    assert np.array_equal(lb.read_rows(tmp_path / "rows.csv")["ap50"].to_numpy(), values)


def test_markdown_table_shows_percent_and_signed_differences():
    rows = _rows({"max_rate": [0.8, 0.9], "mine": [0.85, 0.96]})
    text = lb.markdown_table(lb.leaderboard_table(rows))
    mine = next(line for line in text.splitlines() if "`mine`" in line)
    cells = [c.strip() for c in mine.strip("|").split("|")]
    assert cells[:5] == ["1", "`mine`", "plugin", "run", "2"]
    assert cells[5] == f"90.50 ± {100 * 12.706204736 * 0.0777817459 / math.sqrt(2):.2f}"
    assert cells[7] == "+5.50 ± 6.35"  # differences 0.05, 0.06: t_{0.975,1} * 0.00707 / 1.414


def test_docs_page_holds_every_tasks_table_as_the_shipped_rows_make_it():
    page = (ROOT / "docs" / "leaderboard.md").read_text()
    sections = lb.docs_sections()
    assert lb.replace_docs_sections(page, sections) == page, (
        "docs/leaderboard.md is not what the shipped rows give; run "
        "`racooper-sumo leaderboard --docs docs/leaderboard.md`"
    )


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "racooper_sumo.cli", "leaderboard", *args],
        capture_output=True, text=True, cwd=cwd,
    )  # fmt: skip


@pytest.mark.parametrize(
    ("args", "names"),
    [
        (["--task", "nope"], "--task nope"),
        (["--methods", "no_such_method", "--episodes", "1", "--seeds", "1"], "no_such_method"),
        (["--episodes", "0"], "--episodes"),
        (["--seeds", "-1"], "--seeds"),
        (["--reference-only", "--methods", "max_rate"], "--reference-only"),
        (["--docs", "missing.md"], "--docs missing.md"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, names):
    done = (
        _cli(*args, "--out", str(tmp_path / "out"), cwd=tmp_path)
        if "--docs" not in args
        else (_cli(*args, cwd=tmp_path))
    )
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("racooper-sumo: error: ")
    assert names in lines[0]
    assert not (tmp_path / "out").exists()


def _default_board(methods: str, out: Path) -> lb.Leaderboard:
    from racooper_sumo.rl.plugins import parse_methods
    from racooper_sumo.tasks import load_task

    task = load_task("default")
    return lb.run_leaderboard(
        "default", task.sim_overrides, task.net, parse_methods(methods), [0, 1], 2, out,
        workers=2, on_point=lambda _: None,
    )  # fmt: skip


REGENERATE = (
    "the shipped 2 x 2 rows of default differ from this code's; if the change is meant, "
    "regenerate them: racooper-sumo leaderboard --task default --seeds 2 --episodes 2 "
    "--methods random,max_rate,weighted_max_rate,rsu_alone,all_features,racooper,flat_ppo "
    "--write-reference --out DIR"
)


@pytest.mark.slow
def test_a_method_run_alone_gives_its_rows_of_a_run_with_others_and_the_shipped_ones(tmp_path):
    alone = _default_board("random", tmp_path / "alone")
    together = _default_board("max_rate,random,weighted_max_rate,rsu_alone", tmp_path / "all")
    mine = alone.run_rows.sort_values("seed").reset_index(drop=True)
    theirs = together.run_rows[together.run_rows["method"] == "random"]
    pd.testing.assert_frame_equal(
        mine, theirs.sort_values("seed").reset_index(drop=True), check_exact=True
    )
    shipped = lb.matching_reference(lb.load_reference("default"), [0, 1], 2, alone.digest)
    for method, group in together.run_rows.groupby("method"):
        assert lb.same_rows(group, shipped[shipped["method"] == method]), f"{method}: {REGENERATE}"
    assert alone.notes == ["random: the run's rows equal the reference rows to the bit"]
    # Every other shipped method comes from the reference, ranked with the one run.
    sources = dict(zip(alone.table["method"], alone.table["source"], strict=True))
    assert sources == {m: "run" if m == "random" else "reference" for m in set(shipped["method"])}


@pytest.mark.slow
def test_leaderboard_ranks_a_plugin_against_the_shipped_rows_end_to_end(tmp_path):
    spec = f"{ROOT}/examples/allocators/proportional_fair.py:ProportionalFair"
    out = tmp_path / "out"
    done = _cli("--task", "default", "--methods", spec, "--seeds", "2", "--episodes", "2",
                "--out", str(out), cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(out / "leaderboard.csv")
    shipped = lb.load_reference("default")
    shipped = shipped[shipped["episodes"] == 2]
    assert sorted(table["method"]) == sorted({*shipped["method"], "proportional_fair"})
    row = table.set_index("method").loc["proportional_fair"]
    assert (row["kind"], row["source"], row["seeds"]) == ("plugin", "run", 2)
    assert set(table.loc[table["method"] != "proportional_fair", "source"]) == {"reference"}
    assert list(table["rank"]) == sorted(table["rank"])
    assert table["ap50"].is_monotonic_decreasing
    # The paired differences, recomputed from the per-seed rows the table was made of, whose
    # reference rows are the shipped ones.
    rows = pd.read_csv(out / "leaderboard_rows.csv").set_index(["method", "seed"])
    for method in ("max_rate", row["best_heuristic"]):
        mine = shipped[shipped["method"] == method].set_index("seed")["ap50"]
        assert rows.loc[method, "ap50"].sort_index().tolist() == mine.sort_index().tolist()
    diff = rows.loc["proportional_fair", "ap50"] - rows.loc["max_rate", "ap50"]
    assert row["ap50_vs_max_rate"] == pytest.approx(diff.mean(), abs=1e-12)
    page = (out / "leaderboard.md").read_text()
    assert "seeds 0-1 (2), 2 live periods a seed" in page and "`proportional_fair`" in page
    assert "proportional_fair" in done.stdout


@pytest.mark.slow
def test_a_trained_policy_file_is_ranked_as_learned_and_pairs_with_the_shipped_rows(tmp_path):
    # The shipped policy under another name: deterministic, so its rows are racooper's to the
    # bit (a method's name keys only its own random stream, which an HPPO policy does not use).
    out = tmp_path / "out"
    policy = f"{ROOT}/racooper_sumo/data/racooper_hppo.pt"
    done = _cli("--task", "default", "--policy", f"mine={policy}", "--seeds", "2",
                "--episodes", "2", "--out", str(out), cwd=tmp_path)  # fmt: skip
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(out / "leaderboard.csv").set_index("method")
    assert (table.loc["mine", "kind"], table.loc["mine", "source"]) == ("learned", "run")
    assert set(table.drop(index="mine")["source"]) == {"reference"}  # only the policy ran
    rows = pd.read_csv(out / "leaderboard_rows.csv").set_index(["method", "seed"])
    for column in ("ap50", "ap70", "det_loss", "sum_rate_mbps"):
        assert rows.loc["mine", column].tolist() == rows.loc["racooper", column].tolist()
    assert f"--policy mine={policy}" in (out / "leaderboard.md").read_text()


def test_a_policy_name_taken_by_a_built_in_is_refused_in_one_line(tmp_path):
    policy = f"{ROOT}/racooper_sumo/data/racooper_hppo.pt"
    done = _cli("--policy", f"max_rate={policy}", "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip() == (
        f"racooper-sumo: error: --policy 'max_rate={policy}': the name max_rate is taken; "
        "choose another method name"
    )
    assert not (tmp_path / "out").exists()


def test_a_tasks_own_policy_stays_learned_when_its_rows_come_from_the_reference(
    tmp_path, monkeypatch
):
    """A run of one method ranks the task's shipped policies (here `any_m`, task default's) as
    learned from their reference rows, as `--docs` does. The sweep is replaced by the shipped
    2 x 2 rows of `random`, so nothing is simulated."""
    from racooper_sumo import experiments as ex
    from racooper_sumo.cli import main
    from racooper_sumo.tasks import load_task

    assert "any_m" in load_task("default").policy_paths
    shipped = lb.load_reference("default")
    two = shipped[(shipped["periods"] == 2) & shipped["seed"].isin([0, 1])]
    reference = pd.concat([two, two[two["method"] == "racooper"].assign(method="any_m")])
    monkeypatch.setattr(lb, "load_reference", lambda task, path=None: reference)

    def sweep(experiment, out, seeds, episodes, specs, net, **kwargs):
        path = Path(out) / "leaderboard_seeds.csv"
        two[two["method"] == "random"].assign(x="default").to_csv(path, index=False)
        return path

    monkeypatch.setattr(ex, "run_sweep", sweep)
    out = tmp_path / "out"
    argv = ["leaderboard", "--task", "default", "--methods", "random", "--seeds", "2",
            "--episodes", "2", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    table = pd.read_csv(out / "leaderboard.csv").set_index("method")
    assert (table.loc["any_m", "kind"], table.loc["any_m", "source"]) == ("learned", "reference")
    assert (table.loc["random", "kind"], table.loc["random", "source"]) == ("heuristic", "run")
