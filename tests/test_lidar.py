"""Synthetic LiDAR: analytic ranges, occlusion, own-vehicle exclusion, frames, brute-force twin."""

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from racooper_sumo.perception.lidar import (
    HIT_BUILDING,
    HIT_GROUND,
    HIT_VEHICLE,
    NO_BOX,
    REFLECTIVITY,
    BoxSet,
    LidarSpec,
    PrismSet,
    cast,
    prisms_from_polygons,
    sensor_to_world,
    world_to_frame,
)

SENSOR_HEIGHT_M = 1.8
NOISE_STD_M = LidarSpec().range_noise_std_m
NOISE_TOL_M = 6.0 * NOISE_STD_M  # a noisy range farther than this from the truth is a bug
EXACT_TOL_M = 1e-4  # float32 storage of a noise-free point up to 70 m
EXACT = LidarSpec(range_noise_std_m=0.0)
NO_BUILDINGS = prisms_from_polygons([], [])
ORIGIN = np.array([0.0, 0.0, SENSOR_HEIGHT_M])


def make_boxes(*rows):
    """BoxSet from rows (x, y, length, width, height, yaw[, bottom])."""
    rows = [tuple(r) + (0.0,) * (7 - len(r)) for r in rows]
    a = np.array(rows, dtype=np.float64).reshape(-1, 7)
    return BoxSet(a[:, :2], a[:, 6], a[:, 2], a[:, 3], a[:, 4], a[:, 5])


def rectangle(x0, y0, x1, y1):
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def scan(boxes=None, prisms=NO_BUILDINGS, spec=EXACT, origin=ORIGIN, yaw=0.0, seed=0, **kw):
    boxes = BoxSet.empty() if boxes is None else boxes
    return cast(origin, yaw, spec, boxes, prisms, np.random.default_rng(seed), **kw)


def world_points(result, origin=ORIGIN, yaw=0.0):
    return sensor_to_world(result.points, origin, yaw)


def ranges(result):
    return np.linalg.norm(result.points[:, :3].astype(np.float64), axis=1)


def elevation_of(result, spec):
    return spec.elevations_rad[result.points[:, 4].astype(int)]


def test_box_near_face_at_analytic_range():
    near_face_x_m, half_width_m, top_m = 8.0, 1.0, 1.5
    boxes = make_boxes((10.0, 0.0, 4.0, 2 * half_width_m, top_m, 0.0))
    for spec, tol in ((EXACT, EXACT_TOL_M), (LidarSpec(), NOISE_TOL_M)):
        result = scan(boxes, spec=spec)
        on_box = result.hit_kind == HIT_VEHICLE
        assert np.all(result.hit_box[on_box] == 0)
        assert np.all(result.hit_box[~on_box] == NO_BOX)
        world = world_points(result)[on_box]
        face = (world[:, 2] < top_m - 0.1) & (np.abs(world[:, 1]) < half_width_m - 0.1)
        assert face.sum() > 20
        azimuth = np.arctan2(world[face, 1], world[face, 0])
        elevation = elevation_of(result, spec)[on_box][face]
        expected_m = near_face_x_m / (np.cos(elevation) * np.cos(azimuth))
        np.testing.assert_allclose(ranges(result)[on_box][face], expected_m, atol=tol)
        # Every box point lies on the near face or on the top (the sensor is above the roof).
        on_front = np.abs(world[:, 0] - near_face_x_m) <= tol
        on_top = np.abs(world[:, 2] - top_m) <= tol
        assert np.all(on_front | on_top)
        assert on_top.any()


def test_box_intensity_follows_incidence():
    boxes = make_boxes((10.0, 0.0, 4.0, 2.0, 1.5, 0.0))
    result = scan(boxes)
    world = world_points(result)
    front = (result.hit_kind == HIT_VEHICLE) & (np.abs(world[:, 0] - 8.0) < EXACT_TOL_M)
    elevation = elevation_of(result, EXACT)[front]
    azimuth = np.arctan2(world[front, 1], world[front, 0])
    expected = REFLECTIVITY[HIT_VEHICLE] * np.cos(elevation) * np.cos(azimuth)
    np.testing.assert_allclose(result.points[front, 3], expected, atol=1e-6)


