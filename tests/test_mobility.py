"""SUMO mobility: traffic demand, snapshots, kinematics, seeding and CAV selection."""

import dataclasses
import math
import re
import xml.etree.ElementTree as ET

import libsumo
import numpy as np
import pytest

import racooper_sumo.mobility as mobility
from racooper_sumo.config import TrafficConfig
from racooper_sumo.mobility import (
    VEHICLE_TYPES,
    SumoMobility,
    VehicleSnapshot,
    heading_from_sumo_angle,
    select_cavs,
    sumo_seed_of,
    write_routes,
)
from racooper_sumo.scenario import ScenarioError, load_scenario

PERIOD_S = 0.2
SHORT_WARMUP_S = 30.0
POSITION_TOL_M = 1e-4  # SUMO rounds positions internally
CURVE_REL_TOL = 0.05  # chord vs arc of a turning vehicle's front over one period
CURVE_ABS_TOL_M = 0.02


def traffic(**changes) -> TrafficConfig:
    return dataclasses.replace(TrafficConfig(warmup_s=SHORT_WARMUP_S), **changes)


def run_periods(net, config: TrafficConfig, num_periods: int, seed: int = 0):
    with SumoMobility(net, config, PERIOD_S, seed=seed) as sim:
        return [sim.step_period() for _ in range(num_periods)]


def make_snapshot(ids, xy) -> VehicleSnapshot:
    n = len(ids)
    xy = np.asarray(xy, dtype=np.float64).reshape(n, 2)
    ones = np.ones(n)
    return VehicleSnapshot(
        time_s=0.0, ids=np.array(ids, dtype=str), x_m=xy[:, 0], y_m=xy[:, 1],
        heading_rad=0 * ones, speed_mps=0 * ones, length_m=4.5 * ones, width_m=1.8 * ones,
        height_m=1.5 * ones, vtype=np.array(["car"] * n, dtype=str),
    )  # fmt: skip


# --- CAV selection -------------------------------------------------------------------------


def test_select_cavs_pads_an_empty_scene():
    sel = select_cavs(make_snapshot([], []), (0.0, 0.0), num_cavs=4, range_m=100.0)
    assert sel.indices.tolist() == [-1, -1, -1, -1]
    assert sel.mask.tolist() == [False] * 4
    assert sel.ids.tolist() == [""] * 4


def test_select_cavs_pads_two_vehicles():
    snap = make_snapshot(["a", "b"], [(30.0, 0.0), (0.0, -10.0)])
    sel = select_cavs(snap, (0.0, 0.0), num_cavs=4, range_m=100.0)
    assert sel.indices.tolist() == [1, 0, -1, -1]
    assert sel.mask.tolist() == [True, True, False, False]
    assert sel.ids.tolist() == ["b", "a", "", ""]


def test_select_cavs_nearest_in_range_ties_by_id():
    ids = ["far", "z", "y", "mid", "out"]
    xy = [(90.0, 0.0), (5.0, 0.0), (0.0, 5.0), (43.0, 35.0), (150.0, 0.0)]
    snap = make_snapshot(ids, xy)
    sel = select_cavs(snap, (10.0, 5.0), num_cavs=3, range_m=100.0)
    # Distances from (10, 5): z 7.07, y 10, mid 43.9, far 80.2, out 140.1 (out of range).
    assert sel.ids.tolist() == ["z", "y", "mid"]
    tie = make_snapshot(["b", "a", "c"], [(0.0, 10.0), (10.0, 0.0), (0.0, -10.0)])
    assert select_cavs(tie, (0.0, 0.0), 2, 50.0).ids.tolist() == ["a", "b"]
    all_in = select_cavs(snap, (0.0, 0.0), 10, 100.0)
    assert all_in.mask.sum() == 4 and "out" not in all_in.ids.tolist()
    with pytest.raises(ValueError, match="num_cavs"):
        select_cavs(snap, (0.0, 0.0), -1, 100.0)


def test_heading_from_sumo_angle():
    angle_deg = np.array([0.0, 90.0, 180.0, 270.0, 45.0, 359.0])
    expected = np.array([np.pi / 2, 0.0, -np.pi / 2, np.pi, np.pi / 4, np.pi / 2 + np.radians(1)])
    assert np.allclose(heading_from_sumo_angle(angle_deg), expected)


# --- route file ----------------------------------------------------------------------------


