"""``run`` on the grid with many RSUs: per-RSU rows and a city row, an ``rsu`` column in both
files, and the refusals of a bad RSU list, each in one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from racooper_sumo.cli import main

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"
FAST = "[traffic]\nwarmup_s = 60.0\n[timing]\nperiod_ms = 50\n"


def test_run_on_the_grid_prints_rows_per_rsu_and_a_city_row(tmp_path):
    config = tmp_path / "fast.toml"
    config.write_text(FAST)
    out = tmp_path / "out"
    result = subprocess.run(
        [
            sys.executable, "-m", "racooper_sumo.cli", "run", "--net", str(GRID_NET),
            "--rsu-junction", "N,NE", "--episodes", "1", "--methods", "max_rate,rsu_alone",
            "--config", str(config), "--out", str(out),
        ],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "2 RSUs (N, NE), 4 CAV slots each, reuse 1 (1 band of 2 RBs), inter-cell " in (
        result.stdout
    )
    table = [line.split() for line in result.stdout.splitlines() if line.split()[:1]]
    shown = {(row[0], row[1]) for row in table if len(row) > 2}
    for rsu in ("N", "NE", "city"):
        assert {(rsu, "max_rate"), (rsu, "rsu_alone")} <= shown
    summary = pd.read_csv(out / "summary.csv")
    episodes = pd.read_csv(out / "episodes.csv")
    assert summary.columns[:2].tolist() == ["rsu", "method"]
    assert summary["rsu"].tolist() == ["N", "N", "NE", "NE", "city", "city"]
    assert episodes.columns[:2].tolist() == ["rsu", "method"]
    assert sorted(set(episodes["rsu"])) == ["N", "NE"]
    assert {"handovers", "reuse_band"} <= set(episodes.columns)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["run", "--rsu-junction", "C,nope"],
            "--rsu-junction nope: no such junction with incoming edges",
        ),
        (["run", "--rsu-junction", "N,N"], "--rsu-junction N,N: junction N given twice"),
        (
            ["record", "--frames", "1", "--rsu-junction", "all"],
            "--rsu-junction all: this command runs one RSU",
        ),
    ],
)
def test_a_bad_rsu_list_is_refused_in_one_line(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*argv, "--net", str(GRID_NET), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("racooper-sumo: error: ") and message in err[0]
    assert not out.exists()


def test_a_bad_reuse_factor_is_refused_in_one_line(tmp_path, capsys):
    config = tmp_path / "reuse.toml"
    config.write_text("[channel]\nreuse_factor = 0\n")
    out = tmp_path / "out"
    argv = ["run", "--net", str(GRID_NET), "--rsu-junction", "all", "--config", str(config)]
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "channel.reuse_factor=0 must be a whole number >= 1" in err[0]
    assert not out.exists()


def test_a_sweep_over_a_city_keeps_the_city_rows_and_every_rsus_beside(tmp_path):
    config = tmp_path / "city.toml"
    config.write_text(
        "[traffic]\nwarmup_s = 60.0\n[timing]\nperiod_ms = 50\n[perception]\n"
        "grid_half_extent_m = 32.0\n[features]\ngrid_cells_x = 32\ngrid_cells_y = 32\n"
    )
    common = ["--net", str(GRID_NET), "--rsu-junction", "N,NE", "--config", str(config)]
    sweep = tmp_path / "sweep"
    argv = ["experiment", "ap", *common, "--seeds", "1", "--first-seed", "4", "--episodes", "1"]
    argv += ["--methods", "max_rate,random", "--reference", "max_rate", "--workers", "1"]
    assert main([*argv, "--out", str(sweep)]) == 0
    city = pd.read_csv(sweep / "ap.csv")
    rsus = pd.read_csv(sweep / "ap_rsu.csv")
    assert "rsu" not in city and city[["seed", "method"]].values.tolist() == [
        [4, "max_rate"],
        [4, "random"],
    ]
    assert rsus["rsu"].tolist() == ["N", "N", "NE", "NE", "city", "city"]
    # The sweep's city rows are `run`'s city rows of the same seed and configuration.
    run_out = tmp_path / "run"
    run_argv = ["run", *common, "--seed", "4", "--episodes", "1", "--methods", "max_rate,random"]
    assert main([*run_argv, "--out", str(run_out)]) == 0
    summary = pd.read_csv(run_out / "summary.csv")
    ran = summary[summary["rsu"] == "city"].set_index("method")
    for column in ("ap50", "ap70", "sum_rate_mbps"):
        assert city.set_index("method")[column].to_dict() == ran[column].to_dict()


def test_a_city_sweep_on_recorded_frames_is_refused_in_one_line(tmp_path, capsys):
    argv = ["experiment", "ap", "--net", str(GRID_NET), "--rsu-junction", "all"]
    assert main([*argv, "--data", str(tmp_path), "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "a city runs the live sweeps" in err[0]
    assert not (tmp_path / "x").exists()
