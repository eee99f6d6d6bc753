"""The command line end to end on the bundled net, in a subprocess as a user runs it."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from racooper_sumo.cli import BUNDLED_NET
from racooper_sumo.config import PerceptionConfig
from racooper_sumo.perception.bev import voxelize
from racooper_sumo.perception.datasets import RECORDING_FILE, V2XSimDataset


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "racooper_sumo.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_scenario_info_reports_junction_and_buildings():
    result = _cli("scenario", "info", "--net", str(BUNDLED_NET))
    assert result.returncode == 0, result.stderr
    assert "RSU position" in result.stdout
    assert "buildings     4" in result.stdout


def test_run_end_to_end_writes_summary_and_episodes(tmp_path):
    config = tmp_path / "quick.toml"
    config.write_text("[traffic]\nwarmup_s = 45.0\n")
    out = tmp_path / "out"
    result = _cli(
        "run",
        "--net",
        str(BUNDLED_NET),
        "--config",
        str(config),
        "--episodes",
        "3",
        "--density",
        "900",
        "--speed",
        "20",
        "--bandwidth-mhz",
        "3",
        "--period-ms",
        "200",
        "--seed",
        "4",
        "--out",
        str(out),
    )
    assert result.returncode == 0, result.stderr
    summary = pd.read_csv(out / "summary.csv")
    episodes = pd.read_csv(out / "episodes.csv")
    # Default: every baseline, both bounds and the learned methods shipped in the package.
    methods = {
        "random",
        "max_rate",
        "max_features",
        "rsu_alone",
        "all_features",
        "racooper",
        "flat_ppo",
    }
    assert set(summary["method"]) == methods
    columns = {"ap50", "ap70", "sum_rate_mbps", "delivered_cells", "det_loss"}
    assert columns | {"wanted_delivered_fraction"} <= set(summary.columns)
    assert len(episodes) == 3 * len(methods)
    table = summary.set_index("method")
    # Max Rate maximises the decision-time sum rate: on the same channel it beats Random.
    assert table.loc["max_rate", "sum_rate_mbps"] > table.loc["random", "sum_rate_mbps"]
    assert ((summary["ap50"] >= 0) & (summary["ap50"] <= 1)).all()
    allocated = table.loc[["random", "max_rate", "max_features"]]
    assert (
        (allocated["wanted_delivered_fraction"] >= 0)
        & (allocated["wanted_delivered_fraction"] <= 1)
    ).all()
    for method in methods:
        assert method in result.stdout
    # The header names the link abstraction; no link beats TS 38.214's peak on its 1.5 MHz RB.
    assert "rate model nr_cqi (TS 38.214 Table 5.2.2.1-3, 256QAM" in result.stdout
    link_rates = episodes.filter(like="rate_mbps_cav").to_numpy(dtype=float)
    assert np.nanmax(link_rates) <= 7.4063 * 1.5 + 1e-9
    # Same seed, same numbers.
    again = _cli(
        "run",
        "--net",
        str(BUNDLED_NET),
        "--config",
        str(config),
        "--episodes",
        "3",
        "--density",
        "900",
        "--speed",
        "20",
        "--seed",
        "4",
        "--out",
        str(tmp_path / "again"),
    )
    assert again.returncode == 0, again.stderr
    pd.testing.assert_frame_equal(episodes, pd.read_csv(tmp_path / "again" / "episodes.csv"))


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["run", "--net", "missing.net.xml"], "missing.net.xml"),
        (["run", "--bandwidth-mhz", "-1"], "bandwidth_hz"),
        (["run", "--period-ms", "198"], "period_ms=198"),
        (["run", "--episodes", "0"], "--episodes"),
        (["run", "--methods", "max_rate,psychic"], "psychic"),
        (["run", "--speed", "fast"], "--speed"),
        (["scenario", "info", "--net", "nope.xml"], "nope.xml"),
        (["train", "--data", "nowhere", "--hppo", "gama=0.9"], "--hppo gama=0.9"),
        (["train", "--data", "nowhere", "--hppo", "gamma=high"], "'high' is not a float"),
        (["train", "--data", "nowhere", "--hppo", "gamma=2"], "hppo.gamma=2.0"),
        (["train", "--data", "nowhere", "--entropy-coef", "-1"], "entropy_coef=-1.0"),
        (["train", "--data", "nowhere"], "nowhere"),
    ],
)
def test_bad_input_gives_one_line_and_nonzero_exit(args, fragment, tmp_path):
    result = _cli(*args, "--out", str(tmp_path / "o")) if args[0] == "run" else _cli(*args)
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    assert fragment in lines[0]
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "o").exists()


def test_record_end_to_end_compact_and_with_points(tmp_path):
    """`record` writes voxels and no clouds, `record --points` the clouds too (the same voxels);
    a voxel-only recording read on another grid stops `perception train` with one line."""
    config = tmp_path / "quick.toml"
    config.write_text("[traffic]\nwarmup_s = 45.0\n")
    common = ["--frames", "3", "--scene-frames", "1", "--config", str(config), "--seed", "2"]
    compact, full = tmp_path / "compact", tmp_path / "full"
    for out, extra in ((compact, []), (full, ["--points"])):
        result = _cli("record", *common, *extra, "--out", str(out))
        assert result.returncode == 0, result.stderr
        assert f"wrote 3 frames to {out}" in result.stdout
    assert sorted(p.name for p in (compact / "voxels").iterdir()) == [
        f"scene_{s:04d}.npy" for s in range(3)
    ]
    assert not (compact / "sweeps").exists()
    assert json.loads((compact / RECORDING_FILE).read_text())["format"]["points"] is False
    stored, clouds = V2XSimDataset(compact), V2XSimDataset(full)
    assert len(list((full / "sweeps").rglob("*.pcd.bin"))) == sum(
        int(clouds.frame_info(i).present.sum()) for i in range(len(clouds))
    )
    perception = PerceptionConfig()
    for i in range(len(stored)):
        points = clouds[i].points_rsu
        assert points[0].shape[1] == 5 and len(points[0]) > 0
        want = np.stack([voxelize(p, perception) for p in points])
        np.testing.assert_array_equal(stored[i].voxels(perception), want)

    other_grid = tmp_path / "grid.toml"
    other_grid.write_text("[perception]\nvoxel_z_m = 0.25\n")
    result = _cli(
        "perception", "train", "--data", str(compact), "--config", str(other_grid),
        "--val-frames", "1", "--test-frames", "1", "--epochs", "1",
        "--out", str(tmp_path / "w" / "detector.pt"),
    )  # fmt: skip
    assert result.returncode == 2
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert "perception.voxel_z_m=0.5" in lines[0] and "set perception.voxel_z_m = 0.5" in lines[0]


def test_unknown_config_key_is_one_line(tmp_path):
    config = tmp_path / "bad.toml"
    config.write_text("[channel]\nbandwidht_hz = 1e6\n")
    result = _cli("run", "--config", str(config), "--out", str(tmp_path / "o"))
    assert result.returncode == 2
    assert "config.channel.bandwidht_hz: unknown key" in result.stderr
    assert "Traceback" not in result.stderr


def test_experiment_end_to_end_writes_sweep_summary_paired_and_report(tmp_path):
    out = tmp_path / "exp"
    args = ["--quick", "--episodes", "1", "--methods", "racooper,max_rate", "--out", str(out)]
    result = _cli("experiment", "fading", *args)
    chosen = _cli("experiment", "bandwidth", "--x", "2.5", *args[:-1], str(tmp_path / "bw"))
    assert chosen.returncode == 0, chosen.stderr
    assert sorted(set(pd.read_csv(tmp_path / "bw" / "bandwidth.csv")["x"])) == [2.5]
    assert result.returncode == 0, result.stderr
    for name in (
        "fading.csv",
        "fading_summary.csv",
        "fading_paired.csv",
        "fading.png",
        "fading_paired.png",
        "fading_forest.png",
    ):
        assert (out / name).is_file(), name
    rows = pd.read_csv(out / "fading.csv")
    assert sorted(set(rows["method"])) == ["max_rate", "racooper"]
    assert sorted(set(rows["x"])) == ["doppler", "iid"]
    paired = pd.read_csv(out / "fading_paired.csv")
    assert paired["method"].tolist() == ["max_rate", "max_rate"]
    report = _cli("experiment", "report", "--out", str(out))
    assert report.returncode == 0, report.stderr
    assert "### fading: paired differences" in report.stdout
    assert "| x | racooper minus | seeds | ap50 | ap70 | sum_rate_mbps |" in report.stdout


def test_experiment_runs_a_named_policy_against_the_others_in_a_forest_plot(tmp_path):
    """``--policy NAME=FILE`` adds a method, ``--reference`` is what the paired table and the
    forest plot (one x: no plot against x) subtract the others from."""
    from racooper_sumo.rl.train import DEFAULT_POLICY

    out = tmp_path / "exp"
    result = _cli(
        "experiment", "ap", "--quick", "--episodes", "1", "--methods", "max_rate,random",
        "--policy", f"mine={DEFAULT_POLICY}", "--reference", "mine", "--out", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert (out / "ap_forest.png").is_file() and not (out / "ap_paired.png").exists()
    assert sorted(set(pd.read_csv(out / "ap.csv")["method"])) == ["max_rate", "mine", "random"]
    paired = pd.read_csv(out / "ap_paired.csv")
    assert set(paired["reference"]) == {"mine"}
    assert sorted(paired["method"]) == ["max_rate", "random"]
    for bad, words in (
        (["--policy", "max_rate=x.pt"], "the name max_rate is taken"),
        (["--policy", f"other={tmp_path / 'none.pt'}"], "not found"),
        (["--policy", "noequals"], "expected NAME=FILE"),
        (["--reference", "oracle"], "--reference oracle: not among the methods"),
        (["--x", "2.7"], "--x 2.7: not a point of experiment ap; its points: 3.0"),
    ):
        result = _cli("experiment", "ap", "--quick", "--out", str(tmp_path / "bad"), *bad)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert result.returncode == 2 and len(lines) == 1, result.stderr
        assert words in lines[0]
        assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_experiment_regime_end_to_end_writes_tables_figure_and_summary(
    tmp_path, untrained_detector_path
):
    config = tmp_path / "quick.toml"
    config.write_text("[traffic]\nwarmup_s = 120.0\n")
    out = tmp_path / "regime"
    result = _cli(
        "experiment", "regime", "--config", str(config), "--weights",
        str(untrained_detector_path), "--seeds", "1", "--episodes", "1", "--workers", "1",
        "--out", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    for name in ("curve", "value_rank", "cavs", "methods", "paired", "bandwidth", "thresholds"):
        assert (out / f"regime_{name}.csv").is_file(), name
    assert (out / "regime.png").stat().st_size > 0
    methods = pd.read_csv(out / "regime_methods.csv")
    assert {"oracle", "max_rate", "random", "rsu_alone", "all_features"} <= set(methods["method"])
    curve = pd.read_csv(out / "regime_curve.csv")
    assert set(curve["kind"]) == {"top_gain", "random_cells", "two_cavs"}
    bandwidth = pd.read_csv(out / "regime_bandwidth.csv")
    assert sorted(bandwidth["bandwidth_mhz"].unique()) == [2.5, 3.0, 3.5]
    summary = (out / "regime_summary.txt").read_text()
    assert "oracle - max_rate" in summary and "value: Spearman rho" in summary
    thresholds = pd.read_csv(out / "regime_thresholds.csv")
    assert thresholds["threshold"].tolist() == [0.0, 0.01, 0.05, 0.1, 0.2, 0.3, 0.5]
    # A higher threshold never leaves a CAV more cells to send.
    assert thresholds["sendable_cells_median"].is_monotonic_decreasing