def test_write_routes_rates_shares_and_types(bundled_net, tmp_path):
    config = traffic(density_veh_per_h=720.0, turn_left_share=0.2, turn_right_share=0.3,
                     truck_share=0.1, bus_share=0.05, max_speed_kmh=18.0)  # fmt: skip
    info = load_scenario(bundled_net)
    root = ET.parse(write_routes(tmp_path / "r.rou.xml", config, info, 100.0)).getroot()
    types = {t.get("id"): t for t in root.iter("vType")}
    assert set(types) == set(VEHICLE_TYPES)
    assert {k: float(t.get("probability")) for k, t in types.items()} == pytest.approx(
        {"car": 0.85, "truck": 0.1, "bus": 0.05}
    )
    for name, t in types.items():
        assert float(t.get("maxSpeed")) == pytest.approx(5.0, abs=1e-6)
        assert float(t.get("length")) == VEHICLE_TYPES[name].length_m
        mean, dev, low, high = map(float, re.fullmatch(r"normc\((.*)\)", t.get("speedFactor"))
                                   .group(1).split(","))  # fmt: skip
        assert high <= 1.0 and low > 0
    routes = {r.get("id"): r.get("edges").split() for r in root.iter("route")}
    turn = {(m.from_edge, m.to_edge): m.turn for m in info.movements}
    rate_by_approach = {}
    for flow in root.iter("flow"):
        from_edge, to_edge = routes[flow.get("route")]
        rate = float(re.fullmatch(r"exp\((.*)\)", flow.get("period")).group(1))
        share = {"left": 0.2, "right": 0.3, "straight": 0.5}[turn[(from_edge, to_edge)]]
        assert rate == pytest.approx(720.0 / 3600.0 * share)
        rate_by_approach[from_edge] = rate_by_approach.get(from_edge, 0.0) + rate
        assert flow.get("departLane") == "best" and flow.get("type") == "mixed"
        assert float(flow.get("end")) == 100.0
    assert rate_by_approach == pytest.approx({e: 0.2 for e in info.incoming_edges})


# --- simulation ----------------------------------------------------------------------------


def test_higher_density_gives_more_vehicles(bundled_net):
    def mean_count(density):
        snaps = run_periods(bundled_net, traffic(density_veh_per_h=density, warmup_s=60.0), 50)
        return np.mean([s.num_vehicles for s in snaps])

    low, high = mean_count(200.0), mean_count(1200.0)
    assert low > 0
    assert high > 2.5 * low


def test_speeds_respect_the_cap(bundled_net):
    config = traffic(max_speed_kmh=15.0)
    snaps = run_periods(bundled_net, config, 100)
    speeds = np.concatenate([s.speed_mps for s in snaps])
    assert speeds.size > 100
    assert speeds.max() <= 15.0 / 3.6 + 1e-6
    assert speeds.max() > 0.8 * 15.0 / 3.6  # and the vehicles do drive near it


def test_snapshot_arrays_and_body_centre(bundled_net):
    config = traffic()
    with SumoMobility(bundled_net, config, PERIOD_S, seed=3) as sim:
        assert sim.rsu_xy_m == pytest.approx((0.0, 0.0))
        assert sim.time_s == pytest.approx(SHORT_WARMUP_S)
        snap = sim.step_period()
        assert snap.time_s == pytest.approx(SHORT_WARMUP_S + PERIOD_S)
        n = snap.num_vehicles
        assert n > 5
        for name in ("x_m", "y_m", "heading_rad", "speed_mps", "length_m", "width_m", "height_m"):
            arr = getattr(snap, name)
            assert arr.dtype == np.float64 and arr.shape == (n,), name
        assert snap.ids.shape == (n,) and snap.vtype.shape == (n,)
        assert np.all((snap.heading_rad > -np.pi) & (snap.heading_rad <= np.pi))
        for vtype, length_m, width_m, height_m in zip(
            snap.vtype, snap.length_m, snap.width_m, snap.height_m, strict=True
        ):
            assert (length_m, width_m, height_m) == VEHICLE_TYPES[vtype][:3]
        # SUMO's position is the front bumper: on the eastbound west approach (heading 0)
        # the centre lies half a length behind it, on the same lane centre line.
        east = np.flatnonzero(np.abs(snap.heading_rad) < 1e-9)
        assert east.size > 0
        for i in east:
            front_x, front_y = libsumo.vehicle.getPosition(str(snap.ids[i]))
            assert snap.x_m[i] == pytest.approx(front_x - snap.length_m[i] / 2)
            assert snap.y_m[i] == pytest.approx(front_y)


