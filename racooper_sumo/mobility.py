"""Vehicle mobility from SUMO through libsumo: traffic demand, one step per perception period,
snapshot arrays of the vehicles, and the choice of CAVs around the RSU.

Coordinates are SUMO/net coordinates [m] (the bundled net has the RSU junction at the origin);
headings are counter-clockwise from +x (east) [rad], wrapped to (-pi, pi].

Traffic (``write_routes``): one SUMO flow per route of the demand (`demand`: the RSU
junction's movements on a lone crossing, turns by the same shares at every crossing of a city,
trips on a net without entries) with Poisson departures (``period="exp(rate)"``); the rates of
an approach sum to ``density_veh_per_h / 3600`` [veh/s].
Vehicle types are drawn per vehicle from a ``vTypeDistribution`` (car, truck, bus). Every type's
``maxSpeed`` and ``desiredMaxSpeed`` are the speed cap and its speed factor is at most 1, so each
vehicle cruises at ``speedFactor * cap <= cap``. SUMO's own RNG, seeded from the instance's
``numpy.random.SeedSequence``, realises the arrivals, types and speed factors; the route file
itself is a deterministic function of the configuration and the net.
"""

from __future__ import annotations

import hashlib
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple

import libsumo
import numpy as np

from racooper_sumo.config import TrafficConfig
from racooper_sumo.demand import MIN_FLOW_RATE_PER_S, demand_flows
from racooper_sumo.scenario import ScenarioError, ScenarioInfo, load_scenario


class VehicleTypeSpec(NamedTuple):
    """Body of one SUMO vehicle type [m] and its SUMO vehicle class."""

    length_m: float
    width_m: float
    height_m: float
    vclass: str


VEHICLE_TYPE_SETS = {
    "v2x_sim": {
        "car": VehicleTypeSpec(4.5, 1.8, 1.5, "passenger"),
        "truck": VehicleTypeSpec(8.0, 2.5, 3.5, "truck"),
        "bus": VehicleTypeSpec(12.0, 2.55, 3.2, "bus"),
    },
    "tr37885": {
        "car": VehicleTypeSpec(5.0, 2.0, 1.6, "passenger"),
        "truck": VehicleTypeSpec(13.0, 2.6, 3.0, "truck"),
        "bus": VehicleTypeSpec(13.0, 2.6, 3.0, "bus"),
    },
}
"""Bodies [m] of the generated traffic's types, per `TrafficConfig.vehicle_types`: ``v2x_sim``
(V2X-Sim/CARLA-like sizes) or ``tr37885`` (3GPP TR 37.885 Table 6.1.1-1's vehicle types:
passenger vehicle 5 x 2 x 1.6 m, bus/truck 13 x 2.6 x 3 m)."""

VEHICLE_TYPES = VEHICLE_TYPE_SETS["v2x_sim"]
"""The default set (``traffic.vehicle_types = "v2x_sim"``)."""


def vehicle_types(traffic: TrafficConfig) -> dict[str, VehicleTypeSpec]:
    """The vehicle types of ``traffic`` (`VEHICLE_TYPE_SETS`)."""
    return VEHICLE_TYPE_SETS[traffic.vehicle_types]


SPEED_FACTOR = "normc(0.9,0.1,0.5,1.0)"
"""Per-vehicle factor on the speed cap: normal, mean 0.9, sd 0.1, clipped to [0.5, 1.0]."""

TIME_TO_TELEPORT_S = 60.0
"""SUMO --time-to-teleport: a vehicle stuck this long [s] (a gridlock in the junction) is
moved ahead along its route; while teleporting it is not in the snapshot."""

MAX_DEPART_DELAY_S = 30.0
"""SUMO --max-depart-delay: a vehicle that cannot enter its approach for this long [s] is
dropped. Above the crossing's capacity (roughly 800-1000 veh/h per approach at a 25 km/h cap)
the approaches then hold full queues instead of an ever-growing backlog of waiting insertions."""

ROUTE_DURATION_S = 86_400.0
"""End of the generated flows [s of simulated time]: one day, longer than any run."""


