"""V2X-Sim 2.0 on disk: SUMO recordings written in its layout, and any folder of that layout read.

One layout serves both a V2X-Sim copy and a recording of the synthetic perception
(DESIGN.md "Perception defaults")::

    <root>/v2.0/*.json                  nuScenes-schema tables (v1.0-mini, v2.0-mini also read)
    <root>/sweeps/LIDAR_TOP_id_k/<scene>_<frame:06d>.pcd.bin
                                        float32 rows x, y, z, intensity, ring (sensor frame);
                                        k = 0 the RSU, 1..M the CAV slots (a V2X-Sim copy, a
                                        recording made with ``record --points`` or before
                                        format 2)
    <root>/voxels/<scene>.npy           a recording's occupancy (format 2): uint8
                                        [frames, 1 + M, ceil(Z*X*Y/8)], np.packbits of each
                                        agent's `voxelize` [Z, X, Y] of its points in the RSU
                                        frame, absent agents all 0
    <root>/racooper_recording.json      provenance of a recording (seed, SUMO seed, net,
                                        configuration, format, counts)

Format (``format`` of the provenance): version 2 stores every scene's voxels, on the grid
``format.voxels.grid`` (`bev.VoxelGrid`: half extent, voxel sizes, z range, counts) of the
recording's perception configuration, and the clouds only where ``format.points`` (``record
--points``): 0.135 MB a frame at the defaults (102,400 bytes of voxels for 5 agents of
10 x 128 x 128, about 32 kB of tables), 2.9 MB with the clouds (README "Recordings"). A
recording without ``format`` (version 1) has clouds only. The sample_data records are the same
either way (their ``filename`` names the cloud, absent without ``--points``). Readers take a
frame's voxels from the voxel file when its grid is the configuration's (`LoadedFrame.voxels`,
no cloud read), else voxelise the clouds; a voxel-only recording read with another grid, or
asked for points, is refused with one line naming the field or ``record --points``.

Poses: a sensor's world pose is ``ego_pose`` x ``calibrated_sensor`` (rotation quaternions w, x,
y, z). A recording writes each CAV's ego pose at the vehicle's centre on the ground, turned by its
heading, with its LiDAR at ``[0, 0, height + mount]`` and identity rotation; the RSU's ego pose is
the foot of its pole (the RSU position on the ground, yaw 0) with its LiDAR at
``[0, 0, rsu_lidar_height_m]``. A CAV slot holds different vehicles over time, so each
(channel, mount height) pair gets its own ``calibrated_sensor`` record.

Boxes: ``sample_annotation`` translation is the box centre in the world, ``size`` is nuScenes'
``[width, length, height]``, ``rotation`` the yaw quaternion; the category comes through the
instance (``vehicle.car``, ``vehicle.truck``, ``vehicle.bus.rigid``). An instance is one vehicle in
one scene (nuScenes' convention); it carries the SUMO id in the extra field
``racooper_vehicle_id``, which readers of the schema ignore. No camera exists, so
``visibility_token`` is "" and ``attribute_tokens`` is empty; ``num_lidar_pts`` counts the points
of all agents on the box.

Tokens are uuid5 hex strings of the record's name (table, scene, frame, channel or vehicle), so
the same recording is byte-identical and tokens of different recordings can collide: do not merge
two recordings' tables.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
import uuid
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

import racooper_sumo
from racooper_sumo.config import PerceptionConfig, SimConfig
from racooper_sumo.mobility import CavSlots, SumoMobility
from racooper_sumo.perception.bev import VoxelGrid, voxelize
from racooper_sumo.perception.synthetic import (
    POINT_COLUMNS,
    RSU_AGENT_ID,
    AgentScan,
    Frame,
    SceneSensors,
    empty_points,
    frame_points_in_rsu_frame,
    gt_rsu_bev,
)

METADATA_DIRS = ("v1.0-mini", "v2.0", "v2.0-mini")
"""Metadata folders looked for under a dataset root, in this order."""

WRITTEN_METADATA_DIR = "v2.0"
"""Metadata folder of a recording."""

READ_TABLES = (
    "scene",
    "sample",
    "sample_data",
    "ego_pose",
    "calibrated_sensor",
    "sensor",
    "sample_annotation",
    "instance",
    "category",
)
"""Tables the reader needs; the others (log, map, attribute, visibility) are not read."""

WRITTEN_TABLES = (*READ_TABLES, "log", "map", "attribute", "visibility")
"""Tables of a recording: the 13 of the nuScenes schema."""

CHANNEL_PREFIX = "LIDAR_TOP_id_"
"""Sensor channel of agent k's LiDAR is ``LIDAR_TOP_id_k`` (V2X-Sim)."""

SWEEPS_DIR = "sweeps"
VOXELS_DIR = "voxels"
RECORDING_FILE = "racooper_recording.json"

FORMAT_VERSION = 2
"""``format.version`` of a recording's provenance: 1 (no ``format`` entry) clouds only, 2 packed
voxels of every scene and, with ``format.points``, the clouds too."""

VOXELS_LAYOUT = (
    "uint8 [frames, agents, ceil(Z*X*Y/8)]: np.packbits of each agent's occupancy [Z, X, Y] "
    "(perception.bev.voxelize of its points in the RSU frame; absent agents all 0)"
)
VEHICLE_CATEGORY_PREFIX = "vehicle."
"""Annotations whose category starts with this are ground truth; pedestrians etc. are not."""

