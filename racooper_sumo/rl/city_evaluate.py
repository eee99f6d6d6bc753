"""Evaluation of a city of RSUs on one SUMO run: every method at every RSU on the same draws,
the RSUs of a method stepping together so that each hears the others' CAVs.

Per period (episode): SUMO advances once; every vehicle is associated with one RSU
(`live.CityScenes`); each RSU's serving channel begins the period on its M CAVs and draws the
period's gains (as `rl.evaluate.run_episodes` does for one RSU); the cross channels
(`phy.interference.CrossChannels`) draw every CAV's gain toward the other co-band RSUs. Each
method in turn runs its RSUs as the environments of one `CollaborativePeriods` (one batched
fusion and head forward a step; never batched with another method's, so a method's numbers do
not depend on the others run beside it, `rl.evaluate`); at each step the allocations of method
X at every RSU give the
interference each RSU of X hears on each RB (`phy.interference.inter_cell_interference_w`),
added to that RSU's SINR (`phy.rates.received_sinr`). The allocators do not see it: an RSU
knows its own CAVs' channels, not the other cells' allocations.

Randomness: RSU 0 draws from the streams of a one-RSU run with the same seed (SUMO, channel,
LiDAR, methods), RSU r > 0 from children keyed by r, the cross channels from a fifth child of
the seed; so a city of one RSU is `run_episodes` bit for bit, and with interference off (or
reuse giving every RSU its own band) the serving channels are the same as with it on.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
import torch

from racooper_sumo.config import SimConfig
from racooper_sumo.live import CityScenes
from racooper_sumo.mobility import sumo_seed_of
from racooper_sumo.perception.detector import EncodedBatch
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.phy.interference import CrossChannels, inter_cell_interference_w, reuse_bands
from racooper_sumo.phy.period_channel import draw_period_channel
from racooper_sumo.rl.allocators import Allocator
from racooper_sumo.rl.evaluate import (
    EPISODE_GAP_S,
    RunResult,
    _allocate_envs,
    _bound_rows,
    _streams,
    make_allocators,
    method_rng,
    summarize,
)
from racooper_sumo.rl.period import CollaborativePeriods
from racooper_sumo.rl.plugins import PluginError, unwrap

CROSS_STREAM = 4
"""Spawn key of the cross channels' SeedSequence child (the run's four streams are 0-3)."""

CITY_ROW = "city"
"""``rsu`` value of summary.csv's row over every RSU."""


def rsu_stream(sequence: np.random.SeedSequence, rsu: int) -> np.random.SeedSequence:
    """RSU ``rsu``'s stream of a run stream: the stream itself for RSU 0 (a city of one RSU
    draws what a one-RSU run draws), a child keyed by ``rsu`` for the others."""
    if rsu == 0:
        return sequence
    return np.random.SeedSequence(sequence.entropy, spawn_key=(*sequence.spawn_key, rsu))


class CityResult(NamedTuple):
    """A city run: the episodes of every RSU and method, and each RSU's detections."""

    episodes: pd.DataFrame
    """One row per RSU, method and episode; ``rsu`` the junction id, ``handovers`` the
    connected vehicles handed over into the RSU since the previous episode."""
    per_rsu: dict[str, RunResult]
    """Each RSU's episodes, detections and ground truth, by junction id."""
    reuse_band: dict[str, int]
    """Band of each RSU (`phy.interference.reuse_bands`)."""


