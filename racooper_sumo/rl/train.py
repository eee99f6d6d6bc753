"""Training of the RACooper policy (HPPO) and of the flat PPO baseline, with validation.

``train_racooper`` trains HPPO on a batched environment over the recording's training frames,
validates every ``val_every`` episodes on the validation frames (greedy policy, one episode per
frame, the mean return; Random's mean return on the same frames as the reference, as in the
paper's Fig. 4), writes a CSV and a TensorBoard log, and saves an atomic training checkpoint at
each validation so ``resume`` continues where it stopped. Every block between two validations
starts from a reset of the environments seeded from (seed, block), and the checkpoint holds
the agent's generator, optimizers and counters, so a resumed run gives the same weights as an
uninterrupted one.

A mix of M (``links_mix``, `train --links`): the envs have M = ``channel.num_links`` slots (the
mix's largest) and each episode opens the first m of them, m drawn from the mix (`rl.env`);
validation draws its episodes' m the same way, the same draws at every validation. The policy
file records the mix and its largest M (``max_links``, `rl.policies.spec_record`).
"""

from __future__ import annotations

import csv
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from racooper_sumo.config import SimConfig
from racooper_sumo.rl.agent import (
    DEFAULT_PRESET,
    HPPOAgent,
    HPPOConfig,
    hppo_preset,
    saved_links_mix,
)
from racooper_sumo.rl.env import BatchedRACooperEnv
from racooper_sumo.rl.policies import (
    DEFAULT_FLAT_POLICY,
    DEFAULT_POLICY,
    PAPER_POLICY,
    spec_record,
)
from racooper_sumo.rl.ppo import train_hppo
from racooper_sumo.rl.sharded import training_env

# The shipped policies' paths live in rl.policies, which loads them; they stay importable from
# here, where users and the tests have imported them.
__all__ = [
    "DEFAULT_FLAT_POLICY",
    "DEFAULT_POLICY",
    "PAPER_POLICY",
    "train_racooper",
    "validation_return",
]


def validation_return(
    env: BatchedRACooperEnv, policy: Callable[[np.ndarray], np.ndarray], episodes: int, seed: int
) -> float:
    """Mean undiscounted return of ``policy`` over ``episodes`` episodes of ``env``."""
    obs, _ = env.reset(seed=seed)
    returns: list[float] = []
    running = np.zeros(env.num_envs)
    while len(returns) < episodes:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        running += reward
        for i in np.flatnonzero(terminated | truncated):
            returns.append(float(running[i]))
            running[i] = 0.0
    return float(np.mean(returns[:episodes]))


def _append_csv(path: Path, row: dict) -> None:
    new = not path.exists()
    with path.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(row))
        if new:
            writer.writeheader()
        writer.writerow(row)
        handle.flush()
        os.fsync(handle.fileno())


def train_racooper(
    config: SimConfig,
    data: Path,
    train_indices: Sequence[int],
    val_indices: Sequence[int],
    episodes: int,
    out: Path,
    log_dir: Path,
    num_envs: int = 16,
    val_every: int = 100,
    hppo: HPPOConfig | None = None,
    resume: bool = False,
    detector_path: Path | None = None,
    log: Callable[[str], None] = print,
    env_workers: int = 1,
    encodings: Path | None = None,
    links_mix: Sequence[int] | None = None,
) -> HPPOAgent:
    """Train HPPO for ``episodes`` episodes; returns the agent (also saved at ``out``).
    ``hppo`` defaults to the shipped policy's preset (`rl.agent.DEFAULT_PRESET`).
    ``env_workers`` > 1 steps the training environments in as many processes
    (`rl.sharded`; the same seed gives the same weights at the same count). ``encodings``:
    a folder where the frames' sparse encodings are kept between runs
    (`rl.encoding_store`; the same weights with or without it). ``links_mix``: the numbers
    of open link slots the episodes draw from (see the module), None for every slot."""
    check_resume(log_dir, resume)
    if resume:  # before the envs are built
        state = log_dir / "training_state.pt"
        check_resumed_mix(saved_links_mix(state), links_mix, config.channel.num_links)
    train_env = training_env(
        num_envs,
        config,
        data,
        env_workers,
        detector_path=detector_path,
        indices=train_indices,
        encodings=encodings,
        link_mix=links_mix,
    )
    val_env = BatchedRACooperEnv(
        len(val_indices),
        config,
        source=data,
        detector=train_env.detector,
        indices=val_indices,
        encodings=encodings,
        link_mix=links_mix,
    )
    try:
        return train_loop(
            config,
            train_env,
            val_env,
            len(val_indices),
            episodes,
            out,
            log_dir,
            val_every=val_every,
            hppo=hppo,
            resume=resume,
            log=log,
            links_mix=links_mix,
        )
    finally:
        train_env.close()
        val_env.close()