class VehicleSnapshot(NamedTuple):
    """The vehicles in the network at ``time_s`` [s], one entry per vehicle, SUMO's order.

    ``x_m``, ``y_m``: centre of the vehicle's body [m] (SUMO reports the front bumper; this is
    shifted back by half the length along the heading). ``heading_rad``: counter-clockwise from
    +x, in (-pi, pi]. ``speed_mps`` [m/s]; ``length_m``, ``width_m``, ``height_m`` [m]. Float
    arrays are float64, shape [N]; ``ids`` and ``vtype`` are str arrays [N]. Vehicles that are
    teleporting (on no lane) are left out.
    """

    time_s: float
    ids: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    heading_rad: np.ndarray
    speed_mps: np.ndarray
    length_m: np.ndarray
    width_m: np.ndarray
    height_m: np.ndarray
    vtype: np.ndarray

    @property
    def num_vehicles(self) -> int:
        return len(self.ids)


class CavSelection(NamedTuple):
    """The M CAV slots of a period. Shape [M] each.

    ``indices`` into the snapshot's arrays, -1 for a padded slot; ``mask`` True where the slot
    holds a vehicle; ``ids`` the vehicle ids, "" for a padded slot.
    """

    indices: np.ndarray
    mask: np.ndarray
    ids: np.ndarray


def heading_from_sumo_angle(angle_deg: np.ndarray) -> np.ndarray:
    """Heading [rad] counter-clockwise from +x, in (-pi, pi], from SUMO's angle [deg]
    (clockwise from north)."""
    heading_rad = np.pi / 2 - np.radians(angle_deg)
    return np.pi - np.mod(np.pi - heading_rad, 2 * np.pi)


def select_cavs(
    snapshot: VehicleSnapshot,
    rsu_xy_m: tuple[float, float],
    num_cavs: int,
    range_m: float,
    eligible: np.ndarray | None = None,
) -> CavSelection:
    """The ``num_cavs`` vehicles nearest the RSU (2-D distance) within ``range_m`` [m].

    Slots are sorted by distance, ties by id; when fewer vehicles are in range the remaining
    slots are padded (index -1, mask False, id ""). ``eligible`` [N] bool: the vehicles that
    may take a slot (a city's: those associated with this RSU); default all.
    """
    if isinstance(num_cavs, bool) or not isinstance(num_cavs, (int, np.integer)) or num_cavs < 0:
        raise ValueError(f"num_cavs={num_cavs!r} must be a whole number >= 0")
    if not range_m > 0:
        raise ValueError(f"range_m={range_m!r} must be > 0 [m]")
    distance_m = np.hypot(snapshot.x_m - rsu_xy_m[0], snapshot.y_m - rsu_xy_m[1])
    in_range = distance_m <= range_m
    if eligible is not None:
        in_range &= eligible
    in_range = np.flatnonzero(in_range)
    order = np.lexsort((snapshot.ids[in_range], distance_m[in_range]))
    chosen = in_range[order][:num_cavs]
    indices = np.full(num_cavs, -1, dtype=np.int64)
    indices[: len(chosen)] = chosen
    mask = indices >= 0
    ids = np.full(num_cavs, "", dtype=object)
    ids[: len(chosen)] = snapshot.ids[chosen]
    return CavSelection(indices=indices, mask=mask, ids=ids.astype(str))


def connected_share_draw(ids: np.ndarray, seed: int) -> np.ndarray:
    """A fixed uniform draw in [0, 1) per vehicle id, from (``seed``, id) alone. Shape [N].

    A vehicle is connected (a CAV) when its draw is below the penetration, so it stays connected
    for its whole trip, whichever periods are looked at, and no global RNG is read.
    """
    draws = np.empty(len(ids))
    for i, vehicle_id in enumerate(ids):
        digest = hashlib.blake2b(f"{seed}:{vehicle_id}".encode(), digest_size=8).digest()
        draws[i] = int.from_bytes(digest, "little") / 2.0**64
    return draws