TOKEN_NAMESPACE = uuid.UUID("6c1b3a52-8f0e-5d7a-9b3c-2e4f6a8d0c15")
"""uuid5 namespace of a recording's tokens (fixed, so tokens are reproducible)."""

NUSCENES_VISIBILITY = (
    ("1", "v0-40", "visibility of whole object is between 0 and 40%"),
    ("2", "v40-60", "visibility of whole object is between 40 and 60%"),
    ("3", "v60-80", "visibility of whole object is between 60 and 80%"),
    ("4", "v80-100", "visibility of whole object is between 80 and 100%"),
)
"""nuScenes' visibility table, written as is (a recording's annotations leave it unset)."""

_SCENE_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")
_CHANNEL = re.compile(rf"^{CHANNEL_PREFIX}(\d+)$")
# |rotation - pure yaw| below which a sensor counts as level (its points are used as read).
_LEVEL_TOL = 1e-9


class DatasetError(ValueError):
    """A dataset folder, table, record or sweep file is missing or invalid; the message names it."""


def channel_name(agent_id: int) -> str:
    """Sensor channel of agent ``agent_id`` (0 the RSU): ``LIDAR_TOP_id_<agent_id>``."""
    return f"{CHANNEL_PREFIX}{agent_id}"


def make_token(*parts: object) -> str:
    """Deterministic 32-hex token of a record named by ``parts``."""
    return uuid.uuid5(TOKEN_NAMESPACE, "/".join(str(p) for p in parts)).hex


def yaw_to_quaternion(yaw_rad: float) -> list[float]:
    """Quaternion [w, x, y, z] of a rotation by ``yaw_rad`` about +z."""
    half = 0.5 * float(yaw_rad)
    return [math.cos(half), 0.0, 0.0, math.sin(half)]


def quaternion_to_matrix(quaternion: Iterable[float]) -> NDArray[np.float64]:
    """Rotation matrix [3, 3] of a quaternion [w, x, y, z] (normalised first)."""
    q = np.asarray(list(quaternion), dtype=np.float64)
    norm = np.linalg.norm(q)
    if q.shape != (4,) or not norm > 0 or not np.isfinite(norm):
        raise ValueError(f"rotation {q.tolist()} must be a non-zero quaternion [w, x, y, z]")
    w, x, y, z = q / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def yaw_of_matrix(rotation: NDArray[np.float64]) -> float:
    """Heading [rad] of a rotation: the angle of its x axis projected on the ground."""
    return float(math.atan2(rotation[1, 0], rotation[0, 0]))


def _rot_z(yaw_rad: float) -> NDArray[np.float64]:
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def sensor_world_pose(
    ego: Mapping[str, Any], calibrated: Mapping[str, Any]
) -> tuple[NDArray[np.float64], tuple[float, float, float, float]]:
    """World rotation [3, 3] of a sensor and its pose (x, y, z, yaw) [m, rad]: ``ego_pose`` x
    ``calibrated_sensor``. Raises KeyError, TypeError or ValueError on a malformed record."""
    ego_rotation = quaternion_to_matrix(ego["rotation"])
    sensor_rotation = quaternion_to_matrix(calibrated["rotation"])
    ego_translation = np.array(_floats(ego["translation"]))
    sensor_translation = np.array(_floats(calibrated["translation"]))
    rotation = ego_rotation @ sensor_rotation
    translation = ego_rotation @ sensor_translation + ego_translation
    x_m, y_m, z_m = (float(v) for v in translation)
    return rotation, (x_m, y_m, z_m, yaw_of_matrix(rotation))


def levelled_points(
    points_sensor: NDArray[np.float32], rotation: NDArray[np.float64], yaw_rad: float
) -> NDArray[np.float32]:
    """Points [P, 5] of a sensor of world ``rotation`` in its levelled frame (turned by
    ``yaw_rad`` only): as read where the sensor is level, rotated where it rolls or pitches."""
    tilt = _rot_z(-yaw_rad) @ rotation
    if np.max(np.abs(tilt - np.eye(3))) <= _LEVEL_TOL:
        return points_sensor
    points = points_sensor.copy()
    points[:, :3] = (points[:, :3].astype(np.float64) @ tilt.T).astype(np.float32)
    return points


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


def _floats(values: Iterable[float]) -> list[float]:
    return [float(v) for v in values]


class _FrameGroundTruth(NamedTuple):
    """What a recording keeps of a frame's ground truth until the tables are written."""

    sample_index: int
    instance_index: NDArray[np.int64]  # [N] into the writer's instances
    boxes_world: NDArray[np.float64]  # [N, 7]
    num_lidar_pts: NDArray[np.int64]  # [N]


