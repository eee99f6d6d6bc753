"""The scene levers on hand-made scenes: the RSU LiDAR's pole, the vehicle bodies, the range."""

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from grid32 import config_32m
from test_synthetic import OFF_GROUND_M, hand_snapshot, inside_boxes, no_cavs

from racooper_sumo import config as config_module
from racooper_sumo.config import ConfigError, SimConfig, with_overrides
from racooper_sumo.mobility import VEHICLE_TYPE_SETS, write_routes
from racooper_sumo.perception.detector import load_detector
from racooper_sumo.perception.synthetic import frame_points_in_rsu_frame, gt_boxes_rsu_bev, perceive
from racooper_sumo.scenario import load_scenario

CORNER = {"perception": {"rsu_lidar_offset_m": [-8.0, -8.0], "rsu_lidar_height_m": 5.0}}
WIDE = {
    "perception": {"grid_half_extent_m": 64.0},
    "features": {"grid_cells_x": 64, "grid_cells_y": 64},
}


def _rsu_points_on(snapshot, boxes, scenario, perception):
    frame = perceive(snapshot, no_cavs(4), scenario, perception, np.random.default_rng(0))
    points = frame_points_in_rsu_frame(frame)[0]
    raised = points[points[:, 2] > OFF_GROUND_M, :2]
    return inside_boxes(raised, boxes).sum(axis=0), frame


def test_a_corner_pole_sees_the_car_a_truck_hides_from_the_centre_mast(bundled_net):
    # A TR 37.885 truck 12 m east of the junction centre hides a car 20 m east from a 2.2 m mast
    # at the centre; from a 5 m pole at (-8, -8) the line of sight to the car passes the truck
    # 1 m south of its side (at x = 12 m it is at y = -2.3 m; the truck ends at y = -1.3 m).
    scenario = dataclasses.replace(load_scenario(bundled_net), buildings=())
    snapshot = hand_snapshot(
        [
            ("truck", 12.0, 0.0, 0.0, 13.0, 2.6, 3.0, "truck"),
            ("car", 20.0, 0.0, 0.0, 5.0, 2.0, 1.6, "car"),
        ]
    )
    centre = SimConfig().perception
    corner = with_overrides(SimConfig(), CORNER).perception
    world = np.array([[12.0, 0.0, 13.0, 2.6, 0.0], [20.0, 0.0, 5.0, 2.0, 0.0]])
    hits_centre, frame_centre = _rsu_points_on(snapshot, world, scenario, centre)
    shifted = world.copy()
    shifted[:, :2] -= [-8.0, -8.0]  # the RSU frame is centred on the pole
    hits_corner, frame_corner = _rsu_points_on(snapshot, shifted, scenario, corner)
    assert hits_centre[1] <= 2 and hits_corner[1] > 20
    assert frame_centre.scans[0].sensor_pose[:3] == (0.0, 0.0, 2.2)
    assert frame_corner.scans[0].sensor_pose[:3] == (-8.0, -8.0, 5.0)
    # Ground truth in the RSU frame moves with the pole.
    gt = gt_boxes_rsu_bev(frame_corner, corner.grid_half_extent_m)
    np.testing.assert_allclose(np.sort(gt[:, 0]), [20.0, 28.0])
    np.testing.assert_allclose(gt[:, 1], [8.0, 8.0])


def test_a_tall_body_hides_what_a_car_body_does_not(bundled_net):
    # From the 2.2 m mast, a car 25 m east behind a 1.6 m car at 15 m keeps its roof in view;
    # behind a 3 m TR 37.885 truck it is hidden.
    scenario = dataclasses.replace(load_scenario(bundled_net), buildings=())
    behind = ("far", 25.0, 0.0, 0.0, 5.0, 2.0, 1.6, "car")
    world = np.array([[25.0, 0.0, 5.0, 2.0, 0.0]])
    perception = SimConfig().perception
    low = hand_snapshot([("front", 15.0, 0.0, 0.0, 5.0, 2.0, 1.6, "car"), behind])
    tall = hand_snapshot([("front", 13.0, 0.0, 0.0, 13.0, 2.6, 3.0, "truck"), behind])
    seen_low, _ = _rsu_points_on(low, world, scenario, perception)
    seen_tall, _ = _rsu_points_on(tall, world, scenario, perception)
    assert seen_low[0] > 10 and seen_tall[0] == 0


def test_tr37885_bodies_reach_sumo(tmp_path, bundled_net):
    traffic = with_overrides(SimConfig(), {"traffic": {"vehicle_types": "tr37885"}}).traffic
    routes = write_routes(tmp_path / "r.rou.xml", traffic, load_scenario(bundled_net))
    types = {t.get("id"): t for t in ET.parse(routes).getroot().iter("vType")}
    # TR 37.885 Table 6.1.1-1: passenger vehicle 5 x 2 x 1.6 m, bus/truck 13 x 2.6 x 3 m.
    body = {"car": (5.0, 2.0, 1.6), "truck": (13.0, 2.6, 3.0), "bus": (13.0, 2.6, 3.0)}
    for name, (length, width, height) in body.items():
        t = types[name]
        assert (float(t.get("length")), float(t.get("width")), float(t.get("height"))) == (
            length,
            width,
            height,
        )
    shares = {name: float(t.get("probability")) for name, t in types.items()}
    assert shares == pytest.approx({"car": 0.85, "truck": 0.10, "bus": 0.05})
    assert tuple(VEHICLE_TYPE_SETS) == config_module.VEHICLE_TYPE_SETS


def test_the_wide_grid_holds_what_the_narrow_one_drops(bundled_net):
    scenario = dataclasses.replace(load_scenario(bundled_net), buildings=())
    snapshot = hand_snapshot(
        [
            ("near", 20.0, 0.0, 0.0, 5.0, 2.0, 1.6, "car"),
            ("far", 50.0, 0.0, 0.0, 5.0, 2.0, 1.6, "car"),
        ]
    )
    narrow = config_32m().perception
    wide = with_overrides(SimConfig(), WIDE).perception
    frame = perceive(snapshot, no_cavs(4), scenario, narrow, np.random.default_rng(0))
    assert sorted(gt_boxes_rsu_bev(frame, narrow.grid_half_extent_m)[:, 0]) == [20.0]
    assert sorted(gt_boxes_rsu_bev(frame, wide.grid_half_extent_m)[:, 0]) == [20.0, 50.0]


def test_the_detector_runs_on_a_wider_grid_of_the_same_cells_only():
    wide = with_overrides(SimConfig(), WIDE)
    model = load_detector(None, wide.perception, wide.features)
    assert model.perception.grid_half_extent_m == 64.0
    coarse = with_overrides(
        SimConfig(),
        {
            "perception": {"grid_half_extent_m": 64.0},
            "features": {"grid_cells_x": 32, "grid_cells_y": 32},
        },
    )
    with pytest.raises(ValueError, match=r"trained on 2 m cells .* configured 4 m cells"):
        load_detector(None, coarse.perception, coarse.features)


def test_lever_values_are_checked():
    with pytest.raises(ConfigError, match=r"traffic.vehicle_types='trucks': unknown; known"):
        with_overrides(SimConfig(), {"traffic": {"vehicle_types": "trucks"}})
    with pytest.raises(ConfigError, match=r"rsu_lidar_offset_m=\[1.0\] must be \[x, y\]"):
        with_overrides(SimConfig(), {"perception": {"rsu_lidar_offset_m": [1.0]}})
