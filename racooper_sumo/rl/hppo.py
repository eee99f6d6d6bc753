"""Hierarchical PPO (HPPO, paper Section IV-D, Algorithm 1): an RB level, then a power level.

Two PPO learners act in sequence at every decision step. The RB level sees s_eta (Eq. 20) and
picks one RB per link (M independent categoricals over K); the power level sees
s_p = [s_eta, one-hot of the chosen RBs (M*K)] and picks one power level per link (M
categoricals over P). Each level has its own actor and critic (MLP 500-250-125 ReLU, Table II)
and is updated on its own transitions (s_eta, a_eta, r, s_eta') and (s_p, a_p, r, s_p') with the
same rewards (Algorithm 1). Greedy evaluation takes the argmax of both levels (Section IV-D).

Environment contract
--------------------
One environment: a ``gymnasium.Env`` with observation_space ``Box(float32, [D])`` holding s_eta
(normalised by the environment) and action_space ``MultiDiscrete([K]*M + [P]*M)``: the first M
entries are each link's RB, the last M each link's power index. ``terminated`` (nothing left to
send: no bootstrap) and ``truncated`` (the period is over: bootstrap with the critic) are kept
apart. ``info["reward_terms"]`` (a dict of floats), when present, is summed per episode and
reported in :class:`EpisodeRecord`.

Training runs on a batched vector environment with gymnasium's ``VectorEnv`` API (``num_envs``,
``reset(seed=...) -> (obs [N, D], infos)``, ``step(actions [N, 2M]) -> (obs, rewards [N],
terminated [N], truncated [N], infos)``) and **same-step autoreset**
(``gymnasium.vector.AutoresetMode.SAME_STEP``): when sub-environment i ends an episode inside
``step()``, the returned ``obs[i]`` is already the first observation of its next episode,
``infos["final_obs"][i]`` holds the episode's last observation (an object array with ``None``
elsewhere, as gymnasium builds it, or a stacked float array [N, D]) and
``infos["final_info"]``, when present, holds that step's info in the same vectorised layout
as ``infos`` (without it, ``infos`` itself is read as that step's info).
``gymnasium.vector.SyncVectorEnv(fns, autoreset_mode=AutoresetMode.SAME_STEP)`` satisfies this;
a vector environment that declares another mode in ``metadata["autoreset_mode"]`` is refused.
:func:`as_vector_env` drives a single ``gymnasium.Env`` through the same path.

Rollouts and updates
--------------------
The learner steps all sub-environments until at least ``update_every_episodes`` episodes have
finished (counted across sub-environments), then updates both levels on everything collected.
Episodes still running at that cut are bootstrapped with the critic of their current
observation and simply continue in the next rollout. ``total_episodes`` is the run's target:
training stops after the first update at which the completed-episode counter reaches it (the
last rollout collects only what is left), so a resumed run given the same target trains only
what is left. Episodes end in lockstep when every sub-environment's period runs its T steps,
so the counter moves in steps of up to ``num_envs``. The power critic's value of a
next state s_p' needs that state's RB choice: inside an episode it is the one the next step
took; at a truncation or at the rollout's cut it is drawn from the current RB policy.

Implementation details (CleanRL's PPO): orthogonal initialisation with a 0.01-gain policy head,
per-minibatch advantage normalisation, unclipped MSE critic loss (Eq. 23), a separate Adam and
a separate gradient-norm clip for each actor and each critic, joint entropy bonus.

Randomness: one ``torch.Generator`` seeded from ``HPPOConfig.seed`` initialises the networks and
draws every action and minibatch permutation; the global torch and numpy RNGs are never read.
Vector-environment resets are seeded from (seed, number of resets so far). Torch's intra-op
thread count is the caller's choice; for MLPs this small one thread is usually fastest and
immune to a busy machine (``torch.set_num_threads(1)``, as the tests do).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import gymnasium
import numpy as np
import torch
from gymnasium.vector import AutoresetMode
from torch import nn

from racooper_sumo.config import ConfigError
from racooper_sumo.io import torch_save_atomic
from racooper_sumo.rl.allocators import NO_RB, Allocation

CHECKPOINT_FORMAT = "racooper-hppo"
CHECKPOINT_VERSION = 1


@dataclass(frozen=True)
class HPPOConfig:
    """HPPO hyper-parameters. Defaults: paper Table II where it gives them, CleanRL's PPO else."""

    hidden_sizes: tuple[int, ...] = (500, 250, 125)
    """Hidden layer widths of every actor and critic (ReLU after each)."""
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
``large_batch`` (docs/results.md, "Convergence")."""

DEFAULT_PRESET = "large_batch"


def hppo_preset(name: str, **overrides: Any) -> HPPOConfig:
    """HPPOConfig of preset ``name`` with ``overrides`` on top."""
    if name not in HPPO_PRESETS:
        raise ConfigError(f"HPPO preset {name!r}: unknown; known: {', '.join(HPPO_PRESETS)}")
    return HPPOConfig(**{**HPPO_PRESETS[name], **overrides})


class LevelStats(NamedTuple):
    """What one level's PPO update did, averaged over its minibatches."""

    policy_loss: float
    value_loss: float
    entropy: float
    """Joint entropy of the level's M categoricals [nats]."""
    approx_kl: float
    """KL(old || new) estimate ((r - 1) - log r), as in CleanRL."""
    clip_fraction: float
    explained_variance: float
    """Of the rollout's critic values with respect to the GAE returns."""