class CavSlots:
    """The M link slots held by connected vehicles in the RSU's range (V2X-Sim-like CAVs).

    A share ``penetration`` of the vehicles is connected (`connected_share_draw` below it). Each
    `update`, a slot whose vehicle left the range (or the network) is freed; free slots are then
    filled by connected vehicles in range that hold no slot, in the order of their draw (a
    random order independent of where they are, so CAVs are spread over the roads rather than
    the M nearest the junction), ties by id. A vehicle keeps its slot while it stays in range.
    Fewer connected vehicles than slots: the rest are padded (index -1, mask False, id "").

    ``rule="nearest"`` gives the earlier rule instead: every vehicle is a candidate and the slots
    are the M nearest the RSU, re-chosen each period (`select_cavs`).
    """

    RULES = ("connected", "nearest")

    def __init__(
        self, num_slots: int, range_m: float, penetration: float, seed: int, rule: str = "connected"
    ) -> None:
        if isinstance(num_slots, bool) or not isinstance(num_slots, (int, np.integer)):
            raise ValueError(f"num_slots={num_slots!r} must be a whole number >= 0")
        if num_slots < 0:
            raise ValueError(f"num_slots={num_slots!r} must be a whole number >= 0")
        if not range_m > 0:
            raise ValueError(f"range_m={range_m!r} must be > 0 [m]")
        if not 0 < penetration <= 1:
            raise ValueError(f"penetration={penetration!r} must be in (0, 1]")
        if rule not in self.RULES:
            raise ValueError(f"rule={rule!r} must be one of {', '.join(self.RULES)}")
        self.num_slots = int(num_slots)
        self.range_m = float(range_m)
        self.penetration = float(penetration)
        self.seed = int(seed)
        self.rule = rule
        self.slot_ids: list[str] = [""] * self.num_slots
        self._draw: dict[str, float] = {}

    @classmethod
    def for_traffic(cls, traffic: TrafficConfig, num_slots: int, seed: int) -> CavSlots:
        """The CAV rule of ``traffic`` for one SUMO run (its draws keyed by the run's seed)."""
        return cls(
            num_slots, traffic.cav_range_m, traffic.cav_penetration, seed, rule=traffic.cav_rule
        )

    def connected(self, snapshot: VehicleSnapshot) -> np.ndarray:
        """[N] bool: the snapshot's connected vehicles (every vehicle under ``nearest``)."""
        if self.rule == "nearest":
            return np.ones(snapshot.num_vehicles, dtype=bool)
        return connected_share_draw(snapshot.ids, self.seed) < self.penetration

    def update(
        self,
        snapshot: VehicleSnapshot,
        rsu_xy_m: tuple[float, float],
        eligible: np.ndarray | None = None,
    ) -> CavSelection:
        """The slots for ``snapshot`` (call once per period, in time order). ``eligible`` [N]
        bool: the vehicles that may hold a slot (a city's: those associated with this RSU; a
        vehicle that hands over leaves its slot); default all."""
        if self.rule == "nearest":
            return select_cavs(snapshot, rsu_xy_m, self.num_slots, self.range_m, eligible)
        distance_m = np.hypot(snapshot.x_m - rsu_xy_m[0], snapshot.y_m - rsu_xy_m[1])
        in_range = distance_m <= self.range_m
        new = [v for v in snapshot.ids if v not in self._draw]
        self._draw.update(zip(new, connected_share_draw(np.array(new), self.seed), strict=True))
        self._draw = {v: self._draw[v] for v in snapshot.ids}  # forget vehicles that left
        draw = np.array([self._draw[v] for v in snapshot.ids])
        candidates = in_range & (draw < self.penetration)
        if eligible is not None:
            candidates &= eligible
        position = {v: i for i, v in enumerate(snapshot.ids)}
        slots = [v if v in position and candidates[position[v]] else "" for v in self.slot_ids]
        holding = np.isin(snapshot.ids, [v for v in slots if v])
        free = np.flatnonzero(candidates & ~holding)
        order = free[np.lexsort((snapshot.ids[free], draw[free]))]
        newcomers = iter(snapshot.ids[order].tolist())
        slots = [v or next(newcomers, "") for v in slots]
        self.slot_ids = slots
        indices = np.array([position[v] if v else -1 for v in slots], dtype=np.int64)
        return CavSelection(indices=indices, mask=indices >= 0, ids=np.array(slots, dtype=str))


def _vtype_shares(traffic: TrafficConfig) -> dict[str, float]:
    return {
        "car": max(0.0, 1.0 - traffic.truck_share - traffic.bus_share),
        "truck": traffic.truck_share,
        "bus": traffic.bus_share,
    }


