"""The HPPO learner (paper Algorithm 1): rollout, advantages, both levels' PPO updates, logging.

:func:`train_hppo` reads top to bottom as CleanRL's PPO does. The learner steps all
sub-environments of a vector env (contract: `rl.vector`) until at least
``update_every_episodes`` episodes have finished (counted across sub-environments), then
updates both levels on everything collected. Episodes still running at that cut are
bootstrapped with the critic of their current observation and simply continue in the next
rollout. ``total_episodes`` is the run's target: training stops after the first update at
which the completed-episode counter reaches it (the last rollout collects only what is left),
so a resumed run given the same target trains only what is left. Episodes end in lockstep
when every sub-environment's period runs its T steps, so the counter moves in steps of up to
``num_envs``. The power critic's value of a next state s_p' needs that state's RB choice:
inside an episode it is the one the next step took; at a truncation or at the rollout's cut it
is drawn from the current RB policy.

Each level is updated on its own transitions, (s_eta, a_eta) and (s_p, a_p), with the same
rewards and its own critic's GAE. Implementation details (CleanRL's PPO): per-minibatch
advantage normalisation, clipped surrogate (Eq. 22), unclipped MSE critic loss (Eq. 23), a
separate Adam and a separate gradient-norm clip for each actor and each critic (one backward
pass serves both: their parameters are disjoint), joint entropy bonus.

A vector env may also report ``infos["waiting"]`` (bool [N]): rows whose sub-environment made
no real step (in a city, an RSU whose period ended before the others' waits for the next one;
`city.CityVectorEnv`). Their action was ignored and their reward is 0; they count no step and
no episode, and their transitions are left out of both updates. A waiting row follows an
episode end, so the advantages of real steps never flow through it.

Randomness: the agent's one ``torch.Generator`` draws every action and minibatch permutation;
the global torch and numpy RNGs are never read. Vector-environment resets are seeded from
(seed, number of resets so far) and tell the env how many periods each sub-environment has
played (``options={"periods_played": episodes done // N}``), so a recording's frames go on
where the last block of training left them: a run validated every 500 episodes walks the
whole recording, not its first 500 frames 40 times over.

Threads: on a machine with more than one CPU core for the process, a second Python thread
runs the power level's update beside the RB level's (each level's minibatch orders drawn
first, in the order one update after the other draws them), whatever torch's thread count.
Nothing that draws from the generator moves, so the numbers are those of one thread doing
everything in turn, at the same torch thread count. With one torch thread a level's
operators run on the thread that calls them, so the two levels take a core each.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NamedTuple

import numpy as np
import torch
from torch import nn

from racooper_sumo.rl.agent import HPPOAgent, HPPOConfig, PPOLevel, sample
from racooper_sumo.rl.networks import power_level_state
from racooper_sumo.rl.vector import (
    accumulate_reward_terms,
    check_vector_env,
    final_obs,
    obs_batch,
)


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


def log_prob(logits: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """Joint log-probability of ``actions`` [N, M] under M independent categoricals. [N]."""
    log_p = torch.log_softmax(logits, dim=-1)
    return log_p.gather(-1, actions.unsqueeze(-1)).squeeze(-1).sum(-1)


def log_prob_entropy(
    logits: torch.Tensor, actions: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Joint log-probability and joint entropy of the M independent categoricals. Shape [N]."""
    log_p = torch.log_softmax(logits, dim=-1)
    joint_log_prob = log_p.gather(-1, actions.unsqueeze(-1)).squeeze(-1).sum(-1)
    entropy = -(log_p.exp() * log_p).sum(-1).sum(-1)
    return joint_log_prob, entropy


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


