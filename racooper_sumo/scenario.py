"""SUMO scenario description: the network's RSU junction, its approaches and the corner buildings.

A scenario is a SUMO network (``.net.xml``) with one main junction, where the RSU stands, and an
optional polygon file of buildings (``buildings.poly.xml`` beside the net by default) whose
footprints and heights occlude the LiDAR and the line of sight. All coordinates are SUMO/net
coordinates [m]; the bundled nets are built with ``--offset.disable-normalization`` so that the
junction sits at the origin.

The RSU junction is the non-internal junction with the most incoming edges (ties: lowest id);
on a net with a single crossing that is the crossing. A city of RSUs (`rsu_junction_ids`) stands
at a list of junctions, or at every crossing (a junction with at least
``CROSSING_MIN_INCOMING`` incoming edges; dead ends and bends are no crossings).
"""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

DEFAULT_BUILDING_HEIGHT_M = 10.0
"""Roof height [m] given to a building polygon without a ``height`` param."""

BUILDINGS_FILE_NAME = "buildings.poly.xml"
"""Polygon file looked for beside the net when no ``buildings_path`` is given."""

NETCONVERT_OPTIONS = (
    "--offset.disable-normalization",
    "true",
    "--no-turnarounds",
    "true",
    "--lefthand",
    "false",
)
"""Options of every net build: keep source coordinates (junction at (0, 0)), no U-turn links,
right-hand traffic."""


class ScenarioError(ValueError):
    """A scenario file (net, routes, polygons) is missing or invalid; the message names it."""


BUNDLED_NETS = {"intersection": "intersection/intersection.net.xml", "grid": "grid/grid.net.xml"}
"""The bundled nets by name: the four-way crossing and the 3 x 3 city grid, each with its
sources and buildings beside it (package data, `bundled_net`)."""


def bundled_net(name: str) -> Path:
    """Path of the bundled net ``name`` (a key of `BUNDLED_NETS`): the package's copy, the
    repository's sumo_scenarios/ in an editable install (`importlib.resources`)."""
    from importlib import resources

    if name not in BUNDLED_NETS:
        raise ScenarioError(
            f"bundled net {name!r}: unknown; known: {', '.join(BUNDLED_NETS)} (or pass a path)"
        )
    # SUMO reads files by name, so the package must lie on disk (pip installs it so).
    return Path(os.fspath(resources.files("racooper_sumo.sumo_scenarios") / BUNDLED_NETS[name]))


BUNDLED_NET = bundled_net("intersection")
"""The bundled intersection (V2X-Sim-like four-way crossing)."""


@dataclass(frozen=True, eq=False)
class Building:
    """One building footprint extruded to a prism from the ground to ``height_m``.

    ``polygon_xy_m``: vertices [m] in net coordinates, shape [N, 2], N >= 3, counter-clockwise,
    the closing vertex not repeated; read-only.
    """

    id: str
    polygon_xy_m: np.ndarray
    height_m: float

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Building):
            return NotImplemented
        return (
            self.id == other.id
            and self.height_m == other.height_m
            and np.array_equal(self.polygon_xy_m, other.polygon_xy_m)
        )

    __hash__ = None  # type: ignore[assignment]


class Movement(NamedTuple):
    """One way through the RSU junction: from an incoming to an outgoing edge.

    ``turn`` is ``"left"``, ``"straight"`` or ``"right"`` by the signed angle ``turn_rad``
    between the incoming edge's last and the outgoing edge's first segment (counter-clockwise
    positive, in (-pi, pi]): beyond +-``TURN_THRESHOLD_RAD`` it is a turn.
    """

    from_edge: str
    to_edge: str
    turn: str
    turn_rad: float


TURN_THRESHOLD_RAD = np.pi / 4
"""|turn angle| above which a movement counts as a left or right turn, not straight on."""

U_TURN_THRESHOLD_RAD = 5 * np.pi / 6
"""|turn angle| above which a movement is a U-turn, which gets no traffic."""

CROSSING_MIN_INCOMING = 3
"""Incoming edges a junction needs to be a crossing (a T or more): RSU sites of ``all``, and
the junctions a city's traffic turns at (`demand.route_rates_per_s`)."""

ALL_RSU_JUNCTIONS = "all"
"""``--rsu-junction`` / ``traffic.rsu_junction`` value for an RSU at every crossing."""


def names_city(rsu_junction: str | None) -> bool:
    """Whether an ``--rsu-junction`` value names a city of RSUs (``all`` or a comma list)
    rather than one junction id; `rsu_junction_ids` gives its junctions."""
    return bool(rsu_junction) and (rsu_junction == ALL_RSU_JUNCTIONS or "," in rsu_junction)