class RecordingWriter:
    """Stream frames into a V2X-Sim layout under ``out_dir`` (which must be empty or absent).

    ``add_frame(scene, frame)`` voxelises the frame on the grid of ``perception`` (the
    occupancy the reader would get from the clouds, bit for bit: the points and poses are taken
    as they read back), writes its ``.pcd.bin`` files at once where ``points``, and keeps only its
    table rows (poses, boxes as arrays) and packed voxels; a scene's voxels are written to
    ``voxels/<scene>.npy`` when the next scene starts or at ``close()``, which writes the JSON
    tables and ``racooper_recording.json`` with ``provenance``, the format and the counts; every
    file but the clouds through a temporary file and a rename. The frames of a scene must come
    together, in order. Padded CAV slots get no ``sample_data`` and no file. Usable as a context
    manager: an exception leaves the tables unwritten.
    """

    def __init__(
        self,
        out_dir: str | Path,
        provenance: Mapping[str, Any] | None = None,
        location: str = "",
        perception: PerceptionConfig | None = None,
        points: bool = False,
    ) -> None:
        self.out_dir = Path(out_dir)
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
        self._scene_voxels: list[NDArray[np.uint8]] = []  # [A, bytes] per frame of the scene
        self.log_token = make_token("log", location)
        self.num_agents: int | None = None
        self._closed = False
        self._scenes: list[dict[str, Any]] = []
        self._scene_names: set[str] = set()
        self._samples: list[dict[str, Any]] = []
        self._sample_data: list[dict[str, Any]] = []
        self._ego_poses: list[dict[str, Any]] = []
        self._calibrated: dict[tuple[int, float], dict[str, Any]] = {}
        self._last_sample_data: dict[int, dict[str, Any]] = {}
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
        if not self._scenes or self._scenes[-1]["name"] != scene:
            if scene in self._scene_names:
                raise DatasetError(
                    f"scene {scene!r} was already closed by another scene; add a scene's "
                    "frames together"
                )
            self._start_scene(scene)
        record = self._scenes[-1]
        frame_index = record["nbr_samples"]
        timestamp_us = int(round(frame.time_s * 1e6))
        sample_token = make_token("sample", scene, frame_index)
        previous = self._samples[-1] if frame_index > 0 else None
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
        self._scene_voxels.append(np.packbits(grids.reshape(num_agents, -1), axis=-1))
        self._add_ground_truth(scene, sample_index, frame)

    def close(self) -> Path:
        """Write the tables and the provenance file; returns ``out_dir``."""
        if self._closed:
            return self.out_dir
        self._write_scene_voxels()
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

    def _write_scene_voxels(self) -> None:
        """Write the current scene's packed voxels [frames, agents, bytes], if it has frames."""
        if self._scene_voxels:
            path = self.out_dir / VOXELS_DIR / f"{self._scenes[-1]['name']}.npy"
            _write_npy_atomic(path, np.stack(self._scene_voxels))
            self._scene_voxels = []

    def _start_scene(self, scene: str) -> None:
        self._write_scene_voxels()
        self._scene_names.add(scene)
        self._last_sample_data = {}
        self._scenes.append(
            {
                "token": make_token("scene", scene),
                "log_token": self.log_token,
                "nbr_samples": 0,
                "first_sample_token": "",
                "last_sample_token": "",
                "name": scene,
                "description": "",
            }
        )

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
        previous = self._last_sample_data.get(scan.agent_id)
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
        self._last_sample_data[scan.agent_id] = record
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
                    "translation": _floats((x_m, y_m, z_m)),
                    "size": _floats((width_m, length_m, height_m)),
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


class SceneInfo(NamedTuple):
    """One scene of a dataset: its name, token and number of frames (samples)."""

    name: str
    token: str
    num_frames: int


class RecordedVoxels(NamedTuple):
    """One frame's occupancy as a recording stores it, and what it was made with."""

    grid: VoxelGrid
    packed: NDArray[np.uint8]
    """[A, ceil(Z*X*Y/8)]: np.packbits of each agent's occupancy [Z, X, Y] (`VOXELS_LAYOUT`)."""
    path: Path
    """The scene's voxel file, named in errors."""
    has_points: bool
    """The recording also holds the clouds (``record --points``)."""


@dataclasses.dataclass(frozen=True, eq=False)
class LoadedFrame:
    """One frame of a dataset, in the RSU frame (see synthetic.py).

    ``present``: bool [M + 1]. ``sensor_poses``: [M + 1, 4] (x, y, z, yaw) in the world, NaN
    where absent. ``gt_boxes``: [N, 5] (x, y, length, width, yaw) of the vehicle boxes whose
    centre is on the grid, in the RSU frame (`gt_rsu_bev`), with their ``gt_ids`` (SUMO id, or
    the instance token of a V2X-Sim copy), ``gt_types`` (category) and ``gt_num_lidar_pts``.
    ``recorded_voxels``: the occupancy a recording stores (None for a V2X-Sim copy, a recording
    made before voxels were stored, or a live frame). `voxels` is what the detector takes.

    ``frame`` (the world-frame `Frame`: scans in sensor frames, poses, boxes) and ``points_rsu``
    (per agent float32 [P, 5] in the RSU frame, `frame_points_in_rsu_frame`) are read on first
    use (a recording with voxels opens no cloud until then); a recording without clouds raises
    a `DatasetError` naming itself and ``record --points``.
    """

    scene: str
    frame_index: int
    present: NDArray[np.bool_]
    sensor_poses: NDArray[np.float64]
    gt_boxes: NDArray[np.float64]
    gt_ids: NDArray[np.str_]
    gt_types: NDArray[np.str_]
    gt_num_lidar_pts: NDArray[np.int64]
    recorded_voxels: RecordedVoxels | None
    _read_frame: Callable[[], Frame] = dataclasses.field(repr=False)

    @functools.cached_property
    def frame(self) -> Frame:
        return self._read_frame()

    @functools.cached_property
    def points_rsu(self) -> list[NDArray[np.float32]]:
        return frame_points_in_rsu_frame(self.frame)

    def voxels(self, perception: PerceptionConfig) -> NDArray[np.uint8]:
        """Each agent's occupancy on the grid of ``perception``: uint8 [A, Z, X, Y] of 0/1
        (absent agents all 0), `voxelize` of `points_rsu`. Taken from ``recorded_voxels``
        without reading a cloud where they were made on this grid; on another grid the clouds
        are voxelised, and a recording without clouds is refused, naming the differing field."""
        recorded = self.recorded_voxels
        grid = VoxelGrid.of(perception)
        if recorded is not None:
            field = recorded.grid.first_difference(grid)
            if field is None:
                count = math.prod(grid.shape)
                return np.unpackbits(recorded.packed, axis=-1, count=count).reshape(-1, *grid.shape)
            if not recorded.has_points:
                recorded_value, wanted = getattr(recorded.grid, field), getattr(grid, field)
                raise DatasetError(
                    f"{recorded.path}: voxels made with perception.{field}={recorded_value}, this "
                    f"configuration has perception.{field}={wanted}, and the recording has no "
                    f"clouds to voxelise again; set perception.{field} = {recorded_value} "
                    "(--config), or record again with this configuration"
                )
        return np.stack([voxelize(points, perception) for points in self.points_rsu])


