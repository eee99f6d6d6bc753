"""HPPO: GAE by hand, toy allocation problems with known optima, determinism, checkpoints."""

from __future__ import annotations

import itertools
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from same_weights import assert_same_parameters, parameters

from racooper_sumo.config import ConfigError
from racooper_sumo.rl.allocators import NO_RB, Allocation
from racooper_sumo.rl.hppo import (
    EpisodeRecord,
    HPPOAgent,
    HPPOAllocator,
    HPPOConfig,
    UpdateStats,
    as_vector_env,
    compute_gae,
    power_level_state,
    train_hppo,
)

NUM_LINKS, NUM_RBS, NUM_POWERS, HORIZON, OBS_DIM = 2, 2, 2, 5, 4
SUB_OPTIMAL_GAP = 0.05
"""A greedy step counts as optimal when its reward is within this of the known optimum (1)."""

# Small networks and faster learning rates than Table II, so the toys train in seconds.
FAST = HPPOConfig(
    hidden_sizes=(64, 64),
    actor_lr=2e-3,
    critic_lr=3e-3,
    update_every_episodes=16,
    seed=3,
)


pytestmark = pytest.mark.usefixtures("single_torch_thread")


class ToyAllocationEnv(gymnasium.Env):
    """M=2 links, K=2 RBs, P=2 powers, 5 steps per episode; s_eta depends on the step only.

    Rewards (mean over links, optimum 1):
    - ``interference``: a link on an RB of its own earns 1 at power 0 and 0.4 at power 1; a link
      sharing its RB earns 0.3 of that. Optimum: different RBs, both at power 0.
    - ``rb_power``: a link earns 1 only for (rb=0, power=1) or (rb=1, power=0); both RBs are
      equally good, so the best power is a function of the chosen RB.
    - ``constant``: 1 every step (for the bootstrap test).
    """

    metadata: dict = {}

    def __init__(
        self, reward: str = "interference", terminate: bool = False, constant_obs: bool = False
    ) -> None:
        self.reward_kind = reward
        self.terminate = terminate
        self.constant_obs = constant_obs
        self.observation_space = gymnasium.spaces.Box(-1.0, 1.0, (OBS_DIM,), np.float32)
        self.action_space = gymnasium.spaces.MultiDiscrete(
            [NUM_RBS] * NUM_LINKS + [NUM_POWERS] * NUM_LINKS
        )
        self.t = 0

    def _obs(self) -> np.ndarray:
        phase = 0.0 if self.constant_obs else self.t / HORIZON
        return np.array([phase, 1.0, -0.5, 0.25], dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        action = np.asarray(action)
        reward = toy_reward(self.reward_kind, action[:NUM_LINKS], action[NUM_LINKS:])
        self.t += 1
        end = self.t >= HORIZON
        info = {"reward_terms": {"rate": reward}}
        return self._obs(), reward, end and self.terminate, end and not self.terminate, info


def toy_reward(kind: str, rb: np.ndarray, power: np.ndarray) -> float:
    if kind == "constant":
        return 1.0
    if kind == "rb_power":
        return float(np.mean(power == 1 - rb))
    shared = np.array([np.sum(rb == rb[m]) > 1 for m in range(NUM_LINKS)])
    per_link = np.where(power == 0, 1.0, 0.4) * np.where(shared, 0.3, 1.0)
    return float(per_link.mean())


class BatchedToyVecEnv:
    """The toy as one natively batched vector env: same-step autoreset, stacked final_obs,
    and (like the project's batched env) the last step's info in ``infos`` itself."""

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int, reward: str = "interference") -> None:
        self.num_envs = num_envs
        self.reward_kind = reward
        self.single_observation_space = ToyAllocationEnv().observation_space
        self.single_action_space = ToyAllocationEnv().action_space
        self.t = np.zeros(num_envs, dtype=np.int64)

    def _obs(self) -> np.ndarray:
        obs = np.tile(np.array([0.0, 1.0, -0.5, 0.25], np.float32), (self.num_envs, 1))
        obs[:, 0] = self.t / HORIZON
        return obs

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.t[:] = 0
        return self._obs(), {}

    def step(self, actions: np.ndarray):
        rewards = np.array(
            [toy_reward(self.reward_kind, a[:NUM_LINKS], a[NUM_LINKS:]) for a in actions]
        )
        self.t += 1
        truncated = self.t >= HORIZON
        final_obs = self._obs()
        self.t[truncated] = 0
        infos = {"reward_terms": {"rate": rewards}, "final_obs": final_obs}
        return self._obs(), rewards, np.zeros(self.num_envs, bool), truncated, infos