class UpdateStats(NamedTuple):
    """One rollout plus one update of both levels."""

    update: int
    """1-based count of updates so far."""
    episodes: int
    """Completed episodes so far (all sub-environments)."""
    env_steps: int
    """Sub-environment steps so far (one vector step of N sub-environments counts N)."""
    episode_returns: tuple[float, ...]
    """Undiscounted returns of the episodes that finished in this rollout."""
    rb: LevelStats
    power: LevelStats

    @property
    def mean_episode_return(self) -> float:
        return float(np.mean(self.episode_returns)) if self.episode_returns else float("nan")

    def as_dict(self) -> dict[str, float]:
        """Flat row for a CSV log: counters, mean return, then ``rb/...`` and ``power/...``."""
        row: dict[str, float] = {
            "update": self.update,
            "episodes": self.episodes,
            "env_steps": self.env_steps,
            "mean_episode_return": self.mean_episode_return,
        }
        for level, stats in (("rb", self.rb), ("power", self.power)):
            row.update({f"{level}/{key}": value for key, value in stats._asdict().items()})
        return row


class EpisodeRecord(NamedTuple):
    """One finished training episode."""

    episode: int
    """0-based index among all episodes this agent has completed."""
    env_index: int
    episode_return: float
    length: int
    reward_terms: dict[str, float]
    """``info["reward_terms"]`` summed over the episode's steps (empty when absent)."""


class GAEResult(NamedTuple):
    advantages: np.ndarray
    """Shape [T, N]."""
    returns: np.ndarray
    """Critic targets: advantages + values. Shape [T, N]."""


def compute_gae(
    rewards: np.ndarray,
    values: np.ndarray,
    next_values: np.ndarray,
    terminated: np.ndarray,
    dones: np.ndarray,
    gamma: float,
    gae_lambda: float,
) -> GAEResult:
    """Generalised advantage estimation over a rollout of shape [T, N] (time, environment).

    ``next_values[t]`` is the critic's value of the state that really followed step t: the
    next step's value inside an episode, V(final_obs) where the episode was truncated, V of
    the current observation at the rollout's last step. ``terminated[t]`` drops that bootstrap
    (the episode really ended); ``dones[t]`` (terminated or truncated) stops the advantage from
    flowing back across an episode boundary.
    """
    rewards, values, next_values = (
        np.asarray(a, dtype=np.float64) for a in (rewards, values, next_values)
    )
    bootstrap = 1.0 - np.asarray(terminated, dtype=np.float64)
    carry = 1.0 - np.asarray(dones, dtype=np.float64)
    deltas = rewards + gamma * next_values * bootstrap - values
    advantages = np.zeros_like(deltas)
    running = np.zeros(deltas.shape[1:])
    for t in reversed(range(deltas.shape[0])):
        running = deltas[t] + gamma * gae_lambda * carry[t] * running
        advantages[t] = running
    return GAEResult(advantages=advantages, returns=advantages + values)


