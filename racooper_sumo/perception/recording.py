"""Writing a SUMO recording in the V2X-Sim 2.0 layout (`perception.v2xsim_layout`): its tables,
each scene's packed voxels and, with ``points``, the clouds."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

import racooper_sumo
from racooper_sumo.config import PerceptionConfig, SimConfig
from racooper_sumo.mobility import CavSlots, SumoMobility, sumo_seed_of
from racooper_sumo.perception.bev import VoxelGrid, voxelize
from racooper_sumo.perception.synthetic import (
    POINT_COLUMNS,
    RSU_AGENT_ID,
    AgentScan,
    Frame,
    SceneSensors,
    frame_points_in_rsu_frame,
)
from racooper_sumo.perception.v2xsim_layout import (
    NUSCENES_VISIBILITY,
    RECORDING_FILE,
    SWEEPS_DIR,
    WRITTEN_METADATA_DIR,
    WRITTEN_TABLES,
    DatasetError,
    channel_name,
    float_list,
    levelled_points,
    make_token,
    sensor_world_pose,
    yaw_to_quaternion,
)
from racooper_sumo.perception.voxel_cache import (
    FORMAT_VERSION,
    VOXELS_DIR,
    VOXELS_LAYOUT,
)

_SCENE_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


def _write_npy_atomic(path: Path, array: np.ndarray) -> None:
    """`np.save` ``array`` to ``path`` through a temporary file in the same folder, then rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            np.save(handle, array, allow_pickle=False)
        os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


def _write_text_atomic(path: Path, chunks: Iterable[str]) -> None:
    """Write ``chunks`` to ``path`` through a temporary file in the same folder, then rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
            for chunk in chunks:
                handle.write(chunk)
        os.replace(tmp_name, path)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise


def _json_array(records: Iterable[Mapping[str, Any]]) -> Iterator[str]:
    """A JSON array, one compact record a line, produced record by record."""
    yield "["
    for i, record in enumerate(records):
        yield ("\n" if i == 0 else ",\n") + json.dumps(record, allow_nan=False)
    yield "\n]\n"


class _FrameGroundTruth(NamedTuple):
    """What a recording keeps of a frame's ground truth until the tables are written."""

    sample_index: int
    instance_index: NDArray[np.int64]  # [N] into the writer's instances
    boxes_world: NDArray[np.float64]  # [N, 7]
    num_lidar_pts: NDArray[np.int64]  # [N]


@dataclasses.dataclass
class _OpenScene:
    """What a scene being written keeps until it ends."""

    record: dict[str, Any]
    voxels: list[NDArray[np.uint8]] = dataclasses.field(default_factory=list)
    """[A, bytes] packed voxels per frame so far."""
    last_sample: dict[str, Any] | None = None
    last_sample_data: dict[int, dict[str, Any]] = dataclasses.field(default_factory=dict)
    """The latest sample_data record of each agent, to chain the next one to."""


