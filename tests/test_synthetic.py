"""Synthetic perception of a SUMO snapshot: scans per agent, frames, occlusion, RSU-frame views."""

import dataclasses

import numpy as np
import pytest
import shapely

from racooper_sumo.config import PerceptionConfig, SimConfig
from racooper_sumo.mobility import CavSelection, SumoMobility, VehicleSnapshot, select_cavs
from racooper_sumo.perception.lidar import LidarSpec
from racooper_sumo.perception.synthetic import (
    AgentScan,
    Frame,
    SceneSensors,
    frame_points_in_rsu_frame,
    gt_boxes_rsu_bev,
    gt_rsu_bev,
    lidar_spec,
    perceive,
)
from racooper_sumo.scenario import Building, load_scenario

# Vehicles start 190 m out at <= 25 km/h: 45 s of warm-up brings several within the CAV range
# (after 20 s none is within 100 m of the RSU yet).
WARMUP_S = 45.0
PERIOD_S = 0.2
BOX_MARGIN_M = 0.3  # range noise is 2 cm; a hit farther than this from its box is a bug
OFF_GROUND_M = 0.15  # points above this (world z) are not on the ground plane
CONFIG = SimConfig()


def inside_boxes(xy, boxes, margin_m=BOX_MARGIN_M):
    """[P, N] True where point p lies in box n (rows x, y, length, width, yaw) grown by margin."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 5)
    dx = xy[:, None, 0] - boxes[None, :, 0]
    dy = xy[:, None, 1] - boxes[None, :, 1]
    c, s = np.cos(boxes[:, 4]), np.sin(boxes[:, 4])
    u = c * dx + s * dy
    v = -s * dx + c * dy
    return (np.abs(u) <= boxes[:, 2] / 2 + margin_m) & (np.abs(v) <= boxes[:, 3] / 2 + margin_m)


def bev_of_world(gt_boxes_world, origin_xy):
    """World boxes [N, 7] as BEV rows [N, 5] in a frame at origin_xy with yaw 0."""
    boxes = np.asarray(gt_boxes_world)[:, [0, 1, 3, 4, 6]].copy()
    boxes[:, :2] -= np.asarray(origin_xy)
    return boxes


def hand_snapshot(rows, time_s=0.0):
    """Snapshot from rows (id, x, y, heading, length, width, height, vtype)."""
    ids, x, y, heading, length, width, height, vtype = zip(*rows, strict=True)
    n = len(rows)
    return VehicleSnapshot(
        time_s=time_s,
        ids=np.array(ids, dtype=str),
        x_m=np.array(x, dtype=float),
        y_m=np.array(y, dtype=float),
        heading_rad=np.array(heading, dtype=float),
        speed_mps=np.zeros(n),
        length_m=np.array(length, dtype=float),
        width_m=np.array(width, dtype=float),
        height_m=np.array(height, dtype=float),
        vtype=np.array(vtype, dtype=str),
    )


def no_cavs(m):
    return CavSelection(np.full(m, -1), np.zeros(m, dtype=bool), np.full(m, "", dtype=str))


@pytest.fixture(scope="module")
def live(request):
    """A perceived frame of the bundled net with all M = 4 CAV slots filled, and its scenario."""
    net = request.config.rootpath / "sumo_scenarios" / "intersection" / "intersection.net.xml"
    traffic = dataclasses.replace(CONFIG.traffic, warmup_s=WARMUP_S)
    with SumoMobility(net, traffic, PERIOD_S, seed=0) as mobility:
        snapshot = mobility.step_period()
        selection = select_cavs(
            snapshot, mobility.rsu_xy_m, CONFIG.channel.num_links, CONFIG.traffic.cav_range_m
        )
        scenario = mobility.scenario
    sensors = SceneSensors(scenario, CONFIG.perception)
    frame = sensors.perceive(snapshot, selection, np.random.default_rng(7))
    return snapshot, selection, scenario, frame


def test_lidar_spec_follows_the_config():
    perception = PerceptionConfig(lidar_beams=16, lidar_azimuth_steps=360, lidar_range_m=50.0)
    spec = lidar_spec(perception)
    assert spec == LidarSpec(
        beams=16,
        upper_fov_deg=perception.lidar_upper_fov_deg,
        lower_fov_deg=perception.lidar_lower_fov_deg,
        azimuth_steps=360,
        range_m=50.0,
        range_noise_std_m=perception.lidar_range_noise_std_m,
    )


def test_frame_has_the_rsu_then_m_cav_scans(live):
    snapshot, selection, scenario, frame = live
    m = CONFIG.channel.num_links
    assert selection.mask.all(), "the warm-up should fill every CAV slot"
    assert len(frame.scans) == m + 1 and frame.num_cavs == m
    assert [scan.agent_id for scan in frame.scans] == list(range(m + 1))
    rsu = frame.scans[0]
    assert rsu.vehicle_id == "" and rsu.present
    assert rsu.sensor_pose == (*scenario.rsu_xy_m, CONFIG.perception.rsu_lidar_height_m, 0.0)
    assert frame.rsu_xy_m == scenario.rsu_xy_m
    for slot, scan in enumerate(frame.scans[1:]):
        i = selection.indices[slot]
        assert scan.present and scan.vehicle_id == selection.ids[slot]
        expected_pose = (
            snapshot.x_m[i],
            snapshot.y_m[i],
            snapshot.height_m[i] + CONFIG.perception.cav_lidar_mount_m,
            snapshot.heading_rad[i],
        )
        np.testing.assert_allclose(scan.sensor_pose, expected_pose, rtol=0, atol=1e-12)
    for scan in frame.scans:
        assert scan.points_sensor.dtype == np.float32 and scan.points_sensor.shape[1] == 5
        assert len(scan.points_sensor) > 1000
        rings = scan.points_sensor[:, 4]
        assert rings.min() >= 0 and rings.max() <= CONFIG.perception.lidar_beams - 1
    n = snapshot.num_vehicles
    assert frame.gt_boxes_world.shape == (n, 7) and frame.gt_boxes_world.dtype == np.float64
    np.testing.assert_array_equal(frame.gt_ids, snapshot.ids)
    np.testing.assert_array_equal(frame.gt_boxes_world[:, 2], snapshot.height_m / 2)
    np.testing.assert_array_equal(frame.gt_boxes_world[:, 3], snapshot.length_m)
    np.testing.assert_array_equal(frame.gt_boxes_world[:, 4], snapshot.width_m)
    assert set(frame.gt_types) <= {"vehicle.car", "vehicle.truck", "vehicle.bus.rigid"}
    assert frame.gt_num_lidar_pts.shape == (n,) and frame.gt_num_lidar_pts.sum() > 0


def test_cav_points_in_the_rsu_frame_land_on_the_boxes(live):
    snapshot, selection, scenario, frame = live
    points_rsu = frame_points_in_rsu_frame(frame)
    origin_xy = np.asarray(scenario.rsu_xy_m)
    boxes = bev_of_world(frame.gt_boxes_world, origin_xy)
    footprints = [
        shapely.Polygon(b.polygon_xy_m - origin_xy).buffer(BOX_MARGIN_M) for b in scenario.buildings
    ]
    checked_neighbours = 0
    for slot, (scan, points) in enumerate(zip(frame.scans[1:], points_rsu[1:], strict=True)):
        own = selection.indices[slot]
        assert points.dtype == np.float32 and points.shape == scan.points_sensor.shape
        np.testing.assert_array_equal(points[:, 3:], scan.points_sensor[:, 3:])
        xy = points[:, :2].astype(np.float64)
        on_building = np.zeros(len(points), dtype=bool)
        for footprint in footprints:
            on_building |= shapely.contains_xy(footprint, xy[:, 0], xy[:, 1])
        raised = (points[:, 2] > OFF_GROUND_M) & ~on_building
        inside = inside_boxes(xy[raised], boxes)
        assert not inside[:, own].any(), "a CAV must not see its own box"
        # Every raised point that is not on a building is on a vehicle box.
        assert inside.any(axis=1).mean() > 0.99
        # Each neighbour this CAV sees: most raised points near it fall in its grown box.
        for n in range(snapshot.num_vehicles):
            if n == own:
                continue
            near = np.hypot(*(xy[raised] - boxes[n, :2]).T) < 0.5 * boxes[n, 2] + 1.0
            if near.sum() >= 20:
                checked_neighbours += 1
                assert inside[near, n].mean() > 0.5
    assert checked_neighbours >= 2


def test_vehicle_behind_a_building_gets_no_rsu_points(bundled_net):
    # A 12 m wall 15-20 m east of the RSU hides a car 30 m east; a car 30 m west stays in view.
    scenario = load_scenario(bundled_net)
    wall = Building("wall", np.array([[15.0, -6.0], [20.0, -6.0], [20.0, 6.0], [15.0, 6.0]]), 12.0)
    walled = dataclasses.replace(scenario, buildings=(wall,))
    snapshot = hand_snapshot(
        [
            ("hidden", 30.0, 0.0, 0.0, 4.5, 1.8, 1.5, "car"),
            ("visible", -30.0, 0.0, np.pi, 4.5, 1.8, 1.5, "car"),
        ]
    )
    boxes = np.array([[30.0, 0.0, 4.5, 1.8, 0.0], [-30.0, 0.0, 4.5, 1.8, np.pi]])

    def rsu_hits(scenario_):
        rng = np.random.default_rng(0)
        frame = perceive(snapshot, no_cavs(2), scenario_, CONFIG.perception, rng)
        points = frame_points_in_rsu_frame(frame)[0]
        raised = points[points[:, 2] > OFF_GROUND_M, :2]
        return inside_boxes(raised, boxes).sum(axis=0), frame

    hits, frame = rsu_hits(walled)
    assert hits[0] == 0 and frame.gt_num_lidar_pts[0] == 0
    assert hits[1] > 20 and frame.gt_num_lidar_pts[1] > 20
    open_hits, _ = rsu_hits(dataclasses.replace(scenario, buildings=()))
    assert open_hits[0] > 20, "without the wall the hidden car is seen"


def test_padded_slots_are_absent_and_empty(bundled_net):
    scenario = load_scenario(bundled_net)
    snapshot = hand_snapshot(
        [
            ("a", 12.0, -1.6, np.pi, 4.5, 1.8, 1.5, "car"),
            ("b", -20.0, 1.6, 0.0, 8.0, 2.5, 3.5, "truck"),
        ]
    )
    selection = select_cavs(snapshot, scenario.rsu_xy_m, 4, 100.0)
    frame = perceive(snapshot, selection, scenario, CONFIG.perception, np.random.default_rng(0))
    np.testing.assert_array_equal(frame.present, [True, True, True, False, False])
    assert [s.vehicle_id for s in frame.scans] == ["", "a", "b", "", ""]
    for scan in frame.scans[3:]:
        assert scan.points_sensor.shape == (0, 5) and scan.points_sensor.dtype == np.float32
        assert np.all(np.isnan(scan.sensor_pose))
    assert frame.scans[2].sensor_pose[2] == pytest.approx(3.5 + CONFIG.perception.cav_lidar_mount_m)
    points = frame_points_in_rsu_frame(frame)
    assert [p.shape[0] == 0 for p in points] == [False, False, False, True, True]
    np.testing.assert_array_equal(frame.gt_types, ["vehicle.car", "vehicle.truck"])


def test_same_generator_state_gives_the_same_frame(live):
    snapshot, selection, scenario, frame = live
    again = SceneSensors(scenario, CONFIG.perception).perceive(
        snapshot, selection, np.random.default_rng(7)
    )
    for a, b in zip(frame.scans, again.scans, strict=True):
        np.testing.assert_array_equal(a.points_sensor, b.points_sensor)
    other = perceive(snapshot, selection, scenario, CONFIG.perception, np.random.default_rng(8))
    assert not np.array_equal(other.scans[0].points_sensor, frame.scans[0].points_sensor)


def test_rsu_frame_transform_by_hand():
    # RSU sensor at (10, 20, 5) turned +90 deg; a CAV at (30, 20, 1.8) turned 180 deg.
    rsu_points = np.array([[1.0, 2.0, -5.0, 0.5, 3.0]], dtype=np.float32)
    cav_points = np.array([[4.0, 1.0, -1.8, 0.25, 7.0], [0.0, -2.0, 0.2, 0.75, 9.0]], np.float32)
    frame = Frame(
        time_s=0.0,
        scans=(
            AgentScan(0, "", rsu_points, (10.0, 20.0, 5.0, np.pi / 2), True),
            AgentScan(1, "v", cav_points, (30.0, 20.0, 1.8, np.pi), True),
        ),
        gt_boxes_world=np.array(
            [
                [10.0, 31.0, 0.75, 4.5, 1.8, 1.5, np.pi],  # 11 m ahead of the RSU
                [10.0, 52.5, 0.75, 4.5, 1.8, 1.5, 0.0],  # 32.5 m ahead: off the grid
                [-11.9, 20.0, 0.75, 4.5, 1.8, 1.5, -np.pi / 2],  # 21.9 m to its right
            ]
        ),
        gt_ids=np.array(["a", "b", "c"]),
        gt_types=np.array(["vehicle.car"] * 3),
        rsu_xy_m=(10.0, 20.0),
        gt_num_lidar_pts=np.array([3, 0, 1]),
    )
    rsu, cav = frame_points_in_rsu_frame(frame)
    # World of the RSU point: (10 - 2, 20 + 1, 0); in the RSU frame x is world +y.
    np.testing.assert_allclose(rsu, [[1.0, 2.0, 0.0, 0.5, 3.0]], atol=1e-5)
    # CAV points: world (26, 19, 0) and (30, 22, 2); RSU frame (x, y) = (wy - 20, 10 - wx).
    np.testing.assert_allclose(
        cav, [[-1.0, -16.0, 0.0, 0.25, 7.0], [2.0, -20.0, 2.0, 0.75, 9.0]], atol=1e-5
    )
    assert rsu.dtype == np.float32 and cav.dtype == np.float32
    truth = gt_rsu_bev(frame, 32.0)
    np.testing.assert_array_equal(truth.ids, ["a", "c"])
    np.testing.assert_array_equal(truth.num_lidar_pts, [3, 1])
    np.testing.assert_allclose(
        truth.boxes, [[11.0, 0.0, 4.5, 1.8, np.pi / 2], [0.0, 21.9, 4.5, 1.8, np.pi]], atol=1e-12
    )
    assert np.all(truth.boxes[:, 4] > -np.pi) and np.all(truth.boxes[:, 4] <= np.pi)
    np.testing.assert_array_equal(gt_boxes_rsu_bev(frame, 32.0), truth.boxes)
    assert len(gt_boxes_rsu_bev(frame, 10.0)) == 0
    with pytest.raises(ValueError, match="half_extent_m"):
        gt_rsu_bev(frame, 0.0)


def test_selection_from_another_snapshot_is_refused(bundled_net):
    scenario = load_scenario(bundled_net)
    snapshot = hand_snapshot([("a", 12.0, -1.6, np.pi, 4.5, 1.8, 1.5, "car")])
    selection = CavSelection(np.array([3]), np.array([True]), np.array(["x"]))
    with pytest.raises(ValueError, match="same snapshot"):
        perceive(snapshot, selection, scenario, CONFIG.perception, np.random.default_rng(0))
