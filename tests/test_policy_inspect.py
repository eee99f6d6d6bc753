"""`racooper-sumo policy inspect` and its counting (`rl.inspection`): known answers on policies
whose behaviour is known, the command end to end on the tiny recording, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from grid32 import QUICK_TOML

from racooper_sumo.cli import main
from racooper_sumo.rl.hppo import HPPOAgent, HPPOConfig
from racooper_sumo.rl.inspection import inspect_policy, permute_links
from racooper_sumo.rl.train import DEFAULT_FLAT_POLICY, DEFAULT_POLICY

M, K, P = 4, 2, 3
D = 3 * M + M * K + 1
LEVELS_DBM = (23.0, 10.5, -100.0)
"""Table I: the lowest level, index 2, is off."""


def states_with(alpha: np.ndarray, value: np.ndarray, mask: np.ndarray) -> np.ndarray:
    states = np.zeros((len(alpha), D), np.float32)
    states[:, :M] = alpha
    states[:, M : M + M * K] = np.repeat(alpha, K, axis=1) * 0.5  # a fading row per link
    states[:, M + M * K : 2 * M + M * K] = value
    states[:, 2 * M + M * K : 3 * M + M * K] = mask
    states[:, -1] = 0.25
    return states


class SlotKeyed:
    """Slot m always gets RB m % K at power m % P: keyed on the index, not on the link."""

    num_links, num_rbs = M, K

    def act(self, obs, greedy=False):
        slots = np.arange(M)
        return np.tile(np.concatenate([slots % K, slots % P]), (len(obs), 1))


class LinkReading:
    """Each link's RB from its alpha, its power from its value: follows any reordering."""

    num_links, num_rbs = M, K

    def act(self, obs, greedy=False):
        alpha, value = obs[:, :M], obs[:, M + M * K : 2 * M + M * K]
        return np.concatenate([(alpha > 0).astype(int), np.where(value > 0.5, 0, 2)], axis=1)


@pytest.fixture
def states() -> np.ndarray:
    rng = np.random.default_rng(0)
    alpha = rng.normal(size=(50, M))
    value = rng.random((50, M))
    mask = np.ones((50, M))
    mask[:10, 3] = 0.0  # 10 states with slot 3 padded
    mask[10:12] = 0.0  # 2 states without any link
    return states_with(alpha, value, mask)


def test_permute_links_moves_each_links_fields_and_keeps_the_step():
    states = np.arange(D, dtype=np.float32)[None]
    order = np.array([2, 0, 3, 1])
    moved = permute_links(states, order, M, K)[0]
    np.testing.assert_array_equal(moved[:M], [2, 0, 3, 1])
    np.testing.assert_array_equal(moved[M : M + M * K], [8, 9, 4, 5, 10, 11, 6, 7])
    np.testing.assert_array_equal(moved[M + M * K : 2 * M + M * K], [14, 12, 15, 13])
    np.testing.assert_array_equal(moved[2 * M + M * K : 3 * M + M * K], [18, 16, 19, 17])
    assert moved[-1] == D - 1


def test_a_slot_keyed_policy_does_not_follow_and_a_link_reading_one_does(states):
    keyed = inspect_policy(SlotKeyed(), states, LEVELS_DBM)
    assert keyed.states == 50 and keyed.states_with_links == 48
    # Reversed, slot m's (RB, power) = (m % 2, m % 3) would have to be ((3-m) % 2, (3-m) % 3).
    assert keyed.follows_reversed == 0.0
    assert keyed.distinct_joint_actions == 3  # all present, slot 3 padded, none present
    np.testing.assert_allclose(keyed.present, [0.96, 0.96, 0.96, 0.76])
    # Slot 2's power index is 2 % 3 = 2, the lowest level: never served.
    np.testing.assert_allclose(keyed.served, [0.96, 0.96, 0.0, 0.76])

    reading = inspect_policy(LinkReading(), states, LEVELS_DBM, seed=3)
    assert reading.follows_reversed == 1.0 and reading.follows_permuted == 1.0
    value = states[:, M + M * K : 2 * M + M * K]
    mask = states[:, 2 * M + M * K : 3 * M + M * K] > 0.5
    np.testing.assert_allclose(reading.served, ((value > 0.5) & mask).mean(axis=0))