class RecordingWriter:
    """Stream frames into a V2X-Sim layout under ``out_dir`` (which must be empty or absent).

    ``add_frame(scene, frame)`` voxelises the frame on the grid of ``perception`` (the
    occupancy the reader would get from the clouds, bit for bit: the points and poses are taken
    as they read back), writes its ``.pcd.bin`` files at once where ``points``, and keeps only its
    table rows (poses, boxes as arrays) and packed voxels; a scene's voxels are written to
    ``voxels/<scene>.npy`` when it ends: when the next scene starts (or, with ``interleaved``,
    at ``end_scene(scene)``) or at ``close()``, which writes the JSON tables and
    ``racooper_recording.json`` with ``provenance``, the format and the counts; every file but
    the clouds through a temporary file and a rename. A scene's frames come in order; without
    ``interleaved`` they come together, with it frames of several open scenes may alternate
    (one scene per RSU of a city, period by period). Padded CAV slots get no ``sample_data`` and
    no file. Usable as a context manager: an exception leaves the tables unwritten.
    """

    def __init__(
        self,
        out_dir: str | Path,
        provenance: Mapping[str, Any] | None = None,
        location: str = "",
        perception: PerceptionConfig | None = None,
        points: bool = False,
        interleaved: bool = False,
    ) -> None:
        self.out_dir = Path(out_dir)
        self.interleaved = bool(interleaved)
        if self.out_dir.exists() and (not self.out_dir.is_dir() or any(self.out_dir.iterdir())):
            raise DatasetError(
                f"recording folder {self.out_dir}: exists and is not an empty folder; "
                "choose a new folder (recordings are never overwritten)"
            )
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.provenance = dict(provenance or {})
        self.location = location
        self.perception = perception or PerceptionConfig()
        self.points = bool(points)
        self._open: dict[str, _OpenScene] = {}
        self.log_token = make_token("log", location)
        self.num_agents: int | None = None
        self._closed = False
        self._scenes: list[dict[str, Any]] = []
        self._scene_names: set[str] = set()
        self._samples: list[dict[str, Any]] = []
        self._sample_data: list[dict[str, Any]] = []
        self._ego_poses: list[dict[str, Any]] = []
        self._calibrated: dict[tuple[int, float], dict[str, Any]] = {}
        self._instances: list[dict[str, Any]] = []
        self._instance_samples: list[list[int]] = []
        self._instance_of: dict[str, int] = {}
        self._categories: dict[str, str] = {}
        self._ground_truth: list[_FrameGroundTruth] = []

    @property
    def num_frames(self) -> int:
        return len(self._samples)

    def add_frame(self, scene: str, frame: Frame) -> None:
        """Append ``frame`` as the next sample of ``scene`` (a new name starts a new scene)."""
        if self._closed:
            raise RuntimeError("this RecordingWriter is closed; open a new one")
        if not _SCENE_NAME.match(scene):
            raise DatasetError(
                f"scene name {scene!r} must be letters, digits, '_', '-' or '.' "
                "(it names the sweep files)"
            )
        num_agents = len(frame.scans)
        agent_ids = [scan.agent_id for scan in frame.scans]
        if agent_ids != list(range(num_agents)):
            raise DatasetError(
                f"frame at t={frame.time_s} s has scans of agents {agent_ids}; expected "
                f"0..{num_agents - 1} in order (RSU first)"
            )
        if self.num_agents is None:
            if num_agents < 1 or not frame.scans[RSU_AGENT_ID].present:
                raise DatasetError("a frame needs the RSU's scan (agent 0, present)")
            self.num_agents = num_agents
        elif num_agents != self.num_agents:
            raise DatasetError(
                f"frame at t={frame.time_s} s has {num_agents} scans; this recording has "
                f"{self.num_agents} (RSU + M CAV slots); keep M fixed within a recording"
            )
        if scene not in self._open:
            if scene in self._scene_names:
                raise DatasetError(
                    f"scene {scene!r} was already closed"
                    + ("" if self.interleaved else " by another scene")
                    + "; add a scene's frames together"
                )
            if not self.interleaved:
                for name in list(self._open):
                    self.end_scene(name)
            self._start_scene(scene)
        open_scene = self._open[scene]
        record = open_scene.record
        frame_index = record["nbr_samples"]
        timestamp_us = int(round(frame.time_s * 1e6))
        sample_token = make_token("sample", scene, frame_index)
        previous = open_scene.last_sample
        sample = {
            "token": sample_token,
            "timestamp": timestamp_us,
            "prev": previous["token"] if previous else "",
            "next": "",
            "scene_token": record["token"],
        }
        if previous is not None:
            previous["next"] = sample_token
        else:
            record["first_sample_token"] = sample_token
        record["last_sample_token"] = sample_token
        record["nbr_samples"] = frame_index + 1
        sample_index = len(self._samples)
        self._samples.append(sample)
        open_scene.last_sample = sample

        read_back = tuple(
            self._add_scan(scene, frame_index, sample_token, timestamp_us, scan)
            if scan.present
            else scan
            for scan in frame.scans
        )
        grids = np.stack(
            [
                voxelize(points, self.perception)
                for points in frame_points_in_rsu_frame(frame._replace(scans=read_back))
            ]
        )
        open_scene.voxels.append(np.packbits(grids.reshape(num_agents, -1), axis=-1))
        self._add_ground_truth(scene, sample_index, frame)

    def close(self) -> Path:
        """Write the tables and the provenance file; returns ``out_dir``."""
        if self._closed:
            return self.out_dir
        for name in list(self._open):
            self.end_scene(name)
        meta = self.out_dir / WRITTEN_METADATA_DIR
        tables: dict[str, Iterable[Mapping[str, Any]]] = {
            "scene": self._scenes,
            "sample": self._samples,
            "sample_data": self._sample_data,
            "ego_pose": self._ego_poses,
            "calibrated_sensor": list(self._calibrated.values()),
            "sensor": [
                {
                    "token": make_token("sensor", channel_name(k)),
                    "channel": channel_name(k),
                    "modality": "lidar",
                }
                for k in range(self.num_agents or 0)
            ],
            "sample_annotation": self._annotations(),
            "instance": self._instance_records(),
            "category": [
                {"token": token, "name": name, "description": ""}
                for name, token in sorted(self._categories.items())
            ],
            "log": [
                {
                    "token": self.log_token,
                    "logfile": "",
                    "vehicle": "racooper-sumo",
                    "date_captured": "",
                    "location": self.location,
                }
            ],
            "map": [
                {
                    "token": make_token("map", self.location),
                    "log_tokens": [self.log_token],
                    "category": "semantic_prior",
                    "filename": "",
                }
            ],
            "attribute": [],
            "visibility": [
                {"token": token, "level": level, "description": text}
                for token, level, text in NUSCENES_VISIBILITY
            ],
        }
        for name in WRITTEN_TABLES:
            _write_text_atomic(meta / f"{name}.json", _json_array(tables[name]))
        provenance = {
            **self.provenance,
            "format": {
                "version": FORMAT_VERSION,
                "points": self.points,
                "voxels": {
                    "files": f"{VOXELS_DIR}/<scene>.npy",
                    "layout": VOXELS_LAYOUT,
                    "grid": VoxelGrid.of(self.perception)._asdict(),
                },
            },
            "counts": {
                "scenes": len(self._scenes),
                "frames": len(self._samples),
                "agents": self.num_agents or 0,
                "sweeps": len(self._sample_data),
                "annotations": int(sum(len(g.instance_index) for g in self._ground_truth)),
            },
        }
        _write_text_atomic(
            self.out_dir / RECORDING_FILE, [json.dumps(provenance, indent=2, allow_nan=False), "\n"]
        )
        self._closed = True
        return self.out_dir

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(self, exc_type: object, *rest: object) -> None:
        if exc_type is None:
            self.close()

    def end_scene(self, scene: str) -> None:
        """End the open ``scene``: write its packed voxels [frames, agents, bytes] and free
        them; a frame of it added later is refused."""
        open_scene = self._open.pop(scene, None)
        if open_scene is None:
            raise DatasetError(f"scene {scene!r} is not open in this recording")
        if open_scene.voxels:
            _write_npy_atomic(
                self.out_dir / VOXELS_DIR / f"{scene}.npy", np.stack(open_scene.voxels)
            )

    def _start_scene(self, scene: str) -> None:
        self._scene_names.add(scene)
        record = {
            "token": make_token("scene", scene),
            "log_token": self.log_token,
            "nbr_samples": 0,
            "first_sample_token": "",
            "last_sample_token": "",
            "name": scene,
            "description": "",
        }
        self._scenes.append(record)
        self._open[scene] = _OpenScene(record)

    def _calibrated_record(self, agent_id: int, mount_z_m: float) -> dict[str, Any]:
        key = (agent_id, mount_z_m)
        record = self._calibrated.get(key)
        if record is None:
            channel = channel_name(agent_id)
            record = {
                "token": make_token("calibrated_sensor", channel, repr(mount_z_m)),
                "sensor_token": make_token("sensor", channel),
                "translation": [0.0, 0.0, mount_z_m],
                "rotation": [1.0, 0.0, 0.0, 0.0],
                "camera_intrinsic": [],
            }
            self._calibrated[key] = record
        return record

    def _add_scan(
        self, scene: str, frame_index: int, sample_token: str, timestamp_us: int, scan: AgentScan
    ) -> AgentScan:
        """Add a present scan's table rows (and its cloud where ``points``); returns the scan as
        a reader gets it back (float32 points, pose through the written records)."""
        channel = channel_name(scan.agent_id)
        x_m, y_m, z_m, yaw_rad = (float(v) for v in scan.sensor_pose)
        if not all(math.isfinite(v) for v in (x_m, y_m, z_m, yaw_rad)):
            raise DatasetError(
                f"scene {scene!r} frame {frame_index}: agent {scan.agent_id} is present but its "
                f"sensor pose {scan.sensor_pose} is not finite"
            )
        points = np.asarray(scan.points_sensor)
        if points.ndim != 2 or points.shape[1] != POINT_COLUMNS:
            raise DatasetError(
                f"scene {scene!r} frame {frame_index}: agent {scan.agent_id} points have shape "
                f"{points.shape}; expected [P, {POINT_COLUMNS}] (x, y, z, intensity, ring)"
            )
        points = np.ascontiguousarray(points, dtype="<f4")
        filename = f"{SWEEPS_DIR}/{channel}/{scene}_{frame_index:06d}.pcd.bin"
        if self.points:
            path = self.out_dir / filename
            path.parent.mkdir(parents=True, exist_ok=True)
            points.tofile(path)

        ego_token = make_token("ego_pose", scene, frame_index, channel)
        ego = {
            "token": ego_token,
            "timestamp": timestamp_us,
            "translation": [x_m, y_m, 0.0],
            "rotation": yaw_to_quaternion(yaw_rad),
        }
        self._ego_poses.append(ego)
        calibrated = self._calibrated_record(scan.agent_id, z_m)
        token = make_token("sample_data", scene, frame_index, channel)
        last_sample_data = self._open[scene].last_sample_data
        previous = last_sample_data.get(scan.agent_id)
        record = {
            "token": token,
            "sample_token": sample_token,
            "ego_pose_token": ego_token,
            "calibrated_sensor_token": calibrated["token"],
            "timestamp": timestamp_us,
            "fileformat": "pcd",
            "is_key_frame": True,
            "height": 0,
            "width": 0,
            "filename": filename,
            "prev": previous["token"] if previous else "",
            "next": "",
        }
        if previous is not None:
            previous["next"] = token
        last_sample_data[scan.agent_id] = record
        self._sample_data.append(record)
        rotation, pose = sensor_world_pose(ego, calibrated)
        return scan._replace(
            points_sensor=levelled_points(points, rotation, pose[3]), sensor_pose=pose
        )

    def _add_ground_truth(self, scene: str, sample_index: int, frame: Frame) -> None:
        boxes = np.asarray(frame.gt_boxes_world, dtype=np.float64).reshape(-1, 7)
        instance_index = np.empty(len(boxes), dtype=np.int64)
        for i, (vehicle_id, category) in enumerate(
            zip(np.asarray(frame.gt_ids).tolist(), np.asarray(frame.gt_types).tolist(), strict=True)
        ):
            key = f"{scene}/{vehicle_id}"
            index = self._instance_of.get(key)
            if index is None:
                index = len(self._instances)
                self._instance_of[key] = index
                category_token = self._categories.setdefault(
                    category, make_token("category", category)
                )
                self._instances.append(
                    {
                        "token": make_token("instance", scene, vehicle_id),
                        "category_token": category_token,
                        "racooper_vehicle_id": vehicle_id,
                    }
                )
                self._instance_samples.append([])
            elif self._instance_samples[index][-1] == sample_index:
                raise DatasetError(
                    f"scene {scene!r} t={frame.time_s} s: vehicle {vehicle_id!r} has two boxes"
                )
            self._instance_samples[index].append(sample_index)
            instance_index[i] = index
        self._ground_truth.append(
            _FrameGroundTruth(
                sample_index,
                instance_index,
                boxes.copy(),
                np.asarray(frame.gt_num_lidar_pts, dtype=np.int64).reshape(len(boxes)).copy(),
            )
        )

    def _annotation_token(self, instance_index: int, sample_index: int) -> str:
        return make_token(
            "sample_annotation",
            self._samples[sample_index]["token"],
            self._instances[instance_index]["token"],
        )

    def _annotations(self) -> Iterator[dict[str, Any]]:
        cursor = [0] * len(self._instances)  # position of the current sample in each chain
        for truth in self._ground_truth:
            sample_token = self._samples[truth.sample_index]["token"]
            for row, instance in enumerate(truth.instance_index.tolist()):
                chain = self._instance_samples[instance]
                at = cursor[instance]
                cursor[instance] = at + 1
                x_m, y_m, z_m, length_m, width_m, height_m, yaw_rad = truth.boxes_world[row]
                yield {
                    "token": self._annotation_token(instance, truth.sample_index),
                    "sample_token": sample_token,
                    "instance_token": self._instances[instance]["token"],
                    "visibility_token": "",
                    "attribute_tokens": [],
                    "translation": float_list((x_m, y_m, z_m)),
                    "size": float_list((width_m, length_m, height_m)),
                    "rotation": yaw_to_quaternion(yaw_rad),
                    "prev": self._annotation_token(instance, chain[at - 1]) if at > 0 else "",
                    "next": (
                        self._annotation_token(instance, chain[at + 1])
                        if at + 1 < len(chain)
                        else ""
                    ),
                    "num_lidar_pts": int(truth.num_lidar_pts[row]),
                    "num_radar_pts": 0,
                }

    def _instance_records(self) -> Iterator[dict[str, Any]]:
        for index, instance in enumerate(self._instances):
            chain = self._instance_samples[index]
            yield {
                "token": instance["token"],
                "category_token": instance["category_token"],
                "nbr_annotations": len(chain),
                "first_annotation_token": self._annotation_token(index, chain[0]),
                "last_annotation_token": self._annotation_token(index, chain[-1]),
                "racooper_vehicle_id": instance["racooper_vehicle_id"],
            }


