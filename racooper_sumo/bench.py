"""Throughput benchmarks: printed figures, never asserted by tests.

- channel sub-steps per second: fading update (Eq. 10) and rates (Eq. 11-12) for a batch of
  environments of M links and K RBs, counted as environment sub-steps per second;
- Max Rate decisions per second (the exhaustive (K P)^M search), and the time of one decision
  against M and K (coordinate ascent beyond the exhaustive range);
- SUMO periods per second on the given net with the configured traffic (libsumo, in process);
- crowds: at M = 4, 8 and 16 link slots, one live period's env step and the decisions of Max
  Rate, the oracle and (M <= 8) the look-ahead oracle (`crowd_figures`);
- a city's period (``bench --city``): the seconds of one evaluated period (association, every
  RSU's LiDARs, one batched backbone forward, the channels, interference and T steps of Max
  Rate at every RSU in one batch) against the number of RSUs on one SUMO run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from racooper_sumo.config import SimConfig
from racooper_sumo.phy.fading import advance_fading, doppler_correlation, initial_fading
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.phy.units import dbm_to_w


def _rate(work: Callable[[], int], seconds: float) -> float:
    """Calls ``work`` (which returns units done) until ``seconds`` pass; units per second."""
    work()  # warm caches and imports outside the timed loop
    done = 0
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        done += work()
    return done / elapsed


def channel_substeps_per_s(config: SimConfig, batch: int, seconds: float) -> float:
    """Environment sub-steps per second for ``batch`` environments stepped together."""
    rng = np.random.default_rng(0)
    channel = config.channel
    shape = (batch, channel.num_links, channel.num_rbs)
    alpha_lin = 10 ** (rng.uniform(-120, -80, size=shape[:2]) / 10)[..., None]
    rho = doppler_correlation(rng.uniform(0, config.traffic.max_speed_mps, size=shape[:2]))
    rb_index = rng.integers(0, channel.num_rbs, size=shape[:2])
    power_w = dbm_to_w(np.array(channel.power_levels_dbm))[
        rng.integers(0, len(channel.power_levels_dbm), size=shape[:2])
    ]
    noise_w = float(dbm_to_w(channel.noise_dbm))
    state = {"h": initial_fading(shape, rng)}

    def work() -> int:
        state["h"] = advance_fading(state["h"], rho, rng)
        gain = alpha_lin * np.abs(state["h"]) ** 2
        link_rates_bps(
            gain, rb_index, power_w, noise_w, channel.rb_bandwidth_hz, link=channel.link_model
        )
        return batch

    return _rate(work, seconds)


def max_rate_decisions_per_s(
    config: SimConfig, seconds: float, num_links: int | None = None, num_rbs: int | None = None
) -> float:
    """Max Rate decisions per second on random CSI, at the configured M and K or the given
    ones (exhaustive search while (K P)^M is small, coordinate ascent beyond)."""
    from racooper_sumo.rl.allocators import AllocationContext, MaxRateAllocator

    rng = np.random.default_rng(0)
    channel = config.channel
    num_links = num_links or channel.num_links
    num_rbs = num_rbs or channel.num_rbs
    contexts = [
        AllocationContext(
            gain_lin=10 ** (rng.uniform(-120, -80, size=(num_links, num_rbs)) / 10),
            large_scale_gain_db=np.full(num_links, -100.0),
            remaining_value=np.ones(num_links),
            link_mask=np.ones(num_links, dtype=bool),
            power_levels_w=dbm_to_w(np.array(channel.power_levels_dbm)),
            noise_w=float(dbm_to_w(channel.noise_dbm)),
            rb_bandwidth_hz=channel.bandwidth_hz / num_rbs,
            link=channel.link_model,
        )
        for _ in range(16)
    ]
    allocator = MaxRateAllocator()
    allocator.reset(np.random.default_rng(1))
    count = [0]

    def work() -> int:
        allocator.allocate(contexts[count[0] % len(contexts)])
        count[0] += 1
        return 1

    return _rate(work, seconds)


MAX_RATE_SIZES = ((4, 2), (8, 2), (8, 4), (16, 4), (16, 8))
"""(M, K) at which `bench` times a Max Rate decision."""


def sumo_periods_per_s(config: SimConfig, net_path: Path, seconds: float) -> tuple[float, float]:
    """(periods per second, mean vehicles in the network) after the configured warm-up."""
    from racooper_sumo.mobility import SumoMobility

    counts: list[int] = []
    with SumoMobility(net_path, config.traffic, config.timing.period_s, seed=config.seed) as mob:

        def work() -> int:
            counts.append(len(mob.step_period().ids))
            return 1

        rate = _rate(work, seconds)
    return rate, float(np.mean(counts))


def run_benchmarks(config: SimConfig, net_path: Path, seconds: float = 2.0) -> None:
    channel = config.channel
    print(
        f"channel: M={channel.num_links} links, K={channel.num_rbs} RBs, {seconds:g} s per figure"
    )
    for batch in (1, 16, 256, 4096):
        rate = channel_substeps_per_s(config, batch, seconds)
        print(f"  batch {batch:>5} envs: {rate:>12,.0f} env sub-steps/s")
    print(f"max rate search: {max_rate_decisions_per_s(config, seconds):,.0f} decisions/s")
    budget = max(seconds / 4, 0.2)
    for num_links, num_rbs in MAX_RATE_SIZES:
        rate = max_rate_decisions_per_s(config, budget, num_links, num_rbs)
        print(f"  max rate, M={num_links:>2}, K={num_rbs}: {1e3 / rate:6.2f} ms/decision")
    rate, vehicles = sumo_periods_per_s(config, net_path, seconds)
    print(
        f"sumo: {rate:,.1f} periods/s on {net_path.name} "
        f"({config.traffic.density_veh_per_h:g} veh/h/approach, mean {vehicles:.1f} vehicles, "
        f"period {config.timing.period_ms} ms)"
    )


STEP_CELLS = 4
"""Cells a CAV sends in one step in the fusion benchmark (a strong 1.5 MHz link at 16 kbit a
cell carries about four a 5 ms step)."""


def perception_figures(config: SimConfig, net_path: Path, periods: int = 5) -> dict[str, float]:
    """Seconds per period of LiDAR (RSU + CAVs) and of feature extraction, and seconds per step
    of fusion + heads for 1 and 16 environments batched."""
    import torch

    from racooper_sumo.live import LiveScenes
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.perception.model import IncrementalHeads
    from racooper_sumo.perception.selection import max_fusion, scatter_max_cells

    detector = load_detector(None, config.perception, config.features)
    lidar_s, encode_s = [], []
    with LiveScenes(config, net_path, detector, config.seed, np.random.default_rng(0)) as scenes:
        for _ in range(periods):
            scene = scenes.next(config.timing.period_s)
            lidar_s.append(scene.lidar_s)
            encode_s.append(scene.encode_s)
    encoded = scene.encoded
    figures = {
        "lidar_s_per_period": float(np.median(lidar_s)),
        "features_s_per_period": float(np.median(encode_s)),
    }
    generator = torch.Generator().manual_seed(0)
    for envs in (1, 16):
        rsu = encoded.rsu_features.expand(envs, -1, -1, -1).contiguous()
        cav = encoded.cav_features.expand(envs, -1, -1, -1, -1).contiguous()
        mask = torch.ones(envs, cav.shape[1], dtype=torch.bool)
        shape = (envs, cav.shape[1], *cav.shape[-2:])
        # A step's new cells: STEP_CELLS per CAV at random places (what a strong link sends).
        steps = [
            torch.rand(shape, generator=generator).flatten(2).argsort(-1)[..., :STEP_CELLS]
            for _ in range(11)
        ]
        masks = []
        for order in steps:
            new = torch.zeros(shape[0], shape[1], shape[2] * shape[3], dtype=torch.bool)
            masks.append(new.scatter_(-1, order, True).view(shape))
        with torch.no_grad():
            fused = rsu.permute(0, 2, 3, 1).contiguous()
            cav_cells = cav.permute(0, 1, 3, 4, 2).contiguous()
            reduced = detector.reduce(rsu)
            heads = IncrementalHeads(detector, envs, *reduced.shape[-2:])
            heads.reset(torch.arange(envs), reduced)
            start = None
            for k, new in enumerate(masks):  # the first call warms up, outside the timing
                if k == 1:
                    start = time.perf_counter()
                # What `CollaborativePeriods.step` does: fuse, reduce and run the heads only
                # where this step's cells reach, then L_det's inputs (the heads' output).
                changed = scatter_max_cells(fused, cav_cells, new)
                values = detector.reduce_cells(fused.view(-1, fused.shape[-1])[changed])
                heads.update(changed, values)
                heads.head_output()
            figures[f"fusion_heads_s_per_step_{envs}env"] = (time.perf_counter() - start) / 10
            sent = torch.stack(masks).any(dim=0)
            detector.heads(max_fusion(rsu, cav, sent, mask))
            start = time.perf_counter()
            for _ in range(3):
                detector.heads(max_fusion(rsu, cav, sent, mask))
            figures[f"dense_fusion_heads_s_per_step_{envs}env"] = (time.perf_counter() - start) / 3
    return figures


def env_steps_per_s(config: SimConfig, source: Path, envs: int, steps: int = 80) -> float:
    """Environment steps per second (perception in the loop) of a batched environment, random
    actions, on frames already encoded (the second pass over the same frames)."""
    from racooper_sumo.rl.env import BatchedRACooperEnv

    env = BatchedRACooperEnv(envs, config, source=source)
    nvec = env.single_action_space.nvec
    for _ in range(2):  # the first pass fills the frame cache; the second is timed
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        start = time.perf_counter()
        for _ in range(steps):
            env.step(rng.integers(0, nvec, size=(envs, len(nvec))))
        rate = steps * envs / (time.perf_counter() - start)
    env.close()
    return rate


class TrainingFigures(NamedTuple):
    """One HPPO training run's throughput and where its time went (shares of the run)."""

    steps_per_s: float
    """Environment steps per second, PPO updates included."""
    env_share: float
    """Inside the vector env's ``step`` (and the first reset)."""
    period_share: float
    """`CollaborativePeriods.step`: rates, selection, fusion, heads, L_det, reward (NaN
    where the envs step in worker processes)."""
    start_share: float
    """Episode starts: the frame, its channel draws, `CollaborativePeriods.start` (NaN
    where the envs step in worker processes)."""

    @property
    def learner_share(self) -> float:
        """Outside the environment: acting, GAE and the PPO updates."""
        return 1.0 - self.env_share


