"""The regime map: over the scene levers, the rate model and the bandwidth, what the CAVs and
the allocation are worth (``racooper-sumo experiment regime-map``).

A *scene* is one value of each lever (`LEVERS`): the RSU-centred perception range, the vehicle
bodies, and where the RSU's LiDAR is mounted. Stage 1 measures every scene's bounds (the RSU
alone, all features fused, every sendable cell fused) on live SUMO periods, without a channel.
Stage 2 runs the allocating methods on the same perceived periods under each rate model and
bandwidth (`CONDITIONS`) and a 100 ms period at 3 MHz, for the scenes `choose_default` reaches
(the rule of docs/results.md, "The regime map"): those that pass the bounds, in the rule's
order, until one passes everything.

Every number equals what ``run`` prints for the same configuration, seed and gap: one SUMO run
per (scene, seed, period), perceived once, then each channel condition replays those scenes
with the run's own channel and method streams (`rl.evaluate._evaluate`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pandas as pd
import torch

from racooper_sumo.config import SimConfig, with_overrides

LEVERS: dict[str, tuple[tuple[str, dict], ...]] = {
    "range": (
        ("32m", {"perception": {"grid_half_extent_m": 32.0},
                 "features": {"grid_cells_x": 32, "grid_cells_y": 32}}),
        ("64m", {"perception": {"grid_half_extent_m": 64.0},
                 "features": {"grid_cells_x": 64, "grid_cells_y": 64}}),
    ),
    "vehicles": (
        ("v2x_sim", {"traffic": {"vehicle_types": "v2x_sim"}}),
        ("tr37885", {"traffic": {"vehicle_types": "tr37885"}}),
    ),
    "mount": (
        ("centre_2.2m", {"perception": {"rsu_lidar_offset_m": [0.0, 0.0],
                                        "rsu_lidar_height_m": 2.2}}),
        ("corner_5m", {"perception": {"rsu_lidar_offset_m": [-8.0, -8.0],
                                      "rsu_lidar_height_m": 5.0}}),
    ),
}  # fmt: skip
"""Each lever's values, the first the paper's / V2X-Sim's setting, and their overrides.

- range: V2X-Sim's vehicle-ego +-32 m, or +-64 m (2 m cells either way) toward the V2I
  datasets' RSU-side ranges (DAIR-V2X: [-100.8, 100.8] x [-40, 40] m); the bundled net's
  arms are 200 m long.
- vehicles: V2X-Sim/CARLA-like bodies or 3GPP TR 37.885's (passenger 5 x 2 x 1.6 m, bus/truck
  13 x 2.6 x 3 m), at the configured share of trucks and buses (15%).
- mount: a 2.2 m mast at the junction centre, or a 5 m traffic-signal pole on the sidewalk
  of the bundled net's south-west corner (carriageway edge at 6.4 m, buildings from 10 m)."""

RATE_MODELS = ("nr_cqi", "truncated_shannon", "shannon")
BANDWIDTHS_MHZ = (1.0, 2.0, 2.5, 3.0, 3.5, 5.0)
BASELINES = ("max_rate", "random", "max_features")
ALL_METHODS = ("oracle", "max_rate", "weighted_max_rate", "max_features", "random")


class Condition(NamedTuple):
    """One channel condition of stage 2: rate model, bandwidth, period and the methods run."""

    rate_model: str
    bandwidth_mhz: float
    period_ms: int
    methods: tuple[str, ...]


def conditions() -> list[Condition]:
    """Stage 2's conditions: under each realisable rate model, every bandwidth (all methods
    from 2.5 to 3.5 MHz, the oracle and Max Rate beyond) and 100 ms at 3 MHz; under Eq. 12's
    Shannon, 3 MHz at 200 ms only (the reference of what the link abstraction changes)."""
    out = []
    for model in RATE_MODELS[:2]:
        for mhz in BANDWIDTHS_MHZ:
            methods = ALL_METHODS if 2.5 <= mhz <= 3.5 else ("oracle", "max_rate")
            out.append(Condition(model, mhz, 200, methods))
        out.append(Condition(model, 3.0, 100, ALL_METHODS))
    out.append(Condition("shannon", 3.0, 200, ALL_METHODS))
    return out


def scenes() -> list[tuple[str, dict]]:
    """Every scene (one value per lever): its name ``range/vehicles/mount`` and overrides, in
    the rule's order: fewest levers moved from the first values first, then mount before
    vehicles before range (the cheaper lever for the learner's step first)."""
    import itertools

    names = list(LEVERS)
    combos = list(itertools.product(*(range(len(LEVERS[n])) for n in names)))
    priority = {"mount": 0, "vehicles": 1, "range": 2}

    def order(combo: tuple[int, ...]) -> tuple:
        moved = [n for n, i in zip(names, combo, strict=True) if i]
        return (len(moved), sorted(priority[n] for n in moved))

    out = []
    for combo in sorted(combos, key=order):
        overrides: dict = {}
        for name, i in zip(names, combo, strict=True):
            for section, values in LEVERS[name][i][1].items():
                overrides.setdefault(section, {}).update(values)
        label = "/".join(LEVERS[n][i][0] for n, i in zip(names, combo, strict=True))
        out.append((label, overrides))
    return out


def _channel_overrides(condition: Condition) -> dict:
    return {
        "channel": {
            "rate_model": condition.rate_model,
            "bandwidth_hz": float(round(condition.bandwidth_mhz * 1e6)),
        },
        "timing": {"period_ms": condition.period_ms},
    }