class FrameInfo(NamedTuple):
    """A frame as the tables give it, without its sweeps (`V2XSimDataset.frame_info`).

    ``present``: bool [M + 1]; ``sensor_poses``: [M + 1, 4] (x, y, z, yaw) of each agent's LiDAR
    in the world [m, rad], NaN where absent; ``vehicle_ids`` [N] and ``vehicle_xy_m`` [N, 2]: the
    annotated vehicles (``vehicle.*``) of the whole frame, box centres in the world [m].
    """

    scene: str
    frame_index: int
    token: str
    time_s: float
    present: NDArray[np.bool_]
    sensor_poses: NDArray[np.float64]
    vehicle_ids: NDArray[np.str_]
    vehicle_xy_m: NDArray[np.float64]


def loaded_frame(
    scene: str,
    frame_index: int,
    frame: Frame,
    half_extent_m: float,
    recorded_voxels: RecordedVoxels | None = None,
    read_frame: Callable[[], Frame] | None = None,
) -> LoadedFrame:
    """The RSU-frame view of ``frame`` (live or read from disk: the same transforms). Its
    poses and boxes make the view; ``read_frame`` gives the frame with its clouds where
    ``frame``'s scans hold no points (a dataset read lazily)."""
    truth = gt_rsu_bev(frame, half_extent_m)
    return LoadedFrame(
        scene=scene,
        frame_index=frame_index,
        present=frame.present,
        sensor_poses=frame.sensor_poses,
        gt_boxes=truth.boxes,
        gt_ids=truth.ids,
        gt_types=truth.types,
        gt_num_lidar_pts=truth.num_lidar_pts,
        recorded_voxels=recorded_voxels,
        _read_frame=read_frame or (lambda: frame),
    )