def write_routes(
    path: str | Path,
    traffic: TrafficConfig,
    scenario: ScenarioInfo,
    duration_s: float = ROUTE_DURATION_S,
) -> Path:
    """Write the SUMO route file (``.rou.xml``) of the traffic demand; returns its path.

    One ``<flow>`` per route of `demand.demand_flows` from t = 0 to ``duration_s``, with
    ``period="exp(rate)"`` (exponential gaps: a Poisson process), type drawn from the
    ``mixed`` vTypeDistribution, ``departLane="best"`` (the lane that leads to the exit) and
    ``departSpeed="max"`` (as fast as safe).
    """
    if not duration_s > 0:
        raise ValueError(f"duration_s={duration_s!r} must be > 0 [s]")
    path = Path(path)
    cap_mps = f"{traffic.max_speed_mps:.6f}"
    root = ET.Element("routes")
    distribution = ET.SubElement(root, "vTypeDistribution", id="mixed")
    types = vehicle_types(traffic)
    for name, vtype_share in _vtype_shares(traffic).items():
        spec = types[name]
        ET.SubElement(
            distribution,
            "vType",
            id=name,
            vClass=spec.vclass,
            length=f"{spec.length_m}",
            width=f"{spec.width_m}",
            height=f"{spec.height_m}",
            maxSpeed=cap_mps,
            desiredMaxSpeed=cap_mps,
            speedFactor=SPEED_FACTOR,
            probability=f"{vtype_share:.6f}",
        )
    vclasses = {types[name].vclass for name, share in _vtype_shares(traffic).items() if share > 0}
    for flow in demand_flows(traffic, scenario, vclasses):
        ET.SubElement(root, "route", id=flow.id, edges=" ".join(flow.edges))
        ET.SubElement(
            root,
            "flow",
            id=flow.id,
            type="mixed",
            route=flow.id,
            begin="0",
            end=f"{duration_s:.3f}",
            period=f"exp({_rate_text(flow.rate_per_s)})",
            departLane="best",
            departSpeed="max",
        )
    ET.indent(root)
    path.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)
    return path


def _rate_text(rate_per_s: float) -> str:
    """A flow's rate as written: nine decimals, or six significant digits where nine decimals
    would keep fewer than four (a whole approach under `demand.MIN_FLOW_RATE_PER_S`)."""
    return f"{rate_per_s:.9f}" if rate_per_s >= MIN_FLOW_RATE_PER_S else f"{rate_per_s:.5e}"


_active: SumoMobility | None = None
"""The SumoMobility whose simulation libsumo runs now (libsumo holds one per process)."""


def sumo_running_here() -> bool:
    """Whether this process's libsumo runs a simulation now (it holds one per process)."""
    return _active is not None or bool(libsumo.simulation.isLoaded())


def sumo_seed_of(seed: int | np.random.SeedSequence) -> int:
    """SUMO's ``--seed`` for a run seeded with ``seed`` (a whole number or a SeedSequence): the
    sequence's first 32-bit word modulo 2^31 - 1 (SUMO takes a positive int)."""
    sequence = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return int(sequence.generate_state(1)[0] % (2**31 - 1))