def test_ground_rings_at_height_over_sine_of_depression():
    for spec, tol in ((EXACT, EXACT_TOL_M), (LidarSpec(), NOISE_TOL_M)):
        result = scan(spec=spec)
        assert np.all(result.hit_kind == HIT_GROUND)
        assert np.all(ranges(result) <= spec.range_m + EXACT_TOL_M)
        ring = result.points[:, 4].astype(int)
        for beam, elevation in enumerate(spec.elevations_rad):
            in_ring = ring == beam
            if elevation >= 0.0:
                assert not in_ring.any()
                continue
            expected_m = SENSOR_HEIGHT_M / np.sin(-elevation)
            if expected_m > spec.range_m + tol:
                assert not in_ring.any()
            elif expected_m < spec.range_m - tol:
                assert in_ring.sum() == spec.azimuth_steps
                np.testing.assert_allclose(ranges(result)[in_ring], expected_m, atol=tol)
                expected_intensity = REFLECTIVITY[HIT_GROUND] * np.sin(-elevation)
                np.testing.assert_allclose(result.points[in_ring, 3], expected_intensity, atol=1e-6)
    # The default fan has both cases: a shallow beam that falls beyond 70 m, steeper ones within.
    depression = -LidarSpec().elevations_rad
    reach_m = SENSOR_HEIGHT_M / np.sin(depression[depression > 0])
    assert (reach_m > 70.0).any() and (reach_m < 70.0).any()


def test_range_noise_statistics():
    truth = scan()
    noisy = scan(spec=LidarSpec(), seed=3)
    assert len(noisy.points) == len(truth.points)  # no ground ring sits within noise of 70 m
    residual_m = ranges(noisy) - ranges(truth)
    n = len(residual_m)
    assert abs(residual_m.mean()) < 4.0 * NOISE_STD_M / math.sqrt(n)
    assert residual_m.std() == pytest.approx(NOISE_STD_M, rel=0.05)
    # The noise is along the ray: the point's direction does not change.
    cos_angle = np.sum(noisy.points[:, :3] * truth.points[:, :3], axis=1) / (
        ranges(noisy) * ranges(truth)
    )
    np.testing.assert_allclose(cos_angle, 1.0, atol=1e-6)


def test_car_behind_truck_is_occluded():
    truck = (15.0, 0.0, 8.0, 2.5, 3.5, 0.0)
    car = (30.0, 0.0, 4.5, 1.8, 1.5, 0.0)
    hidden = scan(make_boxes(truck, car))
    assert not np.any(hidden.hit_box == 1)
    assert np.any(hidden.hit_box == 0)
    alone = scan(make_boxes(car))
    assert np.sum(alone.hit_box == 0) > 10


def test_car_behind_building_is_occluded():
    car = make_boxes((30.0, 0.0, 4.5, 1.8, 1.5, 0.0))
    building = prisms_from_polygons([rectangle(12.0, -5.0, 18.0, 5.0)], [10.0])
    hidden = scan(car, building)
    assert not np.any(hidden.hit_kind == HIT_VEHICLE)
    assert np.any(hidden.hit_kind == HIT_BUILDING)
    assert np.all(hidden.hit_box[hidden.hit_kind == HIT_BUILDING] == NO_BOX)


def test_street_canyon_blocks_sides_not_street():
    # A street along +x between two 20 m blocks; one car down the street, one behind a block.
    blocks = prisms_from_polygons(
        [rectangle(10.0, 6.0, 50.0, 20.0), rectangle(10.0, -20.0, 50.0, -6.0)], [20.0, 20.0]
    )
    cars = make_boxes((60.0, 0.0, 4.5, 1.8, 1.5, 0.0), (30.0, 25.0, 4.5, 1.8, 1.5, 0.0))
    result = scan(cars, blocks, spec=LidarSpec())
    assert np.sum(result.hit_box == 0) > 3
    assert not np.any(result.hit_box == 1)
    world = world_points(result)
    inside_block = (
        (world[:, 0] > 10.0 + NOISE_TOL_M)
        & (world[:, 0] < 50.0)
        & (np.abs(world[:, 1]) > 6.0 + NOISE_TOL_M)
        & (np.abs(world[:, 1]) < 20.0)
    )
    assert not inside_block.any()
    walls = result.hit_kind == HIT_BUILDING
    on_street_side = np.abs(np.abs(world[walls, 1]) - 6.0) < NOISE_TOL_M
    on_end_facing_sensor = np.abs(world[walls, 0] - 10.0) < NOISE_TOL_M
    assert np.all(on_street_side | on_end_facing_sensor) and on_street_side.any()
    street_ground = (result.hit_kind == HIT_GROUND) & (world[:, 0] > 50.0)
    assert street_ground.any()


