"""Hierarchical PPO (HPPO, paper Section IV-D, Algorithm 1): the agent, its configuration and
its checkpoints.

Two PPO learners act in sequence at every decision step. The RB level sees s_eta (Eq. 20) and
picks one RB per link (M independent categoricals over K); the power level sees
s_p = [s_eta, one-hot of the chosen RBs (M*K)] and picks one power level per link (M
categoricals over P). Each level has its own actor and critic (`rl.networks`: MLP 500-250-125
ReLU, Table II, or a per-link set network) and is updated on its own transitions
(s_eta, a_eta, r, s_eta') and (s_p, a_p, r, s_p') with the same rewards (Algorithm 1;
the learner is `rl.ppo`, the environment contract `rl.vector`). Greedy evaluation takes the
argmax of both levels (Section IV-D).

Randomness: one ``torch.Generator`` seeded from ``HPPOConfig.seed`` initialises the networks and
draws every action and minibatch permutation; the global torch and numpy RNGs are never read.
Torch's intra-op thread count is the caller's choice; for networks this small one thread is
fastest and immune to a busy machine (``torch.set_num_threads(1)``, as `train` and the tests
do); the learner takes a second core for the other level's update (`rl.ppo`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import torch
from torch import nn

from racooper_sumo.config import ConfigError
from racooper_sumo.io import torch_save_atomic
from racooper_sumo.rl.allocators import NO_RB, Allocation
from racooper_sumo.rl.networks import NETWORKS, build_networks, links_of_state, power_level_state
from racooper_sumo.rl.vector import EnvDims, dims_from_spaces

CHECKPOINT_FORMAT = "racooper-hppo"
CHECKPOINT_VERSION = 1


def sample(logits: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """One draw per categorical of ``logits`` [N, M, C] -> [N, M] int64."""
    probs = torch.softmax(logits, dim=-1).reshape(-1, logits.shape[-1])
    return torch.multinomial(probs, 1, generator=generator).view(logits.shape[:-1])


@dataclass(frozen=True)
class HPPOConfig:
    """HPPO hyper-parameters. Defaults: paper Table II where it gives them, CleanRL's PPO else."""

    network: str = "mlp"
    """Actors and critics: ``"mlp"`` on the flat state (Table II) or ``"set"``, per link and
    permutation-equivariant over links (`rl.networks`). Files saved before the field: mlp."""
    hidden_sizes: tuple[int, ...] = (500, 250, 125)
    """Hidden layer widths of every actor and critic of network ``"mlp"`` (ReLU after each);
    the set network's sizes are `rl.networks.SET_WIDTH` and `SET_BLOCKS`."""
    actor_lr: float = 1e-4
    critic_lr: float = 3e-4
    clip_epsilon: float = 0.2
    """PPO ratio clip (Eq. 22)."""
    gamma: float = 0.99
    gae_lambda: float = 0.95
    entropy_coef: float = 0.01
    """Weight of the joint entropy (sum over links) in each actor's loss."""
    update_epochs: int = 4
    num_minibatches: int = 4
    max_grad_norm: float = 0.5
    """Global gradient-norm clip, applied to each actor and each critic separately."""
    update_every_episodes: int = 10
    """Update both levels once at least this many episodes have finished (Algorithm 1)."""
    seed: int = 0

    def __post_init__(self) -> None:
        if self.network not in NETWORKS:
            raise ConfigError(
                f"hppo.network={self.network!r}: unknown; known: {', '.join(NETWORKS)}"
            )
        object.__setattr__(self, "hidden_sizes", tuple(self.hidden_sizes))
        if not self.hidden_sizes or not all(
            isinstance(h, int) and not isinstance(h, bool) and h > 0 for h in self.hidden_sizes
        ):
            raise ConfigError(
                f"hppo.hidden_sizes={self.hidden_sizes!r} must be a non-empty tuple of "
                "positive whole numbers, e.g. (500, 250, 125)"
            )
        for name in ("actor_lr", "critic_lr", "clip_epsilon", "max_grad_norm"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and value > 0 and math.isfinite(value)):
                raise ConfigError(f"hppo.{name}={value!r} must be a positive finite number")
        for name in ("gamma", "gae_lambda"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0.0 <= value <= 1.0):
                raise ConfigError(f"hppo.{name}={value!r} must lie in [0, 1]")
        if not (isinstance(self.entropy_coef, int | float) and self.entropy_coef >= 0):
            raise ConfigError(f"hppo.entropy_coef={self.entropy_coef!r} must be >= 0")
        for name in ("update_epochs", "num_minibatches", "update_every_episodes"):
            value = getattr(self, name)
            if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
                raise ConfigError(f"hppo.{name}={value!r} must be a whole number >= 1")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0):
            raise ConfigError(f"hppo.seed={self.seed!r} must be a whole number >= 0")


