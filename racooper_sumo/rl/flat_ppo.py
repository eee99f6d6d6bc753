"""Flat PPO baseline: stable-baselines3's PPO on the joint MultiDiscrete action (RBs and powers
of every link in one policy), on the same batched environment as HPPO.

`SB3BatchedEnv` adapts `BatchedRACooperEnv` (same-step autoreset) to SB3's VecEnv API (done =
terminated or truncated, the last observation in ``infos[i]["terminal_observation"]``, and
``TimeLimit.truncated`` so SB3 bootstraps at the period's end).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv

from racooper_sumo.config import SimConfig
from racooper_sumo.rl.env import BatchedRACooperEnv


class SB3BatchedEnv(VecEnv):
    """`BatchedRACooperEnv` seen through stable-baselines3's VecEnv interface."""

    def __init__(self, env: BatchedRACooperEnv) -> None:
        self.env = env
        self._actions: np.ndarray | None = None
        self._seed: int | None = None
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)

    def reset(self):
        obs, _ = self.env.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.env.step(self._actions)
        dones = terminated | truncated
        per_env = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            per_env[i]["terminal_observation"] = infos["final_obs"][i]
            per_env[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            per_env[i]["episode"] = {
                "r": float(infos["episode_return"][i]),
                "l": int(infos["episode_length"][i]),
            }
        return obs, rewards.astype(np.float32), dones, per_env

    def close(self) -> None:
        self.env.close()

    def seed(self, seed: int | None = None):
        self._seed = seed
        return [seed] * self.num_envs

    def get_attr(self, attr_name: str, indices=None):
        return [getattr(self.env, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs):
        return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._indices(indices))

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._indices(indices))

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)


def train_flat_ppo(
    config: SimConfig,
    data: Path,
    train_indices: Sequence[int],
    episodes: int,
    out: Path,
    num_envs: int = 10,
    detector_path: Path | None = None,
    hidden_sizes: tuple[int, ...] = (500, 250, 125),
    entropy_coef: float = 0.01,
) -> PPO:
    """PPO with the paper's network and learning rate, an update every 10 episodes' steps."""
    env = SB3BatchedEnv(
        BatchedRACooperEnv(
            num_envs, config, source=data, detector_path=detector_path, indices=train_indices
        )
    )
    steps = config.timing.steps_per_period
    n_steps = max(1, (10 * steps) // num_envs)
    model = PPO(
        "MlpPolicy",
        env,
        learning_rate=1e-4,
        n_steps=n_steps,
        batch_size=max(1, (n_steps * num_envs) // 4),
        clip_range=0.2,
        ent_coef=entropy_coef,
        policy_kwargs={"net_arch": {"pi": list(hidden_sizes), "vf": list(hidden_sizes)}},
        seed=config.seed,
        device="cpu",
        verbose=0,
    )
    model.learn(total_timesteps=episodes * steps)
    from racooper_sumo.rl.policies import spec_record

    # Saved in the zip's JSON (no pickling): what `rl.policies.load_flat_policy` checks.
    model.racooper_env = spec_record(config.channel)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.tmp.zip")
    model.save(tmp)
    tmp.replace(out)
    env.close()
    return model
