"""Evaluation loop: live SUMO periods, perceived and allocated by every method on the same draws.

Each period (one episode) SUMO advances once; the M CAVs are selected; the channel's
large-scale state is updated from their positions and its small-scale fading is drawn for all
T x T_s sub-steps once; the RSU and CAV LiDARs scan the same scene and the frozen backbone
encodes every agent once. Every method then runs the T decision steps of the period on that same
channel and the same features (common random numbers), so differences between methods are
differences of allocation. The methods run one after the other, each alone on the single
environment of the `CollaborativePeriods`, never batched together: a row's float result can
depend on how many rows a matrix product holds (MKL's small-M kernels), so a shared batch would
make a method's L_det depend, in its last bits, on which other methods share the run.

The two bounds need no channel: ``rsu_alone`` (nothing delivered) and ``all_features``
(every CAV cell delivered).

Two scene sources feed the same loop (`_evaluate`): live SUMO periods (`run_episodes`) and the
frames of a recording or a V2X-Sim copy, one period each (`run_frames`, `racooper_sumo.recorded`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pandas as pd
import torch

from racooper_sumo.config import SimConfig
from racooper_sumo.live import LiveScene, LiveScenes
from racooper_sumo.mobility import sumo_seed_of
from racooper_sumo.perception.detector import EncodedBatch
from racooper_sumo.perception.loss import detection_loss, encode_targets
from racooper_sumo.perception.metrics import ap_at
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.perception.postprocess import detect
from racooper_sumo.perception.quantise import quantise
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.phy.period_channel import PeriodChannel, draw_period_channel
from racooper_sumo.rl.allocators import BASELINES, NO_RB, Allocator
from racooper_sumo.rl.period import CollaborativePeriods

if TYPE_CHECKING:
    from racooper_sumo.recorded import RecordedScenes

BOUNDS = ("rsu_alone", "all_features")
"""Reference methods that need no allocation."""

EPISODE_GAP_S = 2.0
"""Simulated seconds between the starts of two evaluated episodes by default."""

WANTED_GAIN = 0.1
"""A cell is wanted from a CAV when its gain G_m^1 (Eq. 5) at the period's start is >= this."""


def method_rng(method_seq: np.random.SeedSequence, episode: int, name: str) -> np.random.Generator:
    """The stream of method ``name`` in ``episode``: keyed by (run seed, episode, name) only,
    so a method draws the same numbers whichever other methods share the run (common random
    numbers that hold whatever the method set)."""
    import hashlib

    name_key = int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")
    return np.random.default_rng(
        np.random.SeedSequence(
            method_seq.entropy, spawn_key=(*method_seq.spawn_key, episode, name_key)
        )
    )


def make_allocators(
    methods: Sequence[str], extra: Mapping[str, Callable[[], Allocator]] | None = None
) -> dict[str, Allocator | None]:
    """Allocators by name (``None`` for a bound); unknown names are refused with the known ones.
    ``extra``: more factories by name, the learned methods' and the plug-ins'
    (`rl.plugins.plugin_factories`: a plug-in's spec is resolved there, not here)."""
    factories: dict[str, Callable[[], Allocator]] = dict(BASELINES)
    factories.update(extra or {})
    known = list(factories) + list(BOUNDS)
    unknown = [m for m in methods if m not in known]
    if unknown:
        hint = ""
        if any(":" in m for m in unknown):
            hint = "; pass a plug-in's factory in extra (rl.plugins.plugin_factories)"
        raise ValueError(f"unknown method(s) {', '.join(unknown)}; known: {', '.join(known)}{hint}")
    if not methods:
        raise ValueError(f"no method given; known: {', '.join(known)}")
    return {name: (None if name in BOUNDS else factories[name]()) for name in methods}


class RunResult(NamedTuple):
    episodes: pd.DataFrame
    """One row per method and episode."""
    detections: dict[str, list[np.ndarray]]
    """Final detections per method, one array [N, 6] per episode."""
    ground_truth: list[np.ndarray]
    """Ground-truth BEV boxes [N, 5] per episode."""


