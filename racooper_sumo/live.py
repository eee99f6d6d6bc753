"""Live scenes: SUMO snapshot -> CAV selection -> LiDAR scans -> frozen-backbone features.

`LiveScenes` perceives around one RSU; `CityScenes` around many RSUs on the same SUMO run,
each with its own grid and M CAV slots, every CAV associated with one RSU at a time
(`phy.association.Association`), all RSUs encoded in one batched backbone forward.

The one pipeline from traffic to what a period needs, shared by the evaluation
(`rl.evaluate.run_episodes`), the live RL environment (`rl.env.LiveFrames`) and the benchmarks.
The channel is not part of it: the evaluation draws one channel per period for every method, the
environment one per episode (`phy.period_channel.draw_period_channel`).
"""

from __future__ import annotations

import dataclasses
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
from racooper_sumo.phy.association import Association
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.scenario import load_scenario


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
        snapshot = self.mobility.advance(advance_s)
        selection = self.slots.update(snapshot, self.mobility.rsu_xy_m)
        part = _scan(self.config, self.sensors, snapshot, selection, self.rng)
        return _perceived([part], self.detector, self.config)[0]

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


class ScannedScene(NamedTuple):
    """One RSU's scene before the backbone: the sample it feeds and what the scene keeps
    (plain arrays: it crosses to the process that holds the backbone, `city`'s worker)."""

    snapshot: VehicleSnapshot
    selection: CavSelection
    sample: object
    gt_boxes: np.ndarray
    lidar_s: float
    encode_s: float
    rsu_xy_m: tuple[float, float]


def _scan(
    config: SimConfig,
    sensors: SceneSensors,
    snapshot: VehicleSnapshot,
    selection: CavSelection,
    rng: np.random.Generator,
) -> ScannedScene:
    """Scan the snapshot from the RSU of ``sensors`` and its CAV slots; voxelise the frame."""
    start = time.perf_counter()
    frame = sensors.perceive(snapshot, selection, rng)
    lidar_s = time.perf_counter() - start
    start = time.perf_counter()
    gt = gt_boxes_rsu_bev(frame, config.perception.grid_half_extent_m)
    sample = frame_sample(frame_points_in_rsu_frame(frame), frame.present, gt, config.perception)
    rsu_xy_m = sensors.scenario.rsu_xy_m
    return ScannedScene(
        snapshot, selection, sample, gt, lidar_s, time.perf_counter() - start, rsu_xy_m
    )


def _perceived(
    parts: list[ScannedScene], detector: BevDetector, config: SimConfig
) -> list[LiveScene]:
    """The scenes of ``parts``, their samples encoded in one batched backbone forward."""
    start = time.perf_counter()
    with torch.no_grad():
        encoded = encode_batch(detector, [p.sample for p in parts])
    encode_share_s = (time.perf_counter() - start) / len(parts)
    scenes = []
    for row, part in enumerate(parts):
        selection, snapshot = part.selection, part.snapshot
        pick = _slot_values(selection)
        scenes.append(
            LiveScene(
                snapshot,
                selection,
                list(selection.ids),
                pick(snapshot.x_m),
                pick(snapshot.y_m),
                pick(snapshot.speed_mps),
                selection.mask.copy(),
                EncodedBatch(*(t[row : row + 1] for t in encoded)) if len(parts) > 1 else encoded,
                part.gt_boxes,
                part.lidar_s,
                part.encode_s + encode_share_s,
                part.rsu_xy_m,
            )
        )
    return scenes


def _slot_values(selection: CavSelection):
    """A function from a snapshot array [N] to its values per CAV slot [M], 0 where padded."""
    index = np.where(selection.mask, selection.indices, 0)

    def pick(values: np.ndarray) -> np.ndarray:
        if len(values) == 0:
            return np.zeros(len(selection.mask))
        return np.where(selection.mask, values[index], 0.0)

    return pick


class CityScene(NamedTuple):
    """One period of a city: a `LiveScene` per RSU, and the handovers that led to it."""

    scenes: list[LiveScene]
    handovers: np.ndarray
    """Connected vehicles handed over into each RSU since the previous period. Shape [R]."""


class CityScan(NamedTuple):
    """One period of a city before the backbone: a `ScannedScene` per RSU, and the handovers."""

    scanned: list[ScannedScene]
    handovers: np.ndarray
    """Connected vehicles handed over into each RSU since the previous period. Shape [R]."""


