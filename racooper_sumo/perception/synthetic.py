"""Perceive a SUMO snapshot: one ray-cast LiDAR scan per agent (RSU, CAV slots) and ground truth.

The scene is the snapshot's vehicles as oriented boxes standing on the ground (bottom z = 0,
heights from SUMO) and the scenario's buildings as prisms. The RSU's LiDAR stands on a pole
``perception.rsu_lidar_offset_m`` from the RSU junction's centre, ``perception.rsu_lidar_height_m``
above the ground, facing world +x (yaw 0); each
present CAV's LiDAR sits on its roof centre, ``perception.cav_lidar_mount_m`` above its height,
facing its heading, and does not see its own box. Points are V2X-Sim ``.pcd.bin`` rows (x, y, z,
intensity, ring, float32) in each sensor's frame (lidar.py).

The RSU frame, shared by every BEV map (DESIGN.md "Perception defaults"), is the RSU sensor's pose
projected to the ground: origin at its x, y, turned by its yaw, z above the ground (world z). A
live `Frame` and a `Frame` read back from a V2X-Sim layout (v2xsim.py) go through the same
`frame_points_in_rsu_frame` and `gt_rsu_bev`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from racooper_sumo.config import PerceptionConfig
from racooper_sumo.mobility import CavSelection, VehicleSnapshot
from racooper_sumo.perception.lidar import (
    NO_BOX,
    BoxSet,
    LidarSpec,
    PrismSet,
    cast,
    prisms_from_polygons,
    sensor_to_world,
    world_to_frame,
)
from racooper_sumo.scenario import ScenarioInfo

RSU_AGENT_ID = 0
"""Agent id of the RSU; CAV slots are 1..M in `CavSelection` order (V2X-Sim's LIDAR_TOP_id_k)."""

POINT_COLUMNS = 5
"""Columns of a point row: x, y, z [m], intensity [0..1], ring (V2X-Sim / nuScenes .pcd.bin)."""

CATEGORY_OF_VTYPE = {
    "car": "vehicle.car",
    "truck": "vehicle.truck",
    "bus": "vehicle.bus.rigid",
}
"""nuScenes category of each SUMO vehicle type of mobility.VEHICLE_TYPES."""

DEFAULT_CATEGORY = "vehicle.car"
"""Category of a SUMO vehicle type missing from `CATEGORY_OF_VTYPE` (e.g. a user's own vType)."""

_NO_POSE = (float("nan"),) * 4


class AgentScan(NamedTuple):
    """One agent's LiDAR revolution of a frame.

    ``agent_id``: 0 the RSU, 1..M the CAV slots. ``vehicle_id``: SUMO id, "" for the RSU, a padded
    slot or a frame read from disk. ``points_sensor``: float32 [P, 5] (x, y, z, intensity, ring) in
    the sensor frame. ``sensor_pose``: (x_m, y_m, z_m, yaw_rad) of the sensor in the world; NaN for
    a padded slot. ``present``: False for a padded CAV slot, whose scan is empty.
    """

    agent_id: int
    vehicle_id: str
    points_sensor: NDArray[np.float32]
    sensor_pose: tuple[float, float, float, float]
    present: bool


class Frame(NamedTuple):
    """Everything perceived in one period, in world coordinates.

    ``scans``: M + 1 `AgentScan`, index 0 the RSU, then the CAV slots in `CavSelection` order.
    ``gt_boxes_world``: float64 [N, 7] (x, y, z_centre, length, width, height, yaw) [m, rad] of
    every vehicle (no extent filter here). ``gt_ids``, ``gt_types``: str [N], SUMO id (or the
    dataset's instance) and nuScenes category (``vehicle.car``, ...). ``gt_num_lidar_pts``: int
    [N], LiDAR points on each box summed over the agents. ``rsu_xy_m``: the RSU position [m].
    """

    time_s: float
    scans: tuple[AgentScan, ...]
    gt_boxes_world: NDArray[np.float64]
    gt_ids: NDArray[np.str_]
    gt_types: NDArray[np.str_]
    rsu_xy_m: tuple[float, float]
    gt_num_lidar_pts: NDArray[np.int64]

    @property
    def num_cavs(self) -> int:
        """M: CAV slots of the frame (padded ones included)."""
        return len(self.scans) - 1

    @property
    def present(self) -> NDArray[np.bool_]:
        """Agent presence mask. Shape [M + 1]; the RSU is always present."""
        return np.array([scan.present for scan in self.scans], dtype=bool)

    @property
    def sensor_poses(self) -> NDArray[np.float64]:
        """(x, y, z, yaw) of each agent's sensor in the world [m, rad]. Shape [M + 1, 4]."""
        return np.array([scan.sensor_pose for scan in self.scans], dtype=np.float64)


class GroundTruthBev(NamedTuple):
    """Ground-truth boxes whose centre lies on the RSU grid, in the RSU frame.

    ``boxes``: float64 [N, 5] (x, y, length, width, yaw) [m, rad], the row layout of boxes.py and
    metrics.average_precision. ``ids``, ``types``: str [N]. ``num_lidar_pts``: int [N].
    """

    boxes: NDArray[np.float64]
    ids: NDArray[np.str_]
    types: NDArray[np.str_]
    num_lidar_pts: NDArray[np.int64]


def empty_points() -> NDArray[np.float32]:
    """A scan without points. Shape [0, 5]."""
    return np.zeros((0, POINT_COLUMNS), dtype=np.float32)


def category_of(vtype: str) -> str:
    """nuScenes category of a SUMO vehicle type (`DEFAULT_CATEGORY` when unknown)."""
    return CATEGORY_OF_VTYPE.get(str(vtype), DEFAULT_CATEGORY)


def lidar_spec(perception: PerceptionConfig) -> LidarSpec:
    """The LiDAR of every agent, from the ``lidar_*`` fields of the configuration."""
    return LidarSpec(
        beams=perception.lidar_beams,
        upper_fov_deg=perception.lidar_upper_fov_deg,
        lower_fov_deg=perception.lidar_lower_fov_deg,
        azimuth_steps=perception.lidar_azimuth_steps,
        range_m=perception.lidar_range_m,
        range_noise_std_m=perception.lidar_range_noise_std_m,
    )


def boxes_from_snapshot(snapshot: VehicleSnapshot) -> BoxSet:
    """The snapshot's vehicles as boxes standing on the ground (bottom z = 0), snapshot order."""
    return BoxSet(
        center_xy_m=np.stack([snapshot.x_m, snapshot.y_m], axis=1).reshape(-1, 2),
        bottom_z_m=np.zeros(snapshot.num_vehicles),
        length_m=np.asarray(snapshot.length_m, dtype=np.float64),
        width_m=np.asarray(snapshot.width_m, dtype=np.float64),
        height_m=np.asarray(snapshot.height_m, dtype=np.float64),
        yaw_rad=np.asarray(snapshot.heading_rad, dtype=np.float64),
    )


def prisms_from_scenario(scenario: ScenarioInfo) -> PrismSet:
    """The scenario's buildings as LiDAR prisms."""
    return prisms_from_polygons(
        [b.polygon_xy_m for b in scenario.buildings], [b.height_m for b in scenario.buildings]
    )


class SceneSensors:
    """The LiDARs of the RSU and the CAVs around one scenario; its building prisms built once."""

    def __init__(self, scenario: ScenarioInfo, perception: PerceptionConfig) -> None:
        self.scenario = scenario
        self.perception = perception
        self.spec = lidar_spec(perception)
        self.prisms = prisms_from_scenario(scenario)
        offset_x_m, offset_y_m = perception.rsu_lidar_offset_m
        self.rsu_pose = (
            float(scenario.rsu_xy_m[0] + offset_x_m),
            float(scenario.rsu_xy_m[1] + offset_y_m),
            float(perception.rsu_lidar_height_m),
            0.0,
        )

    def perceive(
        self, snapshot: VehicleSnapshot, selection: CavSelection, rng: np.random.Generator
    ) -> Frame:
        """Scan the snapshot from the RSU and every present CAV slot.

        The range noise is drawn from ``rng`` in agent order (RSU, then slots 1..M), so the same
        generator state gives the same frame.
        """
        n = snapshot.num_vehicles
        indices = np.asarray(selection.indices)
        if np.any(indices >= n):
            raise ValueError(
                f"selection.indices={indices.tolist()} point past the snapshot's {n} vehicles; "
                "select the CAVs from this same snapshot"
            )
        boxes = boxes_from_snapshot(snapshot)
        num_lidar_pts = np.zeros(n, dtype=np.int64)

        def scan(pose: tuple[float, float, float, float], exclude: int | None):
            result = cast(pose[:3], pose[3], self.spec, boxes, self.prisms, rng, exclude)
            on_box = result.hit_box[result.hit_box != NO_BOX]
            num_lidar_pts[:] += np.bincount(on_box, minlength=n)
            return result.points

        scans = [AgentScan(RSU_AGENT_ID, "", scan(self.rsu_pose, None), self.rsu_pose, True)]
        mount_m = self.perception.cav_lidar_mount_m
        for slot, (index, present) in enumerate(
            zip(indices.tolist(), np.asarray(selection.mask).tolist(), strict=True), start=1
        ):
            if not present or index < 0:
                scans.append(AgentScan(slot, "", empty_points(), _NO_POSE, False))
                continue
            pose = (
                float(snapshot.x_m[index]),
                float(snapshot.y_m[index]),
                float(snapshot.height_m[index]) + mount_m,
                float(snapshot.heading_rad[index]),
            )
            scans.append(AgentScan(slot, str(snapshot.ids[index]), scan(pose, index), pose, True))

        gt_boxes = np.zeros((n, 7), dtype=np.float64)
        gt_boxes[:, 0] = snapshot.x_m
        gt_boxes[:, 1] = snapshot.y_m
        gt_boxes[:, 2] = 0.5 * np.asarray(snapshot.height_m)
        gt_boxes[:, 3] = snapshot.length_m
        gt_boxes[:, 4] = snapshot.width_m
        gt_boxes[:, 5] = snapshot.height_m
        gt_boxes[:, 6] = snapshot.heading_rad
        return Frame(
            time_s=float(snapshot.time_s),
            scans=tuple(scans),
            gt_boxes_world=gt_boxes,
            gt_ids=np.asarray(snapshot.ids, dtype=str).reshape(n),
            gt_types=np.array([category_of(v) for v in snapshot.vtype], dtype=str).reshape(n),
            rsu_xy_m=(self.rsu_pose[0], self.rsu_pose[1]),
            gt_num_lidar_pts=num_lidar_pts,
        )


def perceive(
    snapshot: VehicleSnapshot,
    selection: CavSelection,
    scenario: ScenarioInfo,
    perception: PerceptionConfig,
    rng: np.random.Generator,
) -> Frame:
    """One frame of `snapshot` (see `SceneSensors.perceive`); rebuilds the building prisms, so
    use a `SceneSensors` when perceiving many snapshots of one scenario."""
    return SceneSensors(scenario, perception).perceive(snapshot, selection, rng)


def wrap_angle_rad(angle_rad: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles wrapped to (-pi, pi] [rad]."""
    return np.pi - np.mod(np.pi - np.asarray(angle_rad, dtype=np.float64), 2.0 * np.pi)


def rsu_frame_pose(frame: Frame) -> tuple[float, float, float]:
    """(x_m, y_m, yaw_rad) of the RSU frame in the world: the RSU sensor projected to the ground."""
    x_m, y_m, _, yaw_rad = frame.scans[RSU_AGENT_ID].sensor_pose
    return float(x_m), float(y_m), float(yaw_rad)


def frame_points_in_rsu_frame(frame: Frame) -> list[NDArray[np.float32]]:
    """Each agent's points [P, 5] float32 in the RSU frame (z = world z), one array per agent.

    Sensor -> world by the agent's sensor pose, world -> RSU frame; intensity and ring are kept.
    A padded slot gives an empty [0, 5] array.
    """
    rsu_x_m, rsu_y_m, rsu_yaw_rad = rsu_frame_pose(frame)
    rsu_origin = (rsu_x_m, rsu_y_m, 0.0)
    out = []
    for scan in frame.scans:
        if not scan.present or len(scan.points_sensor) == 0:
            out.append(empty_points())
            continue
        x_m, y_m, z_m, yaw_rad = scan.sensor_pose
        # In float64 throughout, rounded to float32 once: world coordinates of 100 m and more
        # would lose millimetres in a float32 intermediate.
        points = np.asarray(scan.points_sensor, dtype=np.float64)
        world = sensor_to_world(points, (x_m, y_m, z_m), yaw_rad)
        out.append(world_to_frame(world, rsu_origin, rsu_yaw_rad).astype(np.float32))
    return out


def gt_rsu_bev(frame: Frame, half_extent_m: float) -> GroundTruthBev:
    """Ground truth on the RSU grid: boxes whose centre has |x|, |y| < ``half_extent_m`` [m] in
    the RSU frame, as BEV rows (x, y, length, width, yaw) in that frame."""
    if not half_extent_m > 0:
        raise ValueError(f"half_extent_m={half_extent_m!r} must be > 0 [m]")
    rsu_x_m, rsu_y_m, rsu_yaw_rad = rsu_frame_pose(frame)
    world = np.asarray(frame.gt_boxes_world, dtype=np.float64).reshape(-1, 7)
    centre = world_to_frame(world[:, :3], (rsu_x_m, rsu_y_m, 0.0), rsu_yaw_rad)
    inside = (np.abs(centre[:, 0]) < half_extent_m) & (np.abs(centre[:, 1]) < half_extent_m)
    boxes = np.empty((int(inside.sum()), 5), dtype=np.float64)
    boxes[:, :2] = centre[inside, :2]
    boxes[:, 2:4] = world[inside, 3:5]
    boxes[:, 4] = wrap_angle_rad(world[inside, 6] - rsu_yaw_rad)
    return GroundTruthBev(
        boxes=boxes,
        ids=np.asarray(frame.gt_ids, dtype=str)[inside],
        types=np.asarray(frame.gt_types, dtype=str)[inside],
        num_lidar_pts=np.asarray(frame.gt_num_lidar_pts, dtype=np.int64)[inside],
    )


def gt_boxes_rsu_bev(frame: Frame, half_extent_m: float) -> NDArray[np.float64]:
    """BEV rows (x, y, length, width, yaw) [N, 5] of `gt_rsu_bev` (the boxes only)."""
    return gt_rsu_bev(frame, half_extent_m).boxes
