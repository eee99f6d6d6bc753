"""Live scenes: SUMO snapshot -> CAV selection -> LiDAR scans -> frozen-backbone features.

The one pipeline from traffic to what a period needs, shared by the evaluation
(`rl.evaluate.run_episodes`), the live RL environment (`rl.env.LiveFrames`) and the benchmarks.
The channel is not part of it: the evaluation draws one channel per period for every method, the
environment one per episode (`phy.period_channel.draw_period_channel`).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch

from racooper_sumo.config import SimConfig
from racooper_sumo.mobility import CavSelection, CavSlots, SumoMobility, VehicleSnapshot
from racooper_sumo.perception.detector import EncodedBatch, encode_batch, frame_sample
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.perception.synthetic import (
    SceneSensors,
    frame_points_in_rsu_frame,
    gt_boxes_rsu_bev,
)
from racooper_sumo.phy.channel import V2IChannel


class LiveScene(NamedTuple):
    """One perceived scene: the M CAV slots (padded), their encodings and the ground truth."""

    snapshot: VehicleSnapshot
    selection: CavSelection
    ids: list[str]
    """Vehicle id per CAV slot ('' for a padded slot)."""
    x_m: np.ndarray
    y_m: np.ndarray
    speed_mps: np.ndarray
    """Per CAV slot, 0 where padded. Shape [M]."""
    mask: np.ndarray
    """Shape [M], bool."""
    encoded: EncodedBatch
    """Frozen-backbone features of the RSU and the CAVs (batch of one)."""
    gt_boxes: np.ndarray
    """Ground-truth BEV boxes in the RSU frame inside the grid. Shape [G, 5]."""
    lidar_s: float
    """Seconds spent scanning (RSU + CAV LiDARs)."""
    encode_s: float
    """Seconds spent on the BEV inputs and the backbone."""
    rsu_xy_m: tuple[float, float] = (0.0, 0.0)
    """The RSU's position [m] (net coordinates)."""


class LiveScenes:
    """A SUMO run whose snapshots are perceived on demand (libsumo: one per process).

    ``next(advance_s)`` runs SUMO ``advance_s`` seconds on (0: the current snapshot), selects the
    M CAVs, scans the scene and encodes it. With a SUMO step shorter than the period
    (``traffic.sumo_step_ms``) scenes can be taken at the same simulated times whatever the
    period, which is what a period sweep needs to compare like with like.
    """

    def __init__(
        self,
        config: SimConfig,
        net_path: str | Path,
        detector: BevDetector,
        sumo_seed: int,
        lidar_rng: np.random.Generator,
    ) -> None:
        self.config = config
        self.detector = detector
        self.mobility = SumoMobility(
            net_path, config.traffic, config.timing.period_s, seed=sumo_seed
        ).start()
        self.sensors = SceneSensors(self.mobility.scenario, config.perception)
        self.slots = CavSlots.for_traffic(config.traffic, config.channel.num_links, sumo_seed)
        self.rng = lidar_rng

    def next(self, advance_s: float) -> LiveScene:
        """Advance SUMO by ``advance_s`` seconds and perceive the snapshot reached."""
        config = self.config
        snapshot = self.mobility.advance(advance_s)
        selection = self.slots.update(snapshot, self.mobility.rsu_xy_m)
        index = np.where(selection.mask, selection.indices, 0)

        def pick(values: np.ndarray) -> np.ndarray:
            if len(values) == 0:
                return np.zeros(len(selection.mask))
            return np.where(selection.mask, values[index], 0.0)

        start = time.perf_counter()
        frame = self.sensors.perceive(snapshot, selection, self.rng)
        lidar_s = time.perf_counter() - start
        start = time.perf_counter()
        gt = gt_boxes_rsu_bev(frame, config.perception.grid_half_extent_m)
        sample = frame_sample(
            frame_points_in_rsu_frame(frame), frame.present, gt, config.perception
        )
        with torch.no_grad():
            encoded = encode_batch(self.detector, [sample])
        return LiveScene(
            snapshot,
            selection,
            list(selection.ids),
            pick(snapshot.x_m),
            pick(snapshot.y_m),
            pick(snapshot.speed_mps),
            selection.mask.copy(),
            encoded,
            gt,
            lidar_s,
            time.perf_counter() - start,
            self.mobility.rsu_xy_m,
        )

    def begin_period(self, channel: V2IChannel, scene: LiveScene) -> None:
        """Update ``channel``'s large-scale state to the scene's CAVs."""
        channel.begin_period(
            scene.ids, scene.x_m, scene.y_m, scene.speed_mps, self.mobility.rsu_xy_m, scene.mask
        )

    def close(self) -> None:
        self.mobility.close()

    def __enter__(self) -> LiveScenes:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