def training_figures(
    config: SimConfig,
    source: Path,
    envs: int,
    episodes: int = 200,
    frames: int = 64,
    network: str = "mlp",
    env_workers: int = 1,
) -> TrainingFigures:
    """HPPO (the shipped preset, actors and critics ``network``) trained for ``episodes``
    episodes on ``frames`` frames of a recording (all of them, if it has fewer), the envs in
    ``env_workers`` processes (`rl.sharded`). A first run as long plays the same frames, so
    every process has their encodings cached; the second run is timed."""
    from racooper_sumo.perception.datasets import V2XSimDataset
    from racooper_sumo.rl.hppo import DEFAULT_PRESET, HPPOAgent, hppo_preset, train_hppo
    from racooper_sumo.rl.sharded import training_env

    frames = min(frames, len(V2XSimDataset(source)))
    env = training_env(envs, config, source, env_workers, indices=range(frames))
    seconds = {"step": 0.0, "period": 0.0, "start": 0.0}

    def timed(name: str, function: Callable) -> Callable:
        def call(*args, **kwargs):
            start = time.perf_counter()
            result = function(*args, **kwargs)
            seconds[name] += time.perf_counter() - start
            return result

        return call

    env.step = timed("step", env.step)
    env.reset = timed("step", env.reset)
    in_process = hasattr(env, "periods")
    if in_process:
        env.periods.step = timed("period", env.periods.step)
        env._start = timed("start", env._start)
    train_hppo(  # warm-up: encodes the frames the timed run plays
        HPPOAgent.from_spaces(env.single_observation_space, env.single_action_space),
        env,
        max(frames, envs, episodes),
    )
    agent = HPPOAgent.from_spaces(
        env.single_observation_space,
        env.single_action_space,
        hppo_preset(DEFAULT_PRESET, seed=config.seed, network=network),
    )
    seconds.update(dict.fromkeys(seconds, 0.0))
    start = time.perf_counter()
    train_hppo(agent, env, episodes)
    total = time.perf_counter() - start
    env.close()
    unknown = float("nan")
    return TrainingFigures(
        steps_per_s=agent.env_steps / total,
        env_share=seconds["step"] / total,
        period_share=seconds["period"] / total if in_process else unknown,
        start_share=seconds["start"] / total if in_process else unknown,
    )


