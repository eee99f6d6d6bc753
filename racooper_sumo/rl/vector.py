"""The environment contract HPPO trains on, and the helpers that check and read it.

One environment: a ``gymnasium.Env`` with observation_space ``Box(float32, [D])`` holding s_eta
(normalised by the environment) and action_space ``MultiDiscrete([K]*M + [P]*M)``: the first M
entries are each link's RB, the last M each link's power index. ``terminated`` (nothing left to
send: no bootstrap) and ``truncated`` (the period is over: bootstrap with the critic) are kept
apart. ``info["reward_terms"]`` (a dict of floats), when present, is summed per episode and
reported in `rl.ppo.EpisodeRecord`.

Training runs on a batched vector environment with gymnasium's ``VectorEnv`` API (``num_envs``,
``reset(seed=..., options=...) -> (obs [N, D], infos)``, ``step(actions [N, 2M]) -> (obs,
rewards [N], terminated [N], truncated [N], infos)``) and **same-step autoreset**
(``gymnasium.vector.AutoresetMode.SAME_STEP``): when sub-environment i ends an episode inside
``step()``, the returned ``obs[i]`` is already the first observation of its next episode,
``infos["final_obs"][i]`` holds the episode's last observation (an object array with ``None``
elsewhere, as gymnasium builds it, or a stacked float array [N, D]) and
``infos["final_info"]``, when present, holds that step's info in the same vectorised layout
as ``infos`` (without it, ``infos`` itself is read as that step's info).
``gymnasium.vector.SyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP)`` satisfies this;
a vector environment that declares another mode in ``metadata["autoreset_mode"]`` is refused.
:func:`as_vector_env` drives a single ``gymnasium.Env`` through the same path.
The learner's resets pass ``options={"periods_played": k}``, the periods each sub-environment
has played so far (episodes done / N): an environment that plays a fixed list of frames goes
on from there instead of replaying its first ones (`rl.env`); others may ignore it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode


class EnvDims(NamedTuple):
    """The sizes an agent is built for."""

    obs_dim: int
    """D, the length of s_eta."""
    num_links: int
    """M."""
    num_rbs: int
    """K."""
    num_powers: int
    """P."""


def as_vector_env(env: gymnasium.Env) -> gymnasium.vector.SyncVectorEnv:
    """One ``gymnasium.Env`` as a one-element vector env with same-step autoreset."""
    return gymnasium.vector.SyncVectorEnv([lambda: env], autoreset_mode=AutoresetMode.SAME_STEP)


def dims_from_spaces(observation_space: gymnasium.Space, action_space: gymnasium.Space) -> EnvDims:
    """(D, M, K, P) of one environment's spaces; ValueError where they break the contract."""
    if not (
        isinstance(observation_space, gymnasium.spaces.Box) and len(observation_space.shape) == 1
    ):
        raise ValueError(
            f"observation_space={observation_space!r}: expected a 1-D Box holding s_eta"
        )
    nvec = getattr(action_space, "nvec", None)
    if (
        not isinstance(action_space, gymnasium.spaces.MultiDiscrete)
        or nvec.ndim != 1
        or len(nvec) % 2
        or len(set(nvec[: len(nvec) // 2])) != 1
        or len(set(nvec[len(nvec) // 2 :])) != 1
    ):
        raise ValueError(
            f"action_space={action_space!r}: expected MultiDiscrete([K]*M + [P]*M), the RB of "
            "each link then its power level"
        )
    num_links = len(nvec) // 2
    return EnvDims(int(observation_space.shape[0]), num_links, int(nvec[0]), int(nvec[num_links]))


def check_vector_env(vec_env: Any, dims: EnvDims) -> None:
    """Refuse a vector env that breaks the contract or was made for other sizes than ``dims``."""
    if not hasattr(vec_env, "num_envs"):
        raise TypeError(
            f"{type(vec_env).__name__} has no num_envs: train on a vector env; wrap a single "
            "gymnasium.Env with as_vector_env(env)"
        )
    mode = (getattr(vec_env, "metadata", None) or {}).get("autoreset_mode")
    if mode is not None and AutoresetMode(mode) != AutoresetMode.SAME_STEP:
        raise ValueError(
            f"vector env autoreset_mode={AutoresetMode(mode).value}; HPPO expects same-step "
            "autoreset: build it with autoreset_mode=gymnasium.vector.AutoresetMode.SAME_STEP"
        )
    obs_space = getattr(vec_env, "single_observation_space", None)
    act_space = getattr(vec_env, "single_action_space", None)
    if obs_space is not None and act_space is not None:
        got = dims_from_spaces(obs_space, act_space)
        if got != dims:
            raise ValueError(
                f"vector env has (obs_dim, M, K, P)={tuple(got)}; the agent was built for "
                f"{tuple(dims)}"
            )


def obs_batch(obs: Any, num_envs: int, obs_dim: int) -> np.ndarray:
    """The vector env's observations as float32 [N, D], refused when of another shape."""
    obs = np.asarray(obs, dtype=np.float32)
    if obs.shape != (num_envs, obs_dim):
        raise ValueError(
            f"vector env returned obs of shape {obs.shape}; expected {(num_envs, obs_dim)}"
        )
    return obs


def final_obs(infos: dict[str, Any], index: np.ndarray, obs_dim: int) -> np.ndarray:
    """The last observations of the sub-environments ``index`` that ended. Shape [len, D]."""
    if "final_obs" not in infos:
        raise ValueError(
            "a sub-environment was truncated but infos has no 'final_obs': HPPO expects "
            "same-step autoreset (AutoresetMode.SAME_STEP), the last observation in "
            "infos['final_obs'][i]"
        )
    rows = [np.asarray(infos["final_obs"][i], dtype=np.float32).reshape(obs_dim) for i in index]
    return np.stack(rows)


def accumulate_reward_terms(
    sums: list[dict[str, float]], infos: dict[str, Any], dones: np.ndarray
) -> None:
    """Add this step's ``reward_terms`` to each sub-environment's running sums.

    Gymnasium's same-step autoreset puts the last step's info of a finished episode in
    ``final_info`` (``infos`` then holds the reset's info); a vector env without
    ``final_info`` is read as reporting that last step's info in ``infos`` itself.
    """
    for i, done in enumerate(dones):
        source = infos["final_info"] if done and "final_info" in infos else infos
        terms = source.get("reward_terms")
        present = source.get("_reward_terms")
        if not isinstance(terms, dict) or (present is not None and not present[i]):
            continue
        for key, values in terms.items():
            if key.startswith("_"):
                continue
            mask = terms.get(f"_{key}")
            if mask is None or mask[i]:
                sums[i][key] = sums[i].get(key, 0.0) + float(values[i])
