"""What a user types that cannot work ends in one line, exit 2, before any simulation, and
leaves no output folder; valid input that used to be refused runs.

In process (``cli.main``), not in a subprocess: the cases are many and each is quick.
"""

from __future__ import annotations

import fcntl
import os
import stat
from pathlib import Path

import pandas as pd
import pytest

from racooper_sumo.cli import main
from racooper_sumo.rl.train import DEFAULT_FLAT_POLICY, DEFAULT_POLICY

DETECTOR = DEFAULT_POLICY.parent / "detector.pt"


def _files(tmp: Path) -> dict[str, Path]:
    """Bad files of every kind the options meet."""
    random_bytes = tmp / "random.bin"
    random_bytes.write_bytes(os.urandom(4096))
    truncated = tmp / "truncated.pt"
    truncated.write_bytes(DEFAULT_POLICY.read_bytes()[:100_000])
    regular = tmp / "regular_file"
    regular.write_text("not a folder")
    tomls = {
        "bandwidth_inf": "[channel]\nbandwidth_hz = inf\n",
        "power_nan": "[channel]\npower_levels_dbm = [23, nan]\n",
        "two_levels": "[channel]\npower_levels_dbm = [23, -100]\n",
        "four_levels": "[channel]\npower_levels_dbm = [23, 10.5, 0, -100]\n",
        "five_cavs": "[channel]\nnum_links = 5\n",
        "one_cav": "[channel]\nnum_links = 1\n",
        "four_rbs": "[channel]\nnum_rbs = 4\n",
        "nine_cavs": "[channel]\nnum_links = 9\n",
        "rate_model": '[channel]\nrate_model = "capped"\n',
    }
    from racooper_sumo.scenario import BUNDLED_NET

    bad_light = tmp / "bad_light.net.xml"  # a signal program SUMO rejects at load time
    bad_light.write_text(
        BUNDLED_NET.read_text().replace('state="GGGgrrrrGGGgrrrr"', 'state="GGGg"', 1)
    )
    files = {
        "random": random_bytes,
        "truncated": truncated,
        "regular": regular,
        "bad_light": bad_light,
    }
    for name, text in tomls.items():
        files[name] = tmp / f"{name}.toml"
        files[name].write_text(text)
    return files


