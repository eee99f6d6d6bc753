"""One policy for any number of links M: the set network reads a state of any M, its padded
slots change nothing, the shipped policy gives at M = 4 what it gave before it ran at any M,
the policy check refuses a flat state's other M only, and `train --links` trains over a mix of
M (`rl.env`'s open slots) end to end."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from grid32 import QUICK_TOML

from racooper_sumo.cli import main
from racooper_sumo.config import ChannelConfig, with_overrides
from racooper_sumo.rl.agent import HPPOAgent, HPPOConfig
from racooper_sumo.rl.env import BatchedRACooperEnv
from racooper_sumo.rl.networks import (
    LinkFeatures,
    link_feature_index,
    links_of_state,
    power_level_state,
)
from racooper_sumo.rl.period import PADDED_ALPHA
from racooper_sumo.rl.policies import (
    DEFAULT_POLICY,
    check_spec,
    config_spec,
    load_hppo_policy,
    spec_record,
)

FIXTURE = Path(__file__).parent / "fixtures" / "shipped_policy_m4.npz"
"""The shipped policy's outputs on `probe_states(4, 2, 64, 2024)`, written by the code before
the set network read any M (logits and values of both levels, greedy actions)."""
PADDED_ATOL = 1e-4
"""Logits and values at M slots against M' > M with the extra slots padded: attention over
another number of keys rounds otherwise (logits reach about 16)."""
K = 2

pytestmark = pytest.mark.usefixtures("single_torch_thread")


def probe_states(m: int, k: int, n: int, seed: int) -> np.ndarray:
    """``n`` states s_eta of ``m`` links in the layout of `rl.env`, about 30% of the slots
    padded as the env pads them (alpha PADDED_ALPHA, fading, value and mask 0)."""
    rng = np.random.default_rng(seed)
    mask = rng.random((n, m)) < 0.7
    alpha = np.where(mask, rng.normal(0, 1, (n, m)), -10.0)
    fading = np.where(mask[..., None], rng.normal(0, 0.5, (n, m, k)), 0.0).reshape(n, m * k)
    value = np.where(mask, rng.exponential(1.0, (n, m)), 0.0)
    step = rng.integers(0, 40, (n, 1)) / 40
    return np.concatenate([alpha, fading, value, mask, step], axis=1).astype(np.float32)


def padded_to(states: np.ndarray, m: int, wider: int, k: int) -> np.ndarray:
    """States of ``m`` links as states of ``wider`` links, slots m.. padded (rl.env's way)."""
    n = len(states)
    alpha = np.full((n, wider), PADDED_ALPHA, np.float32)
    fading = np.zeros((n, wider, k), np.float32)
    value, mask = np.zeros((n, wider), np.float32), np.zeros((n, wider), np.float32)
    alpha[:, :m] = states[:, :m]
    fading[:, :m] = states[:, m : m + m * k].reshape(n, m, k)
    value[:, :m] = states[:, m + m * k : 2 * m + m * k]
    mask[:, :m] = states[:, 2 * m + m * k : 3 * m + m * k]
    return np.concatenate([alpha, fading.reshape(n, -1), value, mask, states[:, -1:]], axis=1)


def outputs(agent: HPPOAgent, states: np.ndarray) -> dict[str, np.ndarray]:
    """Both levels' logits and values on ``states``, the power level on the greedy RBs."""
    with torch.no_grad():
        s_eta = torch.from_numpy(states)
        rb_logits = agent.rb_level.logits(s_eta)
        s_p = power_level_state(s_eta, rb_logits.argmax(-1), agent.num_rbs)
        return {
            "rb_logits": rb_logits.numpy(),
            "power_logits": agent.power_level.logits(s_p).numpy(),
            "rb_value": agent.rb_level.value(s_eta).numpy(),
            "power_value": agent.power_level.value(s_p).numpy(),
        }


# -- the set network at any M ---------------------------------------------------------------


def test_each_links_features_are_gathered_from_the_layout_by_hand():
    # M = 2, K = 2: s_eta = [a0 a1 | h00 h01 h10 h11 | v0 v1 | m0 m1 | t], then s_p's one-hots.
    assert link_feature_index(2, 2, power_level=False).tolist() == [
        [0, 2, 3, 6, 8, 10],
        [1, 4, 5, 7, 9, 10],
    ]
    assert link_feature_index(2, 2, power_level=True).tolist() == [
        [0, 2, 3, 6, 8, 10, 11, 12],
        [1, 4, 5, 7, 9, 10, 13, 14],
    ]
    assert [links_of_state(w, 2, False) for w in (11, 21, 41, 81)] == [2, 4, 8, 16]
    assert links_of_state(3 * 16 + 2 * 16 * 2 + 1, 2, True) == 16
    with pytest.raises(ValueError, match="a state of 22 values fits no number of links M"):
        links_of_state(22, 2, False)
    # Built for M = 4, fed M = 8: the index of M = 8, the one built for M = 8 reads alike.
    states = torch.from_numpy(probe_states(8, K, 5, 0))
    for got, want in zip(
        LinkFeatures(4, K, False)(states), LinkFeatures(8, K, False)(states), strict=True
    ):
        assert torch.equal(got, want)


def test_the_shipped_policy_gives_at_m4_what_it_gave_before_it_read_any_m():
    expected = np.load(FIXTURE)
    agent = HPPOAgent.load(DEFAULT_POLICY)
    states = probe_states(4, K, 64, 2024)
    np.testing.assert_array_equal(states, expected["states"])
    np.testing.assert_array_equal(agent.act(states, greedy=True), expected["actions"])
    for name, got in outputs(agent, states).items():
        # Bit for bit on the machine that wrote the fixture; another CPU's kernels may round
        # the last digit otherwise.
        np.testing.assert_allclose(got, expected[name], rtol=1e-6, atol=1e-6, err_msg=name)


@pytest.mark.parametrize("wider", [8, 16])
def test_padded_slots_change_nothing_on_the_present_links(wider):
    agent = HPPOAgent.load(DEFAULT_POLICY)
    states = probe_states(4, K, 64, 3)
    present = states[:, 12:16] > 0.5  # [S, 4]: what counts (a padded link stays silent)
    assert (~present.any(axis=1)).sum() > 0  # states without a link are among them
    wide = padded_to(states, 4, wider, K)
    narrow_actions, wide_actions = agent.act(states, greedy=True), agent.act(wide, greedy=True)
    assert wide_actions.shape == (64, 2 * wider)
    for got, want in (
        (wide_actions[:, :4], narrow_actions[:, :4]),  # RBs
        (wide_actions[:, wider : wider + 4], narrow_actions[:, 4:]),
    ):  # powers
        np.testing.assert_array_equal(got[present], want[present])  # fmt: skip
    narrow, wide_out = outputs(agent, states), outputs(agent, wide)
    for name in ("rb_logits", "power_logits"):
        np.testing.assert_allclose(
            wide_out[name][:, :4][present], narrow[name][present], atol=PADDED_ATOL
        )
    with_links = present.any(axis=1)
    for name in ("rb_value", "power_value"):
        np.testing.assert_allclose(
            wide_out[name][with_links], narrow[name][with_links], atol=PADDED_ATOL
        )


def test_an_mlp_agent_reads_its_own_m_only():
    agent = HPPOAgent(21, 4, K, 3, HPPOConfig(hidden_sizes=(8,)))
    agent.act(probe_states(4, K, 2, 0), greedy=True)
    with pytest.raises(ValueError, match=r"this mlp agent reads \[N, 21\] \(M=4"):
        agent.act(probe_states(8, K, 2, 0), greedy=True)


# -- the policy check -----------------------------------------------------------------------


def test_the_check_refuses_a_flat_states_other_m_and_notes_a_set_network_past_its_m():
    at_4, at_16 = ChannelConfig(), ChannelConfig(num_links=16)
    flat = config_spec(at_4)._replace(any_links=False)
    assert check_spec(flat, at_4, "p.pt") is None
    with pytest.raises(ValueError) as caught:
        check_spec(flat, at_16, "p.pt")
    message = str(caught.value)
    assert "p.pt: trained for M=4, K=2" in message and "configured M=16, K=2" in message
    assert "its flat state fixes M" in message and "\n" not in message

    trained_16 = config_spec(at_4)._replace(any_links=True, max_links=16)
    assert check_spec(trained_16, at_4, "p.pt") is None
    assert check_spec(trained_16, ChannelConfig(num_links=8), "p.pt") is None
    assert check_spec(trained_16, at_16, "p.pt") is None
    note = check_spec(config_spec(at_4)._replace(any_links=True), at_16, "p.pt")
    assert note.startswith("p.pt: trained at up to M=4 links, run at M=16")
    assert "train --links 4,16" in note
    with pytest.raises(ValueError, match="trained for M up to 16 .*K=2.*configured M=16, K=3"):
        check_spec(trained_16, ChannelConfig(num_links=16, num_rbs=3), "p.pt")
    recorded = config_spec(at_4)._replace(any_links=True, rate_model="shannon")
    assert "trained under rate model shannon, run under nr_cqi" in check_spec(
        recorded, at_4, "p.pt"
    )


def test_the_trained_maximum_m_is_read_from_the_file_or_is_its_m(tmp_path):
    _, shipped = load_hppo_policy(DEFAULT_POLICY)
    assert shipped.any_links and shipped.max_links is None and shipped.trained_max_links == 4
    channel = ChannelConfig(num_links=16)
    agent = HPPOAgent(3 * 16 + 16 * K + 1, 16, K, 3, HPPOConfig(network="set"))
    agent.env_spec = spec_record(channel, (4, 8, 16))
    agent.save(tmp_path / "mix.pt")
    _, spec = load_hppo_policy(tmp_path / "mix.pt")
    assert (spec.num_links, spec.max_links, spec.rate_model) == (16, 16, "nr_cqi")
    assert check_spec(spec, ChannelConfig(num_links=4), "mix.pt") is None
    assert HPPOAgent.load(tmp_path / "mix.pt").env_spec["links_mix"] == [4, 8, 16]


# -- a mix of M in the env ------------------------------------------------------------------


def env_steps(env: BatchedRACooperEnv, steps: int, seed: int):
    """``steps`` steps in which every slot is given RB 0 at the highest power: each step's
    (observation, slots open in its episode), and (reward, cells sent, slots open in the
    episode it acted in). The first list has the reset's observation first."""
    obs, _ = env.reset(seed=seed)
    action = np.zeros((env.num_envs, 2 * env.num_links), dtype=np.int64)
    observed, acted = [(obs.copy(), env.open_links.copy())], []
    for _ in range(steps):
        opened = env.open_links.copy()
        obs, reward, _, _, infos = env.step(action)  # autoreset: obs may start a new episode
        observed.append((obs.copy(), env.open_links.copy()))
        acted.append((reward, np.asarray(infos["cells_sent"]), opened))
    return observed, acted


def test_a_mix_of_one_m_is_the_env_without_a_mix(
    quick_config, tiny_recording, untrained_detector_path
):
    def run(mix):
        env = BatchedRACooperEnv(
            2, quick_config, source=tiny_recording, detector_path=untrained_detector_path,
            link_mix=mix,
        )  # fmt: skip
        try:
            return env_steps(env, 45, seed=3)
        finally:
            env.close()

    plain, mixed = run(None), run((4,))
    for records, others in zip(plain, mixed, strict=True):
        for record, other in zip(records, others, strict=True):
            for a, b in zip(record, other, strict=True):
                np.testing.assert_array_equal(a, b)


def test_each_episode_opens_the_first_m_slots_of_the_mix(
    quick_config, tiny_recording, untrained_detector_path
):
    m = quick_config.channel.num_links
    env = BatchedRACooperEnv(
        3, quick_config, source=tiny_recording, detector_path=untrained_detector_path,
        link_mix=(1, 2),
    )  # fmt: skip
    try:
        observed, acted = env_steps(env, 160, seed=4)  # 4 periods of 40 steps
        again, _ = env_steps(env, 160, seed=4)
    finally:
        env.close()
    opened = np.array([o for _, o in observed])
    assert set(np.unique(opened)) == {1, 2}  # both drawn over 12 episodes
    np.testing.assert_array_equal(opened, np.array([o for _, o in again]))  # same seed
    k = quick_config.channel.num_rbs
    for obs, opened_now in observed:
        closed = np.arange(m)[None, :] >= opened_now[:, None]  # [N, M]
        assert (obs[:, 2 * m + m * k : 3 * m + m * k][closed] == 0).all()  # mask
        assert (obs[:, :m][closed] == PADDED_ALPHA).all()
        assert (obs[:, m + m * k : 2 * m + m * k][closed] == 0).all()  # value
    for _, cells, opened_then in acted:
        closed = np.arange(m)[None, :] >= opened_then[:, None]
        assert (cells[closed] == 0).all()  # given RB 0 at 23 dBm, a closed slot is silent
    assert sum(cells.sum() for _, cells, _ in acted) > 0  # the open slots do send


def test_a_mix_outside_the_envs_slots_is_refused(quick_config, tiny_recording):
    for mix in ((0, 2), (2, 5), ()):
        with pytest.raises(ValueError, match="link mix .*from 1 to the env's M"):
            BatchedRACooperEnv(1, quick_config, source=tiny_recording, link_mix=mix)


# -- end to end -----------------------------------------------------------------------------


def train_args(tiny: Path, detector: Path, tmp: Path, *extra: str) -> list[str]:
    config = tmp / "quick.toml"
    config.write_text(QUICK_TOML)
    return [
        "train", "--data", str(tiny), "--config", str(config), "--weights", str(detector),
        "--episodes", "4", "--envs", "2", "--val-every", "2", "--val-frames", "2",
        "--test-frames", "3", "--hppo", "network=set", "--hppo", "update_every_episodes=2",
        "--out", str(tmp / "mix.pt"), "--log-dir", str(tmp / "logs"), *extra,
    ]  # fmt: skip


def test_train_over_a_mix_of_m_end_to_end(
    tiny_recording, untrained_detector_path, tmp_path, capsys, quick_config
):
    args = train_args(tiny_recording, untrained_detector_path, tmp_path, "--links", "2,1")
    assert main(args) == 0, capsys.readouterr().err
    agent, spec = load_hppo_policy(tmp_path / "mix.pt")
    assert agent.env_spec["links_mix"] == [1, 2] and spec.max_links == 2
    assert agent.num_links == 2  # the envs' M: the mix's largest
    state = HPPOAgent.load_training_state(tmp_path / "logs" / "training_state.pt")
    assert state.updates_done == 2  # trained, in 2 env worker processes (the default)
    assert len(pd.read_csv(tmp_path / "logs" / "validation.csv")) == 2
    # It runs at M = 1 and 2 silently, at the recording's 4 with a note.
    assert check_spec(spec, with_overrides(quick_config, {"channel": {"num_links": 1}}).channel,
                      "mix.pt") is None  # fmt: skip
    assert "trained at up to M=2 links, run at M=4" in check_spec(
        spec, quick_config.channel, "mix.pt"
    )
    assert agent.act(probe_states(4, K, 3, 0), greedy=True).shape == (3, 8)
    # Resuming over another mix is refused.
    other = train_args(tiny_recording, untrained_detector_path, tmp_path, "--links", "1,4")
    assert main([*other, "--resume"]) == 2
    assert "the run resumed was trained over 1,2; pass --links 1,2" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (("--links", "2,8"), "holds 4 CAV slots a frame, so slots past 4 would stay empty"),
        (("--links", "2,x"), "'2,x': pass whole numbers of link slots separated by commas"),
        (("--links", "0,2"), "every number of link slots must be >= 1"),
        (("--links", "2", "--algo", "flat_ppo"), "train --data --algo flat_ppo does not use"),
    ],
)
def test_bad_links_are_one_line_exit_2(
    extra, fragment, tiny_recording, untrained_detector_path, tmp_path, capsys
):
    code = main(train_args(tiny_recording, untrained_detector_path, tmp_path, *extra))
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and fragment in lines[0], lines
    assert not (tmp_path / "mix.pt").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("links", "penetration"), [(8, 0.3), (16, 0.6)])
def test_the_shipped_policy_runs_live_at_more_links(links, penetration, tmp_path):
    config = tmp_path / "crowded.toml"
    config.write_text(
        f"[channel]\nnum_links = {links}\n[traffic]\ncav_penetration = {penetration}\n"
    )
    result = subprocess.run(
        [sys.executable, "-m", "racooper_sumo.cli", "run", "--config", str(config),
         "--methods", "racooper,random", "--episodes", "1", "--out", str(tmp_path / "out")],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f"trained at up to M=4 links, run at M={links}" in result.stderr
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert list(summary["method"]) == ["racooper", "random"]
    assert np.isfinite(summary["ap50"]).all()
    episodes = pd.read_csv(tmp_path / "out" / "episodes.csv").set_index("method")
    assert episodes.loc["racooper", "num_cavs"] > 4  # the policy served more than 4 links
    served = episodes.loc["racooper", [f"delivered_cells_cav{m}" for m in range(links)]]
    assert (served > 0).sum() > 4
