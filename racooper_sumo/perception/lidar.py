"""Synthetic spinning LiDAR: first hits of a beam x azimuth ray fan on ground, vehicles, buildings.

The scene is plain arrays in the world frame (ground plane z = 0): oriented vehicle boxes
(`BoxSet`) and extruded building footprints (`PrismSet`, from `prisms_from_polygons`). `cast`
returns one revolution as V2X-Sim / nuScenes ``.pcd.bin`` rows (x, y, z, intensity, ring, float32)
in the sensor frame. DESIGN.md "Perception defaults": 32 beams, +10 to -30 deg, 70 m.

Every ray's direction factors into a horizontal unit vector (its azimuth) and an elevation, so a
ray's horizontal distance `s` fixes its height `z = z_sensor + s tan(elevation)` and its range
`s / cos(elevation)`. The casting uses this: the 2-D tests (box footprints, wall segments) run
once per azimuth x object, only the few azimuth x object pairs that meet are then tested per beam
against the object's height interval, and no array ever has the full rays x objects size.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: `LidarScan.hit_kind` of a point on the ground plane z = 0.
HIT_GROUND = 0
#: `LidarScan.hit_kind` of a point on a vehicle box.
HIT_VEHICLE = 1
#: `LidarScan.hit_kind` of a point on a building wall or roof.
HIT_BUILDING = 2
#: `LidarScan.hit_box` of a point that is not on a vehicle box.
NO_BOX = -1

#: Intensity of a return at normal incidence, per hit kind (index = hit kind) [0..1]. The returned
#: intensity is this times |cos(incidence angle)|: a deterministic stand-in for a real reflectance
#: model, enough to tell the kinds apart and to fill V2X-Sim's intensity column.
REFLECTIVITY = np.array([0.3, 0.6, 0.4])

# Distance along the horizontal [m] below which a surface is the one the ray starts on, not a hit.
_MIN_DISTANCE_M = 1e-6
# Magnitude that replaces an exactly-zero direction component, so slab divisions stay finite.
_TINY = 1e-12


@dataclass(frozen=True)
class LidarSpec:
    """A spinning LiDAR with evenly spaced beams, each fired at `azimuth_steps` azimuths a turn.

    Ring index = beam index; ring 0 is the lowest beam (`lower_fov_deg`) and rings climb to
    `upper_fov_deg`, as the ring column of nuScenes' Velodyne HDL-32E (which V2X-Sim's loader
    layout follows; CARLA's own channel order is the reverse).
    """

    beams: int = 32
    upper_fov_deg: float = 10.0
    lower_fov_deg: float = -30.0
    azimuth_steps: int = 1024  # rays per beam per revolution
    range_m: float = 70.0
    range_noise_std_m: float = 0.02

    def __post_init__(self) -> None:
        if self.beams < 1 or self.azimuth_steps < 1:
            raise ValueError(
                f"beams={self.beams}, azimuth_steps={self.azimuth_steps}: both must be >= 1"
            )
        if not -90.0 < self.lower_fov_deg < self.upper_fov_deg < 90.0:
            raise ValueError(
                f"lower_fov_deg={self.lower_fov_deg}, upper_fov_deg={self.upper_fov_deg}: need "
                "-90 < lower_fov_deg < upper_fov_deg < 90"
            )
        if not self.range_m > 0.0:
            raise ValueError(f"range_m={self.range_m} must be > 0")
        if not self.range_noise_std_m >= 0.0:
            raise ValueError(f"range_noise_std_m={self.range_noise_std_m} must be >= 0")

    @property
    def elevations_rad(self) -> NDArray[np.float64]:
        """Beam elevation above the horizontal [rad]. Shape [beams]; index = ring, 0 = lowest."""
        return np.deg2rad(np.linspace(self.lower_fov_deg, self.upper_fov_deg, self.beams))

    @property
    def azimuths_rad(self) -> NDArray[np.float64]:
        """Ray azimuth, counter-clockwise from the sensor's +x [rad]. Shape [azimuth_steps]."""
        return np.arange(self.azimuth_steps) * (2.0 * np.pi / self.azimuth_steps)


class BoxSet(NamedTuple):
    """Oriented vehicle boxes in the world frame, N of them [m, rad]."""

    center_xy_m: NDArray[np.float64]  # [N, 2] footprint centre
    bottom_z_m: NDArray[np.float64]  # [N] underside height above the ground
    length_m: NDArray[np.float64]  # [N] along the heading
    width_m: NDArray[np.float64]  # [N]
    height_m: NDArray[np.float64]  # [N]
    yaw_rad: NDArray[np.float64]  # [N] heading, counter-clockwise from world +x

    @classmethod
    def empty(cls) -> BoxSet:
        """A scene without vehicles."""
        return cls(np.zeros((0, 2)), *(np.zeros(0) for _ in range(5)))


