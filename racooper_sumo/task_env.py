"""A named task as one gymnasium environment: ``racooper_sumo/RACooper-<Name>-v0``.

A task at one RSU (``default``, ``paper``) is `rl.env.RACooperEnv` live on the task's net with
the task's configuration. A city task (``city``: ``rsu_junction`` ``all`` or a comma list) is
`CityCentralEnv`: every RSU of the city's `city.CityParallelEnv` under one central allocator,
so the city is a single-agent environment too (its ``parallel_env`` stays the multi-agent
form). ``gymnasium.make(id, overrides={...})`` applies nested SimConfig overrides over the
task's configuration, ``config=`` replaces it; other keywords go to the environment.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from racooper_sumo.config import SimConfig, with_overrides
from racooper_sumo.scenario import ALL_RSU_JUNCTIONS, names_city
from racooper_sumo.tasks import load_task


def make_task_env(
    task: str,
    config: SimConfig | None = None,
    overrides: dict | None = None,
    **kwargs: Any,
) -> gym.Env:
    """The environment of task ``task`` (see the module docstring)."""
    named = load_task(task)
    config = config if config is not None else named.config()
    if overrides:
        config = with_overrides(config, overrides)
    if names_city(named.rsu_junction):
        kwargs.setdefault("rsu_junction", named.rsu_junction)
        return CityCentralEnv(named.net, config=config, **kwargs)
    from racooper_sumo.rl.env import RACooperEnv

    kwargs.setdefault("source", named.net)
    return RACooperEnv(config, **kwargs)


class CityCentralEnv(gym.Env):
    """The RSUs of a city (`city.CityParallelEnv`, one SUMO run) under one allocator.

    Observation: the R RSUs' s_eta (Eq. 20, `rl.env`'s layout) one after the other, float32
    [R * (3M + MK + 1)], RSU-major in ``rsu_ids`` order; an RSU whose period is over keeps its
    last observation. Action: MultiDiscrete, R blocks of [K] * M + [P] * M (each RSU's RBs,
    then its power levels); a finished RSU's block is ignored. Reward: the sum over the RSUs
    still in the period of their Eq. (21) rewards, with the summed unweighted terms in
    ``info["reward_terms"]`` and the per-RSU rewards in ``info["rsu_rewards"]`` (R,). The
    episode is one period: it ends when every RSU's period is over, ``truncated`` when the T
    steps ran out for any RSU, else ``terminated`` (every CAV of the city had nothing left).
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        net: str | Path,
        config: SimConfig | None = None,
        rsu_junction: str = ALL_RSU_JUNCTIONS,
        detector_path: str | Path | None = None,
        seed: int | None = None,
    ) -> None:
        super().__init__()
        from racooper_sumo.city import CityParallelEnv

        self.city = CityParallelEnv(
            net, config=config, rsu_junction=rsu_junction, detector_path=detector_path, seed=seed
        )
        self.rsu_ids = tuple(self.city.possible_agents)
        single_obs = self.city.observation_space(self.rsu_ids[0])
        single_action = self.city.action_space(self.rsu_ids[0])
        self._obs_size = single_obs.shape[0]
        self._action_size = len(single_action.nvec)
        count = len(self.rsu_ids)
        self.observation_space = spaces.Box(
            float(single_obs.low.min()),
            float(single_obs.high.max()),
            (count * self._obs_size,),
            np.float32,
        )
        self.action_space = spaces.MultiDiscrete(np.tile(single_action.nvec, count))
        self._obs = np.zeros((count, self._obs_size), np.float32)

    def _stack(self, observations: dict[str, np.ndarray]) -> np.ndarray:
        for r, rsu in enumerate(self.rsu_ids):
            if rsu in observations:
                self._obs[r] = observations[rsu]
        return self._obs.reshape(-1).copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        observations, infos = self.city.reset(seed=seed, options=options)
        self._obs[:] = 0.0
        handovers = np.array([infos[rsu]["handovers"] for rsu in self.rsu_ids])
        return self._stack(observations), {"handovers": handovers}

    def step(self, action):
        actions = np.asarray(action, dtype=np.int64).reshape(len(self.rsu_ids), self._action_size)
        live = set(self.city.agents)
        observations, rewards, terminations, truncations, infos = self.city.step(
            {rsu: actions[r] for r, rsu in enumerate(self.rsu_ids) if rsu in live}
        )
        count = len(self.rsu_ids)
        rsu_rewards, rate, drop = np.zeros(count), np.zeros(count), np.zeros(count)
        det_loss = np.full(count, np.nan)
        for r, rsu in enumerate(self.rsu_ids):
            if rsu in rewards:
                rsu_rewards[r] = rewards[rsu]
                rate[r] = infos[rsu]["reward_terms"]["rate"]
                drop[r] = infos[rsu]["reward_terms"]["det_loss_drop"]
                det_loss[r] = infos[rsu]["det_loss"]
        over = not self.city.agents
        truncated = over and any(truncations.values())
        info = {
            "reward_terms": {"rate": float(rate.sum()), "det_loss_drop": float(drop.sum())},
            "rsu_rewards": rsu_rewards,
            "det_loss": det_loss,
        }
        return (
            self._stack(observations),
            float(rsu_rewards.sum()),
            over and not truncated,
            truncated,
            info,
        )

    def close(self) -> None:
        self.city.close()
