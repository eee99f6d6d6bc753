"""The bundled intersection scenario, its rebuild from sources, and scenario file errors."""

import shutil

import numpy as np
import pytest
import sumolib
from shapely.geometry import LineString, Polygon

from racooper_sumo.scenario import (
    DEFAULT_BUILDING_HEIGHT_M,
    ScenarioError,
    build_net,
    load_buildings,
    load_scenario,
    sumo_binary,
)

LANE_WIDTH_M = 3.2  # netconvert's default lane width
JUNCTION_TOL_M = 1.0


def test_bundled_scenario_geometry(bundled_net):
    info = load_scenario(bundled_net)
    assert info.junction_id == "C"
    assert np.allclose(info.rsu_xy_m, (0.0, 0.0), atol=JUNCTION_TOL_M)
    assert len(info.incoming_edges) == 4 and len(info.outgoing_edges) == 4
    assert info.num_edges == 8
    assert all(info.lanes_per_edge[e] >= 2 for e in info.incoming_edges + info.outgoing_edges)
    assert set(info.approach_lengths_m) == set(info.incoming_edges)
    assert all(length_m >= 150.0 for length_m in info.approach_lengths_m.values())
    x_min, y_min, x_max, y_max = info.bounds_m
    assert x_min <= -150 and y_min <= -150 and x_max >= 150 and y_max >= 150


def test_bundled_lane_use_and_speed(bundled_net):
    """Right turns only from the right lane, left turns only from the left lane, straight on
    from both; 13.89 m/s everywhere; right-hand traffic (incoming lanes right of the centre)."""
    net = sumolib.net.readNet(str(bundled_net))
    for edge in net.getNode("C").getIncoming():
        lanes_by_dir = {"r": set(), "s": set(), "l": set()}
        for connections in edge.getOutgoing().values():
            for conn in connections:
                lanes_by_dir[conn.getDirection()].add(conn.getFromLane().getIndex())
        assert lanes_by_dir == {"r": {0}, "s": {0, 1}, "l": {1}}, edge.getID()
        for lane in edge.getLanes():
            assert lane.getSpeed() == pytest.approx(13.89)
    # The northbound approach from S drives on the east side (x > 0) in right-hand traffic.
    assert all(x > 0 for x, _ in net.getEdge("S2C").getShape())


def test_movements_follow_geometry(bundled_net):
    info = load_scenario(bundled_net)
    turns = {(m.from_edge, m.to_edge): m.turn for m in info.movements}
    # Driving east from W: north is to the left, south to the right.
    assert turns[("W2C", "C2N")] == "left"
    assert turns[("W2C", "C2S")] == "right"
    assert turns[("W2C", "C2E")] == "straight"
    assert turns[("N2C", "C2E")] == "left"
    assert turns[("N2C", "C2W")] == "right"
    for from_edge in info.incoming_edges:
        kinds = sorted(m.turn for m in info.movements if m.from_edge == from_edge)
        assert kinds == ["left", "right", "straight"]
    # Agrees with netconvert's own classification of the links.
    net = sumolib.net.readNet(str(bundled_net))
    sumo_dir = {"l": "left", "s": "straight", "r": "right"}
    for m in info.movements:
        conns = net.getEdge(m.from_edge).getOutgoing()[net.getEdge(m.to_edge)]
        assert {sumo_dir[c.getDirection()] for c in conns} == {m.turn}


def test_bundled_buildings_occlude_neighbouring_approaches(bundled_net):
    info = load_scenario(bundled_net)
    assert len(info.buildings) == 4
    road_half_width_m = 2 * LANE_WIDTH_M
    quadrants = set()
    for building in info.buildings:
        poly = building.polygon_xy_m
        assert poly.shape[1] == 2 and poly.shape[0] >= 3 and poly.dtype == np.float64
        assert 12.0 <= building.height_m <= 20.0
        assert Polygon(poly).is_valid and Polygon(poly).exterior.is_ccw
        # Set back from the carriageway by a sidewalk of at least 2 m on both roads.
        assert np.min(np.abs(poly[:, 0])) >= road_half_width_m + 2.0
        assert np.min(np.abs(poly[:, 1])) >= road_half_width_m + 2.0
        quadrants.add((bool(np.all(poly[:, 0] > 0)), bool(np.all(poly[:, 1] > 0))))
    assert len(quadrants) == 4
    footprints = [Polygon(b.polygon_xy_m) for b in info.buildings]
    # Line of sight from the west approach (eastbound, y < 0) to the north approach
    # (southbound, x < 0), 40 m out each, and the same for the other three corners.
    for (ax, ay), (bx, by) in [
        ((-40.0, -3.2), (-3.2, 40.0)),
        ((3.2, 40.0), (40.0, 3.2)),
        ((40.0, 3.2), (3.2, -40.0)),
        ((-3.2, -40.0), (-40.0, -3.2)),
    ]:
        sight = LineString([(ax, ay), (bx, by)])
        assert any(sight.crosses(f) for f in footprints)