CASES = [
    # (arguments, fragment of the one line); {name} is a file of _files, {out} the --out folder
    (["run", "--density", "inf"], "--density"),
    (["run", "--density", "nan"], "--density"),
    (["run", "--gap-s", "nan"], "--gap-s"),
    (["run", "--gap-s", "0"], "--gap-s"),
    (["run", "--bandwidth-mhz", "inf"], "--bandwidth-mhz"),
    (["run", "--speed", "-inf"], "--speed"),
    (["run", "--config", "{bandwidth_inf}"], "channel.bandwidth_hz=inf"),
    (["run", "--config", "{power_nan}"], "power_levels_dbm"),
    (["run", "--config", "{rate_model}"], "channel.rate_model='capped': unknown; known: nr_cqi"),
    (["experiment", "ap", "--config", "{rate_model}"], "channel.rate_model='capped': unknown"),
    (["experiment", "ap", "--ray-address", "auto", "--backend", "local"], "drop --backend local"),
    (["experiment", "ap", "--config", "{tmp}/none.toml"], "none.toml: not found"),
    (["experiment", "bandwidth", "--weights", "{random}"], "the sweeps run the shipped detector"),
    (["run", "--out", "{regular}"], "exists and is not a folder"),
    (["run", "--out", "{regular}/below"], "cannot write there"),
    (["run", "--out", "{tmp}/" + "x" * 300], "cannot write there"),
    (["run", "--weights", "{random}"], "not a racooper-sumo detector checkpoint"),
    (["run", "--weights", "{truncated}"], "not a racooper-sumo detector checkpoint"),
    (["run", "--policy", "{random}", "--methods", "random"], "--policy"),
    (["run", "--policy", "{truncated}", "--methods", "random"], "--policy"),
    (["run", "--policy", str(DETECTOR), "--methods", "random"], "--policy"),
    (["run", "--policy", str(DEFAULT_FLAT_POLICY)], "not a readable HPPO policy"),
    (["run", "--flat-policy", str(DEFAULT_POLICY)], "not a readable flat PPO policy"),
    (["run", "--flat-policy", "{random}"], "--flat-policy"),
    (["run", "--policy", "/nonexistent/policy.pt"], "--policy /nonexistent/policy.pt: not found"),
    (["run", "--config", "{two_levels}", "--methods", "racooper"], "power levels [23, -100]"),
    (["run", "--config", "{four_levels}", "--methods", "racooper"], "power levels"),
    (["run", "--config", "{four_levels}", "--methods", "flat_ppo"], "power levels"),
    # A set network runs at any M (a note, not a refusal); a flat state fixes M.
    (["run", "--config", "{five_cavs}", "--methods", "flat_ppo"], "configured M=5"),
    (["run", "--config", "{one_cav}", "--methods", "flat_ppo"], "configured M=1"),
    (["run", "--config", "{four_rbs}", "--methods", "racooper"], "K=4"),
    (["run", "--config", "{two_levels}", "--policy", str(DEFAULT_POLICY)], "--policy"),
    # The look-ahead's link limit is refused with the arguments, not at its first decision.
    (
        ["run", "--config", "{nine_cavs}", "--methods", "random,oracle_lookahead"],
        "--methods oracle_lookahead: runs up to 8 link slots",
    ),
    (
        ["experiment", "ap", "--config", "{nine_cavs}", "--methods", "oracle_lookahead"],
        "--methods oracle_lookahead: runs up to 8 link slots",
    ),
    (["run", "--rsu-junction", "nope"], "--rsu-junction nope: no such junction"),
    (["run", "--net", "{bad_light}", "--methods", "random"], "SUMO rejected net"),
    (["run", "--net", "{random}"], "not a readable SUMO network"),
    (["record", "--frames", "1", "--out", "{tmp}/" + "r" * 300], "cannot write there"),
    (["record", "--frames", "1", "--out", "{regular}"], "--out"),
    (["record", "--frames", "1", "--rsu-junction", "X", "--out", "{out}"], "candidates: C, E"),
    (["train", "--data", "{tmp}", "--resume", "--log-dir", "{tmp}/nolog"], "--resume"),
    (["train", "--data", "{tmp}", "--episodes", "1"], "--episodes 1"),
    # --envs defaults to the preset's episodes an update: 50, 10 for paper, or as overridden.
    (["train", "--data", "{tmp}", "--episodes", "49"], "--envs 50 (the default: the preset"),
    (["train", "--data", "{tmp}", "--preset", "paper", "--episodes", "9"], "--envs 10 (the def"),
    (
        ["train", "--data", "{tmp}", "--hppo", "update_every_episodes=7", "--episodes", "6"],
        "with --envs 7 (the default: the preset updates every 7 episodes)",
    ),
    (
        ["train", "--data", "{tmp}", "--algo", "flat_ppo", "--episodes", "9"],
        "--envs 10 (the default)",
    ),
    (["train", "--data", "{tmp}", "--envs", "3", "--episodes", "2"], "--envs 3: the envs'"),
    (["train", "--data", "{tmp}", "--algo", "flat_ppo", "--resume"], "--resume"),
    (["train", "--episodes", "5", "--log-dir", "{out}"], "--data is required to train on a"),
    (["train", "--data", "{tmp}", "--rsu-junction", "all", "--log-dir", "{out}"], "drop --data"),
    (["experiment", "convergence", "--weights", "{random}"], "runs no detector; drop --weights"),
    (["scenario", "handovers", "--speeds", "10,nan"], "--speeds must be finite and > 0 km/h"),
    (["scenario", "handovers", "--minutes", "-1"], "--minutes -1: must be > 0"),
    (["perception", "train", "--data", "{tmp}", "--resume", "--out", "{out}/d.pt"], "--resume"),
]