class SumoMobility:
    """One SUMO simulation of the scenario, advanced one perception period per step.

    SUMO's step length is the period, so ``step_period`` is exactly one SUMO step. SUMO's
    ``--seed`` comes from ``numpy.random.SeedSequence(seed)`` (or from ``seed`` itself when it
    is a SeedSequence, e.g. a child the caller spawned for mobility): the same seed gives
    identical snapshots. libsumo runs one simulation per process, so only one instance can be
    started at a time.
    """

    def __init__(
        self,
        net_path: str | Path,
        traffic: TrafficConfig,
        period_s: float,
        seed: int | np.random.SeedSequence,
        buildings_path: str | Path | None = None,
        work_dir: str | Path | None = None,
    ) -> None:
        if not period_s > 0 or abs(period_s * 1e3 - round(period_s * 1e3)) > 1e-9:
            raise ValueError(
                f"period_s={period_s!r} must be > 0 and a whole number of milliseconds "
                "(SUMO's time resolution)"
            )
        step_ms = traffic.sumo_step_ms or round(period_s * 1e3)
        if round(period_s * 1e3) % step_ms:
            raise ValueError(
                f"traffic.sumo_step_ms={traffic.sumo_step_ms} must divide the period "
                f"({round(period_s * 1e3)} ms); use 0 for one SUMO step per period"
            )
        self.scenario: ScenarioInfo = load_scenario(
            net_path, buildings_path, traffic.rsu_junction or None
        )
        self.traffic = traffic
        self.period_s = float(period_s)
        self.step_s = step_ms / 1e3
        """SUMO's step length [s]: the period, or ``traffic.sumo_step_ms`` when set."""
        self.seed = seed
        self.sumo_seed = sumo_seed_of(seed)
        self.work_dir = Path(work_dir) if work_dir is not None else None
        self.warmup_steps = int(round(traffic.effective_warmup_s / self.step_s))
        self.routes_path: Path | None = None
        self._tmp: tempfile.TemporaryDirectory | None = None
        self._body: dict[str, tuple[float, float, float, str]] = {}
        self._started = False

    @property
    def rsu_xy_m(self) -> tuple[float, float]:
        """RSU position [m]: the centre of the scenario's main junction."""
        return self.scenario.rsu_xy_m

    @property
    def time_s(self) -> float:
        """Simulated time [s]."""
        self._require_started()
        return float(libsumo.simulation.getTime())

    def sumo_command(self, routes_path: Path) -> list[str]:
        """The SUMO command line of this simulation."""
        return [
            "sumo",
            "-n", str(self.scenario.net_path),
            "-r", str(routes_path),
            "--step-length", f"{self.step_s:.3f}",
            "--seed", str(self.sumo_seed),
            "--no-step-log", "true",
            "--no-warnings", "true",
            "--duration-log.disable", "true",
            "--time-to-teleport", f"{TIME_TO_TELEPORT_S:g}",
            "--max-depart-delay", f"{MAX_DEPART_DELAY_S:g}",
            # Overlaps of the simple car-following model are reported, not teleported away.
            "--collision.action", "warn",
        ]  # fmt: skip

    def start(self) -> SumoMobility:
        """Write the routes, start SUMO and run the warm-up (``traffic.effective_warmup_s``
        rounded to whole SUMO steps)."""
        global _active
        if self._started:
            raise RuntimeError("this SumoMobility is already started; call close() first")
        if sumo_running_here():
            raise RuntimeError(
                "libsumo runs one simulation per process; close the other or use a separate process"
            )
        if self.work_dir is None:
            self._tmp = route_temp_dir()
            route_dir = Path(self._tmp.name)
        else:
            route_dir = self.work_dir
        self.routes_path = write_routes(route_dir / "traffic.rou.xml", self.traffic, self.scenario)
        try:
            with _native_stderr() as sumo_output:
                libsumo.start(self.sumo_command(self.routes_path))
        except libsumo.TraCIException as exc:
            if libsumo.simulation.isLoaded():
                libsumo.close()
            self._cleanup()
            errors = [line for line in sumo_output if line.startswith("Error:")]
            reason = errors[0][len("Error:") :].strip() if errors else str(exc).strip()
            more = f" (and {len(errors) - 1} more errors)" if len(errors) > 1 else ""
            raise ScenarioError(
                f"SUMO rejected net {self.scenario.net_path}: {reason}{more}; fix the net, "
                "or rebuild it from its sources with `racooper-sumo scenario build`"
            ) from None
        _active = self
        self._started = True
        for _ in range(self.warmup_steps):
            libsumo.simulationStep()
        return self

    def step_period(self) -> VehicleSnapshot:
        """Advance SUMO by one period and return the new snapshot."""
        return self.advance(self.period_s)

    def advance(self, seconds: float) -> VehicleSnapshot:
        """Advance SUMO by ``seconds`` (a whole number of SUMO steps; 0 stays) and return the
        snapshot reached."""
        self._require_started()
        steps = round(seconds / self.step_s)
        if seconds < 0 or abs(steps * self.step_s - seconds) > 1e-9:
            raise ValueError(
                f"advance by {seconds!r} s: must be >= 0 and a whole number of SUMO steps "
                f"of {self.step_s:g} s"
            )
        for _ in range(steps):
            libsumo.simulationStep()
        return self.snapshot()

    def snapshot(self) -> VehicleSnapshot:
        """The vehicles in the network now (none teleporting)."""
        self._require_started()
        vehicle = libsumo.vehicle
        ids = [v for v in vehicle.getIDList() if vehicle.getLaneID(v)]
        # A vehicle's body and type never change here: read them once, when it is first seen.
        body = {v: self._body.get(v) or self._read_body(v) for v in ids}
        self._body = body
        n = len(ids)
        front_xy_m = np.array([vehicle.getPosition(v) for v in ids], dtype=np.float64)
        front_xy_m = front_xy_m.reshape(n, 2)
        angle_deg = np.array([vehicle.getAngle(v) for v in ids], dtype=np.float64)
        speed_mps = np.array([vehicle.getSpeed(v) for v in ids], dtype=np.float64)
        dims = np.array([body[v][:3] for v in ids], dtype=np.float64).reshape(n, 3)
        heading_rad = heading_from_sumo_angle(angle_deg)
        half_length_m = 0.5 * dims[:, 0]
        return VehicleSnapshot(
            time_s=float(libsumo.simulation.getTime()),
            ids=np.array(ids, dtype=str),
            x_m=front_xy_m[:, 0] - half_length_m * np.cos(heading_rad),
            y_m=front_xy_m[:, 1] - half_length_m * np.sin(heading_rad),
            heading_rad=heading_rad,
            speed_mps=speed_mps,
            length_m=dims[:, 0].copy(),
            width_m=dims[:, 1].copy(),
            height_m=dims[:, 2].copy(),
            vtype=np.array([body[v][3] for v in ids], dtype=str),
        )

    def close(self) -> None:
        """Stop SUMO (if started) and remove the temporary route file."""
        global _active
        if self._started:
            if libsumo.simulation.isLoaded():
                libsumo.close()
            self._started = False
            _active = None
            self._body = {}
        self._cleanup()

    def __enter__(self) -> SumoMobility:
        return self.start()

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @staticmethod
    def _read_body(vehicle_id: str) -> tuple[float, float, float, str]:
        vehicle = libsumo.vehicle
        return (
            vehicle.getLength(vehicle_id),
            vehicle.getWidth(vehicle_id),
            vehicle.getHeight(vehicle_id),
            vehicle.getTypeID(vehicle_id),
        )

    def _require_started(self) -> None:
        if not self._started:
            raise RuntimeError(
                "SumoMobility is not started; call start() or use it in a with block"
            )

    def _cleanup(self) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