class PeriodScene(NamedTuple):
    """One period's scene as the loop needs it, once the channel has begun the period on it."""

    mask: np.ndarray
    """CAV slots holding a CAV. Shape [M], bool."""
    encoded: EncodedBatch
    gt_boxes: np.ndarray
    """Shape [G, 5]."""
    columns: dict
    """episodes.csv columns describing the scene (episode, time, vehicles, ...)."""


class _Streams(NamedTuple):
    """The four children of a run's SeedSequence, in spawn order."""

    sumo: np.random.SeedSequence
    channel: np.random.SeedSequence
    method: np.random.SeedSequence
    lidar: np.random.SeedSequence


def _streams(seed: int) -> _Streams:
    """The run's random streams: one SeedSequence from ``seed``, four children."""
    return _Streams(*np.random.SeedSequence(seed).spawn(4))


def _repeat(encoded: EncodedBatch, times: int) -> EncodedBatch:
    return EncodedBatch(*(t.expand(times, *t.shape[1:]).clone() for t in encoded))


@torch.no_grad()
def _bound_rows(
    detector: BevDetector, config: SimConfig, encoded: EncodedBatch, gt: np.ndarray
) -> dict[str, tuple[np.ndarray, float, float]]:
    cells = encoded.cav_features.shape[-2:]
    cavs = encoded.cav_mask.shape[1]
    targets = encode_targets([gt], config.perception, config.features)
    out = {}
    for name, send in (("rsu_alone", False), ("all_features", True)):
        sent = torch.full((1, cavs, *cells), send, dtype=torch.bool)
        received = quantise(encoded.cav_features, config.features.bits_per_value)
        fused = detector.fuse(encoded.rsu_features, received, sent, encoded.cav_mask)
        head = detector.heads(fused)
        parts = detection_loss(head, targets, config.perception)
        out[name] = (detect(head, config.perception)[0], float(parts.total[0]), float(parts.cls[0]))
    return out


def scene_columns(episode: int, scene: LiveScene) -> dict:
    """episodes.csv's columns describing a live period's scene."""
    return {
        "episode": episode,
        "sim_time_s": scene.snapshot.time_s,
        "num_vehicles": scene.snapshot.num_vehicles,
        "num_cavs": int(scene.mask.sum()),
        "num_gt": len(scene.gt_boxes),
    }


def run_episodes(
    config: SimConfig,
    net_path: str | Path,
    methods: Sequence[str],
    episodes: int,
    detector: BevDetector,
    extra_allocators: Mapping[str, Callable[[], Allocator]] | None = None,
    on_episode: Callable[[int], None] | None = None,
    trace: list[dict] | None = None,
    gap_s: float = EPISODE_GAP_S,
    on_scene: Callable[[int, LiveScene], None] | None = None,
) -> RunResult:
    """Run ``episodes`` live SUMO periods through every method, their scenes ``gap_s`` seconds
    of simulated time apart (so that the episodes are not near-copies of one scene; the first
    is the snapshot at the end of the warm-up). ``gap_s`` must be a whole number of SUMO steps
    (`TrafficConfig.sumo_step_ms`, by default the period).

    Randomness: one SeedSequence from ``config.seed`` spawns the SUMO seed, the channel's
    stream, the LiDAR noise and one stream per method and episode, so the same seed gives the
    same table. ``on_scene(episode, scene)`` sees each perceived scene before the methods run.
    """
    if episodes < 1:
        raise ValueError(f"episodes={episodes} must be >= 1")
    allocators = make_allocators(methods, extra_allocators)
    streams = _streams(config.seed)
    sumo_seed = sumo_seed_of(streams.sumo)
    channel = V2IChannel(
        config.channel, config.timing.substep_s, np.random.default_rng(streams.channel)
    )
    lidar_rng = np.random.default_rng(streams.lidar)

    def live_periods(scenes: LiveScenes) -> Iterator[PeriodScene]:
        for episode in range(episodes):
            scene = scenes.next(gap_s if episode else 0.0)
            scenes.begin_period(channel, scene)
            columns = scene_columns(episode, scene)
            if on_scene is not None:
                on_scene(episode, scene)
            yield PeriodScene(scene.mask, scene.encoded, scene.gt_boxes, columns)

    with LiveScenes(config, net_path, detector, sumo_seed, lidar_rng) as scenes:
        return _evaluate(
            config,
            detector,
            allocators,
            channel,
            streams.method,
            live_periods(scenes),
            on_episode,
            trace,
        )


