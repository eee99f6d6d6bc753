"""What a trained HPPO policy does with the states it visits (`racooper-sumo policy inspect`).

Three figures over states s_eta [S, D] (layout `rl.networks`):

- the number of distinct joint actions it takes (padded links' entries left out: they stay
  silent whatever the policy picks);
- how often each link slot is present (holds a CAV) and served: present, and given a power
  level above the lowest (every present link gets an RB; the lowest level, -100 dBm by
  default, is "off");
- how often its choices follow the links when the slots of the state are reordered: the share
  of states (with at least one link present) where the greedy action on the reordered state
  equals the original action reordered the same way, on every present link. Reordering means
  moving each link's alpha, fading row, value and mask to its new slot. A policy that reads
  the links' channels and values scores 1; one keyed on the slot index scores near 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple, Protocol

import numpy as np

from racooper_sumo.config import SimConfig
from racooper_sumo.rl.networks import links_of_state


class GreedyPolicy(Protocol):
    num_rbs: int

    def act(self, obs: np.ndarray, greedy: bool = False) -> np.ndarray: ...


class PolicyInspection(NamedTuple):
    """The figures of :func:`inspect_policy`."""

    states: int
    distinct_joint_actions: int
    present: np.ndarray
    """Share of the states in which slot m holds a CAV. Shape [M]."""
    served: np.ndarray
    """Share of the states in which slot m is present and above the lowest power. Shape [M]."""
    follows_reversed: float
    """Share of the states with a link present whose action follows the links when the slot
    order is reversed."""
    follows_permuted: float
    """The same under one random slot permutation per state."""
    states_with_links: int
    """States with at least one link present (the denominator of the two above)."""

    def as_row(self) -> dict[str, Any]:
        """One flat CSV row: counts, ``present_m`` and ``served_m`` per slot, the two shares."""
        row: dict[str, Any] = {
            "states": self.states,
            "states_with_links": self.states_with_links,
            "distinct_joint_actions": self.distinct_joint_actions,
        }
        row.update({f"present_{m}": float(v) for m, v in enumerate(self.present)})
        row.update({f"served_{m}": float(v) for m, v in enumerate(self.served)})
        row["follows_reversed"] = self.follows_reversed
        row["follows_permuted"] = self.follows_permuted
        return row

    def describe(self) -> list[str]:
        """The lines `policy inspect` prints."""
        slots = range(len(self.present))
        return [
            f"distinct joint actions: {self.distinct_joint_actions} over {self.states} states",
            "slot     " + "".join(f"{m:>7}" for m in slots),
            "present  " + "".join(f"{v:>7.2f}" for v in self.present),
            "served   " + "".join(f"{v:>7.2f}" for v in self.served),
            f"follows the links ({self.states_with_links} states with a link present): "
            f"reversed slots {self.follows_reversed:.2f}, randomly permuted slots "
            f"{self.follows_permuted:.2f}",
        ]


def link_mask(states: np.ndarray, num_links: int, num_rbs: int) -> np.ndarray:
    """The link mask of states s_eta [S, D] as bool [S, M]."""
    start = 2 * num_links + num_links * num_rbs
    return states[:, start : start + num_links] > 0.5


def permute_links(
    states: np.ndarray, order: np.ndarray, num_links: int, num_rbs: int
) -> np.ndarray:
    """States s_eta [S, D] whose slot m holds the link of slot ``order[s, m]`` (alpha, fading
    row, value, mask); t/T is left alone. ``order``: [S, M] or [M]."""
    m, k = num_links, num_rbs
    order = np.broadcast_to(order, (len(states), m))
    rows = np.arange(len(states))[:, None]
    out = states.copy()
    for start in (0, m + m * k, 2 * m + m * k):  # alpha, value, mask
        out[:, start : start + m] = states[:, start : start + m][rows, order]
    fading = states[:, m : m + m * k].reshape(-1, m, k)
    out[:, m : m + m * k] = fading[rows, order].reshape(-1, m * k)
    return out


def inspect_policy(
    policy: GreedyPolicy,
    states: np.ndarray,
    power_levels_dbm: Sequence[float],
    seed: int = 0,
) -> PolicyInspection:
    """The figures of the module docstring for ``policy`` (greedy) on ``states`` [S, D], of
    the M that D gives (a set network acts at any M)."""
    states = np.asarray(states, dtype=np.float32)
    k = policy.num_rbs
    m = links_of_state(states.shape[1], k, power_level=False)
    present = link_mask(states, m, k)
    actions = policy.act(states, greedy=True)
    rb, power = actions[:, :m], actions[:, m:]

    silent = np.where(np.concatenate([present, present], axis=1), actions, -1)
    distinct = len(np.unique(silent, axis=0))
    lowest = int(np.argmin(power_levels_dbm))
    served = present & (power != lowest)

    def follows(order: np.ndarray) -> np.ndarray:
        moved = policy.act(permute_links(states, order, m, k), greedy=True)
        rows = np.arange(len(states))[:, None]
        same = (moved[:, :m] == rb[rows, order]) & (moved[:, m:] == power[rows, order])
        return np.all(same | ~present[rows, order], axis=1)

    rng = np.random.default_rng(seed)
    reversed_order = np.arange(m)[::-1]
    random_order = np.argsort(rng.random((len(states), m)), axis=1)
    with_links = present.any(axis=1)
    denominator = max(int(with_links.sum()), 1)
    return PolicyInspection(
        states=len(states),
        distinct_joint_actions=distinct,
        present=present.mean(axis=0),
        served=served.mean(axis=0),
        follows_reversed=float((follows(reversed_order) & with_links).sum() / denominator),
        follows_permuted=float((follows(random_order) & with_links).sum() / denominator),
        states_with_links=int(with_links.sum()),
    )


MAX_ENVS = 16
"""Environments `policy_states` runs at most (one per frame)."""


def visited_states(policy: GreedyPolicy, env: Any, vector_steps: int, seed: int) -> np.ndarray:
    """The states s_eta a vector env shows ``policy`` acting greedily over ``vector_steps``
    steps from a reset seeded with ``seed``, step by step. Shape [steps * N, D]."""
    obs, _ = env.reset(seed=seed)
    batches: list[np.ndarray] = []
    for _ in range(vector_steps):
        batches.append(np.array(obs, dtype=np.float32))
        obs, *_ = env.step(policy.act(obs, greedy=True))
    return np.concatenate(batches)


def policy_states(
    policy: GreedyPolicy,
    config: SimConfig,
    num_states: int,
    source: str | Path = "live",
    indices: Sequence[int] | None = None,
    detector_path: Path | None = None,
    seed: int = 0,
) -> np.ndarray:
    """``num_states`` states visited by ``policy`` (greedy), spread evenly over whole episodes:
    on a recording, one environment per frame of ``indices`` (at most :data:`MAX_ENVS`); live,
    ceil(S / T) environments; each plays as many whole periods as S needs."""
    from racooper_sumo.rl.env import BatchedRACooperEnv

    steps_per_period = config.timing.steps_per_period
    if indices is None:
        num_envs = math.ceil(num_states / steps_per_period)
    else:
        num_envs = min(len(indices), MAX_ENVS)
    periods = math.ceil(num_states / (num_envs * steps_per_period))
    env = BatchedRACooperEnv(
        num_envs, config, source=source, detector_path=detector_path, indices=indices
    )
    try:
        states = visited_states(policy, env, periods * steps_per_period, seed)
    finally:
        env.close()
    return states[np.linspace(0, len(states) - 1, num_states).round().astype(int)]
