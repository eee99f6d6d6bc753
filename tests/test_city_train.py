"""One set of HPPO weights trained on every RSU of a city: `city.CityVectorEnv` (an RSU whose
period ends early waits, and the learner trains on none of its waiting rows) and ``train
--rsu-junction`` live on the grid."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces

from racooper_sumo.city import CityVectorEnv
from racooper_sumo.cli import main
from racooper_sumo.rl.hppo import HPPOAgent, hppo_preset
from racooper_sumo.rl.ppo import train_hppo

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"
M, K, P = 4, 2, 3
OBS_DIM = 3 * M + M * K + 1


class TwoRSUs:
    """A hand-made city of two agents in PettingZoo's parallel form: ``short`` terminates
    after ``short_steps`` steps, ``long`` is truncated after ``long_steps``; the reward of a
    step is 1 + the agent's first RB choice, and every action is logged."""

    def __init__(self, short_steps: int = 2, long_steps: int = 5) -> None:
        self.possible_agents = ["long", "short"]
        self.agents: list[str] = []
        self.limits = {"long": long_steps, "short": short_steps}
        self.actions: list[dict[str, np.ndarray]] = []
        self.periods = 0
        self._t = 0

    def observation_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-10.0, 10.0, (OBS_DIM,), np.float32)

    def action_space(self, agent: str) -> spaces.MultiDiscrete:
        return spaces.MultiDiscrete([K] * M + [P] * M)

    def _obs(self) -> dict[str, np.ndarray]:
        return {
            a: np.full(OBS_DIM, (self.periods * 10 + self._t) / 100 + r, np.float32)
            for r, a in enumerate(self.possible_agents)
            if a in self.agents
        }

    def reset(self, seed=None, options=None):
        self.periods += 1
        self._t = 0
        self.agents = list(self.possible_agents)
        return self._obs(), {a: {} for a in self.agents}

    def step(self, actions):
        self.actions.append({a: np.array(v) for a, v in actions.items()})
        self._t += 1
        live = list(self.agents)
        rewards = {a: 1.0 + float(actions[a][0]) for a in live}
        ended = {a: self._t >= self.limits[a] for a in live}
        terminations = {a: ended[a] and a == "short" for a in live}
        truncations = {a: ended[a] and a == "long" for a in live}
        infos = {a: {"reward_terms": {"rate": 1.0, "det_loss_drop": 0.0}} for a in live}
        obs = self._obs()
        self.agents = [a for a in live if not ended[a]]
        return obs, rewards, terminations, truncations, infos

    def close(self) -> None:
        self.agents = []


def test_an_rsu_whose_period_ended_waits_for_the_others():
    city = TwoRSUs(short_steps=2, long_steps=5)
    env = CityVectorEnv(city)
    assert env.num_envs == 2
    obs, _ = env.reset(seed=0)
    assert obs.shape == (2, OBS_DIM)
    actions = np.zeros((2, 2 * M), dtype=np.int64)
    actions[:, 0] = [1, 0]
    waiting, terminated, rewards = [], [], []
    for _ in range(5):
        obs, reward, term, trunc, infos = env.step(actions)
        waiting.append(infos["waiting"].tolist())
        terminated.append(term.tolist())
        rewards.append(reward.tolist())
    # `short` terminates at its 2nd step, then waits 3 steps with no action and reward 0.
    assert terminated == [[False, False], [False, True], [False, False], [False, False]] + [
        [False, False]
    ]
    assert waiting == [[False, False]] * 2 + [[False, True]] * 3
    assert rewards == [[2.0, 1.0]] * 2 + [[2.0, 0.0]] * 3
    assert [sorted(a) for a in city.actions] == [["long", "short"]] * 2 + [["long"]] * 3
    # `long` is truncated at step 5: the next period starts at both RSUs in the same step.
    assert trunc.tolist() == [True, False] and "final_obs" in infos
    assert city.periods == 2
    np.testing.assert_allclose(infos["final_obs"][0], 0.15)  # period 1, step 5, row 0
    np.testing.assert_allclose(obs[:, 0], [0.20, 1.20])  # period 2, step 0


def test_the_learner_trains_on_no_waiting_row(monkeypatch):
    import racooper_sumo.rl.ppo as ppo

    batches: list[int] = []
    update = ppo.ppo_update

    def counting_update(level, states, *args, **kwargs):
        batches.append(len(states))
        return update(level, states, *args, **kwargs)

    monkeypatch.setattr(ppo, "ppo_update", counting_update)
    env = CityVectorEnv(TwoRSUs(short_steps=1, long_steps=4))
    config = hppo_preset("paper", seed=0, update_every_episodes=4)
    agent = HPPOAgent.from_spaces(env.single_observation_space, env.single_action_space, config)
    stats = train_hppo(agent, env, total_episodes=4)
    # Two periods of 4 vector steps: `long` steps 4 times, `short` once and then waits 3 steps.
    assert agent.episodes_done == 4 and agent.env_steps == 2 * (4 + 1)
    assert batches == [10, 10]  # each level's batch: the 10 real steps, no waiting row
    assert sorted(len(s.episode_returns) for s in stats) == [4]