@dataclass(frozen=True)
class ScenarioInfo:
    """What the rest of the simulator needs to know about a scenario.

    ``rsu_xy_m``: the RSU junction's centre [m]. ``lanes_per_edge``: lane count of every
    non-internal edge. ``approach_lengths_m``: length [m] of each edge entering the RSU junction.
    ``incoming_edges`` / ``outgoing_edges``: ids of the edges entering / leaving the RSU junction,
    sorted. ``bounds_m``: the net's bounding box ``(x_min, y_min, x_max, y_max)`` [m].
    ``movements``: the connected, non-U-turn ways through the RSU junction, sorted.
    ``crossing_movements``: the same for every crossing of the net (`CROSSING_MIN_INCOMING`),
    by junction id. ``edge_from_node`` / ``edge_to_node``: the junctions at either end of every
    non-internal edge.
    """

    net_path: Path
    junction_id: str
    rsu_xy_m: tuple[float, float]
    num_edges: int
    lanes_per_edge: dict[str, int]
    approach_lengths_m: dict[str, float]
    incoming_edges: tuple[str, ...]
    outgoing_edges: tuple[str, ...]
    buildings: tuple[Building, ...]
    bounds_m: tuple[float, float, float, float]
    movements: tuple[Movement, ...]
    crossing_movements: dict[str, tuple[Movement, ...]] = field(default_factory=dict)
    edge_from_node: dict[str, str] = field(default_factory=dict)
    edge_to_node: dict[str, str] = field(default_factory=dict)


def sumo_home() -> Path:
    """SUMO_HOME of the ``eclipse-sumo`` wheel (binaries, tools, XML schemas)."""
    try:
        import sumo
    except ImportError:
        raise ScenarioError(
            "the eclipse-sumo package is not installed; install it with `pip install eclipse-sumo`"
        ) from None
    return Path(sumo.SUMO_HOME)


def sumo_binary(name: str) -> Path:
    """Path of the SUMO program ``name`` (e.g. ``netconvert``) inside the eclipse-sumo wheel."""
    exe = name + (".exe" if sys.platform == "win32" else "")
    path = sumo_home() / "bin" / exe
    if not path.is_file():
        raise ScenarioError(
            f"SUMO program {path}: not found; reinstall the eclipse-sumo wheel "
            "(`pip install --force-reinstall eclipse-sumo`)"
        )
    return path


def _read_net(net_path: Path):
    import sumolib

    if not net_path.is_file():
        raise ScenarioError(f"SUMO net {net_path}: not found; pass an existing .net.xml file")
    try:
        net = sumolib.net.readNet(str(net_path))
    except Exception as exc:  # sumolib raises SAX, value and attribute errors alike
        raise ScenarioError(
            f"SUMO net {net_path}: not a readable SUMO network ({exc}); "
            "rebuild it from its sources with `racooper-sumo scenario build --sources DIR`"
        ) from None
    if not net.getEdges(withInternal=False) or not net.getNodes():
        raise ScenarioError(
            f"SUMO net {net_path}: contains no edges or junctions; pass a .net.xml written by "
            "netconvert"
        )
    return net


def candidate_junctions(net) -> list:
    """Junctions an RSU can stand at (not internal, with incoming edges), most incoming edges
    first, ties by id: the first is the default RSU junction."""
    nodes = [n for n in net.getNodes() if n.getType() != "internal" and n.getIncoming()]
    return sorted(nodes, key=lambda n: (-len(n.getIncoming()), n.getID()))


def crossing_junctions(net) -> list:
    """The crossings among `candidate_junctions` (at least ``CROSSING_MIN_INCOMING`` incoming
    edges), in the same order."""
    return [n for n in candidate_junctions(net) if len(n.getIncoming()) >= CROSSING_MIN_INCOMING]


def rsu_junction_ids(net_path: str | Path, spec: str | None = None) -> tuple[str, ...]:
    """The junctions RSUs stand at for ``spec`` (``--rsu-junction``): "" or None, the default
    junction alone; ``all``, every crossing sorted by id (the default junction alone on a net
    without crossings); else a comma-separated list of junction ids, each an RSU candidate,
    none twice, kept in the given order."""
    net_path = Path(net_path)
    net = _read_net(net_path)
    spec = (spec or "").strip()
    if not spec:
        return (_rsu_junction(net, net_path).getID(),)
    if spec == ALL_RSU_JUNCTIONS:
        crossings = sorted(n.getID() for n in crossing_junctions(net))
        return tuple(crossings) or (_rsu_junction(net, net_path).getID(),)
    ids = [part.strip() for part in spec.split(",")]
    if any(not part for part in ids):
        raise ScenarioError(
            f"--rsu-junction {spec}: an empty junction id in the list; pass ids separated by "
            "single commas, e.g. C,N"
        )
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        raise ScenarioError(
            f"--rsu-junction {spec}: junction {', '.join(repeated)} given twice; one RSU a "
            "junction, list each once"
        )
    for junction_id in ids:
        _rsu_junction(net, net_path, junction_id)
    return tuple(ids)