CROWD_SIZES = ((4, None), (8, 0.3), (16, 0.6))
"""(M link slots, connected share of the traffic) of `bench`'s crowd lines (None: the
configured share); 30% and 60% fill 8 and 16 slots at the bundled net's default density."""


class CrowdFigures(NamedTuple):
    """One live period's costs at M link slots: seconds per step, means over its steps."""

    cavs: int
    """CAVs present in the slots."""
    steps: int
    """Steps the period ran (it ends early once no CAV has anything left to send)."""
    env_step_s: float
    """`CollaborativePeriods.step` of one env (rates, selection, fusion, heads, L_det)."""
    max_rate_s: float
    oracle_s: float
    lookahead_s: float
    """NaN beyond `LOOKAHEAD_MAX_LINKS`."""


def crowd_figures(
    config: SimConfig, net_path: Path, num_links: int, penetration: float | None
) -> CrowdFigures:
    """Mean seconds per step of one live period with ``num_links`` slots (the first after
    the warm-up): the env step, Max Rate's, the oracle's and (up to `LOOKAHEAD_MAX_LINKS`)
    the look-ahead oracle's decisions, on the same states (the env follows the oracle)."""
    from racooper_sumo.config import with_overrides
    from racooper_sumo.live import LiveScenes
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.phy.channel import V2IChannel
    from racooper_sumo.phy.period_channel import draw_period_channel
    from racooper_sumo.rl.allocators import (
        LOOKAHEAD_MAX_LINKS,
        MaxRateAllocator,
        OracleAllocator,
        OracleLookaheadAllocator,
    )
    from racooper_sumo.rl.period import CollaborativePeriods

    traffic = {} if penetration is None else {"cav_penetration": penetration}
    config = with_overrides(config, {"channel": {"num_links": num_links}, "traffic": traffic})
    detector = load_detector(None, config.perception, config.features)
    rng = np.random.default_rng(0)
    channel = V2IChannel(config.channel, config.timing.substep_s, rng)
    with LiveScenes(config, net_path, detector, config.seed, rng) as scenes:
        scene = scenes.next(0.0)
        scenes.begin_period(channel, scene)
    timing = config.timing
    period = draw_period_channel(
        channel, scene.mask, timing.steps_per_period, timing.substeps_per_step
    )
    periods = CollaborativePeriods(config, detector, 1, channel.power_levels_w, channel.noise_w)
    periods.start([0], [period], scene.encoded, [scene.gt_boxes])
    max_rate, oracle = MaxRateAllocator(), OracleAllocator()
    max_rate.reset(np.random.default_rng(1))
    lookahead = OracleLookaheadAllocator() if num_links <= LOOKAHEAD_MAX_LINKS else None
    spent = np.zeros(4)
    steps = 0
    while steps < timing.steps_per_period:
        context = periods.contexts()[0]
        start = time.perf_counter()
        max_rate.allocate(context)
        middle = time.perf_counter()
        choice = oracle.allocate(context)
        end = time.perf_counter()
        if lookahead is not None:
            lookahead.allocate(context)
        spent[:3] += middle - start, end - middle, time.perf_counter() - end
        start = time.perf_counter()
        result = periods.step(choice.rb_index[None], choice.power_index[None])
        spent[3] += time.perf_counter() - start
        steps += 1
        if result.terminated[0]:
            break
    mean = spent / steps
    return CrowdFigures(
        cavs=int(scene.mask.sum()),
        steps=steps,
        env_step_s=float(mean[3]),
        max_rate_s=float(mean[0]),
        oracle_s=float(mean[1]),
        lookahead_s=float(mean[2]) if lookahead is not None else float("nan"),
    )