@pytest.mark.slow
def test_train_live_on_two_rsus_of_the_grid(tmp_path, capsys):
    config = _small_city_toml(tmp_path)
    out, logs = tmp_path / "city.pt", tmp_path / "logs"
    argv = ["train", "--net", str(GRID_NET), "--rsu-junction", "N,NE", "--config", str(config)]
    argv += ["--episodes", "4", "--val-every", "4", "--val-periods", "1"]
    assert main([*argv, "--out", str(out), "--log-dir", str(logs)]) == 0
    printed = capsys.readouterr().out
    assert "live on 2 RSUs" in printed and "trained 4 episodes" in printed
    assert HPPOAgent.load(out).dims.obs_dim == OBS_DIM
    state = HPPOAgent.load_training_state(logs / "training_state.pt")
    assert state.episodes_done == 4 and state.env_steps <= 4 * 10  # 2 periods of 10 steps
    rows = (logs / "validation.csv").read_text().strip().splitlines()
    assert len(rows) == 2 and rows[1].startswith("4,")


def _small_city_toml(tmp_path: Path) -> Path:
    """`SMALL_CITY` as a ``--config`` file."""
    path = tmp_path / "city.toml"
    path.write_text(
        "".join(
            f"[{section}]\n" + "".join(f"{k} = {v}\n" for k, v in values.items())
            for section, values in SMALL_CITY.items()
        )
    )
    return path


SMALL_CITY = {
    "traffic": {"warmup_s": 60.0},
    "timing": {"period_ms": 50},
    "perception": {"grid_half_extent_m": 32.0},
    "features": {"grid_cells_x": 32, "grid_cells_y": 32},
}


def _steps(env, seed: int, steps: int) -> list:
    """What ``env`` (cities of two RSUs) returns over ``steps`` steps from ``reset(seed)``
    under fixed actions."""
    obs, _ = env.reset(seed=seed)
    out = [obs]
    per_city = np.random.default_rng(7).integers(0, [K] * M + [P] * M, (steps, 2, 2 * M))
    actions = np.tile(per_city, (1, env.num_envs // 2, 1))  # every city's two RSUs alike
    for t in range(steps):
        obs, reward, terminated, truncated, infos = env.step(actions[t])
        out += [obs, reward, terminated, truncated, infos["waiting"]]
        out += [infos["reward_terms"]["rate"], infos["reward_terms"]["det_loss_drop"]]
        out.append(infos.get("final_obs", np.zeros(0)))
    return out


@pytest.mark.slow
def test_cities_on_ray_workers_equal_the_city_in_this_process():
    """One city on a Ray worker equals the city stepped here bit for bit, across a period's
    end (10 steps of 5 ms); with two cities the first city's rows are again the same and the
    second city, reset from its own seed, sees other traffic."""
    ray = pytest.importorskip("ray")
    import torch

    from racooper_sumo.city import CityParallelEnv
    from racooper_sumo.city_training import CitiesVectorEnv, city_seed, start_city_workers
    from racooper_sumo.config import SimConfig, with_overrides

    config = with_overrides(SimConfig(), SMALL_CITY)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as on a worker: one Ray CPU
    try:
        here = CityVectorEnv(CityParallelEnv(GRID_NET, config, "N,NE"))
        expected = _steps(here, seed=3, steps=12)
        here.close()
    finally:
        torch.set_num_threads(threads)
    assert expected[8 * 9 + 8].shape == (2, OBS_DIM)  # the 10th step ended the period
    workers = start_city_workers(2, GRID_NET, config, "N,NE")
    try:
        one = CitiesVectorEnv(workers[:1])
        assert one.num_envs == 2 and one.rows == [2]
        for got, want in zip(_steps(one, seed=3, steps=12), expected, strict=True):
            np.testing.assert_array_equal(got, want)
        two = CitiesVectorEnv(workers)
        assert two.num_envs == 4 and city_seed(3, 0) == 3 and city_seed(3, 1) != 3
        both = _steps(two, seed=3, steps=12)
        for got, want in zip(both, expected, strict=True):
            if got.ndim and got.shape[0] == 4:
                np.testing.assert_array_equal(got[:2], want)
        assert not np.array_equal(both[0][2:], both[0][:2])
    finally:
        for worker in workers:
            ray.kill(worker)
        ray.shutdown()


@pytest.mark.slow
def test_train_two_cities_on_local_ray(tmp_path, capsys):
    pytest.importorskip("ray")
    import ray

    config = _small_city_toml(tmp_path)
    out, logs = tmp_path / "city.pt", tmp_path / "logs"
    argv = ["train", "--net", str(GRID_NET), "--rsu-junction", "N,NE", "--config", str(config)]
    argv += ["--episodes", "8", "--val-every", "8", "--val-periods", "1", "--cities", "2"]
    try:
        assert main([*argv, "--backend", "ray", "--out", str(out), "--log-dir", str(logs)]) == 0
    finally:
        ray.shutdown()
    printed = capsys.readouterr().out
    assert "2 cities on Ray workers" in printed and "trained 8 episodes" in printed
    state = HPPOAgent.load_training_state(logs / "training_state.pt")
    # One step of the two cities is 4 rows: 8 episodes of 10 steps are one period of each.
    assert state.episodes_done == 8 and state.env_steps <= 8 * 10
    assert HPPOAgent.load(out).dims.obs_dim == OBS_DIM


def test_more_cities_need_ray(capsys):
    argv = ["train", "--net", str(GRID_NET), "--rsu-junction", "N,NE", "--cities", "2"]
    assert main([*argv, "--episodes", "8"]) != 0
    err = capsys.readouterr().err
    assert "--cities 2" in err and "--backend ray" in err and "Traceback" not in err
    argv = ["train", "--data", "somewhere", "--backend", "ray"]
    assert main(argv) != 0
    assert "a recording trains in this process" in capsys.readouterr().err