def test_roof_seen_from_above():
    # From 15 m the -30..-10 deg beams meet the 10 m roof plane 8.7..28 m away: on the roof.
    footprint_xy = rectangle(10.0, -5.0, 30.0, 5.0)
    building = prisms_from_polygons([footprint_xy], [10.0])
    origin = np.array([0.0, 0.0, 15.0])
    result = scan(prisms=building, origin=origin)
    world = world_points(result, origin)
    roof = (result.hit_kind == HIT_BUILDING) & (np.abs(world[:, 2] - 10.0) < EXACT_TOL_M)
    assert roof.sum() > 50
    np.testing.assert_allclose(
        result.points[roof, 3],
        REFLECTIVITY[HIT_BUILDING] * np.abs(np.sin(elevation_of(result, EXACT)[roof])),
        atol=1e-6,
    )
    footprint = Polygon(footprint_xy).buffer(EXACT_TOL_M)
    assert all(footprint.contains(Point(x, y)) for x, y in world[roof, :2])
    ground = result.hit_kind == HIT_GROUND
    under = Polygon(footprint_xy).buffer(-EXACT_TOL_M)
    assert not any(under.contains(Point(x, y)) for x, y in world[ground, :2])


def test_own_vehicle_is_excluded():
    own = (0.0, 0.0, 4.5, 1.8, 1.5, 0.3)
    other = (12.0, 3.0, 4.5, 1.8, 1.5, 0.0)
    boxes = make_boxes(own, other)
    on_roof = np.array([0.0, 0.0, 1.7])
    assert np.any(scan(boxes, origin=on_roof, yaw=0.3).hit_box == 0)
    excluded = scan(boxes, origin=on_roof, yaw=0.3, exclude_box=0)
    assert not np.any(excluded.hit_box == 0)
    assert np.any(excluded.hit_box == 1)
    # Inside its own box (roof-mounted at the top face) the sensor never sees that box either.
    inside = scan(boxes, origin=np.array([0.0, 0.0, 1.4]), yaw=0.3)
    assert not np.any(inside.hit_box == 0)


def test_rotated_box_hits_stay_in_rotated_footprint():
    x, y, length, width, yaw = 12.0, 5.0, 4.5, 1.8, math.radians(30.0)
    result = scan(make_boxes((x, y, length, width, 1.6, yaw)), spec=LidarSpec())
    world = world_points(result)[result.hit_kind == HIT_VEHICLE]
    assert len(world) > 20
    local = world_to_frame(world, np.array([x, y, 0.0]), yaw)
    assert np.all(np.abs(local[:, 0]) <= length / 2 + NOISE_TOL_M)
    assert np.all(np.abs(local[:, 1]) <= width / 2 + NOISE_TOL_M)
    # The rotation matters: some hits fall outside the unrotated footprint.
    outside_unrotated = (np.abs(world[:, 0] - x) > length / 2 + NOISE_TOL_M) | (
        np.abs(world[:, 1] - y) > width / 2 + NOISE_TOL_M
    )
    assert outside_unrotated.any()


def test_frame_transforms_are_inverse():
    rng = np.random.default_rng(7)
    points = rng.normal(0.0, 20.0, (100, 5)).astype(np.float32)
    origin, yaw = np.array([12.0, -4.0, 2.5]), 2.1
    world = sensor_to_world(points, origin, yaw)
    assert world.dtype == np.float32 and world.shape == points.shape
    np.testing.assert_array_equal(world[:, 3:], points[:, 3:])
    np.testing.assert_allclose(world_to_frame(world, origin, yaw), points, atol=1e-4)
    forward = sensor_to_world(np.array([[1.0, 0.0, 0.0]]), np.array([5.0, 5.0, 1.0]), np.pi / 2)
    np.testing.assert_allclose(forward, [[5.0, 6.0, 1.0]], atol=1e-12)