class PrismSet(NamedTuple):
    """Buildings extruded from the ground: footprints (for roofs) and their edges as walls."""

    segments_m: NDArray[np.float64]  # [S, 2, 2] wall foot, (start, end) x (x, y)
    segment_height_m: NDArray[np.float64]  # [S] height of the wall's building
    polygons_m: tuple[NDArray[np.float64], ...]  # per building [K, 2] footprint, open ring
    heights_m: NDArray[np.float64]  # [buildings]


class LidarScan(NamedTuple):
    """One revolution. Points are ordered by ring, then by azimuth."""

    points: NDArray[np.float32]  # [P, 5] x, y, z [m] sensor frame, intensity [0..1], ring
    hit_kind: NDArray[np.int8]  # [P] HIT_GROUND, HIT_VEHICLE or HIT_BUILDING
    hit_box: NDArray[np.int32]  # [P] index into the BoxSet, NO_BOX off vehicles


def prisms_from_polygons(polygons: list[ArrayLike], heights_m: list[float]) -> PrismSet:
    """Buildings from footprints [K, 2] (world x, y [m], closed or open), heights [m]."""
    if len(polygons) != len(heights_m):
        raise ValueError(
            f"got {len(polygons)} polygons and {len(heights_m)} heights; give one height a polygon"
        )
    rings, segments, segment_heights = [], [], []
    for i, (polygon, height_m) in enumerate(zip(polygons, heights_m, strict=True)):
        ring = np.asarray(polygon, dtype=np.float64)
        if ring.ndim != 2 or ring.shape[1] != 2:
            raise ValueError(f"polygon {i} has shape {ring.shape}; expected [K, 2] (x, y) vertices")
        if len(ring) > 1 and np.array_equal(ring[0], ring[-1]):
            ring = ring[:-1]
        if len(ring) < 3:
            raise ValueError(f"polygon {i} has {len(ring)} distinct vertices; a footprint needs 3")
        if not height_m > 0.0:
            raise ValueError(f"heights_m[{i}]={height_m} must be > 0")
        rings.append(ring)
        segments.append(np.stack([ring, np.roll(ring, -1, axis=0)], axis=1))
        segment_heights.append(np.full(len(ring), float(height_m)))
    return PrismSet(
        segments_m=np.concatenate(segments) if segments else np.zeros((0, 2, 2)),
        segment_height_m=np.concatenate(segment_heights) if segments else np.zeros(0),
        polygons_m=tuple(rings),
        heights_m=np.asarray(heights_m, dtype=np.float64).reshape(-1),
    )


def sensor_to_world(
    points: ArrayLike, origin_xyz_m: ArrayLike, yaw_rad: float
) -> NDArray[np.floating]:
    """Points [P, C >= 3] from a frame at `origin_xyz_m` turned by `yaw_rad` (ccw) to the world.

    Columns past x, y, z (intensity, ring) are kept; the dtype of `points` is kept.
    """
    points = np.asarray(points)
    xyz = points[:, :3].astype(np.float64)
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    world = np.empty_like(xyz)
    world[:, 0] = c * xyz[:, 0] - s * xyz[:, 1]
    world[:, 1] = s * xyz[:, 0] + c * xyz[:, 1]
    world[:, 2] = xyz[:, 2]
    out = points.copy()
    out[:, :3] = world + np.asarray(origin_xyz_m, dtype=np.float64)
    return out