class V2XSimDataset:
    """A V2X-Sim 2.0 layout (a V2X-Sim copy or a recording), frame by frame in the RSU frame.

    Frames are numbered scene by scene (scenes in ``scene.json`` order, each walked through
    ``first_sample_token`` / ``next``). Agent k is the sensor channel ``LIDAR_TOP_id_k`` (k = 0
    the RSU, which every sample must have); ``num_agents`` is 1 + the highest k of the sensor
    table, so every frame has the same M + 1 slots, absent agents masked. Only key-frame
    sample_data are read. Ground truth is the annotations of ``vehicle.*`` categories, kept when
    their centre is inside ``grid_half_extent_m`` of the RSU frame. A sensor rotated out of the
    horizontal (roll, pitch) has its points levelled on reading, so each scan's pose is
    (x, y, z, yaw) as for a synthetic frame.

    A recording of format 2 (``voxel_grid`` set) gives each frame its stored voxels and reads
    its clouds only when asked (``has_points``: it has them); without a format (a V2X-Sim copy,
    an older recording) a frame's clouds are read with it, and voxelised by `LoadedFrame.voxels`.
    """

    def __init__(self, root: str | Path, grid_half_extent_m: float = 32.0) -> None:
        self.root = Path(root)
        if not self.root.is_dir():
            raise DatasetError(f"dataset root {self.root}: not a folder")
        if not grid_half_extent_m > 0:
            raise DatasetError(f"grid_half_extent_m={grid_half_extent_m!r} must be > 0 [m]")
        self.grid_half_extent_m = float(grid_half_extent_m)
        candidates = [self.root / name for name in METADATA_DIRS]
        found = [path for path in candidates if path.is_dir()]
        if not found:
            raise DatasetError(
                f"dataset root {self.root}: no metadata folder; looked for "
                f"{', '.join(str(p) for p in candidates)}"
            )
        self.metadata_dir = found[0]
        self.format_version, self.has_points, self.voxel_grid = _recording_format(
            read_provenance(self.root), self.root / RECORDING_FILE
        )
        self._voxel_files: dict[int, NDArray[np.uint8]] = {}
        tables = {name: self._load_table(name) for name in READ_TABLES}

        self._channel_agent: dict[str, int] = {}
        for record in tables["sensor"]:
            match = _CHANNEL.match(str(record.get("channel", "")))
            if match:
                self._channel_agent[self._field(record, "token", "sensor")] = int(match.group(1))
        agents = set(self._channel_agent.values())
        if RSU_AGENT_ID not in agents:
            raise DatasetError(
                f"{self._table_path('sensor')}: no {channel_name(RSU_AGENT_ID)} sensor (the RSU "
                "LiDAR, which defines the RSU frame)"
            )
        self.num_agents = max(agents) + 1

        self._calibrated = {
            self._field(r, "token", "calibrated_sensor"): r for r in tables["calibrated_sensor"]
        }
        self._ego_poses = {self._field(r, "token", "ego_pose"): r for r in tables["ego_pose"]}
        self._samples = {self._field(r, "token", "sample"): r for r in tables["sample"]}
        self._sweeps = self._index_sweeps(tables["sample_data"])
        self._instances = self._index_instances(tables["instance"], tables["category"])
        self._annotations = self._index_annotations(tables["sample_annotation"])
        self.scenes: list[SceneInfo] = []
        self._scene_samples: list[list[str]] = []
        for record in tables["scene"]:
            samples = self._walk_scene(record)
            self.scenes.append(
                SceneInfo(str(record["name"]), self._field(record, "token", "scene"), len(samples))
            )
            self._scene_samples.append(samples)
        self._scene_index = {scene.name: i for i, scene in enumerate(self.scenes)}
        self._frames = [
            (scene, frame)
            for scene, samples in enumerate(self._scene_samples)
            for frame in range(len(samples))
        ]

    @property
    def num_cavs(self) -> int:
        """M: CAV slots (agents besides the RSU)."""
        return self.num_agents - 1

    def __len__(self) -> int:
        return len(self._frames)

    def __getitem__(self, index: int) -> LoadedFrame:
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} out of range: the dataset has {len(self)} frames")
        scene, frame_index = self._frames[index]
        return self._load(scene, frame_index)

    def __iter__(self) -> Iterator[LoadedFrame]:
        for index in range(len(self)):
            yield self[index]

    def frame_for_period(self, scene: str | int, period_index: int) -> LoadedFrame:
        """Frame ``period_index`` of ``scene`` (its name or index): the frame of SUMO period
        ``period_index`` of an episode played on that scene."""
        if isinstance(scene, str):
            if scene not in self._scene_index:
                raise DatasetError(
                    f"scene {scene!r} is not in {self.metadata_dir}; scenes: "
                    f"{', '.join(s.name for s in self.scenes[:10])}"
                    + (", ..." if len(self.scenes) > 10 else "")
                )
            scene_index = self._scene_index[scene]
        else:
            scene_index = int(scene)
            if not 0 <= scene_index < len(self.scenes):
                raise IndexError(f"scene {scene} out of range: {len(self.scenes)} scenes")
        frames = self.scenes[scene_index].num_frames
        if not 0 <= period_index < frames:
            raise IndexError(
                f"period_index={period_index}: scene {self.scenes[scene_index].name!r} has "
                f"frames 0..{frames - 1}"
            )
        return self._load(scene_index, period_index)

    def frame_info(self, index: int) -> FrameInfo:
        """Frame ``index``'s token, time, agent poses and vehicle positions, read from the tables
        only (no sweep file is opened): what the channel and the traffic statistics need."""
        if not -len(self) <= index < len(self):
            raise IndexError(f"frame {index} out of range: the dataset has {len(self)} frames")
        scene_index, frame_index = self._frames[index]
        sample_token = self._scene_samples[scene_index][frame_index]
        sweeps = self._sweeps.get(sample_token, {})
        poses = np.full((self.num_agents, 4), np.nan)
        for agent, record in sweeps.items():
            poses[agent] = self._sweep_pose(record)[1]
        annotations = self._annotations.get(sample_token, [])
        xy = np.zeros((len(annotations), 2))
        for row, record in enumerate(annotations):
            try:
                xy[row] = _floats(record["translation"])[:2]
            except (KeyError, TypeError, ValueError) as exc:
                raise DatasetError(
                    f"{self._table_path('sample_annotation')} record {record.get('token')}: "
                    f"needs translation [x, y, z] ({exc})"
                ) from None
        return FrameInfo(
            scene=self.scenes[scene_index].name,
            frame_index=frame_index,
            token=sample_token,
            time_s=float(self._samples[sample_token].get("timestamp", 0)) / 1e6,
            present=np.array([a in sweeps for a in range(self.num_agents)], dtype=bool),
            sensor_poses=poses,
            vehicle_ids=np.array(
                [self._instances[r["instance_token"]][0] for r in annotations], dtype=str
            ).reshape(len(annotations)),
            vehicle_xy_m=xy,
        )

    def _load(self, scene_index: int, frame_index: int) -> LoadedFrame:
        scene = self.scenes[scene_index].name
        sample_token = self._scene_samples[scene_index][frame_index]
        sample = self._samples[sample_token]
        sweeps = self._sweeps.get(sample_token, {})
        if RSU_AGENT_ID not in sweeps:
            raise DatasetError(
                f"scene {scene!r} sample {sample_token}: no {channel_name(RSU_AGENT_ID)} "
                "sample_data (the RSU scan, which defines the RSU frame)"
            )
        scans, rotations = [], {}
        for agent in range(self.num_agents):
            record = sweeps.get(agent)
            if record is None:
                scans.append(AgentScan(agent, "", empty_points(), (math.nan,) * 4, False))
                continue
            rotations[agent], pose = self._sweep_pose(record)
            scans.append(AgentScan(agent, "", empty_points(), pose, True))

        annotations = self._annotations.get(sample_token, [])
        boxes = np.zeros((len(annotations), 7), dtype=np.float64)
        ids, types, num_points = [], [], np.zeros(len(annotations), dtype=np.int64)
        for row, record in enumerate(annotations):
            where = f"{self._table_path('sample_annotation')} record {record.get('token')}"
            try:
                width_m, length_m, height_m = _floats(record["size"])
                boxes[row, :3] = _floats(record["translation"])
                yaw_rad = yaw_of_matrix(quaternion_to_matrix(record["rotation"]))
            except (KeyError, TypeError, ValueError) as exc:
                raise DatasetError(
                    f"{where}: needs translation [x, y, z], size [w, l, h] and rotation "
                    f"[w, x, y, z] ({exc})"
                ) from None
            boxes[row, 3:] = (length_m, width_m, height_m, yaw_rad)
            vehicle_id, category = self._instances[record["instance_token"]]
            ids.append(vehicle_id)
            types.append(category)
            num_points[row] = int(record.get("num_lidar_pts", 0))
        rsu_x_m, rsu_y_m = scans[RSU_AGENT_ID].sensor_pose[:2]
        poses_only = Frame(
            time_s=float(sample.get("timestamp", 0)) / 1e6,
            scans=tuple(scans),
            gt_boxes_world=boxes,
            gt_ids=np.array(ids, dtype=str).reshape(len(annotations)),
            gt_types=np.array(types, dtype=str).reshape(len(annotations)),
            rsu_xy_m=(rsu_x_m, rsu_y_m),
            gt_num_lidar_pts=num_points,
        )

        def read_clouds() -> Frame:
            if not self.has_points:
                raise DatasetError(
                    f"recording {self.root}: has no LiDAR points (recorded without --points, "
                    "voxels only); record it again with `racooper-sumo record --points` to read "
                    "its clouds"
                )
            read = [
                scan._replace(
                    points_sensor=self._read_sweep(
                        sweeps[scan.agent_id], rotations[scan.agent_id], scan.sensor_pose[3]
                    )
                )
                if scan.present
                else scan
                for scan in scans
            ]
            return poses_only._replace(scans=tuple(read))

        if self.voxel_grid is None:
            frame = read_clouds()
            return loaded_frame(scene, frame_index, frame, self.grid_half_extent_m)
        path, packed = self._scene_voxels(scene_index, self.voxel_grid)
        recorded = RecordedVoxels(
            self.voxel_grid, np.array(packed[frame_index]), path, self.has_points
        )
        return loaded_frame(
            scene, frame_index, poses_only, self.grid_half_extent_m, recorded, read_clouds
        )

    def _scene_voxels(self, scene_index: int, grid: VoxelGrid) -> tuple[Path, NDArray[np.uint8]]:
        """The voxel file of a scene and its packed voxels [frames, agents, bytes] (mapped)."""
        name = self.scenes[scene_index].name
        path = self.root / VOXELS_DIR / f"{name}.npy"
        if scene_index not in self._voxel_files:
            if not path.is_file():
                raise DatasetError(
                    f"voxel file {path}: missing (scene {name!r}); the recording copy is incomplete"
                )
            try:
                packed = np.load(path, mmap_mode="r", allow_pickle=False)
            except (OSError, ValueError) as exc:
                raise DatasetError(f"voxel file {path}: not a readable .npy ({exc})") from None
            expected = (
                self.scenes[scene_index].num_frames,
                self.num_agents,
                -(-math.prod(grid.shape) // 8),
            )
            if packed.dtype != np.uint8 or packed.shape != expected:
                raise DatasetError(
                    f"voxel file {path}: {packed.dtype} {list(packed.shape)}; expected uint8 "
                    f"{list(expected)} ([frames, agents, ceil(Z*X*Y/8)] of the scene and the "
                    f"grid in {RECORDING_FILE}); the file does not belong to this recording"
                )
            self._voxel_files[scene_index] = packed
        return path, self._voxel_files[scene_index]

    def _read_sweep(
        self, record: Mapping[str, Any], rotation: NDArray[np.float64], yaw_rad: float
    ) -> NDArray[np.float32]:
        """A sweep's points in its levelled sensor frame (its world ``rotation``, ``yaw_rad``)."""
        path = self.root / self._field(record, "filename", "sample_data")
        if not path.is_file():
            raise DatasetError(
                f"sweep file {path}: missing (sample_data {record.get('token')}); "
                "the dataset copy is incomplete"
            )
        raw = np.fromfile(path, dtype="<f4")
        if raw.size == 0:
            raise DatasetError(
                f"sweep file {path}: empty; a LiDAR sweep holds at least its ground returns, so "
                "the file was truncated or never written: copy or record the dataset again"
            )
        if raw.size % POINT_COLUMNS:
            raise DatasetError(
                f"sweep file {path}: {raw.size} float32 values, not a multiple of "
                f"{POINT_COLUMNS} (x, y, z, intensity, ring)"
            )
        return levelled_points(raw.reshape(-1, POINT_COLUMNS), rotation, yaw_rad)

    def _sweep_pose(
        self, record: Mapping[str, Any]
    ) -> tuple[NDArray[np.float64], tuple[float, float, float, float]]:
        """World rotation [3, 3] of a sweep's sensor and its pose (x, y, z, yaw) [m, rad]."""
        ego_token = self._field(record, "ego_pose_token", "sample_data")
        ego = self._get("ego_pose", self._ego_poses, ego_token)
        calibrated = self._calibrated[record["calibrated_sensor_token"]]  # checked at load
        try:
            return sensor_world_pose(ego, calibrated)
        except (KeyError, TypeError, ValueError) as exc:
            raise DatasetError(
                f"ego_pose {ego_token} / calibrated_sensor "
                f"{record['calibrated_sensor_token']}: needs translation [x, y, z] and rotation "
                f"[w, x, y, z] ({exc})"
            ) from None

    def _index_sweeps(self, sample_data: list[dict[str, Any]]) -> dict[str, dict[int, dict]]:
        """sample token -> agent id -> its key-frame LiDAR sample_data (others skipped)."""
        sweeps: dict[str, dict[int, dict[str, Any]]] = {}
        for record in sample_data:
            if not record.get("is_key_frame", True):
                continue
            calibrated = self._get(
                "calibrated_sensor",
                self._calibrated,
                self._field(record, "calibrated_sensor_token", "sample_data"),
            )
            agent = self._channel_agent.get(
                self._field(calibrated, "sensor_token", "calibrated_sensor")
            )
            if agent is None:
                continue  # a camera or another sensor
            sample = self._field(record, "sample_token", "sample_data")
            sweeps.setdefault(sample, {}).setdefault(agent, record)
        return sweeps

    def _index_instances(
        self, instances: list[dict[str, Any]], categories: list[dict[str, Any]]
    ) -> dict[str, tuple[str, str]]:
        """instance token -> (vehicle id, category name); the id is the token for V2X-Sim."""
        names = {
            self._field(r, "token", "category"): self._field(r, "name", "category")
            for r in categories
        }
        out = {}
        for record in instances:
            token = self._field(record, "token", "instance")
            category = self._get(
                "category", names, self._field(record, "category_token", "instance")
            )
            out[token] = (str(record.get("racooper_vehicle_id", token)), category)
        return out

    def _index_annotations(self, annotations: list[dict[str, Any]]) -> dict[str, list[dict]]:
        """sample token -> its annotations of vehicle categories."""
        out: dict[str, list[dict[str, Any]]] = {}
        for record in annotations:
            instance = self._get(
                "instance",
                self._instances,
                self._field(record, "instance_token", "sample_annotation"),
            )
            if instance[1].startswith(VEHICLE_CATEGORY_PREFIX):
                sample = self._field(record, "sample_token", "sample_annotation")
                out.setdefault(sample, []).append(record)
        return out

    def _walk_scene(self, scene: Mapping[str, Any]) -> list[str]:
        """Sample tokens of a scene, from first_sample_token along next."""
        name = self._field(scene, "name", "scene")
        samples, token = [], self._field(scene, "first_sample_token", "scene")
        while token:
            if len(samples) > len(self._samples):
                raise DatasetError(
                    f"{self._table_path('sample')}: the samples of scene {name!r} form a "
                    "cycle through 'next'"
                )
            samples.append(token)
            token = self._get("sample", self._samples, token).get("next", "")
        return samples

    def _table_path(self, name: str) -> Path:
        return self.metadata_dir / f"{name}.json"

    def _load_table(self, name: str) -> list[dict[str, Any]]:
        path = self._table_path(name)
        if not path.is_file():
            raise DatasetError(
                f"table {path}: missing; a V2X-Sim metadata folder needs {name}.json"
            )
        try:
            records = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise DatasetError(f"table {path}: not readable JSON ({exc})") from None
        if not isinstance(records, list) or not all(isinstance(r, dict) for r in records):
            raise DatasetError(f"table {path}: must be a JSON list of records")
        return records

    def _field(self, record: Mapping[str, Any], key: str, table: str) -> Any:
        if key not in record:
            raise DatasetError(
                f"table {self._table_path(table)}: record {record.get('token', '?')} has no "
                f"field {key!r}"
            )
        return record[key]

    def _get(self, table: str, index: Mapping[str, Any], token: str) -> Any:
        if token not in index:
            raise DatasetError(f"table {self._table_path(table)}: no record with token {token!r}")
        return index[token]


def read_provenance(root: str | Path) -> dict[str, Any] | None:
    """A recording's ``racooper_recording.json`` (seed, SUMO seed, net, configuration, counts),
    or None for a folder without one (a V2X-Sim copy)."""
    path = Path(root) / RECORDING_FILE
    if not path.is_file():
        return None
    try:
        provenance = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"recording provenance {path}: not readable JSON ({exc})") from None
    if not isinstance(provenance, dict):
        raise DatasetError(f"recording provenance {path}: must be a JSON object")
    return provenance