def check_resume(log_dir: Path, resume: bool) -> None:
    """Refuse ``--resume`` where ``log_dir`` holds no training state to continue."""
    if resume and not (log_dir / "training_state.pt").is_file():
        raise ValueError(
            f"--resume: no training state {log_dir / 'training_state.pt'} to continue; run "
            "without --resume to start fresh, or pass the --log-dir of the run to continue"
        )


def check_resumed_mix(trained: Sequence[int], links_mix: Sequence[int] | None, num_links: int):
    """Refuse to resume a run over another mix of M (``links_mix``, None: every episode at
    ``num_links``) than the one it was trained over (``trained``)."""
    given = sorted({int(m) for m in links_mix}) if links_mix is not None else [num_links]
    if list(trained) != given:
        raise ValueError(
            f"--links {','.join(map(str, given))}: the run resumed was trained over "
            f"{','.join(map(str, trained))}; pass --links {','.join(map(str, trained))} to "
            "continue it"
        )


def train_loop(
    config: SimConfig,
    train_env: Any,
    val_env: Any,
    val_episodes: int,
    episodes: int,
    out: Path,
    log_dir: Path,
    val_every: int = 100,
    hppo: HPPOConfig | None = None,
    resume: bool = False,
    log: Callable[[str], None] = print,
    before_validation: Callable[[], None] | None = None,
    after_validation: Callable[[], None] | None = None,
    val_seed: int = 1,
    links_mix: Sequence[int] | None = None,
) -> HPPOAgent:
    """HPPO on the vector env ``train_env``, validated every ``val_every`` episodes on
    ``val_episodes`` greedy episodes of ``val_env`` (Random's return on the same as the
    reference). ``before_validation`` and ``after_validation`` run around each validation (a
    city closes the one SUMO there and starts the other: libsumo holds one simulation per
    process; the next block restarts the training city from its seed). Every
    validation resets ``val_env`` with ``val_seed``. ``links_mix``: the mix of M the envs
    draw from, recorded in the policy file."""
    from torch.utils.tensorboard import SummaryWriter

    state_path = log_dir / "training_state.pt"
    check_resume(log_dir, resume)
    log_dir.mkdir(parents=True, exist_ok=True)
    if resume:
        check_resumed_mix(saved_links_mix(state_path), links_mix, config.channel.num_links)
        agent = HPPOAgent.load_training_state(state_path)
        log(f"resumed at episode {agent.episodes_done}")
    else:
        agent = HPPOAgent.from_spaces(
            train_env.single_observation_space,
            train_env.single_action_space,
            hppo or hppo_preset(DEFAULT_PRESET, seed=config.seed),
        )
        agent.env_spec = spec_record(config.channel, links_mix)
        for name in ("updates.csv", "validation.csv"):
            (log_dir / name).unlink(missing_ok=True)
    writer = SummaryWriter(str(log_dir / "tensorboard"))
    rng = np.random.default_rng(config.seed)
    space = train_env.single_action_space

    def random_policy(obs: np.ndarray) -> np.ndarray:
        return rng.integers(0, space.nvec, size=(len(obs), len(space.nvec)))

    def validate(policy: Callable[[np.ndarray], np.ndarray]) -> float:
        if before_validation is not None:
            before_validation()
        value = validation_return(val_env, policy, val_episodes, seed=val_seed)
        if after_validation is not None:
            after_validation()
        return value

    random_return = validate(random_policy)
    started = time.perf_counter()
    first_episode = target = agent.episodes_done
    while target < episodes:
        target = min(episodes, (agent.episodes_done // val_every + 1) * val_every)
        # Each block between validations starts fresh, seeded episodes: what a run resumed
        # from the block's checkpoint does, so resuming reproduces an uninterrupted run.
        agent.drop_episodes_in_flight()
        for stats in train_hppo(agent, train_env, target):
            row = {"seconds": round(time.perf_counter() - started, 2), **stats.as_dict()}
            _append_csv(log_dir / "updates.csv", row)
            for key, value in stats.as_dict().items():
                writer.add_scalar(f"train/{key}", value, stats.episodes)
        val = validate(lambda obs: agent.act(obs, greedy=True))
        elapsed = time.perf_counter() - started
        _append_csv(
            log_dir / "validation.csv",
            {
                "episodes": agent.episodes_done,
                "seconds": round(elapsed, 2),
                "racooper_return": val,
                "random_return": random_return,
            },
        )
        writer.add_scalar("val/racooper_return", val, agent.episodes_done)
        writer.add_scalar("val/random_return", random_return, agent.episodes_done)
        agent.save_training_state(state_path)
        agent.save(out)
        log(
            f"episodes {agent.episodes_done:>6}  val return {val:8.3f}  "
            f"(random {random_return:8.3f})  "
            f"{(agent.episodes_done - first_episode) / max(elapsed, 1e-9) * 3600:,.0f} episodes/h"
        )
    writer.close()
    return agent
