"""Reading a folder of the V2X-Sim 2.0 layout (`perception.v2xsim_layout`), a V2X-Sim copy or a
recording, frame by frame in the RSU frame."""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from racooper_sumo.config import PerceptionConfig
from racooper_sumo.perception.bev import VoxelGrid, voxelize
from racooper_sumo.perception.synthetic import (
    POINT_COLUMNS,
    RSU_AGENT_ID,
    AgentScan,
    Frame,
    empty_points,
    frame_points_in_rsu_frame,
    gt_rsu_bev,
)
from racooper_sumo.perception.v2xsim_layout import (
    CHANNEL_PREFIX,
    METADATA_DIRS,
    READ_TABLES,
    RECORDING_FILE,
    VEHICLE_CATEGORY_PREFIX,
    DatasetError,
    channel_name,
    float_list,
    levelled_points,
    quaternion_to_matrix,
    sensor_world_pose,
    yaw_of_matrix,
)
from racooper_sumo.perception.voxel_cache import (
    VOXELS_DIR,
    RecordedVoxels,
    recording_format,
)

_CHANNEL = re.compile(rf"^{CHANNEL_PREFIX}(\d+)$")


class SceneInfo(NamedTuple):
    """One scene of a dataset: its name, token and number of frames (samples)."""

    name: str
    token: str
    num_frames: int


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
    their centre is inside ``grid_half_extent_m`` of the RSU frame (default: the configuration's
    default grid; pass ``config.perception.grid_half_extent_m``). A sensor rotated out of the
    horizontal (roll, pitch) has its points levelled on reading, so each scan's pose is
    (x, y, z, yaw) as for a synthetic frame.

    A recording of format 2 (``voxel_grid`` set) gives each frame its stored voxels and reads
    its clouds only when asked (``has_points``: it has them); without a format (a V2X-Sim copy,
    an older recording) a frame's clouds are read with it, and voxelised by `LoadedFrame.voxels`.
    """

    def __init__(
        self,
        root: str | Path,
        grid_half_extent_m: float = PerceptionConfig.grid_half_extent_m,
    ) -> None:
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
        self.format_version, self.has_points, self.voxel_grid = recording_format(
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
                xy[row] = float_list(record["translation"])[:2]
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
                width_m, length_m, height_m = float_list(record["size"])
                boxes[row, :3] = float_list(record["translation"])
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
        from racooper_sumo.mobility import sumo_seed_of

        sumo_seq = np.random.SeedSequence(int(provenance["seed"])).spawn(2)[0]
        return [sumo_seed_of(sumo_seq)]
    return None
