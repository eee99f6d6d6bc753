"""The city as a multi-agent environment: a PettingZoo ParallelEnv whose agents are the RSUs.

Each agent is one RSU of a city on one SUMO run (`live.CityScenes`), with the single-RSU
environment's observation and action (`rl.env.RACooperEnv`): s_eta (Eq. 20) of its own M
CAVs, float32 [3M + MK + 1], and MultiDiscrete([K] * M + [P] * M) (RB then power level per
link). One perception period is one episode for every agent, all stepping together: at each
step the CAVs of the other co-band RSUs interfere on the RBs they were given
(`phy.interference`), so what one RSU hears depends on the others' actions. An agent whose
period terminates (nothing left to send) or is truncated (T steps done) leaves ``agents``; the
episode ends when none is left, and `reset` starts the next period.

libsumo runs one simulation per process: the first city env of a process runs its SUMO here,
a further one (while another env holds libsumo) in a worker process (`CityScansWorker`), which
sends the scans; the backbone runs here either way, so the numbers do not depend on where SUMO
ran. Several city envs therefore live in one process (PettingZoo's ``parallel_seed_test``
makes two).

Per agent: ``rewards`` Eq. (21) of its own links, ``infos`` the unweighted ``reward_terms``
(``rate`` [Mbit/s], ``det_loss_drop``), ``det_loss`` and ``handovers`` (connected vehicles
handed over into the RSU before this period).

    env = racooper_sumo.city.parallel_env(net="sumo_scenarios/grid/grid.net.xml")
    observations, infos = env.reset(seed=0)
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from pettingzoo import ParallelEnv

from racooper_sumo.config import SimConfig
from racooper_sumo.live import CityScan, CityScenes, perceive_city
from racooper_sumo.mobility import sumo_running_here, sumo_seed_of
from racooper_sumo.perception.detector import EncodedBatch, load_detector
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.phy.interference import CrossChannels, reuse_bands
from racooper_sumo.phy.period_channel import draw_period_channel
from racooper_sumo.rl.allocators import NO_RB
from racooper_sumo.rl.city_evaluate import CROSS_STREAM, _interference_of, rsu_stream
from racooper_sumo.rl.env import (
    OBS_BOUND,
    VALUE_SCALE,
    WorkerClient,
    serve,
)
from racooper_sumo.rl.evaluate import _streams
from racooper_sumo.rl.period import CollaborativePeriods, observation
from racooper_sumo.scenario import (
    ALL_RSU_JUNCTIONS,
    ScenarioError,
    load_scenario,
    rsu_junction_ids,
)


class CityParallelEnv(ParallelEnv):
    """RSUs of one SUMO run as PettingZoo agents (see the module docstring).

    Args:
        net: SUMO .net.xml (e.g. the bundled ``sumo_scenarios/grid/grid.net.xml``).
        config: simulation configuration (default `SimConfig()`).
        rsu_junction: ``all`` (an RSU at every crossing), a comma list of junction ids or one
            id (`scenario.rsu_junction_ids`); the agents are named by these ids.
        detector_path: frozen backbone weights (default: the shipped ones).
        seed: seed of every stream until `reset` is given one (default ``config.seed``).
    """

    metadata = {"name": "racooper_city_v0", "render_modes": []}
    render_mode = None

    def __init__(
        self,
        net: str | Path,
        config: SimConfig | None = None,
        rsu_junction: str = ALL_RSU_JUNCTIONS,
        detector_path: str | Path | None = None,
        seed: int | None = None,
    ) -> None:
        self.config = config or SimConfig()
        config = self.config
        self.net = Path(net)
        self.possible_agents = list(rsu_junction_ids(self.net, rsu_junction))
        self.agents: list[str] = []
        self.detector = load_detector(detector_path, config.perception, config.features)
        m, k = config.channel.num_links, config.channel.num_rbs
        p = len(config.channel.power_levels_dbm)
        self._observation_space = spaces.Box(
            -OBS_BOUND, OBS_BOUND, (3 * m + m * k + 1,), np.float32
        )
        self._action_space = spaces.MultiDiscrete([k] * m + [p] * m)
        self._seed = config.seed if seed is None else int(seed)
        self._city: CityScenes | CityScansWorker | None = None
        self._periods: CollaborativePeriods | None = None
        self._interference = None
        self._handovers = np.zeros(len(self.possible_agents), dtype=np.int64)
        self._step = 0

    def observation_space(self, agent: str) -> spaces.Box:
        return self._observation_space

    def action_space(self, agent: str) -> spaces.MultiDiscrete:
        return self._action_space

    # -- episodes ----------------------------------------------------------------------
    def _restart(self, seed: int) -> None:
        """(Re)start SUMO and every stream from ``seed``, as `run_city_episodes` lays them."""
        self.agents = []
        config, num_rsus = self.config, len(self.possible_agents)
        timing = config.timing
        streams = _streams(seed)
        sumo_seed = sumo_seed_of(streams.sumo)
        self._channels = [
            V2IChannel(
                config.channel,
                timing.substep_s,
                np.random.default_rng(rsu_stream(streams.channel, r)),
            )
            for r in range(num_rsus)
        ]
        lidar = [np.random.default_rng(rsu_stream(streams.lidar, r)) for r in range(num_rsus)]
        run = (config, self.net, tuple(self.possible_agents), sumo_seed, lidar)
        if isinstance(self._city, CityScansWorker):
            self._city.start(*run)
        else:
            if self._city is not None:
                self._city.close()
                self._city = None
            if sumo_running_here():  # another env holds this process's libsumo
                worker = CityScansWorker()
                worker.start(*run)
                self._city = worker
            else:
                self._city = CityScenes(*run[:3], None, *run[3:])
        bands = reuse_bands(self._city.rsu_xy_m, config.channel.reuse_factor)
        self._cross = None
        if config.channel.inter_cell_interference and len(set(bands.tolist())) < num_rsus:
            cross_seq = np.random.SeedSequence(seed, spawn_key=(CROSS_STREAM,))
            self._cross = CrossChannels(
                config.channel,
                num_rsus,
                bands,
                timing.substep_s,
                [np.random.default_rng(s) for s in cross_seq.spawn(num_rsus)],
            )
        self._periods = CollaborativePeriods(
            config,
            self.detector,
            num_rsus,
            self._channels[0].power_levels_w,
            self._channels[0].noise_w,
        )
        self._first = True

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Start the next period at every RSU (``seed``: restart SUMO and every stream)."""
        del options
        if seed is not None or self._city is None:
            self._restart(self._seed if seed is None else int(seed))
        timing = self.config.timing
        scan = self._city.scan(0.0 if self._first else timing.period_s)
        city_scene = perceive_city(scan, self.detector, self.config)
        self._first = False
        scenes = city_scene.scenes
        self._handovers = city_scene.handovers
        periods = []
        for channel, scene in zip(self._channels, scenes, strict=True):
            channel.begin_period(
                scene.ids, scene.x_m, scene.y_m, scene.speed_mps, scene.rsu_xy_m, scene.mask
            )
            periods.append(
                draw_period_channel(
                    channel, scene.mask, timing.steps_per_period, timing.substeps_per_step
                )
            )
        self._interference = None
        if self._cross is not None:
            self._cross.begin_period(
                [v for scene in scenes for v in scene.ids],
                np.concatenate([scene.x_m for scene in scenes]),
                np.concatenate([scene.y_m for scene in scenes]),
                np.concatenate([scene.speed_mps for scene in scenes]),
                np.concatenate([scene.mask for scene in scenes]),
                self._city.rsu_xy_m,
            )
            gains = self._cross.draw_period(timing.steps_per_period, timing.substeps_per_step)
            self._interference = _interference_of(
                gains, self._cross.interferes, self._channels[0].power_levels_w, 1
            )
        encoded = EncodedBatch(
            *(torch.cat(parts) for parts in zip(*[s.encoded for s in scenes], strict=True))
        )
        self._periods.start(
            range(len(scenes)), periods, encoded, [scene.gt_boxes for scene in scenes]
        )
        self._step = 0
        self.agents = list(self.possible_agents)
        infos = {a: {"handovers": int(self._handovers[r])} for r, a in enumerate(self.agents)}
        return self._observations(), infos

    def _observations(self) -> dict[str, np.ndarray]:
        contexts = self._periods.contexts()
        return {
            agent: np.clip(
                observation(contexts[self.possible_agents.index(agent)], VALUE_SCALE),
                -OBS_BOUND,
                OBS_BOUND,
            )
            for agent in self.agents
        }

    def step(self, actions: dict[str, Any]):
        """One decision step of every live agent; an agent without an action (or gone) sends
        nothing. Returns PettingZoo's (observations, rewards, terminations, truncations, infos)
        of the agents live before the step."""
        if not self.agents:
            return {}, {}, {}, {}, {}
        m = self.config.channel.num_links
        num_rsus = len(self.possible_agents)
        rb = np.full((num_rsus, m), NO_RB, dtype=np.int64)
        power = np.zeros((num_rsus, m), dtype=np.int64)
        for r, agent in enumerate(self.possible_agents):
            if agent in self.agents and agent in actions:
                action = np.asarray(actions[agent], dtype=np.int64).reshape(-1)
                if action.shape != (2 * m,) or not self._action_space.contains(action):
                    raise ValueError(
                        f"action of {agent}: expected {2 * m} integers, RBs in [0, "
                        f"{self.config.channel.num_rbs}) then power levels in [0, "
                        f"{len(self.config.channel.power_levels_dbm)}), got {action.tolist()}"
                    )
                rb[r], power[r] = action[:m], action[m:]
        rb[~self._periods.cav_mask.numpy()] = NO_RB
        interference_w = (
            None if self._interference is None else self._interference(self._step, rb, power)
        )
        result = self._periods.step(rb, power, interference_w)
        self._step += 1
        live = list(self.agents)
        index = {a: self.possible_agents.index(a) for a in live}
        rewards = {a: float(result.reward[index[a]]) for a in live}
        terminations = {a: bool(result.terminated[index[a]]) for a in live}
        truncations = {a: bool(result.truncated[index[a]]) and not terminations[a] for a in live}
        infos = {
            a: {
                "reward_terms": {
                    "rate": float(result.rate_term[index[a]]),
                    "det_loss_drop": float(result.det_loss_drop[index[a]]),
                },
                "det_loss": float(result.det_loss[index[a]]),
                "handovers": int(self._handovers[index[a]]),
            }
            for a in live
        }
        observations = self._observations()
        self.agents = [a for a in live if not (terminations[a] or truncations[a])]
        return observations, rewards, terminations, truncations, infos

    def close(self) -> None:
        if self._city is not None:
            self._city.close()
            self._city = None
        self.agents = []


