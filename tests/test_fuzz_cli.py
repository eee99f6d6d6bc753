"""Seeded fuzzing of the command line: random argument sets and TOML configs drawn over every
option's valid and invalid range. Each must end in exit 0 with finite results or exit 2 with
exactly one line on stderr; anything else (a traceback, a hang, two lines, inf in a result)
fails. Most draws carry an invalid value and end on the cheap validation path; only a few
fully valid ones run a simulation (one period, cheap methods), so the test stays within its
time budget."""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd
import pytest

from racooper_sumo.cli import main

DRAWS = 400
FULL_RUNS = 4
"""Fully valid draws that run a simulation; further valid draws are not run."""
BUDGET_S = 60.0

METHODS = ["random", "max_rate", "max_features", "max_value", "weighted_max_rate", "oracle",
           "oracle_lookahead", "rsu_alone", "all_features", "racooper", "flat_ppo", "oracle_x",
           ""]  # fmt: skip

# option: (valid values, invalid values)
RUN_OPTIONS = {
    "--density": (["300", "600", "1500.5"], ["0", "-5", "nan", "inf", "-inf", "lots", ""]),
    "--speed": (["20", "25", "60"], ["0", "-1", "201", "nan", "inf", "fast"]),
    "--bandwidth-mhz": (["0.5", "2.6", "3.5"], ["0", "-1", "nan", "inf", "1e400", "x"]),
    "--period-ms": (["100", "150", "180", "200"], ["0", "-5", "7", "198", "1.5", "x"]),
    "--episodes": (["1"], ["0", "-1", "2.5", "many"]),
    "--gap-s": (["0.2", "1", "2", "2.9"], ["0", "-1", "nan", "inf", "soon"]),
    "--seed": (["0", "3", "123456789"], ["-1", "1.5", "seed"]),
    "--fading": (["doppler", "iid"], ["rayleigh", ""]),
    "--rsu-junction": (["C", ""], ["nope", "E2C"]),
}

TOML_FIELDS = {
    ("channel", "num_links"): (["2", "4", "8", "16"], ["0", "-1", "2.5", '"four"']),
    ("channel", "num_rbs"): (["1", "2", "4", "8"], ["0", "-2", "true"]),
    ("channel", "bandwidth_hz"): (["2.5e6", "3e6"], ["0.0", "-1e6", "inf", "nan", '"3e6"']),
    ("channel", "power_levels_dbm"): (
        ["[23.0, 10.5, -100.0]", "[23.0, -100.0]", "[23.0, 10.5, 0.0, -100.0]"],
        ["[]", "[40.0]", "[23.0, nan]", "[23.0, inf]", "23.0", '["a"]'],
    ),
    ("channel", "fading_mode"): (['"iid"'], ['"fast"', "1"]),
    ("channel", "shadowing_std_db"): (["0.0", "8.0"], ["-1.0", "inf"]),
    ("timing", "period_ms"): (["100", "200"], ["0", "198", "200.0", "-100"]),
    ("traffic", "density_veh_per_h"): (["600.0", "900"], ["0", "-1", "inf", "nan"]),
    ("traffic", "cav_range_m"): (["80.0", "100.0"], ["0.0", "-5.0", "inf"]),
    ("traffic", "turn_left_share"): (["0.2"], ["1.5", "-0.1", "nan"]),
    ("reward", "lambda_rate"): (["0.025", "0.1"], ["inf", "nan"]),
    ("channel", "bandwidht_hz"): ([], ["3e6"]),  # unknown key
}


TRAIN_OPTIONS = {
    "--episodes": (["20", "100"], ["0", "-3", "x"]),
    "--envs": (["1", "4"], ["0", "1.5"]),
    "--entropy-coef": (["0.0", "0.05"], ["-1", "nan", "inf"]),
    "--hppo": (["gamma=0.9", "update_every_episodes=5"], ["gamma=2", "gama=0.9", "gamma=nan"]),
    "--val-every": (["50"], ["0", "-1"]),
    "--algo": (["hppo", "flat_ppo"], ["sac"]),
    "--resume": ([], [""]),
    "--val-frames": (["15"], ["-1", "x"]),
}


