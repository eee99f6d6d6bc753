"""The bundled grid: its net is its sources', it has nine crossings 200 m apart, buildings at
their corners, and its traffic reaches every road while the intersection keeps its routes."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from racooper_sumo.config import TrafficConfig
from racooper_sumo.demand import movement_rates_per_s, route_rates_per_s
from racooper_sumo.mobility import write_routes
from racooper_sumo.scenario import (
    BUNDLED_NET,
    ScenarioError,
    build_net,
    load_scenario,
    rsu_junction_ids,
)

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"


def test_grid_rebuilds_from_its_sources(tmp_path):
    rebuilt = build_net(GRID_NET.parent, tmp_path / "grid.net.xml")

    def body(path):
        return path.read_text().split("-->", 1)[1]

    assert body(rebuilt) == body(GRID_NET)


def test_grid_crossings_spacing_and_buildings():
    ids = rsu_junction_ids(GRID_NET, "all")
    assert ids == ("C", "E", "N", "NE", "NW", "S", "SE", "SW", "W")
    xy = np.array([load_scenario(GRID_NET, rsu_junction=j).rsu_xy_m for j in ids])
    assert sorted(set(xy[:, 0])) == [-200.0, 0.0, 200.0]
    assert sorted(set(xy[:, 1])) == [-200.0, 0.0, 200.0]
    scenario = load_scenario(GRID_NET)
    assert scenario.junction_id == "C" and len(scenario.crossing_movements) == 9
    assert len(scenario.buildings) == 36
    # One building in each quadrant around every crossing, clear of the carriageways.
    for x_m, y_m in xy:
        quadrants = set()
        for b in scenario.buildings:
            centre = b.polygon_xy_m.mean(axis=0) - (x_m, y_m)
            if np.all(np.abs(centre) < 100):
                quadrants.add((np.sign(centre[0]), np.sign(centre[1])))
                assert np.all(np.abs(b.polygon_xy_m - (x_m, y_m)).min(axis=0) >= 10.0 - 1e-9)
        assert len(quadrants) == 4


def test_rsu_junction_lists_are_checked():
    assert rsu_junction_ids(GRID_NET, "") == ("C",)
    assert rsu_junction_ids(GRID_NET, "N, C") == ("N", "C")
    assert rsu_junction_ids(BUNDLED_NET, "all") == ("C",)  # one crossing: one RSU
    with pytest.raises(ScenarioError, match="--rsu-junction C,C: junction C given twice"):
        rsu_junction_ids(GRID_NET, "C,C")
    with pytest.raises(ScenarioError, match="--rsu-junction nope: no such junction"):
        rsu_junction_ids(GRID_NET, "C,nope")
    with pytest.raises(ScenarioError, match="an empty junction id"):
        rsu_junction_ids(GRID_NET, "C,,N")


def test_intersection_keeps_its_movements_as_routes():
    traffic = TrafficConfig()
    scenario = load_scenario(BUNDLED_NET)
    routes = route_rates_per_s(traffic, scenario)
    movements = movement_rates_per_s(traffic, scenario)
    assert list(routes.items()) == list(movements.items())  # same routes, rates, order


def test_grid_traffic_reaches_every_road(tmp_path):
    traffic = TrafficConfig(density_veh_per_h=600.0)
    scenario = load_scenario(GRID_NET)
    routes = route_rates_per_s(traffic, scenario)
    per_edge_veh_per_h = defaultdict(float)
    per_entry_veh_per_h = defaultdict(float)
    movements = {
        (m.from_edge, m.to_edge) for ms in scenario.crossing_movements.values() for m in ms
    }
    for edges, rate_per_s in routes.items():
        per_entry_veh_per_h[edges[0]] += 3600 * rate_per_s
        for a, b in zip(edges, edges[1:], strict=False):
            assert (a, b) in movements  # every hop is a movement of the crossing between
        nodes = [scenario.edge_to_node[e] for e in edges[:-1]]
        assert len(set(nodes)) == len(nodes)  # no crossing passed twice
        assert scenario.edge_to_node[edges[-1]] not in scenario.crossing_movements
        for e in edges:
            per_edge_veh_per_h[e] += 3600 * rate_per_s
    assert set(per_edge_veh_per_h) == set(scenario.lanes_per_edge)  # every road
    assert len(per_entry_veh_per_h) == 12
    # Each entry carries the demand, less the few routes that could only loop back.
    for total in per_entry_veh_per_h.values():
        assert 0.99 * 600 <= total <= 600 + 1e-9
    assert min(per_edge_veh_per_h.values()) > 0.5 * 600
    text = write_routes(tmp_path / "grid.rou.xml", traffic, scenario).read_text()
    assert text.count("<flow ") == len(routes)
