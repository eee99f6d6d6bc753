"""The set network of HPPO (`rl.networks`): on real states of the tiny recording, after a few
updates, its greedy choices follow the links when the slots are permuted and its critics ignore
the slot order, where an MLP trained the same way does not; its checkpoints, its config, and
`train --hppo network=set` end to end."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest
import torch
from grid32 import QUICK_TOML
from same_weights import assert_same_parameters

from racooper_sumo.cli import main
from racooper_sumo.config import ConfigError
from racooper_sumo.rl.env import BatchedRACooperEnv
from racooper_sumo.rl.hppo import HPPOAgent, HPPOConfig, power_level_state, train_hppo
from racooper_sumo.rl.train import DEFAULT_POLICY, PAPER_POLICY

NUM_STATES = 200
FOLLOWS_AT_LEAST = 0.9
"""Share of states whose greedy action must follow the permuted links: nearly tied logits may
round to a different argmax once reordered."""
VALUE_ATOL = 1e-4
"""Critic values of a state and of its permutation differ by float rounding only."""
M, K, P = 4, 2, 3
"""The default channel: links, RBs, power levels."""


pytestmark = pytest.mark.usefixtures("single_torch_thread")


class Trained(NamedTuple):
    agents: dict[str, HPPOAgent]
    """A set and an MLP agent, each after 3 updates on the tiny recording."""
    states: np.ndarray
    """200 states s_eta of the tiny recording met by a random policy. Shape [200, D]."""
    orders: np.ndarray
    """One random slot permutation per state. Shape [200, M]."""


@pytest.fixture(scope="module")
def trained(quick_config, tiny_recording, untrained_detector_path) -> Trained:
    torch.set_num_threads(1)
    env = BatchedRACooperEnv(
        4, quick_config, source=tiny_recording, detector_path=untrained_detector_path
    )
    agents = {}
    for network in ("set", "mlp"):
        config = HPPOConfig(
            network=network,
            hidden_sizes=(64, 64),
            actor_lr=1e-3,
            critic_lr=1e-3,
            update_every_episodes=4,
            seed=1,
        )
        agent = HPPOAgent.from_spaces(env.single_observation_space, env.single_action_space, config)
        train_hppo(agent, env, total_episodes=12)
        assert agent.updates_done == 3
        agents[network] = agent
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=7)
    batches = []
    while sum(len(b) for b in batches) < NUM_STATES:
        batches.append(obs.copy())
        obs, *_ = env.step(rng.integers(0, env.single_action_space.nvec, (4, 2 * M)))
    env.close()
    orders = np.argsort(rng.random((NUM_STATES, M)), axis=1)
    return Trained(agents, np.concatenate(batches)[:NUM_STATES], orders)


def permuted(states: np.ndarray, orders: np.ndarray) -> np.ndarray:
    """Slot ``new`` of state s takes the link of slot ``orders[s, new]``: its alpha, fading
    row, value and mask (the layout of `rl.env`); t/T stays."""
    out = states.copy()
    for s, order in enumerate(orders):
        for new, old in enumerate(order):
            out[s, new] = states[s, old]
            out[s, M + new * K : M + (new + 1) * K] = states[s, M + old * K : M + (old + 1) * K]
            out[s, M + M * K + new] = states[s, M + M * K + old]
            out[s, 2 * M + M * K + new] = states[s, 2 * M + M * K + old]
    return out


def share_following(agent: HPPOAgent, states: np.ndarray, orders: np.ndarray) -> float:
    """Share of states where the greedy (RB, power) of every link follows the link."""
    actions = agent.act(states, greedy=True)
    moved = agent.act(permuted(states, orders), greedy=True)
    rows = np.arange(len(states))[:, None]
    expected = np.concatenate([actions[:, :M][rows, orders], actions[:, M:][rows, orders]], axis=1)
    return float(np.all(moved == expected, axis=1).mean())


def test_the_states_are_real_and_the_agents_trained(trained):
    mask = trained.states[:, 2 * M + M * K : 3 * M + M * K]
    assert set(np.unique(mask)) <= {0.0, 1.0} and mask.sum(1).min() >= 2
    # Distinct links (alpha and value differ), or a permutation would change nothing.
    alpha = trained.states[:, :M]
    assert (np.ptp(alpha, axis=1) > 0.05).mean() > 0.9
    for agent in trained.agents.values():
        fresh = HPPOAgent(agent.obs_dim, M, K, P, agent.config)
        changed = [
            not torch.equal(a, b)
            for a, b in zip(agent.parameters(), fresh.parameters(), strict=True)
        ]
        assert all(changed)


def test_set_agent_greedy_choices_follow_permuted_links(trained):
    agent = trained.agents["set"]
    assert share_following(agent, trained.states, trained.orders) >= FOLLOWS_AT_LEAST
    # Not trivially: the links do not all get the same choice.
    actions = agent.act(trained.states, greedy=True)
    per_link = actions[:, :M] * P + actions[:, M:]
    assert (np.ptp(per_link, axis=1) > 0).mean() > 0.5


def test_mlp_agent_trained_the_same_way_keys_on_the_slot_index(trained):
    assert share_following(trained.agents["mlp"], trained.states, trained.orders) < 0.9


def test_set_critics_ignore_the_slot_order_and_actors_reorder_their_logits(trained):
    agent = trained.agents["set"]
    states = torch.from_numpy(trained.states)
    moved = torch.from_numpy(permuted(trained.states, trained.orders))
    orders = torch.from_numpy(trained.orders)
    rows = torch.arange(len(states))[:, None]
    rb = torch.from_numpy(agent.act(trained.states, greedy=True)[:, :M])
    s_p = power_level_state(states, rb, K)
    moved_s_p = power_level_state(moved, rb[rows, orders], K)
    with torch.no_grad():
        for level, state, moved_state in (
            (agent.rb_level, states, moved),
            (agent.power_level, s_p, moved_s_p),
        ):
            torch.testing.assert_close(
                level.value(moved_state), level.value(state), rtol=0, atol=VALUE_ATOL
            )
            torch.testing.assert_close(
                level.logits(moved_state), level.logits(state)[rows, orders], rtol=0, atol=1e-5
            )
        mlp = trained.agents["mlp"]
        gap = (mlp.rb_level.value(moved) - mlp.rb_level.value(states)).abs().max()
        assert gap > 100 * VALUE_ATOL  # the check can fail


def test_padded_links_are_left_out_and_a_state_without_links_stays_finite():
    agent = HPPOAgent(3 * M + M * K + 1, M, K, P, HPPOConfig(network="set", seed=2))
    rng = np.random.default_rng(3)
    states = rng.normal(size=(64, agent.obs_dim)).astype(np.float32)
    mask = np.zeros((64, M), np.float32)
    mask[:, :2] = 1.0  # links 2 and 3 padded
    states[:, 2 * M + M * K : 3 * M + M * K] = mask
    # A padded link's features change nothing for the present links nor for the values.
    other = states.copy()
    other[:, 2] += 5.0
    other[:, M + 3 * K : M + 4 * K] -= 3.0
    with torch.no_grad():
        ta, tb = torch.from_numpy(states), torch.from_numpy(other)
        torch.testing.assert_close(agent.rb_level.value(tb), agent.rb_level.value(ta))
        torch.testing.assert_close(
            agent.rb_level.logits(tb)[:, :2], agent.rb_level.logits(ta)[:, :2]
        )
        states[:, 2 * M + M * K : 3 * M + M * K] = 0.0
        none = torch.from_numpy(states)
        assert torch.isfinite(agent.rb_level.logits(none)).all()
        assert torch.isfinite(agent.rb_level.value(none)).all()


def test_set_agent_draws_nothing_from_the_global_rngs():
    torch_state = torch.random.get_rng_state()
    a = HPPOAgent(3 * M + M * K + 1, M, K, P, HPPOConfig(network="set", seed=4))
    b = HPPOAgent(3 * M + M * K + 1, M, K, P, HPPOConfig(network="set", seed=4))
    assert torch.equal(torch.random.get_rng_state(), torch_state)
    assert_same_parameters(a, b)


def test_set_agent_checkpoints_round_trip(trained, tmp_path: Path):
    agent = trained.agents["set"]
    loaded = HPPOAgent.load(agent.save(tmp_path / "set.pt"))
    assert loaded.config == agent.config and loaded.config.network == "set"
    np.testing.assert_array_equal(
        loaded.act(trained.states, greedy=True), agent.act(trained.states, greedy=True)
    )
    resumed = HPPOAgent.load_training_state(agent.save_training_state(tmp_path / "state.pt"))
    assert_same_parameters(agent, resumed)
    assert torch.equal(resumed.generator.get_state(), agent.generator.get_state())
    moments = resumed.power_level.actor_optimizer.state_dict()["state"]
    for key, value in agent.power_level.actor_optimizer.state_dict()["state"].items():
        assert torch.equal(moments[key]["exp_avg_sq"], value["exp_avg_sq"])


def test_files_saved_before_the_network_field_load_as_mlp(tmp_path: Path):
    # Policies trained before the field existed hold no "network" in their config.
    payload = torch.load(PAPER_POLICY, map_location="cpu", weights_only=True)
    payload["config"].pop("network", None)
    old = tmp_path / "before_the_field.pt"
    torch.save(payload, old)
    loaded = HPPOAgent.load(old)
    assert loaded.config.network == "mlp"
    assert_same_parameters(HPPOAgent.load(PAPER_POLICY), loaded)


def test_the_shipped_policy_is_the_set_network_and_the_papers_agent_beside_it():
    assert HPPOAgent.load(DEFAULT_POLICY).config.network == "set"
    paper = HPPOAgent.load(PAPER_POLICY)
    assert paper.config.network == "mlp" and paper.config.hidden_sizes == (500, 250, 125)
    assert paper.config.update_every_episodes == 10 and paper.config.actor_lr == 1e-4


def test_unknown_network_is_one_clear_config_error(tmp_path: Path, capsys):
    with pytest.raises(ConfigError, match=r"hppo.network='sets': unknown; known: mlp, set"):
        HPPOConfig(network="sets")
    with pytest.raises(ValueError, match="network 'set' reads the s_eta layout"):
        HPPOAgent(4, 2, 2, 2, HPPOConfig(network="set"))
    code = main(["train", "--data", str(tmp_path), "--hppo", "network=sets"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "hppo.network='sets'" in err[0]


def test_train_with_hppo_network_set_end_to_end(tiny_recording, untrained_detector_path, tmp_path):
    config = tmp_path / "quick.toml"
    config.write_text(QUICK_TOML)
    out = tmp_path / "set.pt"
    code = main(
        [
            "train",
            "--data",
            str(tiny_recording),
            "--config",
            str(config),
            "--weights",
            str(untrained_detector_path),
            "--episodes",
            "4",
            "--envs",
            "2",
            "--val-every",
            "4",
            "--val-frames",
            "2",
            "--test-frames",
            "3",
            "--hppo",
            "network=set",
            "--hppo",
            "update_every_episodes=2",
            "--out",
            str(out),
            "--log-dir",
            str(tmp_path / "logs"),
        ]
    )
    assert code == 0
    agent = HPPOAgent.load(out)
    assert agent.config.network == "set"
    assert HPPOAgent.load_training_state(tmp_path / "logs" / "training_state.pt").updates_done == 2