def write_recording(
    out_dir: str | Path,
    frames_by_scene: Iterable[tuple[str, Iterable[Frame]]],
    provenance: Mapping[str, Any] | None = None,
    perception: PerceptionConfig | None = None,
    points: bool = False,
) -> Path:
    """Write scenes of frames (``(scene_name, frames)`` pairs) as one recording; see
    `RecordingWriter` (voxels on the grid of ``perception``, clouds where ``points``) to stream
    frames as they are made."""
    with RecordingWriter(out_dir, provenance, perception=perception, points=points) as writer:
        for scene, frames in frames_by_scene:
            for frame in frames:
                writer.add_frame(scene, frame)
    return Path(out_dir)


class RecordingProgress(NamedTuple):
    """Reported after every recorded frame."""

    frames_done: int
    frames_total: int
    scene: str


def scene_name(index: int, rsu: int | None = None) -> str:
    """Name of a recording's scene ``index`` (0-based): ``scene_0000``, ``scene_0001``, ...;
    in a city recording, RSU ``rsu``'s view of SUMO scene ``index``: ``scene_0000_rsu0``, ..."""
    return f"scene_{index:04d}" if rsu is None else f"scene_{index:04d}_rsu{rsu}"


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class RecordingPlan(NamedTuple):
    """A recording's scenes and seeds (`recording_plan`)."""

    scene_lengths: list[int]
    """Frames (periods) of each SUMO scene."""
    scene_seqs: list[np.random.SeedSequence]
    """Each SUMO scene's seed sequence (SUMO's seed: `mobility.sumo_seed_of`)."""
    lidar_seq: np.random.SeedSequence
    """The LiDAR range noise's."""


