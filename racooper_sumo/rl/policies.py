"""Learned policies behind the allocator interface: RACooper (HPPO) and the flat PPO baseline.

Both see the environment's observation s_eta (Eq. 20), rebuilt from the allocator context with
the same normalisation as `rl.env`, and act greedily, as the paper evaluates.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from racooper_sumo.config import ChannelConfig
from racooper_sumo.perception.detector import load_error_reason
from racooper_sumo.rl.agent import HPPOAgent, HPPOAllocator
from racooper_sumo.rl.allocators import NO_RB, Allocation, AllocationContext, Allocator
from racooper_sumo.rl.env import OBS_BOUND, OBSERVATION_LAYOUT, VALUE_SCALE
from racooper_sumo.rl.period import observation

PACKAGE_DATA = Path(__file__).resolve().parents[1] / "data"
DEFAULT_POLICY = PACKAGE_DATA / "racooper_hppo.pt"
"""HPPO policy shipped in the package, trained at 3 MHz by ``racooper-sumo train``."""
PAPER_POLICY = PACKAGE_DATA / "racooper_paper.pt"
"""The paper's agent as Table II writes it (``train --preset paper``, MLP, 20,000 episodes),
shipped beside the better policy (docs/results.md); run it with ``--policy``."""
DEFAULT_FLAT_POLICY = PACKAGE_DATA / "flat_ppo.zip"
"""Flat PPO (stable-baselines3) baseline shipped in the package."""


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


class PolicySpec(NamedTuple):
    """What a learned policy was trained for: its action space and observation layout."""

    num_links: int
    """M of its networks' shapes (a set network's weights run at any M)."""
    num_rbs: int
    """K."""
    power_levels_dbm: tuple[float, ...]
    """The levels its power indices stand for (P = their count)."""
    observation: str
    """Layout name of its observation (`rl.env.OBSERVATION_LAYOUT`): what each link's
    features are and how they are normalised."""
    recorded: bool
    """False where the file predates the record and the spec was inferred from its shapes."""
    any_links: bool = False
    """True for a set network, which reads each link's features and runs at any M; False for
    a flat state (network ``mlp``, flat PPO), tied to its own M."""
    max_links: int | None = None
    """The most links it was trained at (``max_links`` in the file; a file without it: its M)."""
    rate_model: str | None = None
    """The link abstraction it was trained under (`config.ChannelConfig.rate_model`), None
    where the file does not say."""

    @property
    def trained_max_links(self) -> int:
        """The most links it met in training."""
        return self.max_links if self.max_links is not None else self.num_links

    def describe(self, any_links: bool | None = None) -> str:
        levels = ", ".join(f"{p:g}" for p in self.power_levels_dbm)
        links = (
            f"M up to {self.trained_max_links} (set network: any M)"
            if (self.any_links if any_links is None else any_links)
            else f"M={self.num_links}"
        )
        return f"{links}, K={self.num_rbs}, power levels [{levels}] dBm"


def config_spec(channel: ChannelConfig) -> PolicySpec:
    """The spec a policy needs to run under ``channel``."""
    return PolicySpec(
        channel.num_links,
        channel.num_rbs,
        tuple(float(p) for p in channel.power_levels_dbm),
        OBSERVATION_LAYOUT,
        True,
        rate_model=channel.rate_model,
    )


def spec_record(channel: ChannelConfig, links_mix: Sequence[int] | None = None) -> dict:
    """The spec as plain values, stored beside a policy's weights when it is saved:
    ``max_links`` is the most links it is trained at (``channel.num_links``), ``links_mix``
    the numbers of link slots its training episodes were drawn from (`rl.env`), [M] without
    a mix."""
    spec = config_spec(channel)
    return {
        "num_links": spec.num_links,
        "num_rbs": spec.num_rbs,
        "power_levels_dbm": list(spec.power_levels_dbm),
        "observation": spec.observation,
        "max_links": spec.num_links,
        "links_mix": [int(m) for m in (links_mix or (spec.num_links,))],
        "rate_model": spec.rate_model,
    }


def _spec_from(
    record: dict | None,
    num_links: int,
    num_rbs: int,
    num_powers: int,
    obs_dim: int,
    any_links: bool = False,
):
    """The stored spec, or, for files saved before it was stored, one inferred from the
    network's shapes: their power levels are Table I's (every shipped policy was trained with
    them), their observation the one layout there was. A file without ``max_links`` was
    trained at its own M."""
    inferred_obs = 3 * num_links + num_links * num_rbs + 1
    if record is None:
        levels = ChannelConfig().power_levels_dbm
        if num_powers != len(levels) or obs_dim != inferred_obs:
            raise ValueError(
                f"network shapes (obs {obs_dim}, M={num_links}, K={num_rbs}, P={num_powers}) "
                "match no known observation layout"
            )
        return PolicySpec(num_links, num_rbs, tuple(levels), OBSERVATION_LAYOUT, False, any_links)
    max_links = record.get("max_links")
    spec = PolicySpec(
        int(record["num_links"]),
        int(record["num_rbs"]),
        tuple(float(p) for p in record["power_levels_dbm"]),
        str(record["observation"]),
        True,
        any_links,
        int(max_links) if max_links is not None else None,
        record.get("rate_model"),
    )
    if (spec.num_links, spec.num_rbs, len(spec.power_levels_dbm)) != (
        num_links,
        num_rbs,
        num_powers,
    ):
        raise ValueError("its recorded M, K and power levels disagree with its network")
    return spec


def check_spec(
    spec: PolicySpec,
    channel: ChannelConfig,
    what: str,
    fix: str = "train one for this configuration (`racooper-sumo train`) or leave the method "
    "out of --methods",
) -> str | None:
    """Refuse a policy whose per-link features (observation layout), K or power levels differ
    from ``channel``'s, or, for a flat state (network ``mlp``, flat PPO), whose M does; the
    message ends with ``fix``. A set network runs at any M: returns a note where ``channel``
    has more links than it was trained at, or another rate model than it records; else None.
    """
    wanted = config_spec(channel)
    same = (
        (spec.any_links or spec.num_links == wanted.num_links)
        and spec.num_rbs == wanted.num_rbs
        and len(spec.power_levels_dbm) == len(wanted.power_levels_dbm)
        and np.allclose(spec.power_levels_dbm, wanted.power_levels_dbm)
        and spec.observation == wanted.observation
    )
    if not same:
        layouts = (
            f" (observation {spec.observation} vs {wanted.observation})"
            if spec.observation != wanted.observation
            else ""
        )
        flat = (
            " (its flat state fixes M; a set network runs at any M)"
            if not spec.any_links and spec.num_links != wanted.num_links
            else ""
        )
        raise ValueError(
            f"{what}: trained for {spec.describe()}, configured "
            f"{wanted.describe(any_links=False)}{layouts}{flat}; {fix}"
        )
    notes = []
    if wanted.num_links > spec.trained_max_links:
        notes.append(
            f"trained at up to M={spec.trained_max_links} links, run at M={wanted.num_links}: "
            "its set network reads any M, but these states hold more links than it met in "
            f"training (train over a mix of M: `racooper-sumo train --links "
            f"{spec.trained_max_links},{wanted.num_links}` on a recording of "
            f"{wanted.num_links} slots)"
        )
    if spec.rate_model is not None and spec.rate_model != wanted.rate_model:
        notes.append(
            f"trained under rate model {spec.rate_model}, run under {wanted.rate_model} (the "
            "same state layout, other rates)"
        )
    return f"{what}: {'; '.join(notes)}" if notes else None


def load_hppo_policy(path: Path) -> tuple[HPPOAgent, PolicySpec]:
    """An HPPO file (weights-only torch load) and its spec; ValueError for anything else."""
    try:
        agent = HPPOAgent.load(path)
        spec = _spec_from(
            agent.env_spec,
            agent.num_links,
            agent.num_rbs,
            agent.num_powers,
            agent.obs_dim,
            agent.any_links,
        )
    except Exception as exc:  # torch raises unpickling, runtime, EOF and zip errors alike
        raise ValueError(
            f"{path}: not a readable HPPO policy ({load_error_reason(exc)}); pass a file "
            "written by `racooper-sumo train`"
        ) from None
    return agent, spec


def load_flat_policy(path: Path):
    """A flat PPO zip of stable-baselines3 and its spec, without unpickling anything.

    SB3 stores spaces, schedules and classes as cloudpickle (code a file could run); those are
    replaced by ones built here from the readable fields beside them (the observation shape and
    the action space's ``nvec``); the weights are read by SB3 with ``weights_only=True``.
    """
    import json
    import zipfile

    from gymnasium import spaces
    from stable_baselines3 import PPO
    from stable_baselines3.common.buffers import RolloutBuffer
    from stable_baselines3.common.policies import ActorCriticPolicy

    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data"))
        obs_dim = int(data["observation_space"]["_shape"][0])
        nvec = [int(v) for v in str(data["action_space"]["nvec"]).strip("[]").split()]
        num_links = len(nvec) // 2
        spec = _spec_from(data.get("racooper_env"), num_links, nvec[0], nvec[num_links], obs_dim)
        replaced = {
            key: None
            for key, value in data.items()
            if isinstance(value, dict) and ":serialized:" in value
        }
        replaced.update(
            policy_class=ActorCriticPolicy,
            observation_space=spaces.Box(-OBS_BOUND, OBS_BOUND, (obs_dim,), np.float32),
            action_space=spaces.MultiDiscrete(nvec),
            rollout_buffer_class=RolloutBuffer,
            clip_range=0.2,
        )
        model = PPO.load(path, device="cpu", custom_objects=replaced)
    except Exception as exc:  # zip, JSON, key and torch errors alike
        raise ValueError(
            f"{path}: not a readable flat PPO policy ({load_error_reason(exc)}); pass a .zip "
            "written by `racooper-sumo train --algo flat_ppo`"
        ) from None
    return model, spec


class LearnedMethods(NamedTuple):
    factories: dict[str, Callable[[], Allocator]]
    """Factories of the learned methods that can run under the configuration."""
    left_out: dict[str, str]
    """Method -> why it cannot (a shipped policy trained for another configuration)."""
    notes: dict[str, str]
    """Method -> what a user should know of a policy that runs (`check_spec`'s note: a set
    network run at more links than it was trained at, another rate model)."""


def load_learned(
    policy_path: Path | None = None,
    flat_path: Path | None = None,
    channel: ChannelConfig | None = None,
    wanted: Sequence[str] = ("racooper", "flat_ppo"),
) -> LearnedMethods:
    """Load the learned methods in ``wanted`` (default files: the shipped ones).

    A path given explicitly must exist and be a policy of its kind (ValueError naming its
    option otherwise). With ``channel``, each policy's spec is checked against it: a mismatch
    is an error for a file given explicitly and a ``left_out`` entry for a shipped one; a
    shipped file that is absent is simply not offered; a policy that runs with a note (a set
    network beyond the M it was trained at) has it in ``notes``.
    """
    factories: dict[str, Callable[[], Allocator]] = {}
    left_out: dict[str, str] = {}
    notes: dict[str, str] = {}
    for name, option, given, default, loader in (
        (RACooperAllocator.name, "--policy", policy_path, DEFAULT_POLICY, load_hppo_policy),
        (FlatPPOAllocator.name, "--flat-policy", flat_path, DEFAULT_FLAT_POLICY, load_flat_policy),
    ):
        path = Path(given) if given is not None else default
        if given is not None and not path.is_file():
            raise ValueError(
                f"{option} {path}: not found; pass an existing policy file or leave {option} out "
                "for the shipped one"
            )
        if name not in wanted and given is None:
            continue
        if not path.is_file():
            continue
        try:
            policy, spec = loader(path)
            note = None if channel is None else check_spec(spec, channel, f"{name} policy {path}")
        except ValueError as exc:
            if given is not None:
                raise ValueError(f"{option} {exc}") from None
            left_out[name] = str(exc)
            continue
        if note is not None:
            notes[name] = note
        if name == RACooperAllocator.name:
            factories[name] = lambda agent=policy: RACooperAllocator(agent)
        else:
            factories[name] = lambda model=policy: FlatPPOAllocator(model)
    return LearnedMethods(factories, left_out, notes)


def learned_allocators(
    policy_path: Path | None = None, flat_path: Path | None = None
) -> dict[str, Callable[[], Allocator]]:
    """Factories of the learned methods whose weights exist (shipped ones by default)."""
    return load_learned(policy_path, flat_path).factories