def perceive_city(scan: CityScan, detector: BevDetector, config: SimConfig) -> CityScene:
    """The `CityScene` of ``scan``: every RSU's sample encoded in one batched backbone forward."""
    return CityScene(_perceived(scan.scanned, detector, config), scan.handovers)


class CityScenes:
    """Many RSUs on one SUMO run (libsumo: one per process), perceived on demand.

    RSU r stands at junction ``junction_ids[r]``, with its own scenario (grid centred on it),
    LiDAR noise stream ``lidar_rngs[r]`` and M CAV slots. Each period every vehicle is
    associated with one RSU (`phy.association.Association`, hysteresis
    ``traffic.handover_margin_db``) and may hold a slot only there, so a CAV is served by one
    RSU at a time and leaves its slot when it hands over. The connected vehicles are the same
    for every RSU (one draw per vehicle id). With one RSU every vehicle is associated with it,
    and the scenes are `LiveScenes`' own. ``detector`` None: `select` (what `record` scans
    itself) and `scan` (what the city env perceives itself), no `next`.
    """

    def __init__(
        self,
        config: SimConfig,
        net_path: str | Path,
        junction_ids: tuple[str, ...],
        detector: BevDetector | None,
        sumo_seed: int,
        lidar_rngs: list[np.random.Generator],
    ) -> None:
        if len(lidar_rngs) != len(junction_ids) or not junction_ids:
            raise ValueError(
                f"CityScenes: expected one LiDAR generator per RSU ({len(junction_ids)}), got "
                f"{len(lidar_rngs)}"
            )
        self.config = config
        self.detector = detector
        self.junction_ids = tuple(junction_ids)
        traffic = dataclasses.replace(config.traffic, rsu_junction=junction_ids[0])
        self.mobility = SumoMobility(
            net_path, traffic, config.timing.period_s, seed=sumo_seed
        ).start()
        self.sensors = []
        for junction in junction_ids:
            scenario = load_scenario(net_path, rsu_junction=junction)
            self.sensors.append(SceneSensors(scenario, config.perception))
        self.rsu_xy_m = np.array([s.scenario.rsu_xy_m for s in self.sensors])
        """RSU positions [m], shape [R, 2]."""
        self.slots = [
            CavSlots.for_traffic(traffic, config.channel.num_links, sumo_seed) for _ in junction_ids
        ]
        self.association = Association(
            self.rsu_xy_m,
            config.traffic.handover_margin_db,
            config.channel.rsu_height_m,
            config.channel.vehicle_height_m,
        )
        self.rngs = lidar_rngs

    def select(self, advance_s: float) -> tuple[VehicleSnapshot, list[CavSelection], np.ndarray]:
        """Advance SUMO by ``advance_s`` seconds; associate every vehicle and fill each RSU's
        CAV slots. Returns the snapshot, each RSU's selection and the handovers into each RSU."""
        snapshot = self.mobility.advance(advance_s)
        connected = self.slots[0].connected(snapshot)
        serving, handovers = self.association.update(
            snapshot.ids, snapshot.x_m, snapshot.y_m, counted=connected
        )
        selections = [
            slots.update(
                snapshot, tuple(self.rsu_xy_m[r]), serving == r if len(self.slots) > 1 else None
            )
            for r, slots in enumerate(self.slots)
        ]
        return snapshot, selections, handovers

    def scan(self, advance_s: float) -> CityScan:
        """Advance SUMO by ``advance_s`` seconds; associate, select and scan every RSU (all
        but the backbone, which `perceive_city` runs)."""
        snapshot, selections, handovers = self.select(advance_s)
        scanned = [
            _scan(self.config, sensors, snapshot, selection, rng)
            for sensors, selection, rng in zip(self.sensors, selections, self.rngs, strict=True)
        ]
        return CityScan(scanned, handovers)

    def next(self, advance_s: float) -> CityScene:
        """Advance SUMO by ``advance_s`` seconds; associate, select and perceive every RSU."""
        if self.detector is None:
            raise RuntimeError("CityScenes without a detector: use select() or scan(), not next()")
        return perceive_city(self.scan(advance_s), self.detector, self.config)

    def close(self) -> None:
        self.mobility.close()

    def __enter__(self) -> CityScenes:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
