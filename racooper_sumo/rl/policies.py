"""Learned policies behind the allocator interface: RACooper (HPPO) and the flat PPO baseline.

Both see the environment's observation s_eta (Eq. 20), rebuilt from the allocator context with
the same normalisation as `rl.env`, and act greedily, as the paper evaluates.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from racooper_sumo.rl.allocators import NO_RB, Allocation, AllocationContext, Allocator
from racooper_sumo.rl.env import OBS_BOUND, VALUE_SCALE
from racooper_sumo.rl.hppo import HPPOAgent, HPPOAllocator
from racooper_sumo.rl.period import observation
from racooper_sumo.rl.train import DEFAULT_FLAT_POLICY, DEFAULT_POLICY


def context_observation(context: AllocationContext) -> np.ndarray:
    """s_eta of `rl.env` for one allocation context."""
    return np.clip(observation(context, VALUE_SCALE), -OBS_BOUND, OBS_BOUND)


class RACooperAllocator:
    """The trained HPPO policy (greedy at both levels)."""

    name = "racooper"

    def __init__(self, agent: HPPOAgent) -> None:
        self._policy = HPPOAllocator(agent)

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        return self._policy.allocate_obs(context_observation(context), context.link_mask)


class FlatPPOAllocator:
    """A stable-baselines3 PPO on the joint MultiDiscrete action (deterministic actions)."""

    name = "flat_ppo"

    def __init__(self, model) -> None:
        self.model = model

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        action, _ = self.model.predict(context_observation(context), deterministic=True)
        num_links = len(context.link_mask)
        rb = np.where(context.link_mask, action[:num_links], NO_RB).astype(np.int64)
        return Allocation(rb_index=rb, power_index=np.asarray(action[num_links:], dtype=np.int64))


def learned_allocators(
    policy_path: Path | None = None, flat_path: Path | None = None
) -> dict[str, Callable[[], Allocator]]:
    """Factories of the learned methods whose weights exist (shipped ones by default)."""
    factories: dict[str, Callable[[], Allocator]] = {}
    policy_path = Path(policy_path) if policy_path else DEFAULT_POLICY
    if policy_path.is_file():
        agent = HPPOAgent.load(policy_path)
        factories[RACooperAllocator.name] = lambda: RACooperAllocator(agent)
    flat_path = Path(flat_path) if flat_path else DEFAULT_FLAT_POLICY
    if flat_path.is_file():
        from stable_baselines3 import PPO

        model = PPO.load(flat_path, device="cpu")
        factories[FlatPPOAllocator.name] = lambda: FlatPPOAllocator(model)
    return factories