def toy_vec_env(num_envs: int = 8, **kwargs) -> SyncVectorEnv:
    return SyncVectorEnv(
        [lambda: ToyAllocationEnv(**kwargs) for _ in range(num_envs)],
        autoreset_mode=AutoresetMode.SAME_STEP,
    )


def new_agent(config: HPPOConfig = FAST) -> HPPOAgent:
    env = ToyAllocationEnv()
    return HPPOAgent.from_spaces(env.observation_space, env.action_space, config)


def episode_obs() -> np.ndarray:
    """The observations of one toy episode's decision steps. Shape [HORIZON, OBS_DIM]."""
    env = ToyAllocationEnv()
    obs, _ = env.reset()
    rows = [obs]
    for _ in range(HORIZON - 1):
        obs, *_ = env.step(env.action_space.sample())
        rows.append(obs)
    return np.stack(rows)


# --- GAE -------------------------------------------------------------------------------------


def test_gae_matches_hand_computation_with_termination_and_truncation():
    gamma, lam, c, c_final, c_cut = 0.9, 0.8, 0.5, 2.0, -1.0
    rewards = np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 2.0], [3.0, 3.0, 3.0]])
    values = np.full((3, 3), c)
    # Env 0 terminates at t=2; env 1 is truncated at t=2 (critic says c_final at the last obs);
    # env 2 is truncated at t=0, starts a new episode at t=1, still running at the cut.
    terminated = np.array([[0, 0, 0], [0, 0, 0], [1, 0, 0]], dtype=bool)
    dones = np.array([[0, 0, 1], [0, 0, 0], [1, 1, 0]], dtype=bool)
    next_values = np.array([[c, c, c_final], [c, c, c], [0.0, c_final, c_cut]])

    gae = compute_gae(rewards, values, next_values, terminated, dones, gamma, lam)

    def chain(deltas):
        out, running = [], 0.0
        for d in reversed(deltas):
            running = d + gamma * lam * running
            out.append(running)
        return out[::-1]

    term = chain([1 + gamma * c - c, 2 + gamma * c - c, 3 - c])
    trunc = chain([1 + gamma * c - c, 2 + gamma * c - c, 3 + gamma * c_final - c])
    first = [1 + gamma * c_final - c]
    second = chain([2 + gamma * c - c, 3 + gamma * c_cut - c])
    expected = np.array([term, trunc, first + second]).T
    np.testing.assert_allclose(gae.advantages, expected, rtol=1e-12)
    np.testing.assert_allclose(gae.returns, expected + c, rtol=1e-12)


def test_rollout_gae_bootstraps_a_truncation_from_its_own_last_state():
    """One env, episode A truncated at t=1 (its last state's value 5), episode B from t=2 on,
    cut after t=2 (value 7 there): A's TD target at t=1 is r + gamma 5, never B's first value."""
    from types import SimpleNamespace

    from racooper_sumo.rl.ppo import level_gae

    gamma, lam = 0.9, 0.8
    values = torch.tensor([[1.0], [2.0], [-3.0]])
    boot = torch.tensor([[0.0], [5.0], [0.0]])
    at_cut = torch.tensor([7.0])
    rewards = np.array([[1.0], [2.0], [4.0]])
    dones = np.array([[False], [True], [False]])
    batch = SimpleNamespace(rewards=rewards, terminated=np.zeros((3, 1), bool), dones=dones)
    cfg = HPPOConfig(gamma=gamma, gae_lambda=lam)
    advantages, returns = level_gae(batch, values, boot, at_cut, cfg)
    delta1 = 2.0 + gamma * 5.0 - 2.0
    delta0 = 1.0 + gamma * 2.0 - 1.0
    delta2 = 4.0 + gamma * 7.0 + 3.0
    want = np.array([delta0 + gamma * lam * delta1, delta1, delta2])
    np.testing.assert_allclose(advantages[:, 0].numpy(), want, rtol=1e-6)
    np.testing.assert_allclose(returns[:, 0].numpy(), want + values[:, 0].numpy(), rtol=1e-6)