def test_scan_layout_and_dtypes():
    spec = LidarSpec()
    boxes = make_boxes((10.0, 0.0, 4.0, 2.0, 1.5, 0.0))
    result = scan(boxes, spec=spec)
    assert result.points.dtype == np.float32 and result.points.shape[1] == 5
    assert result.hit_kind.dtype == np.int8 and result.hit_box.dtype == np.int32
    assert len(result.hit_kind) == len(result.hit_box) == len(result.points)
    ring = result.points[:, 4]
    assert np.all((ring >= 0) & (ring < spec.beams)) and np.all(ring == np.round(ring))
    # Ring 0 is the lowest beam: each point's elevation is its ring's.
    elevation = np.arcsin(result.points[:, 2] / ranges(result))
    np.testing.assert_allclose(elevation, elevation_of(result, spec), atol=1e-3)
    assert np.all(np.diff(spec.elevations_rad) > 0)
    assert np.all((result.points[:, 3] >= 0.0) & (result.points[:, 3] <= 1.0))


def test_same_seed_same_points():
    boxes = make_boxes((10.0, 0.0, 4.0, 2.0, 1.5, 0.0), (20.0, -6.0, 4.5, 1.8, 1.5, 0.4))
    building = prisms_from_polygons([rectangle(-20.0, 5.0, -10.0, 15.0)], [12.0])
    first = scan(boxes, building, spec=LidarSpec(), seed=11)
    again = scan(boxes, building, spec=LidarSpec(), seed=11)
    other = scan(boxes, building, spec=LidarSpec(), seed=12)
    np.testing.assert_array_equal(first.points, again.points)
    np.testing.assert_array_equal(first.hit_kind, again.hit_kind)
    assert not np.array_equal(first.points, other.points)


def _reference_first_hit(origin, direction, boxes, polygons, heights, exclude_box):
    """(t, kind, box) of one unit ray's first hit, by scalar 3-D slab tests; t = inf if none."""
    best = (math.inf, None, NO_BOX)
    if direction[2] < 0.0 < origin[2]:
        best = (-origin[2] / direction[2], HIT_GROUND, NO_BOX)
    for i in range(len(boxes.bottom_z_m)):
        if i == exclude_box:
            continue
        c, s = math.cos(boxes.yaw_rad[i]), math.sin(boxes.yaw_rad[i])
        rx, ry = origin[0] - boxes.center_xy_m[i, 0], origin[1] - boxes.center_xy_m[i, 1]
        o = (c * rx + s * ry, -s * rx + c * ry, origin[2] - boxes.bottom_z_m[i])
        d = (
            c * direction[0] + s * direction[1],
            -s * direction[0] + c * direction[1],
            direction[2],
        )
        half = (boxes.length_m[i] / 2, boxes.width_m[i] / 2)
        bounds = ((-half[0], half[0]), (-half[1], half[1]), (0.0, boxes.height_m[i]))
        t_in, t_out = -math.inf, math.inf
        for (lo, hi), ok, dk in zip(bounds, o, d, strict=True):
            if dk == 0.0:
                if not lo <= ok <= hi:
                    t_in, t_out = math.inf, -math.inf
                continue
            t1, t2 = sorted(((lo - ok) / dk, (hi - ok) / dk))
            t_in, t_out = max(t_in, t1), min(t_out, t2)
        if 0.0 < t_in <= t_out and t_in < best[0]:
            best = (t_in, HIT_VEHICLE, i)
    for ring, height in zip(polygons, heights, strict=True):
        for p, q in zip(ring, np.roll(ring, -1, axis=0), strict=True):
            matrix = np.array([[direction[0], p[0] - q[0]], [direction[1], p[1] - q[1]]])
            if abs(np.linalg.det(matrix)) < 1e-12:
                continue
            t, v = np.linalg.solve(matrix, p - origin[:2])
            if t > 0.0 and 0.0 <= v <= 1.0 and 0.0 <= origin[2] + t * direction[2] <= height:
                best = min(best, (t, HIT_BUILDING, NO_BOX), key=lambda h: h[0])
        if direction[2] != 0.0:
            t = (height - origin[2]) / direction[2]
            x, y = origin[0] + t * direction[0], origin[1] + t * direction[1]
            if 0.0 < t < best[0] and Polygon(ring).contains(Point(x, y)):
                best = (t, HIT_BUILDING, NO_BOX)
    return best


