"""``run`` on the grid with many RSUs: per-RSU rows and a city row, an ``rsu`` column in both
files, and the refusals of a bad RSU list, each in one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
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
            ["record", "--frames", "1", "--rsu-junction", "N,nope"],
            "--rsu-junction nope: no such junction with incoming edges",
        ),
    ],
)
def test_a_bad_rsu_list_is_refused_in_one_line(argv, message, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([*argv, "--net", str(GRID_NET), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("racooper-sumo: error: ") and message in err[0]
    assert not out.exists()


def test_bench_refuses_a_city_in_one_line_and_points_to_bench_city(capsys):
    assert main(["bench", "--net", str(GRID_NET), "--rsu-junction", "all"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--rsu-junction all: this command runs one RSU" in err[0]


def test_record_of_a_city_writes_each_rsus_view_of_every_period_as_its_scene(tmp_path):
    """Two RSUs, two periods: scenes scene_0000_rsu0 and scene_0000_rsu1 of two frames each,
    agent 0 standing at its junction; no vehicle is a CAV of both RSUs in the same period
    (it is associated with one); the provenance lists each scene's junction and SUMO seed;
    and the recorded frames read back as single-RSU periods around their junction."""
    from racooper_sumo.perception.v2xsim import V2XSimDataset, read_provenance
    from racooper_sumo.recorded import cav_links
    from racooper_sumo.scenario import load_scenario

    config = tmp_path / "city.toml"
    config.write_text(
        "[traffic]\nwarmup_s = 60.0\n[perception]\ngrid_half_extent_m = 32.0\n"
        "[features]\ngrid_cells_x = 32\ngrid_cells_y = 32\n"
    )
    out = tmp_path / "rec"
    argv = ["record", "--net", str(GRID_NET), "--rsu-junction", "N,NE", "--frames", "2"]
    assert main([*argv, "--config", str(config), "--seed", "3", "--out", str(out)]) == 0
    dataset = V2XSimDataset(out, grid_half_extent_m=32.0)
    assert [(s.name, s.num_frames) for s in dataset.scenes] == [
        ("scene_0000_rsu0", 2),
        ("scene_0000_rsu1", 2),
    ]
    provenance = read_provenance(out)
    assert provenance["rsu_junctions"] == ["N", "NE"] and provenance["frames"] == 4
    assert [s["rsu_junction"] for s in provenance["scenes"]] == ["N", "NE"]
    assert len({s["sumo_seed"] for s in provenance["scenes"]}) == 1
    for scene, junction in ((0, "N"), (1, "NE")):
        rsu_xy = load_scenario(GRID_NET, rsu_junction=junction).rsu_xy_m
        for frame in range(2):
            info = dataset.frame_info(2 * scene + frame)
            assert np.allclose(info.sensor_poses[0, :2], rsu_xy, atol=1e-3)
            assert cav_links(dataset, 2 * scene + frame, 4, 20.0).rsu_xy_m == pytest.approx(rsu_xy)
    for frame in range(2):
        poses = [dataset.frame_info(2 * scene + frame) for scene in (0, 1)]
        cavs = [p.sensor_poses[1:][p.present[1:], :2] for p in poses]
        assert all(len(c) > 0 for c in cavs)
        gaps = np.hypot(*(cavs[0][:, None, :] - cavs[1][None, :, :]).transpose(2, 0, 1))
        assert gaps.min() > 0.5  # no vehicle in both RSUs' slots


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