@pytest.mark.parametrize("terminate", [False, True])
def test_truncation_bootstraps_and_termination_does_not(terminate):
    # Constant s_eta and reward 1, gamma 0.5: when episodes are truncated every TD target is
    # 1 + 0.5 V, so V -> 2; when they terminate after 5 steps the targets average below 2.
    config = HPPOConfig(hidden_sizes=(32,), critic_lr=1e-2, gamma=0.5, update_every_episodes=16)
    agent = new_agent(config)
    env = toy_vec_env(reward="constant", terminate=terminate, constant_obs=True)
    train_hppo(agent, env, total_episodes=320)
    obs = torch.from_numpy(ToyAllocationEnv(constant_obs=True).reset()[0][None])
    with torch.no_grad():
        value_rb = agent.rb_level.value(obs).item()
        rb = agent.act(obs.numpy(), greedy=True)[:, :NUM_LINKS]
        s_p = power_level_state(obs, torch.from_numpy(rb), NUM_RBS)
        value_power = agent.power_level.value(s_p).item()
    for value in (value_rb, value_power):
        if terminate:
            assert 1.3 < value < 1.85
        else:
            assert value == pytest.approx(2.0, abs=0.1)


# --- Learning the toys ------------------------------------------------------------------------


def test_learns_the_interference_toy_optimum():
    agent = new_agent()
    history = train_hppo(agent, toy_vec_env(8), total_episodes=480)
    actions = agent.act(episode_obs(), greedy=True)
    rewards = [toy_reward("interference", a[:NUM_LINKS], a[NUM_LINKS:]) for a in actions]
    assert min(rewards) > 1.0 - SUB_OPTIMAL_GAP, actions
    assert history[-1].mean_episode_return > history[0].mean_episode_return


def test_power_level_learns_the_power_that_fits_the_chosen_rb():
    agent = new_agent()
    train_hppo(agent, toy_vec_env(8, reward="rb_power"), total_episodes=720)
    obs = torch.from_numpy(episode_obs())
    # Every RB combination forced on the power level: its greedy power must follow the RB.
    for combo in itertools.product(range(NUM_RBS), repeat=NUM_LINKS):
        rb = torch.tensor(combo).expand(len(obs), NUM_LINKS)
        with torch.no_grad():
            power = agent.power_level.logits(power_level_state(obs, rb, NUM_RBS)).argmax(-1)
        np.testing.assert_array_equal(power.numpy(), 1 - rb.numpy(), err_msg=f"rb={combo}")
    actions = agent.act(obs.numpy(), greedy=True)
    assert all(toy_reward("rb_power", a[:NUM_LINKS], a[NUM_LINKS:]) == 1.0 for a in actions)


# --- Determinism and checkpoints -------------------------------------------------------------


def test_same_seed_gives_identical_actions_and_parameters():
    torch_state, numpy_state = torch.random.get_rng_state(), np.random.get_state()
    a, b = new_agent(), new_agent()
    assert_same_parameters(a, b)
    obs = np.random.default_rng(0).uniform(-1, 1, (16, OBS_DIM)).astype(np.float32)
    np.testing.assert_array_equal(a.act(obs), b.act(obs))
    train_hppo(a, toy_vec_env(4), total_episodes=32)
    train_hppo(b, toy_vec_env(4), total_episodes=32)
    assert_same_parameters(a, b)
    np.testing.assert_array_equal(a.act(obs), b.act(obs))
    # Everything came from the agents' own generators: the global RNGs were never drawn.
    assert torch.equal(torch.random.get_rng_state(), torch_state)
    assert np.random.get_state()[1].tolist() == numpy_state[1].tolist()
    other = new_agent(HPPOConfig(hidden_sizes=(64, 64), seed=4))
    assert not torch.equal(
        parameters(a)["rb_level.actor.net.0.weight"],
        parameters(other)["rb_level.actor.net.0.weight"],
    )


