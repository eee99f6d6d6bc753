"""The traffic demand of a net: the routes its vehicles take and each route's Poisson rate.

Rates are departures per second [veh/s]; every approach (an edge the demand starts on) carries
``traffic.density_veh_per_h / 3600`` in all, split over its routes. What the routes are depends
on the net (`scenario.ScenarioInfo`; a crossing is a junction with at least
``scenario.CROSSING_MIN_INCOMING`` incoming edges, an *entry* an edge from a junction that is no
crossing into a crossing, an *exit* the first edge into a junction that is no crossing):

* at most one crossing (the bundled intersection): the RSU junction's movements, each
  approach's demand split by the turn shares (`movement_rates_per_s`);
* several crossings and entries (the bundled grid, ``netgenerate --grid`` and ``--rand`` nets):
  every entry carries the demand and vehicles turn at each crossing by the turn shares, never
  through a crossing twice (`turn_share_walk`). When that walk ends within
  ``WALK_STEP_LIMIT`` steps (the bundled grid: 908), its routes are the demand, each at the
  entry rate times the product of its turns' fractions. On a larger net the walk only sets each
  entry's shares of its exits (branches under ``MIN_ROUTE_SHARE`` of the entry cut, the cut
  share spread over the exits reached, in proportion), and each (entry, exit) pair gets one
  route, the fastest at the speed cap (`RoadGraph.fastest_routes`, the travel time SUMO's
  router minimises), so the demand grows with entries x exits, not with the paths;
* no entry, or no entry with a way out (``netgenerate --spider``, a ring): trips between the
  net's edges, as SUMO's ``randomTrips.py`` draws them (`trip_routes`).

No flow runs below ``MIN_FLOW_RATE_PER_S``: a smaller one is dropped and its rate goes to the
other routes of its approach in proportion (`without_tiny_flows`), so each approach keeps its
configured total and SUMO never reads a rate printed as zero.
"""

from __future__ import annotations

import hashlib
import heapq
from collections.abc import Collection
from pathlib import Path
from typing import NamedTuple

from racooper_sumo.config import TrafficConfig
from racooper_sumo.scenario import Movement, ScenarioError, ScenarioInfo

MOVEMENT_KINDS = ("left", "straight", "right")

WALK_STEP_LIMIT = 20_000
"""Partial routes the turn-share walk follows, at most, before the demand of a net of crossings
switches to one fastest route per (entry, exit) pair (the bundled grid's walk takes 908)."""

MIN_ROUTE_SHARE = 1e-3
"""Share of its entry's demand below which a branch of the walk is cut on a large net: each
entry then follows at most (crossings / MIN_ROUTE_SHARE) partial routes."""

MIN_FLOW_RATE_PER_S = 1e-6
"""Smallest rate [veh/s] a flow is written with (0.0036 veh/h: under 0.1 expected departures in
a day-long route file); SUMO refuses a rate printed as zero."""

TRIP_ORIGINS = 250
"""Origin edges of a net without entries, at most (drawn as `trip_routes` says)."""

TRIPS_PER_ORIGIN = 4
"""Destinations drawn for each origin edge of a net without entries."""


class Flow(NamedTuple):
    """One route of the demand and its Poisson departure rate."""

    id: str
    """SUMO id of the route and its flow (vehicles are ``<id>.<n>``)."""
    edges: tuple[str, ...]
    """The route's edge ids, first to last."""
    rate_per_s: float
    """Departures per second [veh/s]."""


def movement_rates_per_s(
    traffic: TrafficConfig, scenario: ScenarioInfo
) -> dict[tuple[str, str], float]:
    """Poisson departure rate [veh/s] of each movement (from_edge, to_edge) of the RSU junction.

    Each approach carries ``density_veh_per_h / 3600``, split by the turn shares (straight: the
    rest); several exits of one kind share it equally; a kind the approach lacks hands its share
    to the kinds it has, in proportion.
    """
    approach_rate_per_s = traffic.density_veh_per_h / 3600.0
    rates: dict[tuple[str, str], float] = {}
    for from_edge in scenario.incoming_edges:
        exits = [m for m in scenario.movements if m.from_edge == from_edge]
        if not exits:
            continue
        for m, share, present_share, count in _turn_fractions(traffic, scenario, from_edge, exits):
            rate = approach_rate_per_s * share / present_share / count
            if rate > 0:
                rates[(m.from_edge, m.to_edge)] = rate
    if not rates:
        raise ScenarioError(
            f"SUMO net {scenario.net_path}: junction {scenario.junction_id} has no way through "
            "it (no connections from an incoming to an outgoing edge); check the net's connections"
        )
    return rates