def _rsu_junction(net, net_path: Path, junction_id: str | None = None):
    candidates = candidate_junctions(net)
    if not candidates:
        raise ScenarioError(f"SUMO net {net_path}: no junction has incoming edges")
    if not junction_id:
        return candidates[0]
    if names_city(junction_id):
        raise ScenarioError(
            f"--rsu-junction {junction_id}: this command runs one RSU; pass one junction id "
            f"(see `racooper-sumo scenario info --net {net_path}`), or run many RSUs with "
            f"`racooper-sumo run --net {net_path} --rsu-junction {junction_id}`"
        )
    for node in candidates:
        if node.getID() == junction_id:
            return node
    shown = ", ".join(n.getID() for n in candidates[:20])
    raise ScenarioError(
        f"--rsu-junction {junction_id}: no such junction with incoming edges in {net_path}; "
        f"candidates: {shown} (see `racooper-sumo scenario info --net {net_path}`)"
    )


def _wrap_angle_rad(angle_rad: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return float(np.pi - np.mod(np.pi - angle_rad, 2 * np.pi))


def _segment_heading_rad(start_xy, end_xy) -> float:
    return float(np.arctan2(end_xy[1] - start_xy[1], end_xy[0] - start_xy[0]))


def _movements(junction) -> tuple[Movement, ...]:
    movements = []
    for in_edge in junction.getIncoming():
        in_shape = in_edge.getShape()
        heading_in_rad = _segment_heading_rad(in_shape[-2], in_shape[-1])
        for out_edge in in_edge.getOutgoing():
            out_shape = out_edge.getShape()
            heading_out_rad = _segment_heading_rad(out_shape[0], out_shape[1])
            turn_rad = _wrap_angle_rad(heading_out_rad - heading_in_rad)
            if abs(turn_rad) > U_TURN_THRESHOLD_RAD:
                continue
            if turn_rad > TURN_THRESHOLD_RAD:
                turn = "left"
            elif turn_rad < -TURN_THRESHOLD_RAD:
                turn = "right"
            else:
                turn = "straight"
            movements.append(Movement(in_edge.getID(), out_edge.getID(), turn, turn_rad))
    return tuple(sorted(movements))


def _polygon_ccw(points: np.ndarray) -> np.ndarray:
    if len(points) > 1 and np.array_equal(points[0], points[-1]):
        points = points[:-1]
    x, y = points[:, 0], points[:, 1]
    signed_area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if signed_area < 0:
        points = points[::-1]
    points = np.ascontiguousarray(points, dtype=np.float64)
    points.setflags(write=False)
    return points


def load_buildings(path: str | Path) -> tuple[Building, ...]:
    """Buildings of a SUMO polygon file: every ``<poly>`` of type ``building``.

    The roof height comes from the polygon's ``<param key="height">`` [m], else
    ``DEFAULT_BUILDING_HEIGHT_M``. Polygons of other types (e.g. ``parking``) are skipped.
    """
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"buildings file {path}: not found; pass an existing .poly.xml file")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ScenarioError(
            f"buildings file {path}: not valid XML ({exc}); fix the file or pass another"
        ) from None
    buildings = []
    for poly in root.iter("poly"):
        if poly.get("type", "building") != "building":
            continue
        poly_id = poly.get("id", "")
        where = f"buildings file {path}, poly {poly_id!r}"
        try:
            points = np.array(
                [[float(v) for v in p.split(",")[:2]] for p in poly.get("shape", "").split()],
                dtype=np.float64,
            )
        except ValueError:
            raise ScenarioError(
                f"{where}: shape must be 'x,y x,y ...' in metres, got {poly.get('shape')!r}"
            ) from None
        polygon = _polygon_ccw(points.reshape(-1, 2))
        if len(polygon) < 3:
            raise ScenarioError(f"{where}: shape needs at least 3 distinct vertices")
        height_m = DEFAULT_BUILDING_HEIGHT_M
        for param in poly.iter("param"):
            if param.get("key") == "height":
                try:
                    height_m = float(param.get("value", ""))
                except ValueError:
                    height_m = -1.0
                if not height_m > 0:
                    raise ScenarioError(
                        f"{where}: param height={param.get('value')!r} must be a number > 0 [m]"
                    )
        buildings.append(Building(id=poly_id, polygon_xy_m=polygon, height_m=height_m))
    return tuple(buildings)