@pytest.mark.parametrize("torch_threads", [1, 2])
def test_two_cores_update_both_levels_at_once_to_the_same_numbers(monkeypatch, torch_threads):
    import threading

    import racooper_sumo.rl.ppo as ppo

    update, threads = ppo.ppo_update, []

    def recording_update(*args, **kwargs):
        threads.append(threading.current_thread() is threading.main_thread())
        return update(*args, **kwargs)

    monkeypatch.setattr(ppo, "ppo_update", recording_update)
    monkeypatch.setattr(ppo, "cores_available", lambda: 2)
    torch.set_num_threads(torch_threads)  # the fixture restores one thread
    together = new_agent()
    stats_together = train_hppo(together, toy_vec_env(4), total_episodes=32)
    # Two updates, each with one level's update on a second thread (the order is either).
    assert sorted(threads) == [False, False, True, True]
    monkeypatch.setattr(ppo, "cores_available", lambda: 1)
    threads.clear()
    alone = new_agent()
    stats_alone = train_hppo(alone, toy_vec_env(4), total_episodes=32)
    assert threads == [True] * 4
    assert_same_parameters(together, alone)
    assert stats_together == stats_alone
    assert torch.equal(together.generator.get_state(), alone.generator.get_state())


def test_save_load_round_trip_gives_identical_greedy_actions(tmp_path: Path):
    agent = new_agent()
    train_hppo(agent, toy_vec_env(4), total_episodes=32)
    path = agent.save(tmp_path / "agent.pt")
    loaded = HPPOAgent.load(path)
    assert loaded.config == agent.config
    assert (loaded.obs_dim, loaded.num_links, loaded.num_rbs, loaded.num_powers) == (
        OBS_DIM,
        NUM_LINKS,
        NUM_RBS,
        NUM_POWERS,
    )
    obs = np.random.default_rng(1).uniform(-1, 1, (64, OBS_DIM)).astype(np.float32)
    np.testing.assert_array_equal(loaded.act(obs, greedy=True), agent.act(obs, greedy=True))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["agent.pt"]
    with pytest.raises(ValueError, match="save_training_state"):
        HPPOAgent.load_training_state(path)


def test_training_resume_continues_deterministically(tmp_path: Path):
    # 8 envs x 5-step episodes, an update every 16 episodes: every update falls on an episode
    # boundary of all envs, so resetting the (deterministic) toy on resume changes nothing.
    straight = new_agent()
    straight_history = train_hppo(straight, toy_vec_env(8), total_episodes=64)
    assert len(straight_history) == 4

    continued = new_agent()
    env = toy_vec_env(8)
    train_hppo(continued, env, total_episodes=32)
    train_hppo(continued, env, total_episodes=64)
    assert_same_parameters(straight, continued)

    halfway = new_agent()
    env = toy_vec_env(8)
    first = train_hppo(halfway, env, total_episodes=32)
    path = halfway.save_training_state(tmp_path / "state.pt")
    resumed = HPPOAgent.load_training_state(path)
    second = train_hppo(resumed, env, total_episodes=64)
    assert_same_parameters(straight, resumed, atol=1e-6)
    assert [s.update for s in first + second] == [1, 2, 3, 4]
    assert (resumed.episodes_done, resumed.updates_done, resumed.env_steps) == (
        straight.episodes_done,
        straight.updates_done,
        straight.env_steps,
    )
    for s, r in zip(straight_history, first + second, strict=True):
        assert s.rb.policy_loss == pytest.approx(r.rb.policy_loss, abs=1e-6)
        assert s.power.value_loss == pytest.approx(r.power.value_loss, abs=1e-6)


# --- Environment plumbing --------------------------------------------------------------------


def test_toy_env_honours_the_gymnasium_contract():
    check_env(ToyAllocationEnv(), skip_render_check=True)


def test_native_batched_env_trains_like_sync_vector_env():
    a, b = new_agent(), new_agent()
    train_hppo(a, toy_vec_env(4), total_episodes=32)
    records: list[EpisodeRecord] = []
    train_hppo(b, BatchedToyVecEnv(4), total_episodes=32, on_episode=records.append)
    assert_same_parameters(a, b)
    assert len(records) == 32
    for record in records:
        assert record.reward_terms["rate"] == pytest.approx(record.episode_return)


