"""Evaluation loop: live SUMO periods through the V2I channel, every method on the same draws.

Each period (one episode) SUMO advances once; the M CAVs are selected; the channel's
large-scale state is updated from their positions and its small-scale fading is drawn for all
T x T_s sub-steps once. Every method then allocates on that same channel realisation (common
random numbers), so differences between methods are differences of allocation, not of luck.

Until the perception stack is wired in, each CAV's remaining value is its count of BEV cells not
yet sent (every cell wanted); the step loop, its masks and its accounting are the ones the RL
environment uses.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from racooper_sumo.config import SimConfig
from racooper_sumo.mobility import SumoMobility, select_cavs
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.phy.features import features_per_step
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.rl.allocators import BASELINES, Allocation, AllocationContext, Allocator


class PeriodChannel(NamedTuple):
    """One period's channel, drawn once and shared by every method."""

    csi_gain_lin: np.ndarray
    """Decision-time gains per step. Shape [T, M, K]."""
    gain_lin: np.ndarray
    """Gains during each step's sub-steps. Shape [T, T_s, M, K]."""
    large_scale_gain_db: np.ndarray
    """alpha_m [dB]. Shape [M]."""
    link_mask: np.ndarray
    """Shape [M], bool."""


class PeriodResult(NamedTuple):
    """What one method achieved in one period."""

    rates_bps: np.ndarray
    """R_m per sub-step of each executed step (Eq. 12). Shape [steps_run, T_s, M]."""
    delivered_cells: np.ndarray
    """Cells sent per executed step: floor(B_m(t)) capped by what is left (Eq. 6, 14).
    Shape [steps_run, M]."""
    rb_index: np.ndarray
    """Shape [steps_run, M]."""
    power_index: np.ndarray
    """Shape [steps_run, M]."""
    terminated: bool
    """True when every CAV had sent everything before the period ended."""


def draw_period_channel(
    channel: V2IChannel, link_mask: np.ndarray, steps: int, substeps: int
) -> PeriodChannel:
    """Advance ``channel`` through one period (after ``begin_period``) and keep every gain."""
    csi = []
    gains = []
    for _ in range(steps):
        csi.append(channel.gain_lin.copy())
        gains.append(channel.advance(substeps))
    return PeriodChannel(
        csi_gain_lin=np.stack(csi),
        gain_lin=np.stack(gains),
        large_scale_gain_db=channel.large_scale_gain_db.copy(),
        link_mask=np.asarray(link_mask, dtype=bool).copy(),
    )


def simulate_period(
    allocator: Allocator,
    period: PeriodChannel,
    config: SimConfig,
    power_levels_w: np.ndarray,
    noise_w: float,
) -> PeriodResult:
    """Run one method through the T steps of one period on a drawn channel."""
    substep_s = config.timing.substep_s
    features = config.features
    remaining = np.where(period.link_mask, float(features.num_cells), 0.0)
    rates, delivered, rbs, powers = [], [], [], []
    terminated = not remaining.any()
    for step in range(config.timing.steps_per_period):
        if terminated:
            break
        context = AllocationContext(
            gain_lin=period.csi_gain_lin[step],
            large_scale_gain_db=period.large_scale_gain_db,
            remaining_value=remaining.copy(),
            link_mask=period.link_mask,
            power_levels_w=power_levels_w,
            noise_w=noise_w,
            rb_bandwidth_hz=config.channel.rb_bandwidth_hz,
        )
        allocation: Allocation = allocator.allocate(context)
        step_rates = link_rates_bps(
            period.gain_lin[step],
            allocation.rb_index,
            power_levels_w[allocation.power_index],
            noise_w,
            config.channel.rb_bandwidth_hz,
        )
        capacity = features_per_step(
            step_rates, substep_s, features.values_per_cell, features.bits_per_value, axis=0
        )
        sent = np.minimum(np.floor(capacity), remaining)
        remaining = remaining - sent
        rates.append(step_rates)
        delivered.append(sent)
        rbs.append(allocation.rb_index)
        powers.append(allocation.power_index)
        terminated = not remaining.any()
    num_links = period.link_mask.shape[0]
    if not rates:
        empty = np.zeros((0, num_links))
        return PeriodResult(
            np.zeros((0, config.timing.substeps_per_step, num_links)),
            empty,
            empty.astype(np.int64),
            empty.astype(np.int64),
            True,
        )
    return PeriodResult(
        rates_bps=np.stack(rates),
        delivered_cells=np.stack(delivered),
        rb_index=np.stack(rbs),
        power_index=np.stack(powers),
        terminated=terminated,
    )