def run_city_episodes(
    config: SimConfig,
    net_path: str | Path,
    junction_ids: Sequence[str],
    methods: Sequence[str],
    episodes: int,
    detector: BevDetector,
    extra_allocators: Mapping[str, Callable[[], Allocator]] | None = None,
    on_episode: Callable[[int], None] | None = None,
    gap_s: float = EPISODE_GAP_S,
) -> CityResult:
    """Run ``episodes`` live SUMO periods, ``gap_s`` apart, through every method at every RSU
    of ``junction_ids`` (a city on one SUMO run; `run_episodes` for the single-RSU semantics).
    Interference and reuse: ``config.channel.inter_cell_interference`` and ``reuse_factor``."""
    if episodes < 1:
        raise ValueError(f"episodes={episodes} must be >= 1")
    junction_ids = tuple(junction_ids)
    num_rsus = len(junction_ids)
    names = list(methods)
    allocating = [n for n, a in make_allocators(names, extra_allocators).items() if a is not None]
    # One allocator per RSU and method: each keeps its own state and stream.
    allocators = [make_allocators(names, extra_allocators) for _ in junction_ids]
    _check_own_instances(allocators, allocating, junction_ids)
    streams = _streams(config.seed)
    sumo_seed = sumo_seed_of(streams.sumo)
    timing, channel_config = config.timing, config.channel
    channels = [
        V2IChannel(
            channel_config,
            timing.substep_s,
            np.random.default_rng(rsu_stream(streams.channel, r)),
        )
        for r in range(num_rsus)
    ]
    lidar_rngs = [np.random.default_rng(rsu_stream(streams.lidar, r)) for r in range(num_rsus)]
    method_seqs = [rsu_stream(streams.method, r) for r in range(num_rsus)]
    rows: list[dict] = []
    detections = {j: {name: [] for name in names} for j in junction_ids}
    ground_truth: dict[str, list[np.ndarray]] = {j: [] for j in junction_ids}
    periods = (
        CollaborativePeriods(
            config, detector, num_rsus, channels[0].power_levels_w, channels[0].noise_w
        )
        if allocating
        else None
    )
    with CityScenes(config, net_path, junction_ids, detector, sumo_seed, lidar_rngs) as city:
        bands = reuse_bands(city.rsu_xy_m, channel_config.reuse_factor)
        cross = None
        if channel_config.inter_cell_interference and len(set(bands.tolist())) < num_rsus:
            cross_seq = np.random.SeedSequence(config.seed, spawn_key=(CROSS_STREAM,))
            cross = CrossChannels(
                channel_config,
                num_rsus,
                bands,
                timing.substep_s,
                [np.random.default_rng(s) for s in cross_seq.spawn(num_rsus)],
            )
        for episode in range(episodes):
            period_scene = city.next(gap_s if episode else 0.0)
            scenes = period_scene.scenes
            period_channels = []
            for r, scene in enumerate(scenes):
                channels[r].begin_period(
                    scene.ids, scene.x_m, scene.y_m, scene.speed_mps, scene.rsu_xy_m, scene.mask
                )
                period_channels.append(
                    draw_period_channel(
                        channels[r], scene.mask, timing.steps_per_period, timing.substeps_per_step
                    )
                )
            cross_gain_lin = None
            if cross is not None:
                cross.begin_period(
                    [v for scene in scenes for v in scene.ids],
                    np.concatenate([scene.x_m for scene in scenes]),
                    np.concatenate([scene.y_m for scene in scenes]),
                    np.concatenate([scene.speed_mps for scene in scenes]),
                    np.concatenate([scene.mask for scene in scenes]),
                    city.rsu_xy_m,
                )
                cross_gain_lin = cross.draw_period(
                    timing.steps_per_period, timing.substeps_per_step
                )
            bases = []
            for r, (junction, scene) in enumerate(zip(junction_ids, scenes, strict=True)):
                base = {
                    "rsu": junction,
                    "episode": episode,
                    "sim_time_s": scene.snapshot.time_s,
                    "num_vehicles": scene.snapshot.num_vehicles,
                    "num_cavs": int(scene.mask.sum()),
                    "num_gt": len(scene.gt_boxes),
                    "handovers": int(period_scene.handovers[r]),
                    "reuse_band": int(bands[r]),
                }
                bases.append(base)
                ground_truth[junction].append(scene.gt_boxes)
                bound = _bound_rows(detector, config, scene.encoded, scene.gt_boxes)
                for name, (dets, loss, cls) in bound.items():
                    if name in names:
                        detections[junction][name].append(dets)
                        rows.append({"method": name, **base, "det_loss": loss, "cls_loss": cls})
            if periods is None:
                if on_episode is not None:
                    on_episode(episode)
                continue
            encoded = _stack_repeated([scene.encoded for scene in scenes], 1)  # env = RSU
            interference = None
            if cross_gain_lin is not None:
                interference = _interference_of(
                    cross_gain_lin, cross.interferes, channels[0].power_levels_w, 1
                )
            for name in allocating:  # one method at a time: env r is its RSU r
                env_rows, final = _allocate_envs(
                    periods,
                    [allocators[r][name] for r in range(num_rsus)],
                    [name] * num_rsus,
                    period_channels,
                    encoded,
                    [scene.gt_boxes for scene in scenes],
                    [method_rng(method_seqs[r], episode, name) for r in range(num_rsus)],
                    bases,
                    interference=interference,
                )
                rows.extend(env_rows)
                for r, junction in enumerate(junction_ids):
                    detections[junction][name].append(final[r])
            if on_episode is not None:
                on_episode(episode)
    frame = pd.DataFrame(rows)
    frame = frame[["rsu", *[c for c in frame.columns if c != "rsu"]]]
    per_rsu = {
        j: RunResult(
            frame[frame["rsu"] == j].reset_index(drop=True), detections[j], ground_truth[j]
        )
        for j in junction_ids
    }
    return CityResult(frame, per_rsu, {j: int(b) for j, b in zip(junction_ids, bands, strict=True)})