def test_single_env_adapter_reports_episodes_and_reward_terms():
    agent = new_agent(HPPOConfig(hidden_sizes=(16,), update_every_episodes=3))
    records: list[EpisodeRecord] = []
    updates: list[UpdateStats] = []
    history = train_hppo(
        agent,
        as_vector_env(ToyAllocationEnv()),
        total_episodes=6,
        on_update=updates.append,
        on_episode=records.append,
    )
    assert updates == history and len(history) == 2
    assert [r.episode for r in records] == list(range(6))
    assert all(r.length == HORIZON and r.env_index == 0 for r in records)
    for record in records:
        assert record.reward_terms["rate"] == pytest.approx(record.episode_return)
    row = history[-1].as_dict()
    assert row["episodes"] == 6 and row["env_steps"] == 6 * HORIZON
    for level in ("rb", "power"):
        for key in ("policy_loss", "value_loss", "entropy", "approx_kl", "clip_fraction"):
            assert np.isfinite(row[f"{level}/{key}"])


def test_next_step_autoreset_is_refused():
    env = SyncVectorEnv([ToyAllocationEnv])
    with pytest.raises(ValueError, match="SAME_STEP"):
        train_hppo(new_agent(), env, total_episodes=1)
    with pytest.raises(TypeError, match="as_vector_env"):
        train_hppo(new_agent(), ToyAllocationEnv(), total_episodes=1)


def test_allocator_is_greedy_and_silences_padded_links():
    agent = new_agent()
    allocator = HPPOAllocator(agent)
    assert allocator.name == "racooper"
    allocator.reset(np.random.default_rng(0))
    obs = episode_obs()[2]
    allocation = allocator.allocate_obs(obs)
    assert isinstance(allocation, Allocation)
    greedy = agent.act(obs[None], greedy=True)[0]
    np.testing.assert_array_equal(allocation.rb_index, greedy[:NUM_LINKS])
    np.testing.assert_array_equal(allocation.power_index, greedy[NUM_LINKS:])
    masked = allocator.allocate_obs(obs, link_mask=np.array([True, False]))
    assert masked.rb_index[1] == NO_RB and masked.rb_index[0] == greedy[0]


def test_config_defaults_follow_table_ii_and_bad_values_are_refused():
    config = HPPOConfig()
    assert config.hidden_sizes == (500, 250, 125)
    assert (config.actor_lr, config.critic_lr, config.clip_epsilon) == (1e-4, 3e-4, 0.2)
    assert config.update_every_episodes == 10
    with pytest.raises(ConfigError, match="clip_epsilon"):
        HPPOConfig(clip_epsilon=0.0)
    with pytest.raises(ConfigError, match="hidden_sizes"):
        HPPOConfig(hidden_sizes=())
    with pytest.raises(ValueError, match=r"expected \[N, 4\]"):
        new_agent().act(np.zeros(OBS_DIM, np.float32))


def test_presets_paper_is_table_ii_and_large_batch_changes_only_its_fields():
    import dataclasses

    from racooper_sumo.rl.hppo import HPPO_PRESETS, hppo_preset

    assert hppo_preset("paper") == HPPOConfig()
    large = dataclasses.asdict(hppo_preset("large_batch", seed=3))
    paper = dataclasses.asdict(HPPOConfig(seed=3))
    changed = {k for k in large if large[k] != paper[k]}
    assert changed == set(HPPO_PRESETS["large_batch"])
    assert hppo_preset("large_batch").update_every_episodes * 40 == 2000  # transitions/update
    assert hppo_preset("paper", gamma=0.5).gamma == 0.5
    with pytest.raises(ConfigError, match="unknown; known: paper, large_batch"):
        hppo_preset("fast")


def test_cli_presets_are_the_library_presets():
    """The CLI lists the presets without importing torch at start-up; keep the two in step."""
    from racooper_sumo.cli import build_parser
    from racooper_sumo.rl.hppo import DEFAULT_PRESET, HPPO_PRESETS

    train = build_parser()._subparsers._group_actions[0].choices["train"]
    preset = next(a for a in train._actions if a.dest == "preset")
    assert set(preset.choices) == set(HPPO_PRESETS)
    assert preset.default == DEFAULT_PRESET