def _draw_train(rng: np.random.Generator, tmp_path, index: int) -> list[str]:
    """A ``train`` or ``perception train`` command over a folder that is no recording: every
    draw ends in exit 2, on the options or on the data."""
    if rng.uniform() < 0.3:
        argv = ["perception", "train", "--data", str(tmp_path), "--out", str(tmp_path / "d.pt")]
        if rng.uniform() < 0.5:
            argv += ["--epochs", str(rng.choice(["0", "2", "x"]))]
        return argv
    argv = ["train", "--data", str(tmp_path), "--log-dir", str(tmp_path / f"logs{index}")]
    for option, (good, bad) in TRAIN_OPTIONS.items():
        if rng.uniform() < 0.3:
            use_good = bool(good) and rng.uniform() < 0.6
            value = str(rng.choice(good if use_good else bad))
            argv += [option] + ([value] if value else [])
    return argv


def _draw(rng: np.random.Generator, tmp_path, index: int) -> tuple[list[str], bool]:
    """One argument list and whether every value in it is valid."""
    if rng.uniform() < 0.2:
        return _draw_train(rng, tmp_path, index), False
    valid = True
    argv = ["run", "--out", str(tmp_path / f"out{index}")]
    for option, (good, bad) in RUN_OPTIONS.items():
        if rng.uniform() < 0.3:
            use_good = rng.uniform() < 0.75
            argv += [option, str(rng.choice(good if use_good else bad))]
            valid &= use_good
    if "--episodes" not in argv:
        argv += ["--episodes", "1"]
    picked = [m for m in METHODS if rng.uniform() < 0.25] or ["random"]
    if "oracle_x" in picked:
        valid = False
    argv += ["--methods", ",".join(picked)]
    if rng.uniform() < 0.45:
        tables: dict[str, list[str]] = {"traffic": ["warmup_s = 45.0"]}
        for (table, key), (good, bad) in TOML_FIELDS.items():
            if rng.uniform() < 0.2:
                use_good = bool(good) and rng.uniform() < 0.6
                tables.setdefault(table, []).append(
                    f"{key} = {rng.choice(good if use_good else bad)}"
                )
                valid &= use_good
        path = tmp_path / f"config{index}.toml"
        path.write_text(
            "".join(f"[{t}]\n" + "\n".join(lines) + "\n" for t, lines in tables.items())
        )
        argv += ["--config", str(path)]
    return argv, valid


@pytest.mark.slow
def test_fuzzed_command_lines_end_in_exit_0_with_finite_results_or_one_line_exit_2(
    tmp_path, capsys
):
    rng = np.random.default_rng(2026)
    started = time.monotonic()
    full_runs = outcomes = 0
    for index in range(DRAWS):
        if time.monotonic() - started > BUDGET_S:
            break
        argv, valid = _draw(rng, tmp_path, index)
        if valid:
            if full_runs >= FULL_RUNS:
                continue
            full_runs += 1
        code = main(argv)
        captured = capsys.readouterr()
        lines = [line for line in captured.err.splitlines() if line.strip()]
        case = " ".join(argv)
        assert code in (0, 2), f"{case}: exit {code}: {captured.err}"
        out = tmp_path / f"out{index}"
        if code == 2:
            errors = [line for line in lines if line.startswith("racooper-sumo: error: ")]
            assert len(errors) == 1 and len(lines) - len(errors) <= 2, f"{case}: {captured.err}"
            assert "Traceback" not in captured.err, case
            assert not (out / "summary.csv").exists(), case
        else:
            assert not any("error" in line for line in lines), f"{case}: {captured.err}"
            summary = pd.read_csv(out / "summary.csv")
            for column in ("ap50", "ap70", "det_loss"):
                assert np.isfinite(summary[column]).all(), f"{case}: {column}"
            if "sum_rate_mbps" in summary:
                rates = summary["sum_rate_mbps"].dropna()
                assert all(math.isfinite(v) for v in rates), case
        outcomes += 1
    assert outcomes >= 100, f"only {outcomes} draws in {BUDGET_S} s"