def run_rl_benchmarks(config: SimConfig, net_path: Path, source: Path | None) -> None:
    figures = perception_figures(config, net_path)
    print(
        f"perception: LiDAR (RSU + {config.channel.num_links} CAVs) "
        f"{1e3 * figures['lidar_s_per_period']:.1f} ms/period, feature extraction "
        f"{1e3 * figures['features_s_per_period']:.1f} ms/period"
    )
    for envs in (1, 16):
        print(
            f"  fusion + heads, {envs:>2} envs batched: "
            f"{1e3 * figures[f'fusion_heads_s_per_step_{envs}env']:.1f} ms/step "
            f"(the step's {STEP_CELLS} new cells a CAV fused in place; fusing the whole "
            f"[E, M, C', H, W] stack: "
            f"{1e3 * figures[f'dense_fusion_heads_s_per_step_{envs}env']:.1f} ms/step)"
        )
    for num_links, penetration in CROWD_SIZES:
        crowd = crowd_figures(config, net_path, num_links, penetration)
        per_period = crowd.steps * crowd.lookahead_s
        lookahead = (
            f", oracle_lookahead {1e3 * crowd.lookahead_s:.0f} ms/decision = "
            f"{per_period:.1f} s/period"
            if np.isfinite(crowd.lookahead_s)
            else ""
        )
        print(
            f"crowd: M={num_links:>2} slots ({crowd.cavs} CAVs, K={config.channel.num_rbs}, "
            f"{crowd.steps} steps of a live period): env step {1e3 * crowd.env_step_s:.1f} ms, "
            f"max rate {1e3 * crowd.max_rate_s:.1f} ms/decision, oracle "
            f"{1e3 * crowd.oracle_s:.0f} ms/decision = {crowd.steps * crowd.oracle_s:.1f} "
            f"s/period{lookahead}"
        )
    if source is None:
        print("env: pass --data RECORDING to time environment steps")
        return
    per_episode = config.timing.steps_per_period
    for envs in (1, 16):
        rate = env_steps_per_s(config, source, envs)
        episodes_h = rate * 3600 / per_episode
        print(f"env: {envs:>2} envs: {rate:,.0f} steps/s = {episodes_h:,.0f} episodes/h")
    for network, envs, workers in TRAINING_BENCHES:
        train = training_figures(config, source, envs, network=network, env_workers=workers)
        where = f"{workers} env processes" if workers > 1 else "envs in the learner's process"
        shares = f"envs {100 * train.env_share:.0f}%"
        if workers == 1:
            shares += (
                f" (period steps {100 * train.period_share:.0f}%, episode starts "
                f"{100 * train.start_share:.0f}%)"
            )
        print(
            f"train: {network} network, {envs:>2} envs, {where}: {train.steps_per_s:,.0f} "
            f"steps/s = {train.steps_per_s * 3600 / per_episode:,.0f} episodes/h with the PPO "
            f"updates; time: {shares}, acting + learning {100 * train.learner_share:.0f}%"
        )