class Rollout(NamedTuple):
    """Preallocated storage of a rollout, axes [capacity, N, ...]; the first ``steps`` rows of
    each field are one rollout's vector steps. Torch tensors feed the networks; rewards and
    episode ends are numpy, as the environment gives them and GAE reads them."""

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
    rewards: np.ndarray
    terminated: np.ndarray
    dones: np.ndarray
    waiting: np.ndarray
    """The row made no real step (``infos["waiting"]``): left out of the updates."""

    @classmethod
    def allocate(cls, capacity: int, num_envs: int, agent: HPPOAgent) -> Rollout:
        shape = (capacity, num_envs)
        power_state_dim = agent.obs_dim + agent.num_links * agent.num_rbs
        links = (*shape, agent.num_links)
        values = [torch.zeros(shape) for _ in range(6)]
        return cls(
            torch.zeros(*shape, agent.obs_dim),
            torch.zeros(*shape, power_state_dim),
            torch.zeros(links, dtype=torch.int64),
            torch.zeros(links, dtype=torch.int64),
            *values,
            np.zeros(shape),
            np.zeros(shape, dtype=bool),
            np.zeros(shape, dtype=bool),
            np.zeros(shape, dtype=bool),
        )

    def grown(self) -> Rollout:
        """Twice the capacity, the rows so far kept."""
        return Rollout(
            *(
                torch.cat([f, torch.zeros_like(f)])
                if isinstance(f, torch.Tensor)
                else np.concatenate([f, np.zeros_like(f)])
                for f in self
            )
        )

    def first(self, steps: int) -> Rollout:
        return Rollout(*(f[:steps] for f in self))