def scene_key(config: SimConfig) -> SimConfig:
    """What a live run's scenes depend on: ``config`` less its channel's bandwidth (SUMO, the
    CAV slots, the LiDAR and the features do not see it; the channel's random draws do not
    either, only the rates computed from them)."""
    import dataclasses

    return dataclasses.replace(config, channel=dataclasses.replace(config.channel, bandwidth_hz=1))


def run_episodes_on_bandwidths(
    configs: Sequence[SimConfig],
    net_path: str | Path,
    methods: Sequence[Sequence[str]],
    episodes: int,
    detector: BevDetector,
    extra_allocators: Mapping[str, Callable[[], Allocator]] | None = None,
    gap_s: float = EPISODE_GAP_S,
) -> list[RunResult]:
    """`run_episodes` of each of ``configs`` (methods ``methods[i]`` for ``configs[i]``), which
    differ only in ``channel.bandwidth_hz`` (`scene_key`), on one SUMO run: the ``episodes``
    scenes are perceived once and kept, then each configuration runs them with its own channel
    from the seed's channel stream. Each result equals `run_episodes` of that configuration
    alone, draw for draw."""
    if episodes < 1:
        raise ValueError(f"episodes={episodes} must be >= 1")
    if len(configs) != len(methods) or not configs:
        raise ValueError(f"expected one method list per configuration, got {len(methods)}")
    first = configs[0]
    if any(scene_key(config) != scene_key(first) for config in configs):
        raise ValueError("run_episodes_on_bandwidths: the configurations differ beyond bandwidth")
    allocators = [make_allocators(names, extra_allocators) for names in methods]
    streams = _streams(first.seed)
    with LiveScenes(
        first, net_path, detector, sumo_seed_of(streams.sumo), np.random.default_rng(streams.lidar)
    ) as scenes:
        perceived = [scenes.next(gap_s if episode else 0.0) for episode in range(episodes)]
        results = []
        for config, chosen in zip(configs, allocators, strict=True):
            channel = V2IChannel(
                config.channel, config.timing.substep_s, np.random.default_rng(streams.channel)
            )

            def live_periods(channel: V2IChannel = channel) -> Iterator[PeriodScene]:
                for episode, scene in enumerate(perceived):
                    scenes.begin_period(channel, scene)
                    columns = scene_columns(episode, scene)
                    yield PeriodScene(scene.mask, scene.encoded, scene.gt_boxes, columns)

            results.append(
                _evaluate(
                    config, detector, chosen, channel, streams.method, live_periods(), None, None
                )
            )
    return results


def run_frames(
    config: SimConfig,
    scenes: RecordedScenes,
    indices: Sequence[int],
    methods: Sequence[str],
    detector: BevDetector,
    extra_allocators: Mapping[str, Callable[[], Allocator]] | None = None,
    on_episode: Callable[[int], None] | None = None,
    trace: list[dict] | None = None,
) -> RunResult:
    """Every method on frames ``indices`` of a recording or a V2X-Sim copy, each frame one
    period (episode), in order; the links' channel from the frames' own agent poses and speeds
    (`racooper_sumo.recorded`). Rows carry the frame's ``scene``, ``frame`` (index within its
    scene) and sample ``token``; ``sim_time_s`` is the frame's timestamp and ``num_vehicles``
    the vehicles annotated in the whole frame.

    Randomness as `run_episodes` (the same seed's channel and method streams; SUMO and LiDAR
    streams unused), so the same seed gives the same table.
    """
    if not len(indices):
        raise ValueError("no frames to evaluate")
    allocators = make_allocators(methods, extra_allocators)
    streams = _streams(config.seed)
    channel = V2IChannel(
        config.channel, config.timing.substep_s, np.random.default_rng(streams.channel)
    )

    def recorded_periods() -> Iterator[PeriodScene]:
        for episode, index in enumerate(indices):
            scene = scenes.scene(index)
            scene.links.begin_period(channel)
            columns = {
                "episode": episode,
                "scene": scene.info.scene,
                "frame": scene.info.frame_index,
                "token": scene.info.token,
                "sim_time_s": scene.info.time_s,
                "num_vehicles": len(scene.info.vehicle_ids),
                "num_cavs": int(scene.links.mask.sum()),
                "num_gt": len(scene.gt_boxes),
            }
            yield PeriodScene(scene.links.mask, scene.encoded, scene.gt_boxes, columns)

    return _evaluate(
        config,
        detector,
        allocators,
        channel,
        streams.method,
        recorded_periods(),
        on_episode,
        trace,
    )