TRAINING_BENCHES = (
    ("mlp", 1, 1),
    ("mlp", 10, 1),
    ("set", 1, 1),
    ("set", 10, 1),
    ("set", 10, 2),
    ("set", 50, 2),
)
"""The ``train:`` lines of ``bench --data``: (network, envs, env processes); 50 envs is the
shipped preset's training batch (`train`'s default ``--envs``: its episodes an update)."""


CITY_RSU_COUNTS = (1, 4, 9)
"""RSU counts of ``bench --city`` (the first crossings of ``--rsu-junction all``)."""


def city_period_seconds(
    config: SimConfig, net_path: Path, junction_ids: tuple[str, ...], periods: int = 2
) -> float:
    """Wall-clock seconds of one evaluated city period (Max Rate at every RSU), the mean over
    ``periods`` periods after the first (which also pays for SUMO's start and warm-up)."""
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.city_evaluate import run_city_episodes

    detector = load_detector(None, config.perception, config.features)
    ends: list[float] = []
    run_city_episodes(
        config,
        net_path,
        junction_ids,
        ["max_rate"],
        periods + 1,
        detector,
        on_episode=lambda _: ends.append(time.perf_counter()),
        gap_s=config.timing.period_s,
    )
    return (ends[-1] - ends[0]) / periods


def run_city_benchmarks(config: SimConfig, net_path: Path) -> None:
    """Print the cost of a city period against the number of RSUs (`CITY_RSU_COUNTS`)."""
    from racooper_sumo.scenario import rsu_junction_ids

    sites = rsu_junction_ids(net_path, "all")
    for count in CITY_RSU_COUNTS:
        if count > len(sites):
            print(f"city: {count} RSUs: skipped, {net_path.name} has {len(sites)} crossings")
            continue
        seconds = city_period_seconds(config, net_path, sites[:count])
        print(
            f"city: {count} RSUs on one SUMO run: {seconds:.2f} s/period "
            f"({seconds / count:.2f} s per RSU; max_rate, {config.timing.steps_per_period} "
            "steps, every RSU in one batch)"
        )