def test_rebuild_from_sources_matches_bundled(bundled_net, tmp_path):
    rebuilt = build_net(bundled_net.parent, tmp_path / "rebuilt.net.xml")
    assert rebuilt == (tmp_path / "rebuilt.net.xml").resolve() and rebuilt.is_file()
    a = load_scenario(bundled_net)
    b = load_scenario(rebuilt, buildings_path=bundled_net.parent / "buildings.poly.xml")
    for field in ("junction_id", "rsu_xy_m", "num_edges", "lanes_per_edge",
                  "approach_lengths_m", "incoming_edges", "outgoing_edges", "bounds_m",
                  "movements"):  # fmt: skip
        assert getattr(a, field) == getattr(b, field), field

    # Below netconvert's header comment (date, output path) the files are identical, so the
    # bundled net is up to date with its sources.
    def body(path):
        return path.read_text().split("-->", 1)[1]

    assert body(rebuilt) == body(bundled_net)


def test_build_net_default_output_and_errors(bundled_net, tmp_path):
    sources = tmp_path / "src"
    sources.mkdir()
    for name in ("intersection.nod.xml", "intersection.edg.xml"):
        shutil.copy(bundled_net.parent / name, sources / name)
    out = build_net(sources)
    assert out == (sources / "intersection.net.xml").resolve()
    assert load_scenario(out).junction_id == "C"

    edges = sources / "intersection.edg.xml"
    edges.write_text(edges.read_text().replace('to="C"', 'to="NOWHERE"', 1))
    with pytest.raises(ScenarioError, match="netconvert on .*src failed: Error: .*NOWHERE"):
        build_net(sources, tmp_path / "broken.net.xml")

    (sources / "intersection.nod.xml").unlink()
    with pytest.raises(ScenarioError, match=r"no \*\.nod\.xml"):
        build_net(sources)


def test_truncated_net_is_refused(bundled_net, tmp_path):
    broken = tmp_path / "broken.net.xml"
    text = bundled_net.read_text()
    broken.write_text(text[: len(text) // 2])
    with pytest.raises(ScenarioError, match=str(broken)):
        load_scenario(broken)


def test_missing_and_foreign_net_are_refused(tmp_path):
    missing = tmp_path / "missing.net.xml"
    with pytest.raises(ScenarioError, match=f"{missing}: not found"):
        load_scenario(missing)
    foreign = tmp_path / "foreign.net.xml"
    foreign.write_text("<html><body/></html>")
    with pytest.raises(ScenarioError, match=f"{foreign}: contains no edges"):
        load_scenario(foreign)


def test_buildings_default_beside_the_net(bundled_net, tmp_path):
    alone = tmp_path / "alone.net.xml"
    shutil.copy(bundled_net, alone)
    assert load_scenario(alone).buildings == ()


def test_malformed_buildings_are_refused(bundled_net, tmp_path):
    broken = tmp_path / "buildings.poly.xml"
    broken.write_text('<additional><poly id="b" type="building" shape="0,0 1,0 1,1"')
    with pytest.raises(ScenarioError, match=f"buildings file {broken}"):
        load_scenario(bundled_net, buildings_path=broken)
    # Beside a net it is found, and refused, too.
    net_copy = tmp_path / "intersection.net.xml"
    shutil.copy(bundled_net, net_copy)
    with pytest.raises(ScenarioError, match=str(broken)):
        load_scenario(net_copy)

    bad_shape = tmp_path / "bad_shape.poly.xml"
    bad_shape.write_text('<additional><poly id="b" type="building" shape="0,0 x,1"/></additional>')
    with pytest.raises(ScenarioError, match="poly 'b': shape"):
        load_buildings(bad_shape)
    bad_height = tmp_path / "bad_height.poly.xml"
    bad_height.write_text(
        '<additional><poly id="b" shape="0,0 1,0 1,1">'
        '<param key="height" value="-3"/></poly></additional>'
    )
    with pytest.raises(ScenarioError, match="height='-3'"):
        load_buildings(bad_height)


def test_building_parsing_rules(tmp_path):
    path = tmp_path / "b.poly.xml"
    path.write_text(
        "<additional>"
        '<poly id="cw" type="building" shape="0,0 0,2 3,2 3,0 0,0"/>'
        '<poly id="lot" type="parking" shape="0,0 1,0 1,1"/>'
        "</additional>"
    )
    (building,) = load_buildings(path)
    assert building.id == "cw"
    assert building.height_m == DEFAULT_BUILDING_HEIGHT_M
    # Clockwise input comes back counter-clockwise, closing vertex dropped, read-only.
    assert building.polygon_xy_m.shape == (4, 2)
    assert Polygon(building.polygon_xy_m).exterior.is_ccw
    assert not building.polygon_xy_m.flags.writeable


def test_sumo_binary():
    assert sumo_binary("netconvert").is_file()
    with pytest.raises(ScenarioError, match="no-such-tool"):
        sumo_binary("no-such-tool")