@pytest.mark.parametrize("args, fragment", CASES, ids=[" ".join(a) for a, _ in CASES])
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(args, fragment, tmp_path, capsys):
    names = {**_files(tmp_path), "tmp": tmp_path, "out": tmp_path / "o"}
    argv = [a.format(**names) for a in args]
    if argv[0] == "run" and "--out" not in argv:
        argv += ["--out", str(tmp_path / "o")]
    code = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1, err
    assert lines[0].startswith("racooper-sumo: error: ") and fragment in lines[0], lines[0]
    assert not (tmp_path / "o").exists()
    assert not (tmp_path / "runs").exists()


def test_second_command_into_a_locked_out_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    with open(out / ".racooper-sumo.lock", "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        code = main(["run", "--methods", "random", "--episodes", "1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "another racooper-sumo command is writing into it" in err
    assert not (out / "summary.csv").exists()


def test_default_training_outputs_go_under_runs_not_into_the_package():
    from racooper_sumo.cli import build_parser

    args = build_parser().parse_args(["perception", "train", "--data", "d"])
    assert args.out is None  # resolved to runs/detector/detector.pt by the command
    train = build_parser().parse_args(["train", "--data", "d"])
    assert train.out is None and train.log_dir is None  # runs/hppo/racooper_hppo.pt


def test_period_150_with_the_default_gap_runs_and_rounds_the_gap(tmp_path, capsys):
    out = tmp_path / "o"
    code = main(
        ["run", "--period-ms", "150", "--methods", "random", "--episodes", "2", "--out", str(out)]
    )
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "1.95 s apart (--gap-s 2 in whole SUMO steps)" in captured.out
    assert "AP in percent" in captured.out
    episodes = pd.read_csv(out / "episodes.csv")
    assert episodes["sim_time_s"].diff().dropna().round(6).tolist() == [1.95]
    # Results are readable by others, as a plain open would make them.
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE((out / "summary.csv").stat().st_mode) == 0o666 & ~umask
    assert not (out / ".racooper-sumo.lock").exists()


def test_no_vehicle_in_the_grid_is_an_error_not_ap_zero(tmp_path, capsys):
    out = tmp_path / "o"
    config = tmp_path / "short.toml"
    config.write_text("[traffic]\nwarmup_s = 25.0\n")  # 56 s at 5 km/h: nobody reaches it
    code = main(
        ["run", "--speed", "5", "--config", str(config), "--methods", "random", "--episodes",
         "1", "--out", str(out)]
    )  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "no vehicle entered the RSU's grid" in err and "--speed" in err
    assert not out.exists()


def test_shipped_policy_for_another_configuration_is_left_out_with_a_note(tmp_path, capsys):
    from racooper_sumo.config import ChannelConfig
    from racooper_sumo.rl.policies import load_learned

    learned = load_learned(channel=ChannelConfig(power_levels_dbm=(23.0, -100.0)))
    assert learned.factories == {}
    assert set(learned.left_out) == {"racooper", "flat_ppo"}
    assert "power levels [23, 10.5, -100] dBm" in learned.left_out["racooper"]
    assert set(load_learned(channel=ChannelConfig()).factories) == {"racooper", "flat_ppo"}


def test_safe_flat_policy_load_acts_like_sb3s_own_load():
    import numpy as np
    from stable_baselines3 import PPO

    from racooper_sumo.rl.policies import load_flat_policy

    safe, spec = load_flat_policy(DEFAULT_FLAT_POLICY)
    trusted = PPO.load(DEFAULT_FLAT_POLICY, device="cpu")  # shipped: trusted, may unpickle
    assert (spec.num_links, spec.num_rbs, len(spec.power_levels_dbm)) == (4, 2, 3)
    obs = np.random.default_rng(0).normal(size=(64, 21)).astype(np.float32)
    np.testing.assert_array_equal(
        safe.predict(obs, deterministic=True)[0], trusted.predict(obs, deterministic=True)[0]
    )


def test_baselines_run_at_eight_cavs_and_four_rbs(tmp_path, capsys):
    """M = 8, K = 4 ran out of memory in Max Rate's exhaustive search."""
    config = tmp_path / "m8.toml"
    config.write_text("[channel]\nnum_links = 8\nnum_rbs = 4\n")
    out = tmp_path / "o"
    methods = "random,max_rate,max_features,weighted_max_rate"
    code = main(["run", "--config", str(config), "--methods", methods, "--episodes", "1",
                 "--out", str(out)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    summary = pd.read_csv(out / "summary.csv").set_index("method")
    assert summary.loc["max_rate", "sum_rate_mbps"] >= summary.loc["random", "sum_rate_mbps"]


def test_sigterm_removes_the_route_folder_and_the_unfinished_out(tmp_path):
    import signal
    import subprocess
    import sys
    import tempfile
    import time

    out = tmp_path / "o"
    process = subprocess.Popen(
        [sys.executable, "-m", "racooper_sumo.cli", "run", "--methods", "random",
         "--episodes", "50", "--out", str(out)],
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    pattern = f"racooper_sumo_{process.pid}_*"
    deadline = time.monotonic() + 120
    while not list(Path(tempfile.gettempdir()).glob(pattern)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert list(Path(tempfile.gettempdir()).glob(pattern)), "SUMO never started"
    process.send_signal(signal.SIGTERM)
    process.wait(timeout=60)
    assert process.returncode == 128 + signal.SIGTERM
    assert not list(Path(tempfile.gettempdir()).glob(pattern))
    assert not out.exists()


def test_route_folders_of_killed_processes_are_swept(tmp_path):
    import subprocess
    import sys
    import tempfile

    from racooper_sumo.mobility import route_temp_dir

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()  # fmt: skip
    stale = Path(tempfile.mkdtemp(prefix=f"racooper_sumo_{dead}_"))
    (stale / "traffic.rou.xml").write_text("<routes/>")
    mine = route_temp_dir()
    try:
        assert not stale.exists()
        assert Path(mine.name).name.startswith(f"racooper_sumo_{os.getpid()}_")
    finally:
        mine.cleanup()


def test_rsu_junction_moves_the_rsu_and_scenario_info_lists_candidates(capsys):
    import dataclasses

    from racooper_sumo.config import TrafficConfig
    from racooper_sumo.mobility import SumoMobility
    from racooper_sumo.scenario import BUNDLED_NET, load_scenario

    default = load_scenario(BUNDLED_NET)
    east = load_scenario(BUNDLED_NET, rsu_junction="E")
    assert default.junction_id == "C" and default.rsu_xy_m == (0.0, 0.0)
    assert east.junction_id == "E" and east.rsu_xy_m[0] > 150 and abs(east.rsu_xy_m[1]) < 1e-6
    traffic = dataclasses.replace(TrafficConfig(), rsu_junction="E")
    assert SumoMobility(BUNDLED_NET, traffic, 0.2, seed=0).rsu_xy_m == east.rsu_xy_m
    assert main(["scenario", "info"]) == 0
    out = capsys.readouterr().out
    assert "candidates    5 junctions" in out and "  C            4 incoming edges" in out


def test_scenario_build_writes_under_build_not_into_the_sources(tmp_path, monkeypatch, capsys):
    import shutil

    from racooper_sumo.scenario import BUNDLED_NET

    sources = tmp_path / "mynet"
    sources.mkdir()
    for path in BUNDLED_NET.parent.glob("*.xml"):
        if not path.name.endswith(".net.xml"):
            shutil.copy(path, sources / path.name)
    monkeypatch.chdir(tmp_path)
    assert main(["scenario", "build", "--sources", str(sources)]) == 0, capsys.readouterr().err
    assert (tmp_path / "build" / "mynet.net.xml").is_file()
    assert not list(sources.glob("*.net.xml"))