def recording_plan(config: SimConfig, frames: int, scene_frames: int) -> RecordingPlan:
    """The scenes of a recording of ``frames`` periods in scenes of ``scene_frames`` and their
    seeds: ``SeedSequence(config.seed)`` spawns two children, the first one child per scene
    (whose state gives that scene's SUMO seed and the CAV draws), the second the LiDAR noise."""
    for name, value, low in (
        ("frames", frames, 1),
        ("scene_frames", scene_frames, 1),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name}={value!r} must be a whole number >= {low}")
    sumo_seq, lidar_seq = np.random.SeedSequence(config.seed).spawn(2)
    num_scenes = -(-frames // scene_frames)
    scene_seqs = sumo_seq.spawn(num_scenes)
    scene_lengths = [min(scene_frames, frames - s * scene_frames) for s in range(num_scenes)]
    return RecordingPlan(scene_lengths, scene_seqs, lidar_seq)


def write_staged(
    out_dir: str | Path,
    provenance: Mapping[str, Any],
    net_path: Path,
    config: SimConfig,
    fill: Callable[[RecordingWriter], None],
    points: bool = False,
    interleaved: bool = False,
) -> Path:
    """A recording written by ``fill(writer)`` into a temporary folder beside ``out_dir`` and
    renamed to ``out_dir`` at the end, so an interrupted run leaves nothing under ``out_dir``;
    an existing, non-empty ``out_dir`` is refused before ``fill`` runs. ``provenance`` goes
    into the recording as it is (`recording_provenance`). Returns ``out_dir``."""
    out_dir = Path(out_dir)
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise DatasetError(
            f"recording folder {out_dir}: exists and is not empty; choose a new --out folder "
            "(recordings are never overwritten)"
        )
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(
        tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".partial", dir=out_dir.parent)
    )
    try:
        writer = RecordingWriter(
            staging,
            provenance,
            location=net_path.stem,
            perception=config.perception,
            points=points,
            interleaved=interleaved,
        )
        fill(writer)
        writer.close()
        if out_dir.exists():
            out_dir.rmdir()  # empty (checked above); a folder made meanwhile fails loudly here
        os.replace(staging, out_dir)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return out_dir