class InFlight:
    """Where the vector environment stands between rollouts (and between ``learn`` calls)."""

    def __init__(self, env: Any, obs: np.ndarray, agent: HPPOAgent) -> None:
        num_envs = obs.shape[0]
        self.env = env
        self.obs = torch.from_numpy(obs.copy())
        """The current observations s_eta [N, D]."""
        self.episode_return = np.zeros(num_envs)
        self.episode_length = np.zeros(num_envs, dtype=np.int64)
        self.reward_terms: list[dict[str, float]] = [{} for _ in range(num_envs)]
        self.rollout = Rollout.allocate(64, num_envs, agent)
        """Reused by every rollout (grown when one needs more steps)."""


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
    check_vector_env(vec_env, agent.dims)
    cfg = agent.config
    gen = agent.generator
    num_envs = int(vec_env.num_envs)
    rb_level, power_level = agent.rb_level, agent.power_level
    num_rbs, obs_dim = agent.num_rbs, agent.obs_dim

    if agent._in_flight is None or agent._in_flight.env is not vec_env:
        reset_seed = int(np.random.SeedSequence([cfg.seed, agent.env_resets]).generate_state(1)[0])
        played = agent.episodes_done // num_envs
        obs, _ = vec_env.reset(seed=reset_seed, options={"periods_played": played})
        agent.env_resets += 1
        agent._in_flight = InFlight(vec_env, obs_batch(obs, num_envs, obs_dim), agent)
    flight = agent._in_flight

    history: list[UpdateStats] = []
    while agent.episodes_done < total_episodes:
        # 1. Rollout: step every sub-environment until enough episodes have finished.
        buf = flight.rollout
        buf.boot_rb.zero_()
        buf.boot_power.zero_()
        finished_returns: list[float] = []
        # The last rollout stops at the target: --episodes 1 must not train a whole batch.
        wanted = min(cfg.update_every_episodes, total_episodes - agent.episodes_done)
        step = 0
        while len(finished_returns) < wanted:
            if step == len(buf.rewards):
                buf = flight.rollout = buf.grown()
            s_eta = buf.s_eta[step]
            s_eta.copy_(flight.obs)
            with torch.no_grad():
                rb_logits = rb_level.logits(s_eta)
                rb = sample(rb_logits, gen)
                s_p = power_level_state(s_eta, rb, num_rbs, out=buf.s_p[step])
                power_logits = power_level.logits(s_p)
                power = sample(power_logits, gen)
                buf.rb[step] = rb
                buf.power[step] = power
                buf.logp_rb[step] = log_prob(rb_logits, rb)
                buf.logp_power[step] = log_prob(power_logits, power)

            next_obs, rewards, terminated, truncated, infos = vec_env.step(
                torch.cat([rb, power], dim=1).numpy()
            )
            # Copies: a vector env may overwrite its arrays on its next step.
            flight.obs.numpy()[...] = obs_batch(next_obs, num_envs, obs_dim)
            buf.rewards[step] = np.reshape(rewards, num_envs)
            buf.terminated[step] = np.reshape(terminated, num_envs)
            truncated = np.array(truncated, dtype=bool).reshape(num_envs)
            waiting = buf.waiting[step]
            waiting[:] = np.reshape(infos.get("waiting", False), -1)
            dones = buf.dones[step]
            np.logical_or(buf.terminated[step], truncated, out=dones)

            # Truncation (period over) is not termination: bootstrap both levels with their
            # critic at the episode's last observation. The power critic needs that state's
            # RB choice too, drawn from the current RB policy as the next step would.
            cut = np.flatnonzero(truncated & ~buf.terminated[step])
            if cut.size:
                last_obs = torch.from_numpy(final_obs(infos, cut, obs_dim))
                with torch.no_grad():
                    last_rb = sample(rb_level.logits(last_obs), gen)
                    buf.boot_rb[step, cut] = rb_level.value(last_obs)
                    last_s_p = power_level_state(last_obs, last_rb, num_rbs)
                    buf.boot_power[step, cut] = power_level.value(last_s_p)

            flight.episode_return += buf.rewards[step]
            flight.episode_length += ~waiting
            accumulate_reward_terms(flight.reward_terms, infos, dones)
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
            agent.env_steps += num_envs - int(waiting.sum())
            step += 1

        # Episodes still running at the cut continue next rollout: bootstrap them here.
        with torch.no_grad():
            rb_at_cut = sample(rb_level.logits(flight.obs), gen)
            cut_rb = rb_level.value(flight.obs)
            cut_power = power_level.value(power_level_state(flight.obs, rb_at_cut, num_rbs))
        batch = buf.first(step)
        # The critics' values of the rollout's states, in one pass each: the weights did not
        # change during the rollout, so these are the values each step would have computed (to
        # float rounding: 2,000 rows sum in another order than 10). One call, not one a step.
        with torch.no_grad():
            batch.value_rb.copy_(rb_level.value(batch.s_eta.flatten(0, 1)).view(step, -1))
            batch.value_power.copy_(power_level.value(batch.s_p.flatten(0, 1)).view(step, -1))

        # 2. Advantages: GAE per level, the same rewards, each level's own critic. Inside an
        # episode the next state's value is the next step's; at an episode end it is the
        # truncation bootstrap (0 when terminated); at the rollout's end, the cut value.
        adv_rb, ret_rb = level_gae(batch, batch.value_rb, batch.boot_rb, cut_rb, cfg)
        adv_power, ret_power = level_gae(batch, batch.value_power, batch.boot_power, cut_power, cfg)

        # 3-4. Each level's update on its own transitions, (s_eta, a_eta) and (s_p, a_p).
        real = torch.from_numpy(~batch.waiting.reshape(-1))

        def rows(t: torch.Tensor, real: torch.Tensor = real) -> torch.Tensor:
            """[T, N, ...] -> the real steps' rows, [steps, ...] (waiting rows left out)."""
            return t.flatten(0, 1)[real]

        rb_batch = LevelBatch(
            rows(batch.s_eta), rows(batch.rb), rows(batch.logp_rb), rows(adv_rb),
            rows(ret_rb), rows(batch.value_rb),
        )  # fmt: skip
        power_batch = LevelBatch(
            rows(batch.s_p), rows(batch.power), rows(batch.logp_power), rows(adv_power),
            rows(ret_power), rows(batch.value_power),
        )  # fmt: skip
        rb_stats, power_stats = update_levels(
            (rb_level, power_level), (rb_batch, power_batch), cfg, gen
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


def level_gae(
    batch: Rollout,
    values: torch.Tensor,
    boot: torch.Tensor,
    at_cut: torch.Tensor,
    cfg: HPPOConfig,
) -> tuple[torch.Tensor, torch.Tensor]:
    """One level's advantages and returns [T, N] (float32) over the rollout ``batch``, from
    its critic's ``values`` [T, N], truncation bootstraps ``boot`` [T, N] and values of the
    observations at the cut ``at_cut`` [N]."""
    following = torch.cat([values[1:], at_cut[None]])
    following = torch.where(torch.from_numpy(batch.dones), boot, following)
    gae = compute_gae(
        batch.rewards,
        values.numpy(),
        following.numpy(),
        batch.terminated,
        batch.dones,
        cfg.gamma,
        cfg.gae_lambda,
    )
    return torch.from_numpy(gae.advantages).float(), torch.from_numpy(gae.returns).float()


class LevelBatch(NamedTuple):
    """One level's transitions of a rollout, the real steps' rows only."""

    states: torch.Tensor
    actions: torch.Tensor
    old_log_probs: torch.Tensor
    advantages: torch.Tensor
    returns: torch.Tensor
    old_values: torch.Tensor


def minibatch_orders(size: int, cfg: HPPOConfig, generator: torch.Generator) -> list[torch.Tensor]:
    """One permutation of a level's ``size`` rows per epoch, drawn from ``generator``."""
    return [torch.randperm(size, generator=generator) for _ in range(cfg.update_epochs)]


def cores_available() -> int:
    """CPU cores this process may run on (its affinity where the platform tells it)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def update_levels(
    levels: tuple[PPOLevel, PPOLevel],
    batches: tuple[LevelBatch, LevelBatch],
    cfg: HPPOConfig,
    generator: torch.Generator,
) -> tuple[LevelStats, LevelStats]:
    """Both levels' PPO updates: the RB level's minibatch orders are drawn first, then the
    power level's, as two updates one after the other would draw them. The levels share no
    parameter, optimiser or tensor, so where the process has two cores (`cores_available`)
    they run on two threads at once (their operators release the GIL); every number is the
    same either way."""
    orders = [minibatch_orders(len(batch.states), cfg, generator) for batch in batches]
    jobs = [
        (level, *batch, cfg, generator, order)
        for level, batch, order in zip(levels, batches, orders, strict=True)
    ]
    if cores_available() < 2:
        return ppo_update(*jobs[0]), ppo_update(*jobs[1])
    with ThreadPoolExecutor(max_workers=1) as pool:
        power = pool.submit(ppo_update, *jobs[1])
        rb = ppo_update(*jobs[0])
        return rb, power.result()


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
    orders: Sequence[torch.Tensor] | None = None,
) -> LevelStats:
    """Clipped-surrogate actor (Eq. 22) and MSE critic (Eq. 23) epochs over one level's batch,
    each epoch's minibatches in the order of ``orders`` (one permutation an epoch), drawn from
    ``generator`` when not given."""
    totals: list[torch.Tensor] = []
    if orders is None:
        orders = minibatch_orders(len(states), cfg, generator)
    for order in orders:
        for index in torch.tensor_split(order, cfg.num_minibatches):
            if index.numel() == 0:
                continue
            minibatch = states[index]
            log_prob_new, entropy = log_prob_entropy(level.logits(minibatch), actions[index])
            log_ratio = log_prob_new - old_log_probs[index]
            ratio = log_ratio.exp()
            adv = advantages[index]
            if adv.numel() > 1:
                adv = (adv - adv.mean()) / (adv.std() + 1e-8)
            clipped = ratio.clamp(1.0 - cfg.clip_epsilon, 1.0 + cfg.clip_epsilon)
            policy_loss = torch.max(-adv * ratio, -adv * clipped).mean()
            entropy = entropy.mean()
            actor_loss = policy_loss - cfg.entropy_coef * entropy
            value_loss = (level.value(minibatch) - returns[index]).pow(2).mean()

            # One backward for both losses: actor and critic share no parameter, so each
            # gets exactly its own loss's gradient, clipped and stepped on its own.
            level.actor_optimizer.zero_grad()
            level.critic_optimizer.zero_grad()
            (actor_loss + value_loss).backward()
            nn.utils.clip_grad_norm_(level.actor.parameters(), cfg.max_grad_norm, foreach=True)
            nn.utils.clip_grad_norm_(level.critic.parameters(), cfg.max_grad_norm, foreach=True)
            level.actor_optimizer.step()
            level.critic_optimizer.step()

            with torch.no_grad():
                approx_kl = ((ratio - 1.0) - log_ratio).mean()
                clip_fraction = ((ratio - 1.0).abs() > cfg.clip_epsilon).float().mean()
                totals.append(
                    torch.stack([policy_loss, value_loss, entropy, approx_kl, clip_fraction])
                )
    means = torch.stack(totals).double().mean(0).tolist() if totals else [0.0] * 5
    return_var = returns.var().item() if returns.numel() > 1 else 0.0
    explained = (
        1.0 - (returns - old_values).var().item() / return_var if return_var > 0 else float("nan")
    )
    return LevelStats(*means, explained_variance=float(explained))