def test_displacement_matches_speed_times_period(bundled_net):
    """SUMO's Krauss model with Euler update moves a vehicle by its new speed:
    x(t+1) - x(t) = v(t+1) * dt. Straight on: along the heading (a lane change adds a
    sideways jump); in a turn: the front bumper's chord, within the arc tolerance."""
    snaps = run_periods(bundled_net, traffic(), 150, seed=1)
    straight_err, curve_err, num_curved = [], [], 0
    for prev, cur in zip(snaps[:-1], snaps[1:], strict=True):
        index = {v: i for i, v in enumerate(prev.ids)}
        for j, vid in enumerate(cur.ids):
            i = index.get(vid)
            if i is None:
                continue
            h0, h1 = prev.heading_rad[i], cur.heading_rad[j]
            step_m = cur.speed_mps[j] * PERIOD_S
            d = np.array([cur.x_m[j] - prev.x_m[i], cur.y_m[j] - prev.y_m[i]])
            if h0 == h1:
                straight_err.append(d @ [math.cos(h0), math.sin(h0)] - step_m)
            else:
                half = cur.length_m[j] / 2
                front_d = d + half * np.array([math.cos(h1) - math.cos(h0),
                                               math.sin(h1) - math.sin(h0)])  # fmt: skip
                curve_err.append(abs(np.linalg.norm(front_d) - step_m) - CURVE_REL_TOL * step_m)
                num_curved += 1
    assert len(straight_err) > 1000 and num_curved > 10
    assert np.max(np.abs(straight_err)) < POSITION_TOL_M
    assert np.max(curve_err) < CURVE_ABS_TOL_M


def test_same_seed_same_snapshots_other_seed_differs(bundled_net):
    config = traffic(warmup_s=20.0)
    a = run_periods(bundled_net, config, 30, seed=7)
    b = run_periods(bundled_net, config, 30, seed=7)
    c = run_periods(bundled_net, config, 30, seed=8)
    for sa, sb in zip(a, b, strict=True):
        for name in VehicleSnapshot._fields:
            assert np.array_equal(getattr(sa, name), getattr(sb, name)), name

    def same(x, y):
        return all(
            np.array_equal(getattr(sx, f), getattr(sy, f))
            for sx, sy in zip(x, y, strict=True)
            for f in VehicleSnapshot._fields
        )

    assert not same(a, c)


def test_vehicles_turn_left_and_right(bundled_net):
    """Each vehicle's heading from first to last sighting: +pi/2 is a left turn, -pi/2 right."""
    snaps = run_periods(bundled_net, traffic(warmup_s=10.0), 750, seed=2)
    first, last = {}, {}
    for snap in snaps:
        for vid, h in zip(snap.ids, snap.heading_rad, strict=True):
            first.setdefault(vid, h)
            last[vid] = h
    turn = np.array([last[v] - first[v] for v in first])
    turn = np.pi - np.mod(np.pi - turn, 2 * np.pi)
    assert np.sum(np.abs(turn - np.pi / 2) < 0.1) >= 3
    assert np.sum(np.abs(turn + np.pi / 2) < 0.1) >= 3
    assert np.sum(np.abs(turn) < 0.1) >= 3


def test_one_simulation_per_process(bundled_net):
    first = SumoMobility(bundled_net, traffic(warmup_s=0.0), PERIOD_S, seed=0)
    second = SumoMobility(bundled_net, traffic(warmup_s=0.0), PERIOD_S, seed=1)
    with first:
        with pytest.raises(RuntimeError, match="one simulation per process"):
            second.start()
    assert not libsumo.simulation.isLoaded()
    with second:
        second.step_period()
    with pytest.raises(RuntimeError, match="not started"):
        second.step_period()


def test_warmup_rounds_to_whole_periods(bundled_net):
    with SumoMobility(bundled_net, traffic(warmup_s=1.05), PERIOD_S, seed=0) as sim:
        assert sim.warmup_steps == 5
        assert sim.time_s == pytest.approx(1.0)


def test_sumo_runs_the_warmup_scaled_to_the_speed_cap(bundled_net):
    """At 6.25 km/h, a quarter of the 25 km/h reference, the warm-up lasts sqrt(4) = 2 times
    ``warmup_s``: 2 s of simulated time for warmup_s = 1, ten 200 ms periods."""
    slow = traffic(warmup_s=1.0, max_speed_kmh=6.25)
    with SumoMobility(bundled_net, slow, PERIOD_S, seed=0) as sim:
        assert sim.time_s == pytest.approx(1.0 * (25.0 / 6.25) ** 0.5)
        assert libsumo.simulation.getTime() == pytest.approx(2.0)