def test_what_a_policy_picks_for_padded_links_does_not_count(states):
    class PaddedNoise(LinkReading):
        def act(self, obs, greedy=False):
            actions = super().act(obs)
            padded = obs[:, 2 * M + M * K : 3 * M + M * K] < 0.5
            noise = np.arange(len(obs))[:, None] % K  # varies from state to state
            actions[:, :M] = np.where(padded, noise, actions[:, :M])
            return actions

    a = inspect_policy(LinkReading(), states, LEVELS_DBM, seed=1)
    b = inspect_policy(PaddedNoise(), states, LEVELS_DBM, seed=1)
    assert (PaddedNoise().act(states) != LinkReading().act(states)).any()  # noise is there
    assert a.distinct_joint_actions == b.distinct_joint_actions
    assert (a.follows_reversed, a.follows_permuted) == (b.follows_reversed, b.follows_permuted)
    np.testing.assert_array_equal(a.served, b.served)


def inspect_args(policy: Path, tiny: Path, detector: Path, tmp: Path, *extra: str) -> list[str]:
    config = tmp / "quick.toml"
    config.write_text(QUICK_TOML)
    return [
        "policy",
        "inspect",
        "--policy",
        str(policy),
        "--data",
        str(tiny),
        "--split",
        "val",
        "--val-frames",
        "2",
        "--test-frames",
        "3",
        "--config",
        str(config),
        "--weights",
        str(detector),
        *extra,
    ]


def test_policy_inspect_end_to_end_on_the_tiny_recording(
    tiny_recording, untrained_detector_path, tmp_path, capsys
):
    torch.set_num_threads(1)
    policy = tmp_path / "set.pt"
    agent = HPPOAgent(D, M, K, P, HPPOConfig(network="set", seed=1))
    agent.save(policy)
    out = tmp_path / "figures" / "inspect.csv"
    args = inspect_args(policy, tiny_recording, untrained_detector_path, tmp_path)
    code = main([*args, "--states", "60", "--seed", "2", "--out", str(out)])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "60 states it visited greedily on split val (2 frames)" in printed
    assert "set network" in printed and "follows the links" in printed
    row = pd.read_csv(out).iloc[0]
    assert row["states"] == 60 and row["network"] == "set"
    assert {f"served_{m}" for m in range(M)} <= set(row.index)
    assert row["follows_reversed"] >= 0.9 and row["follows_permuted"] >= 0.9
    assert 1 <= row["distinct_joint_actions"] <= 60
    assert sorted(p.name for p in out.parent.iterdir()) == ["inspect.csv"]  # no temporary left


@pytest.mark.parametrize(
    "case, fragment",
    [
        ("missing", "--policy {tmp}/none.pt: not found"),
        ("flat", "flat_ppo.zip: not a readable HPPO policy"),
        ("no_data", "--data {tmp}/nowhere: not a folder"),
        ("split_alone", "--split chooses frames of --data ROOT"),
        ("five_links", "configured M=5, K=2, power levels [23, 10.5, -100] dBm (its flat "
         "state fixes M"),
        ("three_rbs", "trained for M up to 4 (set network: any M), K=2"),
    ],
)
def test_bad_input_is_one_line_exit_2(case, fragment, tmp_path, capsys):
    policy = {"flat": DEFAULT_FLAT_POLICY}.get(case, tmp_path / "none.pt")
    argv = ["policy", "inspect", "--policy", str(policy)]
    if case == "no_data":
        argv = ["policy", "inspect", "--policy", str(DEFAULT_FLAT_POLICY)]
        argv += ["--data", str(tmp_path / "nowhere")]
    if case == "split_alone":
        argv += ["--split", "val"]
    if case == "five_links":  # an MLP's flat state fixes M (a set network runs at any M)
        HPPOAgent(D, M, K, P, HPPOConfig(hidden_sizes=(8,))).save(tmp_path / "mlp.pt")
        (tmp_path / "five.toml").write_text("[channel]\nnum_links = 5\n")
        argv = ["policy", "inspect", "--policy", str(tmp_path / "mlp.pt")]
        argv += ["--config", str(tmp_path / "five.toml")]
    if case == "three_rbs":
        (tmp_path / "three.toml").write_text("[channel]\nnum_rbs = 3\n")
        argv = ["policy", "inspect", "--policy", str(DEFAULT_POLICY)]
        argv += ["--config", str(tmp_path / "three.toml")]
    code = main(argv)
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, lines
    assert fragment.format(tmp=tmp_path) in lines[0], lines[0]