def _check_own_instances(
    allocators: Sequence[Mapping[str, Allocator | None]],
    allocating: Sequence[str],
    junction_ids: Sequence[str],
) -> None:
    """Every RSU runs its own instance of each method, its state and stream its own: a
    plug-in whose factory hands one object to two RSUs is refused."""
    for name in allocating:
        owner: dict[int, str] = {}
        for junction, per_rsu in zip(junction_ids, allocators, strict=True):
            instance = unwrap(per_rsu[name])
            if id(instance) in owner:
                raise PluginError(
                    f"plug-in {name}",
                    f"its factory gave RSUs {owner[id(instance)]} and {junction} the same "
                    "object; a city runs one instance per RSU: return a new one on each call",
                )
            owner[id(instance)] = junction


def _stack_repeated(batches: list[EncodedBatch], times: int) -> EncodedBatch:
    """Each RSU's encoding (a batch of one) repeated ``times`` (once per method), RSU-major:
    row ``r * times + a``. Shape [R * times, ...] per field."""
    return EncodedBatch(
        *(torch.cat(parts).repeat_interleave(times, dim=0) for parts in zip(*batches, strict=True))
    )


def _interference_of(
    cross_gain_lin: np.ndarray,
    interferes: np.ndarray,
    power_levels_w: np.ndarray,
    num_alloc: int,
) -> Callable[[int, np.ndarray, np.ndarray], np.ndarray]:
    """The step callback of `_allocate_envs`: env ``r A + a`` hears the links of method a at
    the other co-band RSUs. ``cross_gain_lin`` [T, T_s, R, L, K]."""
    num_rsus = cross_gain_lin.shape[2]

    rb_count = cross_gain_lin.shape[-1]

    def interference(step: int, rb: np.ndarray, power: np.ndarray) -> np.ndarray:
        num_links = rb.shape[1]
        # City links of each method: [A, L], RSU-major like the cross channels' links.
        city_rb = rb.reshape(num_rsus, num_alloc, num_links).transpose(1, 0, 2)
        city_rb = city_rb.reshape(num_alloc, num_rsus * num_links)
        city_power = power.reshape(num_rsus, num_alloc, num_links).transpose(1, 0, 2)
        city_power_w = power_levels_w[city_power.reshape(num_alloc, num_rsus * num_links)]
        external_w = inter_cell_interference_w(
            cross_gain_lin[step][np.newaxis],  # [1, Ts, R, L, K]
            city_rb[:, np.newaxis],  # [A, 1, L]
            city_power_w[:, np.newaxis],
            interferes,
        )  # [A, Ts, R, K]
        # [A, Ts, R, K] -> env-major [R * A, Ts, K].
        return external_w.transpose(2, 0, 1, 3).reshape(num_rsus * num_alloc, -1, rb_count)

    return interference


def summarize_city(result: CityResult) -> pd.DataFrame:
    """One row per RSU and method (`rl.evaluate.summarize` on the RSU's episodes), then one
    ``city`` row per method: AP over every RSU's frames together, the other columns the means
    over every RSU's episodes (so per RSU, like the RSU rows), ``handovers`` the city's total."""
    tables = []
    for junction, run in result.per_rsu.items():
        table = summarize(run)
        table.insert(0, "rsu", junction)
        table["handovers"] = [
            int(run.episodes.loc[run.episodes["method"] == m, "handovers"].sum())
            for m in table["method"]
        ]
        tables.append(table)
    methods = tables[0]["method"].tolist()
    pooled_detections = {
        m: [d for run in result.per_rsu.values() for d in run.detections[m]] for m in methods
    }
    pooled_truth = [g for run in result.per_rsu.values() for g in run.ground_truth]
    city = summarize(RunResult(result.episodes, pooled_detections, pooled_truth))
    city.insert(0, "rsu", CITY_ROW)
    episodes = result.episodes
    city["handovers"] = [
        int(episodes.loc[episodes["method"] == m, "handovers"].sum()) for m in city["method"]
    ]
    return pd.concat([*tables, city], ignore_index=True)