def test_sub_period_sumo_steps_give_the_same_scenes_for_every_period(bundled_net):
    """With SUMO at 10 ms steps the period only sets how far `step_period` goes: runs with 150
    and 200 ms periods reach identical snapshots at the same simulated times."""
    config = traffic(sumo_step_ms=10)
    snaps = {}
    for period_s in (0.15, 0.2):
        with SumoMobility(bundled_net, config, period_s, seed=3) as sim:
            assert sim.step_s == pytest.approx(0.01)
            first = sim.step_period()
            assert first.time_s == pytest.approx(SHORT_WARMUP_S + period_s)
            snaps[period_s] = sim.advance(2.0 - period_s)
    a, b = snaps[0.15], snaps[0.2]
    assert a.time_s == pytest.approx(SHORT_WARMUP_S + 2.0) == b.time_s
    assert a.num_vehicles > 0
    assert a.ids.tolist() == b.ids.tolist()
    np.testing.assert_array_equal(a.x_m, b.x_m)
    np.testing.assert_array_equal(a.speed_mps, b.speed_mps)


def test_sumo_step_must_divide_the_period_and_advances_whole_steps(bundled_net):
    with pytest.raises(ValueError, match="sumo_step_ms=30 must divide the period"):
        SumoMobility(bundled_net, traffic(sumo_step_ms=30), PERIOD_S, seed=0)
    with SumoMobility(bundled_net, traffic(warmup_s=0.0), PERIOD_S, seed=0) as sim:
        assert sim.advance(0.0).time_s == 0.0
        with pytest.raises(ValueError, match="whole number of SUMO steps"):
            sim.advance(0.3)
        assert sim.advance(0.4).time_s == pytest.approx(0.4)


def test_bad_inputs_are_refused(bundled_net, tmp_path):
    missing = tmp_path / "missing.net.xml"
    with pytest.raises(ScenarioError, match=str(missing)):
        SumoMobility(missing, traffic(), PERIOD_S, seed=0)
    broken = tmp_path / "broken.net.xml"
    broken.write_text(bundled_net.read_text()[:5000])
    with pytest.raises(ScenarioError, match=str(broken)):
        SumoMobility(broken, traffic(), PERIOD_S, seed=0)
    bad_poly = tmp_path / "bad.poly.xml"
    bad_poly.write_text("<additional><poly")
    with pytest.raises(ScenarioError, match=str(bad_poly)):
        SumoMobility(bundled_net, traffic(), PERIOD_S, seed=0, buildings_path=bad_poly)
    with pytest.raises(ValueError, match="whole number of milliseconds"):
        SumoMobility(bundled_net, traffic(), 0.0005, seed=0)


def test_sumo_load_failure_names_the_file(bundled_net, tmp_path, monkeypatch):
    """A route file SUMO cannot read is reported with its path, and libsumo is left closed."""

    def broken_routes(path, *args, **kwargs):
        path.write_text("<routes><flow id=")
        return path

    monkeypatch.setattr(mobility, "write_routes", broken_routes)
    sim = SumoMobility(bundled_net, traffic(), PERIOD_S, seed=0, work_dir=tmp_path)
    with pytest.raises(ScenarioError, match=re.escape(str(tmp_path / "traffic.rou.xml"))):
        sim.start()
    assert not libsumo.simulation.isLoaded()
    monkeypatch.undo()
    with sim:  # the instance is usable once the routes are fine
        assert sim.step_period().time_s > 0


def test_work_dir_keeps_the_routes(bundled_net, tmp_path):
    with SumoMobility(bundled_net, traffic(warmup_s=0.0), PERIOD_S, seed=0, work_dir=tmp_path):
        pass
    assert (tmp_path / "traffic.rou.xml").is_file()


def test_empty_network_and_seed_sequence(bundled_net):
    """At t = 0 nothing has departed: an empty snapshot, and CAV slots all padded. A
    SeedSequence seeds like the int it was built from."""
    seed_sequence = np.random.SeedSequence(5)
    with SumoMobility(bundled_net, traffic(warmup_s=0.0), PERIOD_S, seed=seed_sequence) as sim:
        assert sim.sumo_seed == SumoMobility(bundled_net, traffic(), PERIOD_S, seed=5).sumo_seed
        snap = sim.snapshot()
        assert snap.num_vehicles == 0 and snap.x_m.shape == (0,) and snap.ids.shape == (0,)
        sel = select_cavs(snap, sim.rsu_xy_m, num_cavs=4, range_m=100.0)
        assert not sel.mask.any() and sel.indices.tolist() == [-1] * 4


def test_sumo_seed_of_is_the_first_word_mod_2_31_minus_1():
    """Every SUMO run's --seed: an int and the SeedSequence built from it give the same, SUMO's
    positive int range, and the value the recordings' provenance lists (hand formula)."""
    word = int(np.random.SeedSequence(7).generate_state(1, dtype=np.uint32)[0])
    assert sumo_seed_of(7) == sumo_seed_of(np.random.SeedSequence(7)) == word % (2**31 - 1)
    seeds = [sumo_seed_of(s) for s in range(200)]
    assert all(0 <= s < 2**31 - 1 for s in seeds) and len(set(seeds)) == 200