@pytest.mark.parametrize(
    "origin, yaw, exclude_box",
    [((0.5, -0.3, SENSOR_HEIGHT_M), 0.7, 0), ((-2.0, 1.0, 12.0), -2.0, None)],
)
def test_matches_brute_force_per_ray(origin, yaw, exclude_box):
    spec = LidarSpec(beams=8, azimuth_steps=180, range_m=40.0, range_noise_std_m=0.0)
    rng = np.random.default_rng(5)
    n = 10
    boxes = BoxSet(
        center_xy_m=rng.uniform(-25.0, 25.0, (n, 2)),
        bottom_z_m=rng.uniform(0.0, 0.5, n),
        length_m=rng.uniform(3.5, 9.0, n),
        width_m=rng.uniform(1.6, 2.6, n),
        height_m=rng.uniform(1.3, 3.5, n),
        yaw_rad=rng.uniform(-np.pi, np.pi, n),
    )
    boxes.center_xy_m[0] = origin[:2]  # box 0 carries the low sensor
    polygons = [
        np.array([[8.0, 8.0], [20.0, 9.0], [18.0, 22.0], [6.0, 15.0]]),
        rectangle(-30.0, -25.0, -12.0, -10.0),
    ]
    heights = [8.0, 25.0]
    prisms: PrismSet = prisms_from_polygons(polygons, heights)
    origin = np.array(origin)
    result = cast(origin, yaw, spec, boxes, prisms, rng, exclude_box=exclude_box)

    got = {}
    azimuth = np.mod(np.arctan2(result.points[:, 1], result.points[:, 0]), 2 * np.pi)
    az_index = np.round(azimuth / (2 * np.pi / spec.azimuth_steps)).astype(int)
    for k in range(len(result.points)):
        key = (int(result.points[k, 4]), int(az_index[k]) % spec.azimuth_steps)
        got[key] = (ranges(result)[k], int(result.hit_kind[k]), int(result.hit_box[k]))
    assert len(got) == len(result.points)

    expected = {}
    for beam, elevation in enumerate(spec.elevations_rad):
        for a, az in enumerate(spec.azimuths_rad):
            world_az = az + yaw
            direction = np.array(
                [
                    math.cos(elevation) * math.cos(world_az),
                    math.cos(elevation) * math.sin(world_az),
                    math.sin(elevation),
                ]
            )
            t, kind, box = _reference_first_hit(
                origin, direction, boxes, polygons, heights, exclude_box
            )
            if t <= spec.range_m:
                expected[(beam, a)] = (t, kind, box)
    assert got.keys() == expected.keys()
    kinds = {kind for _, kind, _ in expected.values()}
    assert kinds == {HIT_GROUND, HIT_VEHICLE, HIT_BUILDING}
    for key, (t, kind, box) in expected.items():
        assert got[key][1:] == (kind, box), key
        assert got[key][0] == pytest.approx(t, abs=EXACT_TOL_M), key


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"beams": 0}, "beams"),
        ({"upper_fov_deg": -40.0}, "lower_fov_deg"),
        ({"range_m": 0.0}, "range_m"),
        ({"range_noise_std_m": -0.1}, "range_noise_std_m"),
    ],
)
def test_spec_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LidarSpec(**kwargs)


def test_bad_scene_input_is_rejected():
    with pytest.raises(ValueError, match="heights"):
        prisms_from_polygons([rectangle(0, 0, 1, 1)], [])
    with pytest.raises(ValueError, match="3"):
        prisms_from_polygons([np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])], [5.0])
    with pytest.raises(ValueError, match="heights_m"):
        prisms_from_polygons([rectangle(0, 0, 1, 1)], [0.0])
    boxes = make_boxes((10.0, 0.0, 4.0, 2.0, 1.5, 0.0))
    with pytest.raises(ValueError, match="exclude_box"):
        scan(boxes, exclude_box=1)
    with pytest.raises(ValueError, match="origin_xyz_m"):
        scan(boxes, origin=np.zeros(2))
    with pytest.raises(ValueError, match="length_m"):
        scan(boxes._replace(length_m=np.zeros(2)))