def _recording_format(
    provenance: Mapping[str, Any] | None, path: Path
) -> tuple[int, bool, VoxelGrid | None]:
    """(format version, has clouds, voxel grid or None) of a recording's provenance at
    ``path``; a folder without provenance (V2X-Sim) or without ``format`` is version 1."""
    entry = (provenance or {}).get("format")
    if entry is None:
        return 1, True, None
    version = entry.get("version") if isinstance(entry, dict) else None
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise DatasetError(f"recording provenance {path}: format.version must be a whole number")
    if version > FORMAT_VERSION:
        raise DatasetError(
            f"recording provenance {path}: format version {version}; this racooper-sumo "
            f"({racooper_sumo.__version__}) reads versions up to {FORMAT_VERSION}: update it"
        )
    if version == 1:
        return 1, True, None
    try:
        grid = VoxelGrid(**entry["voxels"]["grid"])
        has_points = entry["points"]
    except (KeyError, TypeError) as exc:
        raise DatasetError(
            f"recording provenance {path}: format.points and format.voxels.grid "
            f"({', '.join(VoxelGrid._fields)}) are needed ({exc})"
        ) from None
    return version, bool(has_points), grid


class RecordingProgress(NamedTuple):
    """Reported after every recorded frame."""

    frames_done: int
    frames_total: int
    scene: str