class CityScansWorker(WorkerClient):
    """A city's SUMO run and LiDAR scans (`live.CityScenes.scan`) in a worker process of its
    own: libsumo runs one simulation per process, so a second city env in a process runs its
    SUMO here. The backbone stays with the env (the worker sends the voxelised scans), so a
    city's numbers are the same in this process and in a worker.

    The worker is a fresh interpreter (`rl.env.spawn_worker`), not a multiprocessing child: the
    caller's script needs no ``if __name__ == "__main__"`` guard. ``start`` (re)starts its SUMO.
    """

    what = "city worker"
    reraised = {"ScenarioError": ScenarioError, "ValueError": ValueError}

    def __init__(self) -> None:
        super().__init__("racooper_sumo.city", "city_worker_main")
        self.rsu_xy_m = np.zeros((0, 2))
        """RSU positions [m] of the run started last, shape [R, 2]."""

    def start(
        self,
        config: SimConfig,
        net: Path,
        junction_ids: tuple[str, ...],
        sumo_seed: int,
        lidar_rngs: list[np.random.Generator],
    ) -> None:
        """(Re)start the worker's `live.CityScenes` (the generators travel as copies)."""
        self.rsu_xy_m = self._call("start", (config, net, junction_ids, sumo_seed, lidar_rngs))

    def scan(self, advance_s: float) -> CityScan:
        """`live.CityScenes.scan` in the worker."""
        return self._call("scan", advance_s)