def _episode_row(
    method: str,
    episode: int,
    time_s: float,
    num_vehicles: int,
    period: PeriodChannel,
    result: PeriodResult,
) -> dict:
    num_links = period.link_mask.shape[0]
    rates_mbps = result.rates_bps / 1e6
    sum_rate_mbps = float(rates_mbps.sum(axis=-1).mean()) if rates_mbps.size else 0.0
    per_cav_cells = (
        result.delivered_cells.sum(axis=0) if result.delivered_cells.size else (np.zeros(num_links))
    )
    per_cav_rate = rates_mbps.mean(axis=(0, 1)) if rates_mbps.size else np.zeros(num_links)
    row = {
        "method": method,
        "episode": episode,
        "sim_time_s": time_s,
        "num_vehicles": num_vehicles,
        "num_cavs": int(period.link_mask.sum()),
        "steps_run": int(result.rates_bps.shape[0]),
        "terminated": result.terminated,
        "sum_rate_mbps": sum_rate_mbps,
        "delivered_cells": float(per_cav_cells.sum()),
    }
    for m in range(num_links):
        row[f"rate_mbps_cav{m}"] = float(per_cav_rate[m])
    for m in range(num_links):
        row[f"delivered_cells_cav{m}"] = float(per_cav_cells[m])
    return row


def make_allocators(methods: Sequence[str]) -> dict[str, Allocator]:
    """Baseline allocators by name; unknown names are refused with the known ones."""
    unknown = [m for m in methods if m not in BASELINES]
    if unknown:
        raise ValueError(f"unknown method(s) {', '.join(unknown)}; known: {', '.join(BASELINES)}")
    return {name: BASELINES[name]() for name in methods}


def run_channel_episodes(
    config: SimConfig,
    net_path: str | Path,
    methods: Sequence[str],
    episodes: int,
    on_episode: Callable[[int], None] | None = None,
) -> pd.DataFrame:
    """Run ``episodes`` live SUMO periods through every method; one row per method and episode.

    Randomness: one SeedSequence from ``config.seed`` spawns the SUMO seed, the channel's
    stream, and one stream per method and episode, so the same seed gives the same table.
    """
    if episodes < 1:
        raise ValueError(f"episodes={episodes} must be >= 1")
    allocators = make_allocators(methods)
    root = np.random.SeedSequence(config.seed)
    sumo_seq, channel_seq, method_seq = root.spawn(3)
    sumo_seed = int(sumo_seq.generate_state(1)[0] % (2**31 - 1))
    channel = V2IChannel(
        config.channel, config.timing.substep_s, np.random.default_rng(channel_seq)
    )
    power_levels_w = channel.power_levels_w
    noise_w = channel.noise_w
    num_links = config.channel.num_links
    rows = []
    with SumoMobility(net_path, config.traffic, config.timing.period_s, seed=sumo_seed) as mob:
        for episode in range(episodes):
            snapshot = mob.step_period()
            selection = select_cavs(snapshot, mob.rsu_xy_m, num_links, config.traffic.cav_range_m)
            index = np.where(selection.mask, selection.indices, 0)

            def pick(values: np.ndarray, index=index, mask=selection.mask) -> np.ndarray:
                if len(values) == 0:
                    return np.zeros(len(mask))
                return np.where(mask, values[index], 0.0)

            channel.begin_period(
                list(selection.ids),
                pick(snapshot.x_m),
                pick(snapshot.y_m),
                pick(snapshot.speed_mps),
                mob.rsu_xy_m,
                selection.mask,
            )
            period = draw_period_channel(
                channel,
                selection.mask,
                config.timing.steps_per_period,
                config.timing.substeps_per_step,
            )
            episode_seqs = method_seq.spawn(len(allocators))
            for (name, allocator), seq in zip(allocators.items(), episode_seqs, strict=True):
                allocator.reset(np.random.default_rng(seq))
                result = simulate_period(allocator, period, config, power_levels_w, noise_w)
                rows.append(
                    _episode_row(name, episode, snapshot.time_s, len(snapshot.ids), period, result)
                )
            if on_episode is not None:
                on_episode(episode)
    return pd.DataFrame(rows)


def summarize(episodes: pd.DataFrame, num_cells: int) -> pd.DataFrame:
    """One row per method: means over episodes, with a 95% normal interval on the sum rate."""
    numeric = [c for c in episodes.columns if c.startswith(("sum_rate", "rate_mbps", "delivered"))]
    grouped = episodes.groupby("method", sort=False)
    summary = grouped[numeric].mean()
    count = grouped.size()
    std = grouped["sum_rate_mbps"].std(ddof=1).fillna(0.0)
    summary.insert(0, "episodes", count)
    summary.insert(2, "sum_rate_mbps_ci95", 1.96 * std / np.sqrt(count))
    cavs = grouped["num_cavs"].mean()
    wanted = (cavs * num_cells).where(cavs > 0)
    summary["delivered_fraction"] = (summary["delivered_cells"] / wanted).fillna(0.0)
    return summary.reset_index()
