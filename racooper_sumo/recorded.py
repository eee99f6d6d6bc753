"""Recorded scenes: the frames of a recording or a V2X-Sim copy as evaluation periods.

Each frame is one period. Its M CAV slots are the dataset's agents 1..M (agent k in slot k-1;
an absent agent pads and masks its slot, agents beyond M are not used) and the RSU is agent 0:
the channel's link distances are those between the agents' LiDAR poses and the RSU's LiDAR pose,
in the dataset's world frame (`V2XSimDataset.frame_info`, ego_pose x calibrated_sensor).

A CAV's speed is its displacement between consecutive frames of its scene over their time
interval (the samples' timestamps): from the previous frame, or, on a scene's first frame (or
where the agent was absent in the previous frame), to the next one; 0 where the agent is in
neither neighbour. A displacement longer than ``2 v_cap dt + 0.5 m`` means that the slot changed
vehicle (a recording's slots follow `mobility.select_cavs`) and is no speed: the other neighbour
is tried, then 0. ``v_cap`` is the recording's maximum speed (its provenance) or, for a V2X-Sim
copy, `V2X_SIM_MAX_SPEED_MPS`.

Link slot ids are ``<scene>/agent<k>``, so the channel keeps a slot's shadowing and fading over
the frames of a scene and starts afresh in the next scene (as `rl.env.RecordedFrames` in
training).

Splits are the ones `train` and `perception train` use (`perception.detector.split_by_scene`),
so the test frames are never seen in training; ``all`` is every frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch

from racooper_sumo.config import PerceptionConfig, SimConfig
from racooper_sumo.perception.detector import EncodedBatch, FrameSample, encode_batch, voxels_sample
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.perception.v2xsim import (
    FrameInfo,
    LoadedFrame,
    V2XSimDataset,
    read_provenance,
    recording_sumo_seeds,
)
from racooper_sumo.perception.v2xsim_layout import DatasetError
from racooper_sumo.phy.channel import V2IChannel

SPLITS = ("test", "val", "train", "all")
"""Frame sets ``run --data`` evaluates: the three parts of `split_by_scene`, or every frame."""

V2X_SIM_MAX_SPEED_MPS = 20.0
"""Speed above which a V2X-Sim agent's displacement is taken as a slot change [m/s] (72 km/h,
above CARLA's town traffic)."""

SLOT_CHANGE_SLACK_M = 0.5
"""Displacement allowed beyond twice the maximum speed before a slot counts as changed [m]."""


class CavLinks(NamedTuple):
    """The channel's view of one frame: what `V2IChannel.begin_period` takes, per CAV slot."""

    ids: list[str]
    """``<scene>/agent<k>`` per slot, '' where padded."""
    x_m: np.ndarray
    y_m: np.ndarray
    speed_mps: np.ndarray
    """Per slot, 0 where padded. Shape [M]."""
    mask: np.ndarray
    """Shape [M], bool."""
    rsu_xy_m: tuple[float, float]
    """The RSU's LiDAR position (agent 0) [m]."""

    def begin_period(self, channel: V2IChannel) -> None:
        """Update ``channel``'s large-scale state to these links."""
        channel.begin_period(self.ids, self.x_m, self.y_m, self.speed_mps, self.rsu_xy_m, self.mask)


class RecordedScene(NamedTuple):
    """One frame as a period: its links, its frozen-backbone features and its ground truth."""

    info: FrameInfo
    links: CavLinks
    encoded: EncodedBatch
    """RSU and M CAV slots (batch of one)."""
    gt_boxes: np.ndarray
    """Ground-truth BEV boxes in the RSU frame inside the grid. Shape [G, 5]."""


def split_frames(
    dataset: V2XSimDataset, split: str, val_frames: int = 15, test_frames: int = 300
) -> list[int]:
    """Frame indices of ``split`` (one of `SPLITS`), split by scene as training splits them."""
    from racooper_sumo.perception.detector import split_by_scene

    if split not in SPLITS:
        raise ValueError(f"split {split!r}: unknown; known: {', '.join(SPLITS)}")
    for name, value in (("val_frames", val_frames), ("test_frames", test_frames)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name}={value!r} must be a whole number >= 1")
    if split == "all":
        indices = list(range(len(dataset)))
    else:
        try:
            parts = split_by_scene(dataset, val_frames=val_frames, test_frames=test_frames)
        except ValueError as exc:
            raise DatasetError(
                f"{exc}, or evaluate every frame with split 'all' (--split all)"
            ) from None
        indices = getattr(parts, split)
    if not indices:
        raise DatasetError(f"dataset {dataset.root}: split {split!r} has no frames")
    return list(indices)