def city_worker_main(fd: int) -> None:
    """Entry of a `CityScansWorker`'s process: one `live.CityScenes` (without a detector) over
    the connection on ``fd``, (re)built by ``start``, scanned by ``scan``."""
    import signal
    from multiprocessing.connection import Connection

    def _stop(signum: int, frame: object) -> None:
        raise SystemExit(128 + signum)  # through the finally below: SUMO closed, temp removed

    signal.signal(signal.SIGTERM, _stop)
    conn = Connection(fd)
    scenes: CityScenes | None = None

    def handle(command: str, argument):
        nonlocal scenes
        if command == "start":
            if scenes is not None:
                scenes.close()
                scenes = None
            config, net, junction_ids, sumo_seed, lidar_rngs = argument
            scenes = CityScenes(config, net, junction_ids, None, sumo_seed, lidar_rngs)
            return scenes.rsu_xy_m
        return scenes.scan(argument)

    try:
        serve(conn, handle)
    except (EOFError, KeyboardInterrupt):
        pass
    finally:
        if scenes is not None:
            scenes.close()


def parallel_env(net: str | Path, **kwargs: Any) -> CityParallelEnv:
    """The city of RSUs on ``net`` as a PettingZoo ParallelEnv (`CityParallelEnv`)."""
    return CityParallelEnv(net, **kwargs)