def _evaluate(
    config: SimConfig,
    detector: BevDetector,
    allocators: Mapping[str, Allocator | None],
    channel: V2IChannel,
    method_seq: np.random.SeedSequence,
    scenes: Iterable[PeriodScene],
    on_episode: Callable[[int], None] | None,
    trace: list[dict] | None,
) -> RunResult:
    """The periods of ``scenes`` through every method: per period, one channel draw for all,
    the two bounds, then each allocating method in turn on one `CollaborativePeriods` env."""
    allocating = [name for name, alloc in allocators.items() if alloc is not None]
    periods = (
        CollaborativePeriods(config, detector, 1, channel.power_levels_w, channel.noise_w)
        if allocating
        else None
    )
    rows: list[dict] = []
    detections: dict[str, list[np.ndarray]] = {name: [] for name in allocators}
    ground_truth: list[np.ndarray] = []
    for episode, scene in enumerate(scenes):
        period = draw_period_channel(
            channel,
            scene.mask,
            config.timing.steps_per_period,
            config.timing.substeps_per_step,
        )
        encoded, gt, base = scene.encoded, scene.gt_boxes, scene.columns
        ground_truth.append(gt)
        for name, (dets, loss, cls) in _bound_rows(detector, config, encoded, gt).items():
            if name in allocators:
                detections[name].append(dets)
                rows.append({"method": name, **base, "det_loss": loss, "cls_loss": cls})
        if periods is not None:
            rows.extend(
                _allocate_period(
                    periods,
                    allocators,
                    allocating,
                    period,
                    encoded,
                    gt,
                    method_seq,
                    base,
                    detections,
                    trace,
                )
            )
        if on_episode is not None:
            on_episode(episode)
    return RunResult(pd.DataFrame(rows), detections, ground_truth)


def _allocate_period(
    periods: CollaborativePeriods,
    allocators: Mapping[str, Allocator | None],
    allocating: Sequence[str],
    period: PeriodChannel,
    encoded: EncodedBatch,
    gt: np.ndarray,
    method_seq: np.random.SeedSequence,
    base: dict,
    detections: dict[str, list[np.ndarray]],
    trace: list[dict] | None = None,
) -> list[dict]:
    """Every allocating method through the T steps of one period, one after the other on the
    single env of ``periods`` (a method's numbers are then those of a run of it alone); with
    ``trace``, one dict per method, step and CAV is appended (rate and remaining value v_m^t
    before the step)."""
    rows = []
    for name in allocating:
        method_rows, final = _allocate_envs(
            periods,
            [allocators[name]],
            [name],
            [period],
            _repeat(encoded, 1),
            [gt],
            [method_rng(method_seq, base["episode"], name)],
            [base],
            trace,
        )
        rows.extend(method_rows)
        detections[name].append(final[0])
    return rows