HPPO_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "large_batch": {
        "update_every_episodes": 50,
        "update_epochs": 10,
        "num_minibatches": 8,
        "actor_lr": 3e-4,
    },
}
"""Named HPPOConfig overrides. ``paper``: Table II and Algorithm 1 as written (an update every
10 episodes, 4 x 4 minibatch passes, actor lr 1e-4); it collapses here to one fixed allocation
(validation return 76.16 after 4000 episodes). ``large_batch``: an update every 50 episodes
(2000 transitions), 10 passes over 8 minibatches, actor lr 3e-4; less noisy gradients keep the
policy exploring longer and reach 78.47 after 4000 episodes. The shipped policy is
``large_batch`` (docs/history.md, "Convergence")."""

DEFAULT_PRESET = "large_batch"


def hppo_preset(name: str, **overrides: Any) -> HPPOConfig:
    """HPPOConfig of preset ``name`` with ``overrides`` on top."""
    if name not in HPPO_PRESETS:
        raise ConfigError(f"HPPO preset {name!r}: unknown; known: {', '.join(HPPO_PRESETS)}")
    return HPPOConfig(**{**HPPO_PRESETS[name], **overrides})


class PPOLevel(nn.Module):
    """One level of the hierarchy: an actor over M categoricals of C choices, a critic, and
    their optimizers."""

    def __init__(
        self,
        state_dim: int,
        num_links: int,
        num_rbs: int,
        num_choices: int,
        power_level: bool,
        config: HPPOConfig,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.num_links = num_links
        self.num_choices = num_choices
        self.actor, self.critic = build_networks(
            config.network,
            state_dim,
            num_links,
            num_rbs,
            num_choices,
            power_level,
            config.hidden_sizes,
            generator,
        )
        self.actor_optimizer = torch.optim.Adam(
            self.actor.parameters(), lr=config.actor_lr, foreach=True
        )
        self.critic_optimizer = torch.optim.Adam(
            self.critic.parameters(), lr=config.critic_lr, foreach=True
        )

    def logits(self, state: torch.Tensor) -> torch.Tensor:
        """Shape [N, M, C] (M of the state: a set network reads any)."""
        return self.actor(state).view(len(state), -1, self.num_choices)

    def value(self, state: torch.Tensor) -> torch.Tensor:
        """Shape [N]."""
        return self.critic(state).squeeze(-1)


class HPPOAgent(nn.Module):
    """The RSU's hierarchical agent: RB level, power level, their optimizers and counters."""

    def __init__(
        self,
        obs_dim: int,
        num_links: int,
        num_rbs: int,
        num_powers: int,
        config: HPPOConfig | None = None,
    ) -> None:
        super().__init__()
        for name, value in (
            ("obs_dim", obs_dim),
            ("num_links", num_links),
            ("num_rbs", num_rbs),
            ("num_powers", num_powers),
        ):
            if not (isinstance(value, int | np.integer) and value >= 1):
                raise ValueError(f"{name}={value!r} must be a whole number >= 1")
        self.config = config if config is not None else HPPOConfig()
        self.obs_dim = int(obs_dim)
        self.num_links = int(num_links)
        self.num_rbs = int(num_rbs)
        self.num_powers = int(num_powers)
        self.generator = torch.Generator().manual_seed(self.config.seed)
        power_state_dim = self.obs_dim + self.num_links * self.num_rbs
        levels = dict(
            num_links=self.num_links,
            num_rbs=self.num_rbs,
            config=self.config,
            generator=self.generator,
        )
        self.rb_level = PPOLevel(
            self.obs_dim, num_choices=self.num_rbs, power_level=False, **levels
        )
        self.power_level = PPOLevel(
            power_state_dim, num_choices=self.num_powers, power_level=True, **levels
        )
        self.episodes_done = 0
        self.updates_done = 0
        self.env_steps = 0
        self.env_resets = 0
        self.env_spec: dict[str, Any] | None = None
        """What the policy was trained for (M, K, power levels, observation layout, the most
        links and the mix of M it was trained over), stored in its checkpoints
        (`rl.policies.spec_record`); None where unknown."""
        self._in_flight: Any = None
        """The learner's episodes in flight between its calls (`rl.ppo.InFlight`), None
        until it first runs."""

    @classmethod
    def from_spaces(
        cls,
        observation_space: gymnasium.Space,
        action_space: gymnasium.Space,
        config: HPPOConfig | None = None,
    ) -> HPPOAgent:
        """Build an agent for one environment's spaces (contract: `rl.vector`)."""
        return cls(*dims_from_spaces(observation_space, action_space), config)

    @property
    def dims(self) -> EnvDims:
        """The sizes the agent was built for."""
        return EnvDims(self.obs_dim, self.num_links, self.num_rbs, self.num_powers)

    @property
    def any_links(self) -> bool:
        """Whether its networks read a state of any M (``"set"``), not only its own M."""
        return self.config.network == "set"

    def links_of(self, obs_dim: int) -> int:
        """M of observations s_eta of ``obs_dim`` values this agent can act on: its own M,
        or for a set network any M; ValueError otherwise."""
        if obs_dim == self.obs_dim:
            return self.num_links
        if self.any_links:
            try:
                return links_of_state(obs_dim, self.num_rbs, power_level=False)
            except ValueError as exc:
                raise ValueError(f"obs of {obs_dim} values: {exc}") from None
        raise ValueError(
            f"obs has {obs_dim} values; this {self.config.network} agent reads [N, "
            f"{self.obs_dim}] (M={self.num_links}: its flat state fixes M)"
        )

    @torch.no_grad()
    def act(self, obs: np.ndarray, greedy: bool = False) -> np.ndarray:
        """Actions [N, 2M] (RBs, then power indices) for observations s_eta [N, D]: D of
        the agent's own M, or, for a set network, of any M (`links_of`).

        ``greedy``: argmax of both levels, the paper's evaluation. Otherwise both levels sample,
        drawing from the agent's own generator (which advances the training stream).
        """
        obs = np.asarray(obs, dtype=np.float32)
        if obs.ndim != 2:
            raise ValueError(
                f"obs has shape {obs.shape}; expected [N, {self.obs_dim}] (add a leading axis "
                "for a single observation)"
            )
        self.links_of(obs.shape[1])
        s_eta = torch.from_numpy(obs)
        rb_logits = self.rb_level.logits(s_eta)
        rb = rb_logits.argmax(-1) if greedy else sample(rb_logits, self.generator)
        power_logits = self.power_level.logits(power_level_state(s_eta, rb, self.num_rbs))
        power = power_logits.argmax(-1) if greedy else sample(power_logits, self.generator)
        return torch.cat([rb, power], dim=1).numpy().astype(np.int64)

    def drop_episodes_in_flight(self) -> None:
        """Forget the vector env's episodes in flight: the next `rl.ppo.train_hppo` resets the
        env, seeded from (seed, resets so far), exactly as an agent resumed from a training
        state does."""
        self._in_flight = None

    # Checkpoints -------------------------------------------------------------------------

    def _payload(self) -> dict[str, Any]:
        return {
            "format": CHECKPOINT_FORMAT,
            "version": CHECKPOINT_VERSION,
            "config": dataclasses.asdict(self.config),
            "obs_dim": self.obs_dim,
            "num_links": self.num_links,
            "num_rbs": self.num_rbs,
            "num_powers": self.num_powers,
            "model": self.state_dict(),
            **({"env": self.env_spec} if self.env_spec is not None else {}),
        }

    def save(self, path: str | Path) -> Path:
        """Write config, dimensions and network weights to ``path`` atomically."""
        return torch_save_atomic(self._payload(), path)

    def save_training_state(self, path: str | Path) -> Path:
        """Like :meth:`save`, plus optimizer states, the generator and the counters.

        The environments' own state is not saved: a resumed agent resets them (seeded from the
        counters) and starts fresh episodes; episodes in flight at the save are dropped.
        """
        payload = self._payload()
        payload["optimizers"] = {
            "rb_actor": self.rb_level.actor_optimizer.state_dict(),
            "rb_critic": self.rb_level.critic_optimizer.state_dict(),
            "power_actor": self.power_level.actor_optimizer.state_dict(),
            "power_critic": self.power_level.critic_optimizer.state_dict(),
        }
        payload["generator"] = self.generator.get_state()
        payload["counters"] = {
            "episodes_done": self.episodes_done,
            "updates_done": self.updates_done,
            "env_steps": self.env_steps,
            "env_resets": self.env_resets,
        }
        return torch_save_atomic(payload, path)

    @classmethod
    def load(cls, path: str | Path) -> HPPOAgent:
        """An agent with the weights of :meth:`save` (or :meth:`save_training_state`)."""
        return cls._from_payload(_read_checkpoint(path))

    @classmethod
    def load_training_state(cls, path: str | Path) -> HPPOAgent:
        """An agent that continues training exactly where :meth:`save_training_state` stopped."""
        payload = _read_checkpoint(path)
        if "optimizers" not in payload:
            raise ValueError(
                f"{path}: holds weights only (written by save); resume needs a file written by "
                "save_training_state"
            )
        agent = cls._from_payload(payload)
        optimizers = payload["optimizers"]
        agent.rb_level.actor_optimizer.load_state_dict(optimizers["rb_actor"])
        agent.rb_level.critic_optimizer.load_state_dict(optimizers["rb_critic"])
        agent.power_level.actor_optimizer.load_state_dict(optimizers["power_actor"])
        agent.power_level.critic_optimizer.load_state_dict(optimizers["power_critic"])
        for level in (agent.rb_level, agent.power_level):
            for optimizer in (level.actor_optimizer, level.critic_optimizer):
                for group in optimizer.param_groups:
                    group["foreach"] = True  # a state saved before reads None: the loop
        agent.generator.set_state(payload["generator"])
        for name, value in payload["counters"].items():
            setattr(agent, name, int(value))
        return agent

    @classmethod
    def _from_payload(cls, payload: dict[str, Any]) -> HPPOAgent:
        config = HPPOConfig(**payload["config"])
        agent = cls(
            payload["obs_dim"],
            payload["num_links"],
            payload["num_rbs"],
            payload["num_powers"],
            config,
        )
        agent.load_state_dict(payload["model"])
        agent.env_spec = payload.get("env")
        return agent


class HPPOAllocator:
    """Greedy HPPO behind the allocator interface: one observation s_eta in, one allocation out.

    The RL environment builds s_eta; this class only maps it to an ``Allocation`` (padded
    links, given by ``link_mask``, stay silent with ``NO_RB``).
    """

    name = "racooper"

    def __init__(self, agent: HPPOAgent) -> None:
        self.agent = agent

    def reset(self, rng: np.random.Generator) -> None:
        del rng  # greedy evaluation draws nothing

    def allocate_obs(
        self, obs_vector: np.ndarray, link_mask: np.ndarray | None = None
    ) -> Allocation:
        action = self.agent.act(np.asarray(obs_vector, dtype=np.float32)[None], greedy=True)[0]
        num_links = len(action) // 2  # the observation's M (a set network reads any)
        rb_index, power_index = action[:num_links], action[num_links:]
        if link_mask is not None:
            rb_index = np.where(np.asarray(link_mask, dtype=bool), rb_index, NO_RB)
        return Allocation(rb_index=rb_index.astype(np.int64), power_index=power_index)


# Helpers -----------------------------------------------------------------------------------


def _read_checkpoint(path: str | Path) -> dict[str, Any]:
    payload = torch.load(Path(path), map_location="cpu", weights_only=True)
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not an HPPO checkpoint (expected format {CHECKPOINT_FORMAT!r})")
    if payload.get("version") != CHECKPOINT_VERSION:
        raise ValueError(
            f"{path}: checkpoint version {payload.get('version')!r}; this code reads "
            f"version {CHECKPOINT_VERSION}"
        )
    return payload


def saved_config(path: str | Path) -> HPPOConfig:
    """The HPPOConfig a checkpoint (weights or training state) was trained with."""
    return HPPOConfig(**_read_checkpoint(path)["config"])


def saved_links_mix(path: str | Path) -> list[int]:
    """The mix of M a checkpoint was trained over (`rl.policies.spec_record`): its own M for
    a file that records none."""
    payload = _read_checkpoint(path)
    return [int(m) for m in (payload.get("env") or {}).get("links_mix", [payload["num_links"]])]