def world_to_frame(
    points_xyz: ArrayLike, origin_xyz: ArrayLike, yaw: float
) -> NDArray[np.floating]:
    """World points [P, C >= 3] into a frame at `origin_xyz` [m] turned by `yaw` [rad] (ccw).

    Inverse of `sensor_to_world`; a CAV scan goes to the RSU frame as
    ``world_to_frame(sensor_to_world(p, cav_origin, cav_yaw), rsu_origin, rsu_yaw)``.
    """
    points = np.asarray(points_xyz)
    rel = points[:, :3].astype(np.float64) - np.asarray(origin_xyz, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    out = points.copy()
    out[:, 0] = c * rel[:, 0] + s * rel[:, 1]
    out[:, 1] = -s * rel[:, 0] + c * rel[:, 1]
    out[:, 2] = rel[:, 2]
    return out


class _Fan(NamedTuple):
    """The rays of one revolution in the world frame, as azimuth x beam factors."""

    heading: NDArray[np.float64]  # [A, 2] horizontal unit direction per azimuth
    sin_elevation: NDArray[np.float64]  # [E]
    cos_elevation: NDArray[np.float64]  # [E]
    tan_elevation: NDArray[np.float64]  # [E] height gained per metre along the horizontal
    max_distance_2d_m: NDArray[np.float64]  # [E] horizontal reach of each beam


class _Hits(NamedTuple):
    """Candidate hits, one row each: which ray, how far along the horizontal, what was hit."""

    beam: NDArray[np.intp]
    azimuth: NDArray[np.intp]
    distance_2d_m: NDArray[np.float64]
    cos_incidence: NDArray[np.float64]
    box: NDArray[np.intp]


def _nonzero_safe(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """`values` with exact zeros replaced by a tiny magnitude, so 1/values is finite and signed."""
    return np.where(np.abs(values) < _TINY, np.copysign(_TINY, values), values)


def _slab(
    origin: NDArray[np.float64], direction: NDArray[np.float64], low: ArrayLike, high: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Entry and exit parameters of the ray `origin + t direction` through `low <= x <= high`."""
    inverse = 1.0 / _nonzero_safe(direction)
    t_low = (low - origin) * inverse
    t_high = (high - origin) * inverse
    return np.minimum(t_low, t_high), np.maximum(t_low, t_high)


def _box_hits(
    origin: NDArray[np.float64], fan: _Fan, boxes: BoxSet, candidates: NDArray[np.intp]
) -> _Hits:
    """Front-face hits on the candidate boxes (slab test in each box's frame, origin outside)."""
    heading = fan.heading
    center = boxes.center_xy_m[candidates]
    cos_yaw = np.cos(boxes.yaw_rad[candidates])
    sin_yaw = np.sin(boxes.yaw_rad[candidates])
    half_length = 0.5 * boxes.length_m[candidates]
    half_width = 0.5 * boxes.width_m[candidates]
    rel = origin[:2] - center
    origin_x = cos_yaw * rel[:, 0] + sin_yaw * rel[:, 1]  # [B] sensor in each box's frame
    origin_y = -sin_yaw * rel[:, 0] + cos_yaw * rel[:, 1]
    heading_x = heading[:, :1] * cos_yaw + heading[:, 1:] * sin_yaw  # [A, B]
    heading_y = -heading[:, :1] * sin_yaw + heading[:, 1:] * cos_yaw
    x_in, x_out = _slab(origin_x, heading_x, -half_length, half_length)
    y_in, y_out = _slab(origin_y, heading_y, -half_width, half_width)
    foot_in = np.maximum(x_in, y_in)  # along the horizontal, footprint entry and exit
    foot_out = np.minimum(x_out, y_out)
    az, pair_box = np.nonzero((foot_out >= foot_in) & (foot_out > _MIN_DISTANCE_M))
    foot_in, foot_out = foot_in[az, pair_box], foot_out[az, pair_box]
    side_cos = np.where(
        x_in[az, pair_box] >= y_in[az, pair_box],
        np.abs(heading_x[az, pair_box]),
        np.abs(heading_y[az, pair_box]),
    )
    bottom = boxes.bottom_z_m[candidates][pair_box]
    top = bottom + boxes.height_m[candidates][pair_box]
    # Height along the horizontal is z0 + s tan(e): the height slab in s, per beam x pair.
    z_in, z_out = _slab(origin[2], fan.tan_elevation[:, None], bottom, top)
    hit_in = np.maximum(foot_in, z_in)
    hit = (hit_in <= np.minimum(foot_out, z_out)) & (hit_in > _MIN_DISTANCE_M)
    beam, pair = np.nonzero(hit)
    through_top_or_bottom = z_in[beam, pair] > foot_in[pair]
    cos_incidence = np.where(
        through_top_or_bottom,
        np.abs(fan.sin_elevation[beam]),
        fan.cos_elevation[beam] * side_cos[pair],
    )
    return _Hits(beam, az[pair], hit_in[beam, pair], cos_incidence, candidates[pair_box[pair]])


def _wall_hits(origin: NDArray[np.float64], fan: _Fan, prisms: PrismSet) -> _Hits:
    """Hits on building walls: 2-D ray/segment crossing whose height lies in [0, wall height]."""
    heading = fan.heading
    start = prisms.segments_m[:, 0]
    edge = prisms.segments_m[:, 1] - start  # [S, 2]
    rel = start - origin[:2]
    denom = heading[:, :1] * edge[:, 1] - heading[:, 1:] * edge[:, 0]  # [A, S] heading x edge
    safe = _nonzero_safe(denom)
    along_ray = (rel[:, 0] * edge[:, 1] - rel[:, 1] * edge[:, 0]) / safe
    along_edge = (rel[:, 0] * heading[:, 1:] - rel[:, 1] * heading[:, :1]) / safe
    crosses = (
        (np.abs(denom) >= _TINY)
        & (along_ray > _MIN_DISTANCE_M)
        & (along_edge >= 0.0)
        & (along_edge <= 1.0)
    )
    az, segment = np.nonzero(crosses)
    distance = along_ray[az, segment]
    z = origin[2] + distance * fan.tan_elevation[:, None]  # [E, pairs]
    beam, pair = np.nonzero((z >= 0.0) & (z <= prisms.segment_height_m[segment]))
    side_cos = np.abs(denom[az, segment]) / np.linalg.norm(edge[segment], axis=1)
    return _Hits(
        beam,
        az[pair],
        distance[pair],
        fan.cos_elevation[beam] * side_cos[pair],
        np.full(len(beam), NO_BOX, dtype=np.intp),
    )


def _inside_polygon(xy: NDArray[np.float64], ring: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Even-odd point-in-polygon for points [P, 2] against an open ring [K, 2]."""
    x0, y0 = ring[:, 0], ring[:, 1]
    x1, y1 = np.roll(ring[:, 0], -1), np.roll(ring[:, 1], -1)
    px, py = xy[:, :1], xy[:, 1:]
    straddles = (y0 > py) != (y1 > py)  # [P, K]
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
    return np.count_nonzero(straddles & (px < x_cross), axis=1) % 2 == 1


def _roof_hits(origin: NDArray[np.float64], fan: _Fan, prisms: PrismSet) -> list[_Hits]:
    """Hits on roofs seen from above, one `_Hits` per building below the sensor.

    A roof is only tested from above: a ray from a sensor outside a building meets a wall before
    it could reach the roof's underside.
    """
    hits = []
    for ring, height_m in zip(prisms.polygons_m, prisms.heights_m, strict=True):
        if origin[2] <= height_m:
            continue
        with np.errstate(divide="ignore"):
            distance = np.where(
                fan.tan_elevation < 0.0, (height_m - origin[2]) / fan.tan_elevation, np.inf
            )
        beams = np.flatnonzero(distance <= fan.max_distance_2d_m)
        if len(beams) == 0:
            continue
        xy = origin[:2] + distance[beams, None, None] * fan.heading  # [beams, A, 2]
        low, high = ring.min(axis=0), ring.max(axis=0)
        near = np.all((xy >= low) & (xy <= high), axis=2)
        beam_i, az = np.nonzero(near)
        inside = _inside_polygon(xy[beam_i, az], ring)
        beam = beams[beam_i[inside]]
        hits.append(
            _Hits(
                beam,
                az[inside],
                distance[beam],
                np.abs(fan.sin_elevation[beam]),
                np.full(len(beam), NO_BOX, dtype=np.intp),
            )
        )
    return hits


def _check_boxes(boxes: BoxSet) -> None:
    n = len(boxes.bottom_z_m)
    if np.shape(boxes.center_xy_m) != (n, 2):
        raise ValueError(
            f"boxes.center_xy_m has shape {np.shape(boxes.center_xy_m)}; expected ({n}, 2) "
            "to match boxes.bottom_z_m"
        )
    for name in ("length_m", "width_m", "height_m", "yaw_rad"):
        if np.shape(getattr(boxes, name)) != (n,):
            raise ValueError(
                f"boxes.{name} has shape {np.shape(getattr(boxes, name))}; expected ({n},)"
            )


def cast(
    origin_xyz_m: ArrayLike,
    yaw_rad: float,
    spec: LidarSpec,
    boxes: BoxSet,
    prisms: PrismSet,
    rng: np.random.Generator,
    exclude_box: int | None = None,
) -> LidarScan:
    """One revolution of `spec` from a sensor at `origin_xyz_m` (world [m]) facing `yaw_rad`.

    Each ray returns its first hit among the ground, the boxes (except `exclude_box`, the
    sensor's own vehicle; a box that contains the sensor is not seen either), the building walls
    and roofs; a ray with nothing within `spec.range_m` returns no point. The range gets Gaussian
    noise of std `spec.range_noise_std_m` along the ray (one draw per hit, from `rng`); a return
    pushed past `range_m` is dropped. Intensity is `REFLECTIVITY[kind] * |cos incidence|`.
    """
    origin = np.asarray(origin_xyz_m, dtype=np.float64)
    if origin.shape != (3,) or not np.all(np.isfinite(origin)):
        raise ValueError(f"origin_xyz_m={origin_xyz_m!r}: expected 3 finite numbers (x, y, z) [m]")
    _check_boxes(boxes)
    n_boxes = len(boxes.bottom_z_m)
    if exclude_box is not None and not 0 <= exclude_box < n_boxes:
        raise ValueError(f"exclude_box={exclude_box} is not a box index in [0, {n_boxes})")

    elevation = spec.elevations_rad
    azimuth = spec.azimuths_rad
    heading_rad = azimuth + yaw_rad
    fan = _Fan(
        heading=np.stack([np.cos(heading_rad), np.sin(heading_rad)], axis=1),
        sin_elevation=np.sin(elevation),
        cos_elevation=np.cos(elevation),
        tan_elevation=np.tan(elevation),
        max_distance_2d_m=spec.range_m * np.cos(elevation),
    )
    n_beams, n_az = len(elevation), len(azimuth)

    # The ground plane is the same distance away at every azimuth of a beam.
    with np.errstate(divide="ignore"):
        ground = np.where(
            (fan.tan_elevation < 0.0) & (origin[2] > 0.0), -origin[2] / fan.tan_elevation, np.inf
        )
    distance = np.repeat(ground[:, None], n_az, axis=1).ravel()  # [E * A] best so far
    kind = np.full(distance.shape, HIT_GROUND, dtype=np.int8)
    box = np.full(distance.shape, NO_BOX, dtype=np.int32)
    cos_incidence = np.repeat(np.abs(fan.sin_elevation)[:, None], n_az, axis=1).ravel()

    # Boxes whose footprint cannot come within reach are left out before any per-ray work.
    reach = np.hypot(boxes.length_m, boxes.width_m) / 2 + fan.max_distance_2d_m.max()
    near = np.hypot(*(boxes.center_xy_m - origin[:2]).T) <= reach
    if exclude_box is not None:
        near[exclude_box] = False
    candidate_sets = [
        (HIT_VEHICLE, _box_hits(origin, fan, boxes, np.flatnonzero(near))),
        (HIT_BUILDING, _wall_hits(origin, fan, prisms)),
    ] + [(HIT_BUILDING, hits) for hits in _roof_hits(origin, fan, prisms)]
    for hit_kind, hits in candidate_sets:
        ray = hits.beam * n_az + hits.azimuth
        # Nearest candidate per ray: sort by (ray, distance) and keep each ray's first row.
        order = np.lexsort((hits.distance_2d_m, ray))
        first = np.ones(len(order), dtype=bool)
        first[1:] = ray[order][1:] != ray[order][:-1]
        pick = order[first]
        closer = pick[hits.distance_2d_m[pick] < distance[ray[pick]]]
        target = ray[closer]
        distance[target] = hits.distance_2d_m[closer]
        kind[target] = hit_kind
        box[target] = hits.box[closer]
        cos_incidence[target] = hits.cos_incidence[closer]

    beam_of_ray = np.repeat(np.arange(n_beams), n_az)
    az_of_ray = np.tile(np.arange(n_az), n_beams)
    range_m = distance / fan.cos_elevation[beam_of_ray]
    returned = np.flatnonzero(range_m <= spec.range_m)
    noisy_m = range_m[returned] + rng.normal(0.0, spec.range_noise_std_m, size=len(returned))
    kept = (noisy_m > 0.0) & (noisy_m <= spec.range_m)
    returned, noisy_m = returned[kept], noisy_m[kept]

    beam_i, az_i = beam_of_ray[returned], az_of_ray[returned]
    horizontal_m = noisy_m * fan.cos_elevation[beam_i]
    points = np.empty((len(returned), 5), dtype=np.float32)
    points[:, 0] = horizontal_m * np.cos(azimuth[az_i])
    points[:, 1] = horizontal_m * np.sin(azimuth[az_i])
    points[:, 2] = noisy_m * fan.sin_elevation[beam_i]
    points[:, 3] = np.clip(REFLECTIVITY[kind[returned]] * cos_incidence[returned], 0.0, 1.0)
    points[:, 4] = beam_i
    return LidarScan(points, kind[returned], box[returned])