@torch.no_grad()
def _sparse_bound(detector, config: SimConfig, encoded, gt: np.ndarray):
    """Detections and L_det with every cell of positive gain (Eq. 5, sparse confidence) fused:
    the best a sparse delivery can do, whatever the channel."""
    from racooper_sumo.perception.selection import gain_map, request_map, sparse_confidence
    from racooper_sumo.regime import _fused_outcomes, _received_and_confidences

    cavs, rsu_conf, cav_conf = _received_and_confidences(detector, config, encoded)
    cav_conf = sparse_confidence(cav_conf, config.perception.sparse_confidence_threshold)
    sent = gain_map(cav_conf, request_map(rsu_conf)) > 0
    loss, dets = _fused_outcomes(detector, config, encoded, cavs, sent, gt)
    return dets[0], float(loss[0])


def _scene_seed(
    scene: str, overrides: dict, net: str, detector_path: str | None, seed: int,
    episodes: int, stage_conditions: Sequence[Condition], gap_s: float,
) -> pd.DataFrame:  # fmt: skip
    """One (scene, seed) in its own process (libsumo: one simulation per process): stage 1's
    bounds, then every condition of ``stage_conditions`` on the same perceived periods."""
    torch.set_num_threads(1)
    from racooper_sumo.live import LiveScenes
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.perception.metrics import ap_at
    from racooper_sumo.phy.channel import V2IChannel
    from racooper_sumo.rl.evaluate import (
        _evaluate,
        _streams,
        make_allocators,
        summarize,
    )

    base = dataclasses.replace(with_overrides(SimConfig(), overrides), seed=int(seed))
    detector = load_detector(detector_path, base.perception, base.features)
    streams = _streams(int(seed))
    sumo_seed = int(streams.sumo.generate_state(1)[0] % (2**31 - 1))
    rows: list[pd.DataFrame] = []
    periods_ms = sorted({c.period_ms for c in stage_conditions} | {base.timing.period_ms})
    for period_ms in periods_ms:
        config = with_overrides(base, {"timing": {"period_ms": period_ms}})
        lidar_rng = np.random.default_rng(streams.lidar)
        with LiveScenes(config, net, detector, sumo_seed, lidar_rng) as live:
            collected = [live.next(gap_s if e else 0.0) for e in range(episodes)]
        if period_ms == base.timing.period_ms:
            bounds = make_allocators(["rsu_alone", "all_features"])
            channel = V2IChannel(config.channel, config.timing.substep_s, np.random.default_rng(0))
            result = _evaluate(
                config, detector, bounds, channel, streams.method,
                _replay(collected, channel), None, None,
            )  # fmt: skip
            summary = summarize(result)
            sparse = [_sparse_bound(detector, config, s.encoded, s.gt_boxes) for s in collected]
            ap = ap_at([d for d, _ in sparse], [s.gt_boxes for s in collected])
            sparse_row = {"method": "sparse_all", "episodes": len(collected), **ap,
                          "det_loss": float(np.mean([loss for _, loss in sparse]))}  # fmt: skip
            summary = pd.concat([summary, pd.DataFrame([sparse_row])], ignore_index=True)
            summary["num_gt"] = float(np.mean([len(s.gt_boxes) for s in collected]))
            rows.append(_label(summary, scene, seed, None))
        for condition in (c for c in stage_conditions if c.period_ms == period_ms):
            run_config = with_overrides(config, _channel_overrides(condition))
            channel = V2IChannel(
                run_config.channel, run_config.timing.substep_s,
                np.random.default_rng(streams.channel),
            )  # fmt: skip
            result = _evaluate(
                run_config, detector, make_allocators(list(condition.methods)), channel,
                streams.method, _replay(collected, channel), None, None,
            )  # fmt: skip
            summary = summarize(result)
            episodes_table = result.episodes
            wanted_bits = (
                episodes_table.groupby("episode")["wanted_cells"].first().mean()
                * run_config.features.bits_per_cell
            )
            summary["wanted_bits"] = wanted_bits
            summary["movable_bits"] = summary["sum_rate_mbps"] * 1e6 * run_config.timing.period_s
            rows.append(_label(summary, scene, seed, condition))
    return pd.concat(rows, ignore_index=True)


def _replay(collected, channel):
    from racooper_sumo.rl.evaluate import PeriodScene

    for episode, scene in enumerate(collected):
        channel.begin_period(
            scene.ids, scene.x_m, scene.y_m, scene.speed_mps, scene.rsu_xy_m, scene.mask
        )
        columns = {
            "episode": episode,
            "sim_time_s": scene.snapshot.time_s,
            "num_vehicles": scene.snapshot.num_vehicles,
            "num_cavs": int(scene.mask.sum()),
            "num_gt": len(scene.gt_boxes),
        }
        yield PeriodScene(scene.mask, scene.encoded, scene.gt_boxes, columns)


def _label(summary: pd.DataFrame, scene: str, seed: int, condition: Condition | None):
    summary = summary.copy()
    summary.insert(0, "scene", scene)
    summary.insert(1, "seed", int(seed))
    summary.insert(2, "rate_model", "" if condition is None else condition.rate_model)
    summary.insert(3, "bandwidth_mhz", np.nan if condition is None else condition.bandwidth_mhz)
    summary.insert(4, "period_ms", np.nan if condition is None else condition.period_ms)
    return summary