def max_speed_of(provenance: dict[str, Any] | None) -> float:
    """``v_cap`` [m/s]: the recording's maximum vehicle speed, V2X-Sim's cap without one."""
    try:
        return float(provenance["config"]["traffic"]["max_speed_kmh"]) / 3.6
    except (KeyError, TypeError, ValueError):
        return V2X_SIM_MAX_SPEED_MPS


def _scene_neighbours(dataset: V2XSimDataset, index: int, info: FrameInfo) -> list[int]:
    """Dataset indices of the previous and next frame of ``index``'s scene, those that exist
    (frames are numbered scene by scene, so they are ``index - 1`` and ``index + 1``)."""
    frames = dataset.scenes[[s.name for s in dataset.scenes].index(info.scene)].num_frames
    out = []
    if info.frame_index > 0:
        out.append(index - 1)
    if info.frame_index + 1 < frames:
        out.append(index + 1)
    return out


def cav_links(dataset: V2XSimDataset, index: int, num_links: int, max_speed_mps: float) -> CavLinks:
    """The CAV slots of frame ``index``: positions, speeds (see the module) and mask."""
    info = dataset.frame_info(index)
    if not info.present[0]:
        raise DatasetError(
            f"dataset {dataset.root}: scene {info.scene!r} frame {info.frame_index} has no RSU "
            "scan (agent 0), whose pose places the RSU"
        )
    agents = min(num_links, dataset.num_cavs)
    mask = np.zeros(num_links, dtype=bool)
    mask[:agents] = info.present[1 : agents + 1]
    xy = np.zeros((num_links, 2))
    xy[:agents] = np.nan_to_num(info.sensor_poses[1 : agents + 1, :2])
    xy[~mask] = 0.0
    speed = np.zeros(num_links)
    undecided = mask.copy()
    for neighbour in _scene_neighbours(dataset, index, info):
        other = dataset.frame_info(neighbour)
        interval_s = abs(other.time_s - info.time_s)
        if not interval_s > 0:
            raise DatasetError(
                f"dataset {dataset.root}: scene {info.scene!r} frames {info.frame_index} and "
                f"{other.frame_index} have the same timestamp; speeds need increasing timestamps"
            )
        moved_m = np.full(num_links, np.inf)
        moved_m[:agents] = np.hypot(*(other.sensor_poses[1 : agents + 1, :2] - xy[:agents]).T)
        usable = undecided & np.isfinite(moved_m)
        usable &= moved_m <= 2 * max_speed_mps * interval_s + SLOT_CHANGE_SLACK_M
        speed[usable] = moved_m[usable] / interval_s
        undecided &= ~usable
    ids = [f"{info.scene}/agent{k + 1}" if mask[k] else "" for k in range(num_links)]
    rsu_x_m, rsu_y_m = (float(v) for v in info.sensor_poses[0, :2])
    return CavLinks(ids, xy[:, 0].copy(), xy[:, 1].copy(), speed, mask, (rsu_x_m, rsu_y_m))


class RecordedScenes:
    """Frames of a dataset folder perceived on demand as periods (`scene(index)`)."""

    def __init__(
        self, config: SimConfig, data: str | Path | V2XSimDataset, detector: BevDetector
    ) -> None:
        self.config = config
        self.detector = detector
        self.dataset = (
            data
            if isinstance(data, V2XSimDataset)
            else V2XSimDataset(data, grid_half_extent_m=config.perception.grid_half_extent_m)
        )
        self.provenance = read_provenance(self.dataset.root)
        self.max_speed_mps = max_speed_of(self.provenance)

    def links(self, index: int) -> CavLinks:
        return cav_links(self.dataset, index, self.config.channel.num_links, self.max_speed_mps)

    def scene(self, index: int) -> RecordedScene:
        """Frame ``index`` read, its agents encoded by the frozen backbone."""
        links = self.links(index)
        frame = self.dataset[index]
        encoded = encode_frame(self.detector, frame, links.mask, self.config.perception)
        return RecordedScene(self.dataset.frame_info(index), links, encoded, frame.gt_boxes)


def slot_sample(frame: LoadedFrame, mask: np.ndarray, perception: PerceptionConfig) -> FrameSample:
    """The voxelised RSU and M slots of ``mask``: M + 1 agents whatever the dataset's count,
    masked and missing slots scanning nothing."""
    present = np.concatenate([[True], np.asarray(mask, dtype=bool)])
    voxels = frame.voxels(perception)
    slots = np.zeros((len(present), *voxels.shape[1:]), dtype=np.uint8)
    slots[present] = voxels[np.flatnonzero(present)]
    return voxels_sample(slots, present, frame.gt_boxes)


def encode_frame(
    detector: BevDetector, frame: LoadedFrame, mask: np.ndarray, perception: PerceptionConfig
) -> EncodedBatch:
    """The frozen backbone's features of `slot_sample` (a batch of one)."""
    with torch.no_grad():
        return encode_batch(detector, [slot_sample(frame, mask, perception)])