def _turn_fractions(
    traffic: TrafficConfig, scenario: ScenarioInfo, from_edge: str, exits: list[Movement]
) -> list[tuple[Movement, float, float, int]]:
    """(movement, share, present share, count) per exit of ``from_edge``: the movement takes
    ``share / (present share x count)`` of the approach (`movement_rates_per_s`'s rule)."""
    share = {
        "left": traffic.turn_left_share,
        "right": traffic.turn_right_share,
        "straight": 1.0 - traffic.turn_left_share - traffic.turn_right_share,
    }
    counts = {kind: sum(m.turn == kind for m in exits) for kind in MOVEMENT_KINDS}
    present_share = sum(share[kind] for kind in MOVEMENT_KINDS if counts[kind])
    if present_share <= 0:
        raise ScenarioError(
            f"SUMO net {scenario.net_path}: approach {from_edge} has only "
            f"{', '.join(k for k in MOVEMENT_KINDS if counts[k])} exits, whose traffic "
            "shares are all 0; raise traffic.turn_left_share / turn_right_share"
        )
    return [(m, share[m.turn], present_share, counts[m.turn]) for m in exits]


def entry_edges(scenario: ScenarioInfo) -> list[str]:
    """The edges from a junction that is no crossing into a crossing, sorted."""
    crossings, to_node = scenario.crossing_movements, scenario.edge_to_node
    return sorted(
        e
        for e, node in to_node.items()
        if node in crossings and scenario.edge_from_node[e] not in crossings
    )


class Walk(NamedTuple):
    """The routes the turn-share walk found from one entry (`turn_share_walk`)."""

    routes: dict[tuple[str, ...], float]
    """Route (edge ids) -> its part of the entry's demand (in the unit of ``demand``)."""
    steps: int
    """Partial routes followed."""


class _WalkTooLong(Exception):
    """The turn-share walk took more steps than it was allowed."""


def turn_share_walk(
    traffic: TrafficConfig,
    scenario: ScenarioInfo,
    entry: str,
    demand: float = 1.0,
    min_share: float = 0.0,
    max_steps: int | None = None,
) -> Walk:
    """The routes of one entry's vehicles and each route's part of the entry's ``demand``.

    At each crossing a vehicle takes a movement by the turn shares (`movement_rates_per_s`'s
    rule) among the exits that do not lead back into a crossing it has passed, and the route
    ends on the first edge into a junction that is no crossing; a vehicle whose every way on
    loops back is not generated (its part is lost). A branch under ``min_share`` of ``demand``
    is cut. Raises `_WalkTooLong` past ``max_steps`` partial routes.
    """
    crossings, to_node = scenario.crossing_movements, scenario.edge_to_node
    floor = min_share * demand
    routes: dict[tuple[str, ...], float] = {}
    steps = 0

    def walk(route: tuple[str, ...], passed: frozenset[str], part: float) -> None:
        nonlocal steps
        steps += 1
        if max_steps is not None and steps > max_steps:
            raise _WalkTooLong
        junction = to_node[route[-1]]
        exits = [
            m
            for m in crossings[junction]
            if m.from_edge == route[-1] and to_node[m.to_edge] not in passed
        ]
        if not exits:
            return  # every way on loops back
        for m, share, present_share, count in _turn_fractions(traffic, scenario, route[-1], exits):
            turned = part * share / present_share / count
            if not turned > 0 or turned < floor:
                continue
            if to_node[m.to_edge] in crossings:
                walk((*route, m.to_edge), passed | {junction}, turned)
            else:
                routes[(*route, m.to_edge)] = turned

    walk((entry,), frozenset(), demand)
    return Walk(routes, steps)


def route_rates_per_s(
    traffic: TrafficConfig, scenario: ScenarioInfo
) -> dict[tuple[str, ...], float]:
    """Poisson departure rate [veh/s] of each route (a tuple of edge ids) of the demand
    (`demand_flows`, where the module docstring says which routes a net gets)."""
    return {flow.edges: flow.rate_per_s for flow in demand_flows(traffic, scenario)}