class CityVectorEnv:
    """The RSUs of one `CityParallelEnv` as the rows of a same-step-autoreset vector env
    (`rl.vector`'s contract), so that `rl.ppo.train_hppo` trains one set of HPPO weights on
    every RSU's transitions: the paper's agent shared across the city's RSUs.

    Row r is RSU ``city.possible_agents[r]``. All rows share one period: an RSU whose period
    terminates early (nothing left to send) waits for the others; while it waits its action
    is ignored, its reward is 0 and ``infos["waiting"][r]`` is True, so the learner counts no
    step and trains on no transition of it. When every RSU's period is over the next period
    starts at all of them (their last observations in ``infos["final_obs"]``).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, city: CityParallelEnv) -> None:
        self.city = city
        self.agents = list(city.possible_agents)
        self.num_envs = len(self.agents)
        self.single_observation_space = city.observation_space(self.agents[0])
        self.single_action_space = city.action_space(self.agents[0])
        self._obs = np.zeros((self.num_envs, *self.single_observation_space.shape), np.float32)

    def _stack(self, observations: dict[str, np.ndarray]) -> None:
        for r, agent in enumerate(self.agents):
            if agent in observations:
                self._obs[r] = observations[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        observations, _ = self.city.reset(seed=seed, options=options)
        self._stack(observations)
        return self._obs.copy(), {}

    def step(self, actions: np.ndarray):
        actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs, -1)
        live = set(self.city.agents)
        observations, rewards, terminations, truncations, infos = self.city.step(
            {a: actions[r] for r, a in enumerate(self.agents) if a in live}
        )
        n = self.num_envs
        reward = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        rate, drop = np.zeros(n), np.zeros(n)
        for r, agent in enumerate(self.agents):
            if agent in rewards:
                reward[r] = rewards[agent]
                terminated[r] = terminations[agent]
                truncated[r] = truncations[agent]
                rate[r] = infos[agent]["reward_terms"]["rate"]
                drop[r] = infos[agent]["reward_terms"]["det_loss_drop"]
        self._stack(observations)
        out = {
            "reward_terms": {"rate": rate, "det_loss_drop": drop},
            "waiting": np.array([a not in rewards for a in self.agents]),
        }
        if not self.city.agents:
            out["final_obs"] = self._obs.copy()
            self._stack(self.city.reset()[0])
        return self._obs.copy(), reward, terminated, truncated, out

    def close(self) -> None:
        self.city.close()


class HandoverCount(NamedTuple):
    """Handovers of the connected vehicles of a city over a stretch of simulated time."""

    minutes: float
    """Simulated minutes counted (after the warm-up)."""
    handovers: int
    """Connected vehicles handed over from one RSU to another."""
    vehicle_minutes: float
    """Connected vehicles present, summed over the periods, in minutes."""

    @property
    def per_minute(self) -> float:
        """Handovers per simulated minute in the whole city."""
        return self.handovers / self.minutes

    @property
    def per_vehicle_minute(self) -> float:
        """Handovers per connected vehicle and minute."""
        return self.handovers / self.vehicle_minutes if self.vehicle_minutes else float("nan")


def count_handovers(
    config: SimConfig, net: str | Path, rsu_junction: str, minutes: float, seed: int
) -> HandoverCount:
    """Run SUMO alone (no perception) for ``minutes`` simulated minutes after the warm-up and
    associate every vehicle once a period, as `live.CityScenes` does, counting the connected
    vehicles' handovers. The traffic is that of ``run --rsu-junction ... --seed seed``: the
    same SUMO seed and the same connected vehicles."""
    from racooper_sumo.mobility import CavSlots, SumoMobility
    from racooper_sumo.phy.association import Association

    junctions = rsu_junction_ids(Path(net), rsu_junction)
    sumo_seed = sumo_seed_of(_streams(seed).sumo)
    traffic = dataclasses.replace(config.traffic, rsu_junction=junctions[0])
    period_s = config.timing.period_s
    periods = round(minutes * 60.0 / period_s)
    if periods < 1:
        raise ValueError(f"minutes={minutes!r}: count at least one period ({period_s:g} s)")
    rsu_xy = np.array([load_scenario(net, rsu_junction=j).rsu_xy_m for j in junctions])
    association = Association(
        rsu_xy,
        config.traffic.handover_margin_db,
        config.channel.rsu_height_m,
        config.channel.vehicle_height_m,
    )
    slots = CavSlots.for_traffic(traffic, config.channel.num_links, sumo_seed)
    mobility = SumoMobility(net, traffic, period_s, seed=sumo_seed).start()
    handovers, present = 0, 0
    try:
        for step in range(periods + 1):
            snapshot = mobility.advance(0.0 if step == 0 else period_s)
            connected = slots.connected(snapshot)
            _, into = association.update(
                snapshot.ids, snapshot.x_m, snapshot.y_m, counted=connected
            )
            if step:  # the first association is every vehicle's join, not a handover
                handovers += int(into.sum())
                present += int(connected.sum())
    finally:
        mobility.close()
    return HandoverCount(periods * period_s / 60.0, handovers, present * period_s / 60.0)
