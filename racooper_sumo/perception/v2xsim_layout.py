"""The V2X-Sim 2.0 layout on disk, shared by the writer of recordings (`perception.recording`)
and the reader of any copy (`perception.v2xsim`): folder, table and channel names, tokens, poses.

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
10 x 128 x 128, about 32 kB of tables), 2.9 MB with the clouds (docs/recordings.md). A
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

import math
import uuid
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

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

RECORDING_FILE = "racooper_recording.json"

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
    ego_translation = np.array(float_list(ego["translation"]))
    sensor_translation = np.array(float_list(calibrated["translation"]))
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


def float_list(values: Iterable[float]) -> list[float]:
    return [float(v) for v in values]