def power_level_state(s_eta: torch.Tensor, rb_index: torch.Tensor, num_rbs: int) -> torch.Tensor:
    """s_p of Eq. (20): s_eta followed by the one-hot of each link's RB. Shape [N, D + M*K]."""
    one_hot = nn.functional.one_hot(rb_index, num_rbs).to(s_eta.dtype).flatten(start_dim=1)
    return torch.cat([s_eta, one_hot], dim=-1)


class MLP(nn.Module):
    """Fully connected ReLU network; orthogonal init from the caller's generator (CleanRL)."""

    def __init__(
        self,
        in_features: int,
        hidden_sizes: tuple[int, ...],
        out_features: int,
        out_gain: float,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        widths = (in_features, *hidden_sizes, out_features)
        layers: list[nn.Module] = []
        for index, (width_in, width_out) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            # skip_init: nn.Linear's default init would draw from the global RNG.
            linear = nn.utils.skip_init(nn.Linear, width_in, width_out)
            last = index == len(widths) - 2
            nn.init.orthogonal_(linear.weight, out_gain if last else math.sqrt(2), generator)
            nn.init.zeros_(linear.bias)
            layers.append(linear)
            if not last:
                layers.append(nn.ReLU())
        self.net = nn.Sequential(*layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class PPOLevel(nn.Module):
    """One level of the hierarchy: an actor over M categoricals of C choices, and a critic."""

    def __init__(
        self,
        state_dim: int,
        num_links: int,
        num_choices: int,
        config: HPPOConfig,
        generator: torch.Generator,
    ) -> None:
        super().__init__()
        self.num_links = num_links
        self.num_choices = num_choices
        # Small last-layer gain: the policy starts near uniform, the critic near zero scale.
        self.actor = MLP(state_dim, config.hidden_sizes, num_links * num_choices, 0.01, generator)
        self.critic = MLP(state_dim, config.hidden_sizes, 1, 1.0, generator)
        self.actor_optimizer = torch.optim.Adam(self.actor.parameters(), lr=config.actor_lr)
        self.critic_optimizer = torch.optim.Adam(self.critic.parameters(), lr=config.critic_lr)

    def logits(self, state: torch.Tensor) -> torch.Tensor:
        """Shape [N, M, C]."""
        return self.actor(state).view(-1, self.num_links, self.num_choices)

    def value(self, state: torch.Tensor) -> torch.Tensor:
        """Shape [N]."""
        return self.critic(state).squeeze(-1)


def _sample(logits: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """One draw per categorical of ``logits`` [N, M, C] -> [N, M] int64."""
    probs = torch.softmax(logits, dim=-1).reshape(-1, logits.shape[-1])
    return torch.multinomial(probs, 1, generator=generator).view(logits.shape[:-1])


def _log_prob_entropy(
    logits: torch.Tensor, actions: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Joint log-probability and joint entropy of the M independent categoricals. Shape [N]."""
    log_p = torch.log_softmax(logits, dim=-1)
    log_prob = log_p.gather(-1, actions.unsqueeze(-1)).squeeze(-1).sum(-1)
    entropy = -(log_p.exp() * log_p).sum(-1).sum(-1)
    return log_prob, entropy


class _InFlight:
    """Where the vector environment stands between rollouts (and between ``learn`` calls)."""

    def __init__(self, env: Any, obs: np.ndarray) -> None:
        num_envs = obs.shape[0]
        self.env = env
        self.obs = obs
        self.episode_return = np.zeros(num_envs)
        self.episode_length = np.zeros(num_envs, dtype=np.int64)
        self.reward_terms: list[dict[str, float]] = [{} for _ in range(num_envs)]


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
        self.rb_level = PPOLevel(obs_dim, num_links, num_rbs, self.config, self.generator)
        self.power_level = PPOLevel(
            power_state_dim, num_links, num_powers, self.config, self.generator
        )
        self.episodes_done = 0
        self.updates_done = 0
        self.env_steps = 0
        self.env_resets = 0
        self.env_spec: dict[str, Any] | None = None
        """What the policy was trained for (M, K, power levels, observation layout), stored
        in its checkpoints (`rl.policies.spec_record`); None where unknown."""
        self._in_flight: _InFlight | None = None

    @classmethod
    def from_spaces(
        cls,
        observation_space: gymnasium.Space,
        action_space: gymnasium.Space,
        config: HPPOConfig | None = None,
    ) -> HPPOAgent:
        """Build an agent for one environment's spaces (see the module's environment contract)."""
        obs_dim, num_links, num_rbs, num_powers = _dims_from_spaces(observation_space, action_space)
        return cls(obs_dim, num_links, num_rbs, num_powers, config)

    @torch.no_grad()
    def act(self, obs: np.ndarray, greedy: bool = False) -> np.ndarray:
        """Actions [N, 2M] (RBs, then power indices) for observations s_eta [N, D].

        ``greedy``: argmax of both levels, the paper's evaluation. Otherwise both levels sample,
        drawing from the agent's own generator (which advances the training stream).
        """
        obs = np.asarray(obs, dtype=np.float32)
        if obs.ndim != 2 or obs.shape[1] != self.obs_dim:
            raise ValueError(
                f"obs has shape {obs.shape}; expected [N, {self.obs_dim}] (add a leading axis "
                "for a single observation)"
            )
        s_eta = torch.from_numpy(obs)
        rb_logits = self.rb_level.logits(s_eta)
        rb = rb_logits.argmax(-1) if greedy else _sample(rb_logits, self.generator)
        power_logits = self.power_level.logits(power_level_state(s_eta, rb, self.num_rbs))
        power = power_logits.argmax(-1) if greedy else _sample(power_logits, self.generator)
        return torch.cat([rb, power], dim=1).numpy().astype(np.int64)

    def drop_episodes_in_flight(self) -> None:
        """Forget the vector env's episodes in flight: the next `learn` resets the env, seeded
        from (seed, resets so far), exactly as an agent resumed from a training state does."""
        self._in_flight = None

    def learn(
        self,
        vec_env: Any,
        total_episodes: int,
        on_update: Callable[[UpdateStats], None] | None = None,
        on_episode: Callable[[EpisodeRecord], None] | None = None,
    ) -> list[UpdateStats]:
        """Train until ``total_episodes`` episodes are done; see :func:`train_hppo`."""
        return train_hppo(self, vec_env, total_episodes, on_update, on_episode)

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


def train_hppo(
    agent: HPPOAgent,
    vec_env: Any,
    total_episodes: int,
    on_update: Callable[[UpdateStats], None] | None = None,
    on_episode: Callable[[EpisodeRecord], None] | None = None,
) -> list[UpdateStats]:
    """Train ``agent`` on a same-step-autoreset vector env until ``total_episodes`` are done.

    Returns one :class:`UpdateStats` per update made in this call. Calling again with the same
    ``vec_env`` continues its episodes in flight; another env object is reset first.
    """
    if not (isinstance(total_episodes, int) and total_episodes >= 0):
        raise ValueError(f"total_episodes={total_episodes!r} must be a whole number >= 0")
    _check_vector_env(vec_env, agent)
    cfg = agent.config
    gen = agent.generator
    num_envs = int(vec_env.num_envs)
    rb_level, power_level = agent.rb_level, agent.power_level
    num_rbs = agent.num_rbs

    if agent._in_flight is None or agent._in_flight.env is not vec_env:
        reset_seed = int(np.random.SeedSequence([cfg.seed, agent.env_resets]).generate_state(1)[0])
        obs, _ = vec_env.reset(seed=reset_seed)
        agent.env_resets += 1
        agent._in_flight = _InFlight(vec_env, _as_obs_batch(obs, num_envs, agent.obs_dim))
    flight = agent._in_flight

    history: list[UpdateStats] = []
    while agent.episodes_done < total_episodes:
        # 1. Rollout: step every sub-environment until enough episodes have finished.
        steps: list[_Step] = []
        finished_returns: list[float] = []
        # The last rollout stops at the target: --episodes 1 must not train a whole batch.
        wanted = min(cfg.update_every_episodes, total_episodes - agent.episodes_done)
        while len(finished_returns) < wanted:
            with torch.no_grad():
                s_eta = torch.from_numpy(flight.obs)
                rb_logits = rb_level.logits(s_eta)
                rb = _sample(rb_logits, gen)
                s_p = power_level_state(s_eta, rb, num_rbs)
                power_logits = power_level.logits(s_p)
                power = _sample(power_logits, gen)
                logp_rb, _ = _log_prob_entropy(rb_logits, rb)
                logp_power, _ = _log_prob_entropy(power_logits, power)
                value_rb, value_power = rb_level.value(s_eta), power_level.value(s_p)

            actions = torch.cat([rb, power], dim=1).numpy()
            next_obs, rewards, terminated, truncated, infos = vec_env.step(actions)
            next_obs = _as_obs_batch(next_obs, num_envs, agent.obs_dim)
            # Copies: a vector env may hand out buffers it overwrites on its next step.
            rewards = np.array(rewards, dtype=np.float64).reshape(num_envs)
            terminated = np.array(terminated, dtype=bool).reshape(num_envs)
            truncated = np.array(truncated, dtype=bool).reshape(num_envs)
            dones = terminated | truncated

            # Truncation (period over) is not termination: bootstrap both levels with their
            # critic at the episode's last observation. The power critic needs that state's
            # RB choice too, drawn from the current RB policy as the next step would.
            boot_rb = torch.zeros(num_envs)
            boot_power = torch.zeros(num_envs)
            cut = np.flatnonzero(truncated & ~terminated)
            if cut.size:
                final_obs = torch.from_numpy(_final_obs(infos, cut, agent.obs_dim))
                with torch.no_grad():
                    final_rb = _sample(rb_level.logits(final_obs), gen)
                    boot_rb[cut] = rb_level.value(final_obs)
                    final_s_p = power_level_state(final_obs, final_rb, num_rbs)
                    boot_power[cut] = power_level.value(final_s_p)

            steps.append(
                _Step(
                    s_eta=s_eta,
                    s_p=s_p,
                    rb=rb,
                    power=power,
                    logp_rb=logp_rb,
                    logp_power=logp_power,
                    value_rb=value_rb,
                    value_power=value_power,
                    boot_rb=boot_rb,
                    boot_power=boot_power,
                    rewards=torch.from_numpy(rewards),
                    terminated=torch.from_numpy(terminated),
                    dones=torch.from_numpy(dones),
                )
            )

            flight.episode_return += rewards
            flight.episode_length += 1
            _accumulate_reward_terms(flight.reward_terms, infos, dones)
            for i in np.flatnonzero(dones):
                record = EpisodeRecord(
                    episode=agent.episodes_done,
                    env_index=int(i),
                    episode_return=float(flight.episode_return[i]),
                    length=int(flight.episode_length[i]),
                    reward_terms=flight.reward_terms[i],
                )
                agent.episodes_done += 1
                finished_returns.append(record.episode_return)
                if on_episode is not None:
                    on_episode(record)
                flight.episode_return[i] = 0.0
                flight.episode_length[i] = 0
                flight.reward_terms[i] = {}
            agent.env_steps += num_envs
            flight.obs = next_obs

        # Episodes still running at the cut continue next rollout: bootstrap them here.
        with torch.no_grad():
            s_eta_cut = torch.from_numpy(flight.obs)
            rb_cut = _sample(rb_level.logits(s_eta_cut), gen)
            cut_rb = rb_level.value(s_eta_cut)
            cut_power = power_level.value(power_level_state(s_eta_cut, rb_cut, num_rbs))
        batch = _Step(*(torch.stack(column) for column in zip(*steps, strict=True)))

        # 2. Advantages: GAE per level, the same rewards, each level's own critic. Inside an
        # episode the next state's value is the next step's; at an episode end it is the
        # truncation bootstrap (0 when terminated); at the rollout's end, the cut value.
        next_rb = torch.cat([batch.value_rb[1:], cut_rb[None]])
        next_rb = torch.where(batch.dones, batch.boot_rb, next_rb)
        gae_rb = compute_gae(
            batch.rewards,
            batch.value_rb,
            next_rb,
            batch.terminated,
            batch.dones,
            cfg.gamma,
            cfg.gae_lambda,
        )
        next_power = torch.cat([batch.value_power[1:], cut_power[None]])
        next_power = torch.where(batch.dones, batch.boot_power, next_power)
        gae_power = compute_gae(
            batch.rewards,
            batch.value_power,
            next_power,
            batch.terminated,
            batch.dones,
            cfg.gamma,
            cfg.gae_lambda,
        )

        # 3. RB level update on its own transitions (s_eta, a_eta).
        rb_stats = ppo_update(
            rb_level,
            states=batch.s_eta.flatten(0, 1),
            actions=batch.rb.flatten(0, 1),
            old_log_probs=batch.logp_rb.flatten(),
            advantages=torch.from_numpy(gae_rb.advantages).float().flatten(),
            returns=torch.from_numpy(gae_rb.returns).float().flatten(),
            old_values=batch.value_rb.flatten(),
            cfg=cfg,
            generator=gen,
        )

        # 4. Power level update on its own transitions (s_p, a_p), independently.
        power_stats = ppo_update(
            power_level,
            states=batch.s_p.flatten(0, 1),
            actions=batch.power.flatten(0, 1),
            old_log_probs=batch.logp_power.flatten(),
            advantages=torch.from_numpy(gae_power.advantages).float().flatten(),
            returns=torch.from_numpy(gae_power.returns).float().flatten(),
            old_values=batch.value_power.flatten(),
            cfg=cfg,
            generator=gen,
        )

        # 5. Logging.
        agent.updates_done += 1
        stats = UpdateStats(
            update=agent.updates_done,
            episodes=agent.episodes_done,
            env_steps=agent.env_steps,
            episode_returns=tuple(finished_returns),
            rb=rb_stats,
            power=power_stats,
        )
        history.append(stats)
        if on_update is not None:
            on_update(stats)
    return history


class _Step(NamedTuple):
    """One vector step of the rollout (leading axis N); stacked, a rollout (axes T, N)."""

    s_eta: torch.Tensor
    s_p: torch.Tensor
    rb: torch.Tensor
    power: torch.Tensor
    logp_rb: torch.Tensor
    logp_power: torch.Tensor
    value_rb: torch.Tensor
    value_power: torch.Tensor
    boot_rb: torch.Tensor
    """V_eta(final obs) where truncated (not terminated), else 0."""
    boot_power: torch.Tensor
    rewards: torch.Tensor
    terminated: torch.Tensor
    dones: torch.Tensor


def ppo_update(
    level: PPOLevel,
    states: torch.Tensor,
    actions: torch.Tensor,
    old_log_probs: torch.Tensor,
    advantages: torch.Tensor,
    returns: torch.Tensor,
    old_values: torch.Tensor,
    cfg: HPPOConfig,
    generator: torch.Generator,
) -> LevelStats:
    """Clipped-surrogate actor (Eq. 22) and MSE critic (Eq. 23) epochs over one level's batch."""
    totals = np.zeros(5)
    count = 0
    for _ in range(cfg.update_epochs):
        order = torch.randperm(len(states), generator=generator)
        for index in torch.tensor_split(order, cfg.num_minibatches):
            if index.numel() == 0:
                continue
            log_prob, entropy = _log_prob_entropy(level.logits(states[index]), actions[index])
            log_ratio = log_prob - old_log_probs[index]
            ratio = log_ratio.exp()
            adv = advantages[index]
            if adv.numel() > 1:
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            clipped = ratio.clamp(1.0 - cfg.clip_epsilon, 1.0 + cfg.clip_epsilon)
            policy_loss = torch.max(-adv * ratio, -adv * clipped).mean()
            actor_loss = policy_loss - cfg.entropy_coef * entropy.mean()
            level.actor_optimizer.zero_grad()
            actor_loss.backward()
            nn.utils.clip_grad_norm_(level.actor.parameters(), cfg.max_grad_norm)
            level.actor_optimizer.step()

            value_loss = (level.value(states[index]) - returns[index]).pow(2).mean()
            level.critic_optimizer.zero_grad()
            value_loss.backward()
            nn.utils.clip_grad_norm_(level.critic.parameters(), cfg.max_grad_norm)
            level.critic_optimizer.step()

            with torch.no_grad():
                approx_kl = ((ratio - 1.0) - log_ratio).mean()
                clip_fraction = ((ratio - 1.0).abs() > cfg.clip_epsilon).float().mean()
            totals += [
                policy_loss.item(),
                value_loss.item(),
                entropy.mean().item(),
                approx_kl.item(),
                clip_fraction.item(),
            ]
            count += 1
    means = totals / max(count, 1)
    return_var = returns.var().item() if returns.numel() > 1 else 0.0
    explained = (
        1.0 - (returns - old_values).var().item() / return_var if return_var > 0 else float("nan")
    )
    return LevelStats(*(float(x) for x in means), explained_variance=float(explained))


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
        num_links = self.agent.num_links
        rb_index, power_index = action[:num_links], action[num_links:]
        if link_mask is not None:
            rb_index = np.where(np.asarray(link_mask, dtype=bool), rb_index, NO_RB)
        return Allocation(rb_index=rb_index.astype(np.int64), power_index=power_index)


def as_vector_env(env: gymnasium.Env) -> gymnasium.vector.SyncVectorEnv:
    """One ``gymnasium.Env`` as a one-element vector env with same-step autoreset."""
    return gymnasium.vector.SyncVectorEnv([lambda: env], autoreset_mode=AutoresetMode.SAME_STEP)


# Helpers -----------------------------------------------------------------------------------


def _dims_from_spaces(
    observation_space: gymnasium.Space, action_space: gymnasium.Space
) -> tuple[int, int, int, int]:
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
    return int(observation_space.shape[0]), num_links, int(nvec[0]), int(nvec[num_links])


def _check_vector_env(vec_env: Any, agent: HPPOAgent) -> None:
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
        dims = _dims_from_spaces(obs_space, act_space)
        expected = (agent.obs_dim, agent.num_links, agent.num_rbs, agent.num_powers)
        if dims != expected:
            raise ValueError(
                f"vector env has (obs_dim, M, K, P)={dims}; the agent was built for {expected}"
            )


def _as_obs_batch(obs: Any, num_envs: int, obs_dim: int) -> np.ndarray:
    obs = np.array(obs, dtype=np.float32)  # a copy, kept in the rollout
    if obs.shape != (num_envs, obs_dim):
        raise ValueError(
            f"vector env returned obs of shape {obs.shape}; expected {(num_envs, obs_dim)}"
        )
    return np.ascontiguousarray(obs)


def _final_obs(infos: dict[str, Any], index: np.ndarray, obs_dim: int) -> np.ndarray:
    if "final_obs" not in infos:
        raise ValueError(
            "a sub-environment was truncated but infos has no 'final_obs': HPPO expects "
            "same-step autoreset (AutoresetMode.SAME_STEP), the last observation in "
            "infos['final_obs'][i]"
        )
    rows = [np.asarray(infos["final_obs"][i], dtype=np.float32).reshape(obs_dim) for i in index]
    return np.stack(rows)


def _accumulate_reward_terms(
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