def demand_flows(
    traffic: TrafficConfig, scenario: ScenarioInfo, vclasses: Collection[str] = ()
) -> tuple[Flow, ...]:
    """The flows of the demand of ``scenario``'s net (the module docstring says which).

    ``vclasses``: SUMO vehicle classes every route must allow (the generated vehicle types');
    the routes SUMO's connections give at the crossings are taken as they are, the fastest
    routes and trips use only edges that allow all of these.
    """
    if len(scenario.crossing_movements) < 2:
        rates = movement_rates_per_s(traffic, scenario)
        return without_tiny_flows(_named(rates))
    entries = entry_edges(scenario)
    flows = _walked_flows(traffic, scenario, entries)
    if flows is None:
        graph = RoadGraph.of(scenario.net_path, traffic.max_speed_mps, vclasses)
        flows = _pair_flows(traffic, scenario, entries, graph)
    if not flows:  # no entry, or none with a way out: a closed net
        graph = RoadGraph.of(scenario.net_path, traffic.max_speed_mps, vclasses)
        flows = trip_routes(traffic, scenario, graph)
    return without_tiny_flows(flows)


def _named(rates: dict[tuple[str, ...], float]) -> tuple[Flow, ...]:
    """Flows named after their whole route (``edge_edge_...``)."""
    return tuple(Flow("_".join(edges), edges, rate) for edges, rate in rates.items())


def _walked_flows(
    traffic: TrafficConfig, scenario: ScenarioInfo, entries: list[str]
) -> tuple[Flow, ...] | None:
    """The walk's own routes from every entry at the entry rate, or None when the walk takes
    more than ``WALK_STEP_LIMIT`` steps in all."""
    approach_rate_per_s = traffic.density_veh_per_h / 3600.0
    rates: dict[tuple[str, ...], float] = {}
    steps_left = WALK_STEP_LIMIT
    try:
        for entry in entries:
            walk = turn_share_walk(
                traffic, scenario, entry, approach_rate_per_s, max_steps=steps_left
            )
            steps_left -= walk.steps
            rates.update(walk.routes)
    except _WalkTooLong:
        return None
    return _named(rates)


def _pair_flows(
    traffic: TrafficConfig, scenario: ScenarioInfo, entries: list[str], graph: RoadGraph
) -> tuple[Flow, ...]:
    """One flow per (entry, exit) on the fastest route, at the entry's walk share of the exit
    (branches under ``MIN_ROUTE_SHARE`` cut and spread in proportion)."""
    approach_rate_per_s = traffic.density_veh_per_h / 3600.0
    flows = []
    for entry in entries:
        exit_share: dict[str, float] = {}
        walk = turn_share_walk(traffic, scenario, entry, min_share=MIN_ROUTE_SHARE)
        for route, share in walk.routes.items():
            exit_share[route[-1]] = exit_share.get(route[-1], 0.0) + share
        routes = graph.fastest_routes(entry, exit_share)
        total = sum(exit_share[e] for e in routes)
        flows += [
            Flow(f"{entry}_{e}", routes[e], approach_rate_per_s * exit_share[e] / total)
            for e in sorted(routes)
        ]
    return tuple(flows)


def _draw_key(text: str) -> bytes:
    """A fixed pseudo-random sort key of ``text`` (the route file stays a function of the net)."""
    return hashlib.blake2b(text.encode(), digest_size=8).digest()


def trip_routes(
    traffic: TrafficConfig, scenario: ScenarioInfo, graph: RoadGraph
) -> tuple[Flow, ...]:
    """Trips between the edges of a net without entries, as ``randomTrips.py`` draws them.

    The net's vehicles depart at ``density_veh_per_h`` per approach of the RSU junction in all
    (the traffic a lone crossing's approaches would carry), spread evenly over the trips. Up to
    ``TRIP_ORIGINS`` origin edges, drawn uniformly among the edges with a way on, and for each
    ``TRIPS_PER_ORIGIN`` destinations, drawn uniformly among the edges it reaches, each trip on
    its fastest route. The draws are a fixed hash of the edge ids, so the same net gives the same
    trips; SUMO's seeded RNG realises the departures.
    """
    total_rate_per_s = traffic.density_veh_per_h / 3600.0 * max(1, len(scenario.incoming_edges))
    origins = sorted((e for e in graph.successors if graph.successors[e]), key=_draw_key)
    by_round: list[list[Flow]] = [[] for _ in range(TRIPS_PER_ORIGIN)]
    for origin in origins[:TRIP_ORIGINS]:
        routes = graph.fastest_routes(origin)
        destinations = sorted(
            (e for e in routes if e != origin), key=lambda e: _draw_key(f"{origin} {e}")
        )
        for k, destination in enumerate(destinations[:TRIPS_PER_ORIGIN]):
            by_round[k].append(Flow(f"{origin}_{destination}", routes[destination], 0.0))
    # Every origin's first trip before any origin's second: a pool cut short stays spread.
    pool = [flow for trips in by_round for flow in trips]
    if not pool:
        raise ScenarioError(
            f"SUMO net {scenario.net_path}: no edge leads on to another that its vehicles "
            f"({', '.join(sorted(graph.vclasses)) or 'any class'}) may drive, so no route can be "
            "made; check the net's connections and lane permissions"
        )
    size = max(1, min(len(pool), int(total_rate_per_s / MIN_FLOW_RATE_PER_S)))
    return tuple(flow._replace(rate_per_s=total_rate_per_s / size) for flow in pool[:size])