def scene_name(index: int) -> str:
    """Name of a recording's scene ``index`` (0-based): ``scene_0000``, ``scene_0001``, ..."""
    return f"scene_{index:04d}"


def _file_sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def recording_sumo_seeds(provenance: dict) -> list[int] | None:
    """SUMO's ``--seed`` of each scene of a recording (`record`: one SUMO run per scene), from
    its provenance; recordings made as one run for all scenes (before per-scene runs) give the
    one seed of that run, derived from ``seed`` as such recordings did. None without one."""
    scenes = provenance.get("scenes", [])
    if scenes and all("sumo_seed" in scene for scene in scenes):
        return [int(scene["sumo_seed"]) for scene in scenes]
    if "sumo_seed" in provenance:
        return [int(provenance["sumo_seed"])]
    if provenance.get("generator") == "racooper-sumo" and "seed" in provenance:
        sumo_seq = np.random.SeedSequence(int(provenance["seed"])).spawn(2)[0]
        return [int(sumo_seq.generate_state(1)[0] % (2**31 - 1))]
    return None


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
    """Record ``frames`` periods of SUMO, perceived by the synthetic LiDARs, as a V2X-Sim layout:
    the tables and each scene's packed voxels on the grid of ``config.perception``, and, where
    ``points``, the ``.pcd.bin`` clouds (a full V2X-Sim-compatible copy; see the module).

    Scenes are ``scene_frames`` consecutive periods (the last may be shorter), each from its own
    SUMO run with its own seed, taken after the warm-up (steady traffic,
    `TrafficConfig.effective_warmup_s`), so that the scenes, and the train / validation / test
    splits made of them, are independent traffic samples rather than stretches of one run. The
    CAVs are the connected vehicles holding the ``config.channel.num_links`` link slots
    (`mobility.CavSlots`): slot k is one vehicle for as long as it stays in range, as V2X-Sim's
    agent k is.

    Randomness: ``SeedSequence(config.seed)`` spawns two children: the first spawns one child
    per scene, whose state gives that scene's SUMO seed (and the CAV draws), the second gives
    the LiDAR range noise. The same configuration gives byte-identical files.

    A recording is written into a temporary folder beside ``out_dir`` and renamed to
    ``out_dir`` at the end, so an interrupted run leaves nothing under ``out_dir``; an existing,
    non-empty ``out_dir`` is refused. Returns ``out_dir``.
    """
    for name, value, low in (
        ("frames", frames, 1),
        ("scene_frames", scene_frames, 1),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name}={value!r} must be a whole number >= {low}")
    out_dir = Path(out_dir)
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise DatasetError(
            f"recording folder {out_dir}: exists and is not empty; choose a new --out folder "
            "(recordings are never overwritten)"
        )
    net_path = Path(net_path)
    root = np.random.SeedSequence(config.seed)
    sumo_seq, lidar_seq = root.spawn(2)
    rng = np.random.default_rng(lidar_seq)
    num_scenes = -(-frames // scene_frames)
    scene_seqs = sumo_seq.spawn(num_scenes)
    # SUMO's --seed of each scene's run, as SumoMobility derives it from the scene's child.
    sumo_seeds = [int(child.generate_state(1)[0] % (2**31 - 1)) for child in scene_seqs]
    provenance = {
        "generator": "racooper-sumo",
        "version": racooper_sumo.__version__,
        "net": {
            "file": net_path.name,
            "sha256": _file_sha256(net_path) if net_path.is_file() else "",
        },
        "seed": config.seed,
        "frames": frames,
        "scene_frames": scene_frames,
        "scenes": [
            {
                "name": scene_name(s),
                "sumo_seed": sumo_seeds[s],
                "frames": min(scene_frames, frames - s * scene_frames),
            }
            for s in range(num_scenes)
        ],
        "config": dataclasses.asdict(config),
    }

    out_dir.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(
        tempfile.mkdtemp(prefix=f".{out_dir.name}.", suffix=".partial", dir=out_dir.parent)
    )
    try:
        writer = RecordingWriter(
            staging, provenance, location=net_path.stem, perception=config.perception, points=points
        )
        done = 0
        for scene_index, scene_seq in enumerate(scene_seqs):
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
                for _ in range(min(scene_frames, frames - done)):
                    snapshot = mobility.step_period()
                    selection = slots.update(snapshot, mobility.rsu_xy_m)
                    writer.add_frame(scene, sensors.perceive(snapshot, selection, rng))
                    done += 1
                    if progress is not None:
                        progress(RecordingProgress(done, frames, scene))
        writer.close()
        if out_dir.exists():
            out_dir.rmdir()  # empty (checked above); a folder made meanwhile fails loudly here
        os.replace(staging, out_dir)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return out_dir