def _allocate_envs(
    periods: CollaborativePeriods,
    env_allocators: Sequence[Allocator],
    env_names: Sequence[str],
    channels: Sequence[PeriodChannel],
    encoded: EncodedBatch,
    gts: Sequence[np.ndarray],
    rngs: Sequence[np.random.Generator],
    bases: Sequence[dict],
    trace: list[dict] | None = None,
    interference: Callable[[int, np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> tuple[list[dict], list[np.ndarray]]:
    """The T steps of one period for E environments in lockstep, env e run by
    ``env_allocators[e]`` (method ``env_names[e]``) on ``channels[e]`` and row e of
    ``encoded``; returns one episodes.csv row per env and its final detections.

    ``interference(step, rb_index [E, M], power_index [E, M])``: the other RSUs' power on each
    RB at each env's RSU during the step, [E, T_s, K] (a city's envs step together so that each
    hears what the others send at the same step); None: none."""
    num = len(env_names)
    periods.start(range(num), list(channels), encoded, list(gts))
    for allocator, rng in zip(env_allocators, rngs, strict=True):
        allocator.reset(rng)
    num_links = channels[0].link_mask.shape[0]
    done = np.zeros(num, dtype=bool)
    steps_run = np.zeros(num, dtype=np.int64)
    rate_sum = np.zeros(num)
    episode_return = np.zeros(num)
    start_loss = periods.det_loss.copy()
    rate_cav = np.zeros((num, num_links))
    cells = np.zeros((num, num_links))
    for step in range(periods.steps):
        contexts = periods.contexts()
        rb = np.empty((num, num_links), dtype=np.int64)
        power = np.zeros((num, num_links), dtype=np.int64)
        for env, allocator in enumerate(env_allocators):
            allocation = allocator.allocate(contexts[env])
            rb[env], power[env] = allocation.rb_index, allocation.power_index
        rb[done] = NO_RB  # a finished period sends nothing more
        value_before = periods.remaining_value().copy()
        interference_w = None if interference is None else interference(step, rb, power)
        result = periods.step(rb, power, interference_w)
        if trace is not None:
            for env, name in enumerate(env_names):
                for m in range(num_links):
                    trace.append(
                        {
                            "method": name,
                            "step": int(steps_run[env]),
                            "cav": m,
                            "rate_mbps": float(result.rates_bps[env, :, m].mean() / 1e6),
                            "remaining_value": float(value_before[env, m]),
                            "cells_sent": int(result.cells_sent[env, m]),
                        }
                    )
        live = ~done
        steps_run += live
        rate_sum += np.where(live, result.rate_term, 0.0)
        episode_return += np.where(live, result.reward, 0.0)
        rate_cav += np.where(live[:, None], result.rates_bps.mean(axis=1) / 1e6, 0.0)
        cells += result.cells_sent
        done |= result.terminated
        if done.all():
            break
    wanted, delivered = periods.wanted_delivered(WANTED_GAIN)
    final = periods.detections()
    rows = []
    for env, name in enumerate(env_names):
        run = max(int(steps_run[env]), 1)
        row = {
            "method": name,
            **bases[env],
            "det_loss": float(periods.det_loss[env]),
            "cls_loss": float(periods.cls_loss[env]),
            "steps_run": int(steps_run[env]),
            "terminated": bool(done[env]),
            "sum_rate_mbps": float(rate_sum[env] / run),
            "episode_return": float(episode_return[env]),
            "det_loss_drop": float(start_loss[env] - periods.det_loss[env]),
            "delivered_cells": float(cells[env].sum()),
            "wanted_cells": int(wanted[env]),
            "wanted_delivered": int(delivered[env]),
        }
        for m in range(num_links):
            row[f"rate_mbps_cav{m}"] = float(rate_cav[env, m] / run)
        for m in range(num_links):
            row[f"delivered_cells_cav{m}"] = float(cells[env, m])
        rows.append(row)
    return rows, final


def summarize(result: RunResult) -> pd.DataFrame:
    """One row per method: AP@0.5/0.7 over all episodes' frames, and means over episodes."""
    episodes = result.episodes
    rows = []
    for method, group in episodes.groupby("method", sort=False):
        ap = ap_at(result.detections[method], result.ground_truth)
        row = {"method": method, "episodes": len(group), "ap50": ap["ap50"], "ap70": ap["ap70"]}
        row["det_loss"] = group["det_loss"].mean()
        row["cls_loss"] = group["cls_loss"].mean()
        if "sum_rate_mbps" in group and group["sum_rate_mbps"].notna().any():
            rate = group["sum_rate_mbps"]
            row["sum_rate_mbps"] = rate.mean()
            row["sum_rate_mbps_ci95"] = (
                1.96 * rate.std(ddof=1) / np.sqrt(len(rate)) if len(rate) > 1 else 0.0
            )
            row["episode_return"] = group["episode_return"].mean()
            row["det_loss_drop"] = group["det_loss_drop"].mean()
            row["delivered_cells"] = group["delivered_cells"].mean()
            for column in sorted(c for c in group.columns if c.startswith("delivered_cells_cav")):
                row[column] = group[column].mean()
            wanted = group["wanted_cells"].sum()
            row["wanted_delivered_fraction"] = (
                group["wanted_delivered"].sum() / wanted if wanted else 0.0
            )
        rows.append(row)
    return pd.DataFrame(rows)