def without_tiny_flows(flows: tuple[Flow, ...]) -> tuple[Flow, ...]:
    """``flows`` less those under ``MIN_FLOW_RATE_PER_S``, whose rate goes to the others of
    their approach (same first edge) in proportion; an approach whose every flow is that small
    keeps its largest at the approach's whole rate. Unchanged (the same tuple) when no flow is
    that small."""
    if all(flow.rate_per_s >= MIN_FLOW_RATE_PER_S for flow in flows):
        return flows
    approaches: dict[str, list[Flow]] = {}
    for flow in flows:
        approaches.setdefault(flow.edges[0], []).append(flow)
    scale: dict[str, float] = {}
    kept: set[str] = set()
    for approach, members in approaches.items():
        large = [f for f in members if f.rate_per_s >= MIN_FLOW_RATE_PER_S]
        large = large or [max(members, key=lambda f: f.rate_per_s)]
        kept.update(f.id for f in large)
        scale[approach] = sum(f.rate_per_s for f in members) / sum(f.rate_per_s for f in large)
    return tuple(
        f._replace(rate_per_s=f.rate_per_s * scale[f.edges[0]]) for f in flows if f.id in kept
    )


class RoadGraph:
    """The edges of a net that vehicles of ``vclasses`` may drive, with their connections and
    the travel time [s] of each at the speed cap (length / min(edge speed, cap))."""

    def __init__(
        self,
        successors: dict[str, tuple[str, ...]],
        travel_time_s: dict[str, float],
        vclasses: Collection[str] = (),
    ) -> None:
        self.successors = successors
        self.travel_time_s = travel_time_s
        self.vclasses = frozenset(vclasses)

    @classmethod
    def of(cls, net_path: Path, cap_mps: float, vclasses: Collection[str] = ()) -> RoadGraph:
        """The graph of the net at ``net_path`` (read with sumolib)."""
        import sumolib

        net = sumolib.net.readNet(str(net_path))
        drivable = {
            e.getID(): e
            for e in net.getEdges(withInternal=False)
            if all(e.allows(vclass) for vclass in vclasses)
        }
        successors = {
            edge_id: tuple(sorted(o.getID() for o in e.getOutgoing() if o.getID() in drivable))
            for edge_id, e in drivable.items()
        }
        travel_time_s = {
            edge_id: e.getLength() / min(e.getSpeed(), cap_mps) for edge_id, e in drivable.items()
        }
        return cls(successors, travel_time_s, vclasses)

    def fastest_routes(
        self, origin: str, targets: Collection[str] | None = None
    ) -> dict[str, tuple[str, ...]]:
        """The fastest route from ``origin`` to each of ``targets`` it reaches (default: every
        edge it reaches), by Dijkstra over the connections; a route's time is the sum of its
        edges' after the origin, ties to the lower edge id. Stops once every target is reached."""
        if origin not in self.successors:
            return {}
        wanted = None if targets is None else set(targets)
        best_s = {origin: 0.0}
        previous: dict[str, str] = {}
        settled: set[str] = set()
        queue = [(0.0, origin)]
        while queue:
            time_s, edge = heapq.heappop(queue)
            if edge in settled:
                continue
            settled.add(edge)
            if wanted is not None:
                wanted.discard(edge)
                if not wanted:
                    break
            for nxt in self.successors[edge]:
                arrive_s = time_s + self.travel_time_s[nxt]
                if arrive_s < best_s.get(nxt, float("inf")):
                    best_s[nxt] = arrive_s
                    previous[nxt] = edge
                    heapq.heappush(queue, (arrive_s, nxt))
        reached = settled if targets is None else settled & set(targets)
        routes = {}
        for target in reached:
            path = [target]
            while path[-1] != origin:
                path.append(previous[path[-1]])
            routes[target] = tuple(reversed(path))
        return routes