def recording_provenance(
    config: SimConfig,
    net_path: Path,
    frames: int,
    scene_frames: int,
    scenes: list[dict[str, Any]],
    city: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """A recording's provenance: generator, net (name and SHA-256), seed, ``frames`` written,
    ``scene_frames``, a city's ``city`` fields (periods, junctions), the ``scenes`` and the
    whole configuration."""
    return {
        "generator": "racooper-sumo",
        "version": racooper_sumo.__version__,
        "net": {
            "file": net_path.name,
            "sha256": _file_sha256(net_path) if net_path.is_file() else "",
        },
        "seed": config.seed,
        "frames": frames,
        "scene_frames": scene_frames,
        **(city or {}),
        "scenes": scenes,
        "config": dataclasses.asdict(config),
    }


def record(
    config: SimConfig,
    net_path: str | Path,
    frames: int,
    out_dir: str | Path,
    scene_frames: int = 100,
    progress: Callable[[RecordingProgress], None] | None = None,
    buildings_path: str | Path | None = None,
    points: bool = False,
) -> Path:
    """Record ``frames`` periods of SUMO around one RSU, perceived by the synthetic LiDARs, as a
    V2X-Sim layout: the tables and each scene's packed voxels on the grid of
    ``config.perception``, and, where ``points``, the ``.pcd.bin`` clouds (a full
    V2X-Sim-compatible copy; see the module). A city's: `racooper_sumo.city_recording`.

    Scenes are ``scene_frames`` consecutive periods (the last may be shorter), each from its own
    SUMO run with its own seed (`recording_plan`), taken after the warm-up (steady traffic,
    `TrafficConfig.effective_warmup_s`), so that the scenes, and the train / validation / test
    splits made of them, are independent traffic samples rather than stretches of one run. The
    CAVs are the connected vehicles holding the ``config.channel.num_links`` link slots
    (`mobility.CavSlots`): slot k is one vehicle for as long as it stays in range, as V2X-Sim's
    agent k is. The same configuration gives byte-identical files, written atomically
    (`write_staged`). Returns ``out_dir``.
    """
    plan = recording_plan(config, frames, scene_frames)
    net_path = Path(net_path)
    scenes = [
        {"name": scene_name(s), "sumo_seed": sumo_seed_of(seq), "frames": length}
        for s, (seq, length) in enumerate(zip(plan.scene_seqs, plan.scene_lengths, strict=True))
    ]
    provenance = recording_provenance(config, net_path, frames, scene_frames, scenes)

    def fill(writer: RecordingWriter) -> None:
        _record_one(config, net_path, plan, writer, progress, buildings_path)

    return write_staged(out_dir, provenance, net_path, config, fill, points=points)


def _record_one(
    config: SimConfig,
    net_path: Path,
    plan: RecordingPlan,
    writer: RecordingWriter,
    progress: Callable[[RecordingProgress], None] | None,
    buildings_path: str | Path | None,
) -> None:
    """`record`'s scenes around one RSU: one SUMO run per scene."""
    rng = np.random.default_rng(plan.lidar_seq)
    done, total = 0, sum(plan.scene_lengths)
    for scene_index, (scene_seq, length) in enumerate(
        zip(plan.scene_seqs, plan.scene_lengths, strict=True)
    ):
        scene = scene_name(scene_index)
        with SumoMobility(
            net_path,
            config.traffic,
            config.timing.period_s,
            seed=scene_seq,
            buildings_path=buildings_path,
        ) as mobility:
            sensors = SceneSensors(mobility.scenario, config.perception)
            slots = CavSlots.for_traffic(
                config.traffic, config.channel.num_links, mobility.sumo_seed
            )
            for _ in range(length):
                snapshot = mobility.step_period()
                selection = slots.update(snapshot, mobility.rsu_xy_m)
                writer.add_frame(scene, sensors.perceive(snapshot, selection, rng))
                done += 1
                if progress is not None:
                    progress(RecordingProgress(done, total, scene))