class DataTraffic(NamedTuple):
    """The traffic of a set of frames: what the recording was made with, and what they show."""

    frames: int
    scenes: int
    vehicles_per_frame: float
    """Annotated vehicles (``vehicle.*``) per frame, mean over the frames (the whole frame, not
    only the grid)."""
    mean_speed_kmh: float
    """Mean over every vehicle seen in two consecutive frames of a scene of its displacement over
    their interval; NaN without such a pair."""
    recorded_density_veh_per_h: float | None
    """SUMO demand per approach the recording was made with (None for a V2X-Sim copy)."""
    recorded_max_speed_kmh: float | None
    seed: int | None
    sumo_seeds: list[int] | None
    """SUMO seed of each run behind the frames (a recording runs SUMO once per scene)."""
    net: str | None


def _scene_sumo_seeds(provenance: dict[str, Any], scenes: Sequence[str]) -> list[int] | None:
    """SUMO seeds of the recording's runs behind ``scenes`` (one run per scene; one run for all
    in recordings made before), in the order of first appearance."""
    seeds = recording_sumo_seeds(provenance) if provenance else None
    if seeds is None:
        return None
    names = [scene.get("name") for scene in provenance.get("scenes", [])]
    if len(seeds) == len(names) and len(seeds) > 1:
        by_name = dict(zip(names, seeds, strict=True))
        return list(dict.fromkeys(by_name[s] for s in scenes if s in by_name))
    return seeds


def data_traffic(dataset: V2XSimDataset, indices: Sequence[int]) -> DataTraffic:
    """`DataTraffic` of frames ``indices`` of ``dataset`` (tables only, no sweep read)."""
    provenance = read_provenance(dataset.root) or {}
    traffic = provenance.get("config", {}).get("traffic", {}) if provenance else {}
    infos = {i: dataset.frame_info(i) for i in indices}
    speeds: list[np.ndarray] = []
    for index, info in infos.items():
        after = infos.get(index + 1)
        if after is None or after.scene != info.scene or not after.time_s > info.time_s:
            continue
        position = dict(zip(info.vehicle_ids.tolist(), info.vehicle_xy_m, strict=True))
        moved = [
            np.hypot(*(xy - position[vid]))
            for vid, xy in zip(after.vehicle_ids.tolist(), after.vehicle_xy_m, strict=True)
            if vid in position
        ]
        speeds.append(np.asarray(moved) / (after.time_s - info.time_s))
    pooled = np.concatenate(speeds) if speeds else np.zeros(0)

    def number(value: Any) -> float | None:
        return None if value is None else float(value)

    net = provenance.get("net", {}).get("file") if provenance else None
    return DataTraffic(
        frames=len(infos),
        scenes=len({info.scene for info in infos.values()}),
        vehicles_per_frame=float(np.mean([len(i.vehicle_ids) for i in infos.values()]))
        if infos
        else 0.0,
        mean_speed_kmh=float(3.6 * pooled.mean()) if pooled.size else float("nan"),
        recorded_density_veh_per_h=number(traffic.get("density_veh_per_h")),
        recorded_max_speed_kmh=number(traffic.get("max_speed_kmh")),
        seed=provenance.get("seed") if provenance else None,
        sumo_seeds=_scene_sumo_seeds(
            provenance, list(dict.fromkeys(info.scene for info in infos.values()))
        ),
        net=net,
    )


def describe_data(
    dataset: V2XSimDataset,
    split: str,
    indices: Sequence[int],
    traffic: DataTraffic,
    val_frames: int,
    test_frames: int,
) -> dict[str, Any]:
    """What a ``--data`` run's ``data.json`` records: the root, whether it is a recording, the
    split with the sizes of its three parts (None below 3 scenes), the frames evaluated, their
    scenes and their traffic (NaN as null)."""
    from racooper_sumo.perception.detector import split_by_scene

    sizes = None
    if len(dataset.scenes) >= 3:
        parts = split_by_scene(dataset, val_frames=val_frames, test_frames=test_frames)
        sizes = {"train": len(parts.train), "val": len(parts.val), "test": len(parts.test)}
    return {
        "root": str(dataset.root),
        "kind": "v2x-sim" if traffic.recorded_density_veh_per_h is None else "recording",
        "split": split,
        "val_frames": val_frames,
        "test_frames": test_frames,
        "split_sizes": sizes,
        "frames": len(indices),
        "scenes": list(dict.fromkeys(dataset.frame_info(i).scene for i in indices)),
        "traffic": {
            key: (None if isinstance(value, float) and not np.isfinite(value) else value)
            for key, value in traffic._asdict().items()
        },
    }
