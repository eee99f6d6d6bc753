"""Hierarchical PPO in one import: the agent (`rl.agent`) and its learner (`rl.ppo`).

The modules of `rl` import each name from the module that defines it; this one keeps the
names users import from ``racooper_sumo.rl.hppo`` (README, tests, notebooks).
"""

from racooper_sumo.rl.agent import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_VERSION,
    DEFAULT_PRESET,
    HPPO_PRESETS,
    HPPOAgent,
    HPPOAllocator,
    HPPOConfig,
    PPOLevel,
    hppo_preset,
)
from racooper_sumo.rl.networks import power_level_state
from racooper_sumo.rl.ppo import (
    EpisodeRecord,
    GAEResult,
    LevelStats,
    UpdateStats,
    compute_gae,
    train_hppo,
)
from racooper_sumo.rl.vector import as_vector_env

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "DEFAULT_PRESET",
    "HPPO_PRESETS",
    "EpisodeRecord",
    "GAEResult",
    "HPPOAgent",
    "HPPOAllocator",
    "HPPOConfig",
    "LevelStats",
    "PPOLevel",
    "UpdateStats",
    "as_vector_env",
    "compute_gae",
    "hppo_preset",
    "power_level_state",
    "train_hppo",
]