def load_scenario(
    net_path: str | Path,
    buildings_path: str | Path | None = None,
    rsu_junction: str | None = None,
) -> ScenarioInfo:
    """Read a SUMO net (and its buildings) into a ``ScenarioInfo``.

    ``buildings_path`` defaults to ``buildings.poly.xml`` beside the net when that file exists;
    otherwise the scenario has no buildings. ``rsu_junction``: the id of the junction the RSU
    stands at; default: the one with most incoming edges (ties: lowest id).
    """
    net_path = Path(net_path)
    net = _read_net(net_path)
    junction = _rsu_junction(net, net_path, rsu_junction)
    if buildings_path is None:
        beside = net_path.parent / BUILDINGS_FILE_NAME
        buildings = load_buildings(beside) if beside.is_file() else ()
    else:
        buildings = load_buildings(buildings_path)
    edges = net.getEdges(withInternal=False)
    incoming = sorted(junction.getIncoming(), key=lambda e: e.getID())
    outgoing = sorted(junction.getOutgoing(), key=lambda e: e.getID())
    x_min, y_min, x_max, y_max = net.getBoundary()
    x_m, y_m = junction.getCoord()[:2]
    crossings = sorted(crossing_junctions(net), key=lambda n: n.getID())
    return ScenarioInfo(
        net_path=net_path,
        junction_id=junction.getID(),
        rsu_xy_m=(float(x_m), float(y_m)),
        num_edges=len(edges),
        lanes_per_edge={e.getID(): e.getLaneNumber() for e in edges},
        approach_lengths_m={e.getID(): float(e.getLength()) for e in incoming},
        incoming_edges=tuple(e.getID() for e in incoming),
        outgoing_edges=tuple(e.getID() for e in outgoing),
        buildings=buildings,
        bounds_m=(float(x_min), float(y_min), float(x_max), float(y_max)),
        movements=_movements(junction),
        crossing_movements={n.getID(): _movements(n) for n in crossings},
        edge_from_node={e.getID(): e.getFromNode().getID() for e in edges},
        edge_to_node={e.getID(): e.getToNode().getID() for e in edges},
    )


def _optional_source(source_dir: Path, suffix: str) -> Path | None:
    found = sorted(source_dir.glob(f"*{suffix}"))
    if len(found) > 1:
        raise ScenarioError(
            f"net sources {source_dir}: {len(found)} *{suffix} files "
            f"({', '.join(p.name for p in found)}); keep exactly one"
        )
    return found[0] if found else None


def _required_source(source_dir: Path, suffix: str) -> Path:
    found = _optional_source(source_dir, suffix)
    if found is None:
        raise ScenarioError(f"net sources {source_dir}: no *{suffix} file; add one")
    return found


def build_net(source_dir: str | Path, out_path: str | Path | None = None) -> Path:
    """Build a net with the wheel's netconvert from the plain XML sources in ``source_dir``.

    Sources: one ``*.nod.xml`` and one ``*.edg.xml``, plus ``*.con.xml`` (lane connections)
    and ``*.tll.xml`` (signal programs) when present. ``out_path`` defaults to
    ``<nodes stem>.net.xml`` in ``source_dir``. Returns the written net's path.
    """
    source_dir = Path(source_dir)
    if not source_dir.is_dir():
        raise ScenarioError(f"net sources {source_dir}: not a directory")
    nodes = _required_source(source_dir, ".nod.xml")
    edges = _required_source(source_dir, ".edg.xml")
    connections = _optional_source(source_dir, ".con.xml")
    lights = _optional_source(source_dir, ".tll.xml")
    if out_path is None:
        out_path = source_dir / (nodes.name.removesuffix(".nod.xml") + ".net.xml")
    out_path = Path(out_path).resolve()
    out_path.parent.mkdir(parents=True, exist_ok=True)
    # Run inside source_dir with relative names so the net's header records no local paths.
    try:
        out_arg = os.path.relpath(out_path, source_dir.resolve())
    except ValueError:  # another drive on Windows
        out_arg = str(out_path)
    cmd = [str(sumo_binary("netconvert")), "-n", nodes.name, "-e", edges.name]
    if connections is not None:
        cmd += ["-x", connections.name]
    if lights is not None:
        cmd += ["-i", lights.name]
    cmd += [*NETCONVERT_OPTIONS, "-o", out_arg]
    env = dict(os.environ, SUMO_HOME=str(sumo_home()))  # enables XML schema validation
    result = subprocess.run(cmd, cwd=source_dir, env=env, capture_output=True, text=True)
    if result.returncode != 0 or not out_path.is_file():
        # netconvert ends with "Quitting (on error)."; the last "Error:" line says why.
        lines = [ln.strip() for ln in result.stderr.splitlines() if ln.strip()]
        errors = [ln for ln in lines if ln.startswith("Error:")]
        reason = (errors or lines or [f"exit status {result.returncode}"])[-1]
        raise ScenarioError(f"netconvert on {source_dir} failed: {reason}")
    return out_path