ROUTE_DIR_PREFIX = "racooper_sumo_"


def route_temp_dir() -> tempfile.TemporaryDirectory:
    """A temporary folder for a simulation's route file, named after this process
    (``racooper_sumo_<pid>_...``). Folders left by processes that no longer run (killed with
    SIGKILL, where no clean-up can run) are removed first; SIGTERM is handled by the command
    line, which exits through the normal clean-up."""
    import os
    import shutil

    root = Path(tempfile.gettempdir())
    for stale in root.glob(f"{ROUTE_DIR_PREFIX}*_*"):
        pid_text = stale.name[len(ROUTE_DIR_PREFIX) :].split("_", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid():
            continue
        try:
            os.kill(int(pid_text), 0)
        except ProcessLookupError:
            shutil.rmtree(stale, ignore_errors=True)
        except PermissionError:
            pass  # another user's live process
    return tempfile.TemporaryDirectory(prefix=f"{ROUTE_DIR_PREFIX}{os.getpid()}_")


class _native_stderr:
    """Collect what native code (SUMO inside libsumo) writes to file descriptor 2 while the
    block runs, as a list of lines; it is written back to stderr unless the block failed (then
    the caller reports it in one line)."""

    def __enter__(self) -> list[str]:
        import os
        import sys

        sys.stderr.flush()
        self._lines: list[str] = []
        self._file = tempfile.TemporaryFile()
        self._saved = os.dup(2)
        os.dup2(self._file.fileno(), 2)
        return self._lines

    def __exit__(self, exc_type, exc, traceback) -> None:
        import os
        import sys

        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._file.seek(0)
        text = self._file.read().decode(errors="replace")
        self._file.close()
        self._lines.extend(line for line in text.splitlines() if line.strip())
        if exc_type is None and text:
            sys.stderr.write(text)
