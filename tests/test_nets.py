"""Nets a user brings: SUMO's ``netgenerate`` grid, random and spider nets get a demand built in
seconds and bounded memory, with no flow SUMO refuses, and ``run`` runs on each of them."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

import pytest

from racooper_sumo.cli import main
from racooper_sumo.config import TrafficConfig
from racooper_sumo.demand import (
    MIN_FLOW_RATE_PER_S,
    TRIPS_PER_ORIGIN,
    entry_edges,
    route_rates_per_s,
)
from racooper_sumo.mobility import SumoMobility, write_routes
from racooper_sumo.scenario import load_scenario, sumo_binary

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"

NETGENERATE = {
    "grid2": ["--grid", "--grid.number", "2"],
    "rand60": ["--rand", "--rand.iterations", "60", "--seed", "1"],
    "rand80": ["--rand", "--rand.iterations", "80", "--seed", "1"],
    "spider": ["--spider"],
}
"""The generated nets: a 2 x 2 grid (no crossing), two random nets (the 60-iteration one had a
flow printed at rate 0, the 80-iteration one enumerated paths for minutes and gigabytes), and a
spider net (every junction a crossing: no entry edge)."""

FAST = "[traffic]\nwarmup_s = 120.0\n[timing]\nperiod_ms = 100\n"
"""A short warm-up and period: these tests check that the demand runs, not steady traffic."""

CAP_MPS = TrafficConfig().max_speed_mps


@pytest.fixture(scope="module")
def nets(tmp_path_factory) -> dict[str, Path]:
    """Each of `NETGENERATE`'s nets, built with the wheel's netgenerate."""
    folder = tmp_path_factory.mktemp("nets")
    paths = {}
    for name, options in NETGENERATE.items():
        paths[name] = folder / f"{name}.net.xml"
        command = [str(sumo_binary("netgenerate")), *options, "-o", str(paths[name])]
        subprocess.run(command, check=True, capture_output=True, timeout=60)
    return paths


def written_flows(routes_path: Path) -> list[tuple[list[str], float, str]]:
    """(edges, rate [veh/s], rate as printed) of every flow of a route file."""
    root = ET.parse(routes_path).getroot()
    edges = {r.get("id"): r.get("edges").split() for r in root.iter("route")}
    flows = []
    for flow in root.iter("flow"):
        printed = re.fullmatch(r"exp\((.*)\)", flow.get("period")).group(1)
        flows.append((edges[flow.get("route")], float(printed), printed))
    return flows


def connections(net_path: Path) -> set[tuple[str, str]]:
    """(from edge, to edge) of every connection of the net, read independently of the code."""
    root = ET.parse(net_path).getroot()
    return {
        (c.get("from"), c.get("to"))
        for c in root.iter("connection")
        if not c.get("from").startswith(":")
    }


@pytest.mark.parametrize("name", list(NETGENERATE))
def test_a_generated_nets_demand_is_drivable_and_keeps_every_approachs_demand(nets, name, tmp_path):
    """Every route follows the net's connections, every flow's rate prints above zero, each
    approach carries the configured demand (a net without entries: the trips' total), and SUMO
    runs it with vehicles on the roads."""
    traffic = TrafficConfig(warmup_s=30.0)
    scenario = load_scenario(nets[name])
    flows = written_flows(write_routes(tmp_path / "r.rou.xml", traffic, scenario))
    assert flows
    linked = connections(nets[name])
    per_approach_veh_per_h: dict[str, float] = defaultdict(float)
    for edges, rate_per_s, printed in flows:
        assert rate_per_s >= MIN_FLOW_RATE_PER_S, printed
        assert all((a, b) in linked for a, b in zip(edges, edges[1:], strict=False)), edges
        per_approach_veh_per_h[edges[0]] += 3600 * rate_per_s
    if name == "spider":
        assert not entry_edges(scenario)  # every junction a crossing
        total = 600.0 * len(scenario.incoming_edges)
        assert sum(per_approach_veh_per_h.values()) == pytest.approx(total, rel=1e-6)
        origins = {edges[0] for edges, _, _ in flows}
        assert len(flows) == TRIPS_PER_ORIGIN * len(origins)  # every origin its trips
    else:
        for total in per_approach_veh_per_h.values():
            assert total == pytest.approx(600.0, rel=1e-6)
    with SumoMobility(nets[name], traffic, 0.1, seed=0, work_dir=tmp_path) as mobility:
        assert mobility.advance(10.0).num_vehicles > 0


def test_a_large_random_nets_routes_are_the_fastest_between_entry_and_exit(nets):
    """Past the walk's limit each (entry, exit) pair has one route, and it is as short as
    sumolib's shortest path (at a 25 km/h cap every edge of these nets is driven at the cap,
    so the fastest route is the shortest)."""
    import sumolib

    scenario = load_scenario(nets["rand60"])
    net = sumolib.net.readNet(str(nets["rand60"]))
    assert all(e.getSpeed() >= CAP_MPS for e in net.getEdges())
    routes = route_rates_per_s(TrafficConfig(), scenario)
    pairs = [(edges[0], edges[-1]) for edges in routes]
    assert len(set(pairs)) == len(pairs) > 10
    for edges in list(routes)[::7]:
        _, shortest_m = net.getShortestPath(net.getEdge(edges[0]), net.getEdge(edges[-1]))
        length_m = sum(net.getEdge(e).getLength() for e in edges)
        assert length_m == pytest.approx(shortest_m, rel=1e-9)


def test_the_demand_of_an_80_iteration_random_net_builds_in_bounded_memory(nets, tmp_path):
    """Under a 4 GB address-space limit (the path enumeration it replaced had taken 12 GB and
    minutes), in a fresh interpreter; the time it took is printed, not asserted."""
    script = textwrap.dedent(
        f"""
        import resource, time
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
        start = time.perf_counter()
        from racooper_sumo.config import TrafficConfig
        from racooper_sumo.mobility import write_routes
        from racooper_sumo.scenario import load_scenario
        scenario = load_scenario({str(nets["rand80"])!r})
        write_routes({str(tmp_path / "r.rou.xml")!r}, TrafficConfig(), scenario)
        print(f"{{time.perf_counter() - start:.2f}}")
        """
    )
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    print(f"rand80 demand built in {result.stdout.strip()} s (imports included)")
    flows = written_flows(tmp_path / "r.rou.xml")
    assert 0 < len(flows) and all(rate >= MIN_FLOW_RATE_PER_S for _, rate, _ in flows)


@pytest.mark.parametrize("density_veh_per_h", [1e-3, 1e-9])
def test_no_flow_prints_at_rate_zero_however_thin_the_demand(density_veh_per_h, tmp_path):
    """On the grid the least likely route takes 4.8e-5 of its entry; at 0.001 veh/h it would
    print as 0 (SUMO refuses the net): it is merged into its approach's others, which keep the
    approach's total. At 1e-9 veh/h each approach keeps one flow at its whole rate, written
    with significant digits, and SUMO accepts it."""
    traffic = TrafficConfig(density_veh_per_h=density_veh_per_h, warmup_s=0.0)
    scenario = load_scenario(GRID_NET)
    flows = written_flows(write_routes(tmp_path / "r.rou.xml", traffic, scenario))
    per_approach: dict[str, float] = defaultdict(float)
    for edges, rate_per_s, printed in flows:
        assert rate_per_s > 0, printed
        per_approach[edges[0]] += rate_per_s
    walked = defaultdict(float)
    for edges, rate_per_s in route_rates_per_s(TrafficConfig(), scenario).items():
        walked[edges[0]] += rate_per_s * density_veh_per_h / 600.0
    assert set(per_approach) == set(walked)
    for approach, rate_per_s in per_approach.items():
        assert rate_per_s == pytest.approx(walked[approach], rel=1e-5)
    if density_veh_per_h < 1e-6:
        assert len(flows) == len(per_approach)
    with SumoMobility(GRID_NET, traffic, 0.1, seed=0, work_dir=tmp_path) as mobility:
        mobility.advance(1.0)


def test_a_net_whose_edges_its_vehicles_may_not_drive_is_refused_naming_why(tmp_path):
    """A spider net that allows only pedestrians has no route for cars, trucks and buses: the
    refusal says so, not that the net is broken."""
    from racooper_sumo.scenario import ScenarioError

    net = tmp_path / "walkers.net.xml"
    command = [str(sumo_binary("netgenerate")), "--spider", "--default.allow", "pedestrian"]
    subprocess.run([*command, "-o", str(net)], check=True, capture_output=True, timeout=60)
    with pytest.raises(ScenarioError, match="no edge leads on to another that its vehicles"):
        write_routes(tmp_path / "r.rou.xml", TrafficConfig(), load_scenario(net))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(NETGENERATE))
def test_run_on_a_generated_net(nets, name, tmp_path):
    """``run --net X --episodes 1 --methods random,rsu_alone`` ends with its summary."""
    config = tmp_path / "fast.toml"
    config.write_text(FAST)
    out = tmp_path / "out"
    argv = ["run", "--net", str(nets[name]), "--episodes", "1", "--methods", "random,rsu_alone"]
    assert main([*argv, "--config", str(config), "--out", str(out)]) == 0
    assert (out / "summary.csv").is_file()
