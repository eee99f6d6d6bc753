"""Training one set of HPPO weights on cities of RSUs: one city in this process, or several
cities on Ray workers (`CitiesVectorEnv`), so that a user with a cluster runs the same command.

libsumo holds one simulation per process, so each further city is one more process: a Ray
actor (`CityWorker`) owns its SUMO run and its `city.CityVectorEnv`, and the learner in this
process steps every city at once. The rows of the vector env are city-major (city 0's RSUs,
then city 1's, ...). City 0 is reset with the learner's seed itself, city c > 0 with
`city_seed` (seed, c), so one city on Ray equals the city in this process bit for bit.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from racooper_sumo.city import CityParallelEnv, CityVectorEnv
from racooper_sumo.config import SimConfig

BACKENDS = ("local", "ray")


def city_seed(seed: int, city: int) -> int:
    """The reset seed of city ``city`` when the learner resets with ``seed``: the seed itself
    for city 0, a SeedSequence child's first word for the others (independent streams)."""
    if city == 0:
        return int(seed)
    return int(np.random.SeedSequence([int(seed), int(city)]).generate_state(1)[0])


class CityWorker:
    """One city's `city.CityVectorEnv`, made in (and stepped by) a Ray actor: its own process,
    its own SUMO run, torch on one thread (one Ray CPU)."""

    def __init__(
        self, net: Path, config: SimConfig, rsu_junction: str, detector_path: Path | None
    ) -> None:
        import torch

        torch.set_num_threads(1)
        self.env = CityVectorEnv(CityParallelEnv(net, config, rsu_junction, detector_path))

    def spaces(self):
        return self.env.single_observation_space, self.env.single_action_space, self.env.num_envs

    def reset(self, seed: int | None):
        return self.env.reset(seed=seed)

    def step(self, actions: np.ndarray):
        return self.env.step(actions)

    def close(self) -> None:
        self.env.close()


class CitiesVectorEnv:
    """Several cities, each in a Ray actor (`CityWorker`), as one same-step-autoreset vector env
    (`rl.vector`'s contract): the rows of every city side by side, city-major. A city whose
    period ends starts its next one in the same step (its last observations in
    ``infos["final_obs"]``); ``infos["waiting"]`` and ``reward_terms`` are every city's, joined.

    Args:
        workers: handles of Ray actors of `CityWorker` (e.g. from `start_city_workers`).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, workers: list[Any]) -> None:
        import ray

        if not workers:
            raise ValueError("CitiesVectorEnv needs at least one city worker")
        self._ray = ray
        self.workers = list(workers)
        specs = ray.get([w.spaces.remote() for w in self.workers])
        obs_space, action_space, _ = specs[0]
        for other, other_actions, _ in specs[1:]:
            if other.shape != obs_space.shape or list(other_actions.nvec) != list(
                action_space.nvec
            ):
                raise ValueError("the cities' RSUs must share one observation and action space")
        self.single_observation_space = obs_space
        self.single_action_space = action_space
        self.rows = [n for _, _, n in specs]
        self.num_envs = int(sum(self.rows))
        self._edges = np.cumsum([0, *self.rows])

    def reset(self, seed: int | None = None, options: dict | None = None):
        del options
        seeds = [None if seed is None else city_seed(seed, c) for c in range(len(self.workers))]
        results = self._ray.get(
            [w.reset.remote(s) for w, s in zip(self.workers, seeds, strict=True)]
        )
        return np.concatenate([obs for obs, _ in results]), {}

    def step(self, actions: np.ndarray):
        actions = np.asarray(actions, dtype=np.int64).reshape(self.num_envs, -1)
        parts = [actions[a:b] for a, b in zip(self._edges[:-1], self._edges[1:], strict=True)]
        results = self._ray.get(
            [w.step.remote(p) for w, p in zip(self.workers, parts, strict=True)]
        )
        obs = np.concatenate([r[0] for r in results])
        reward, terminated, truncated = (np.concatenate([r[i] for r in results]) for i in (1, 2, 3))
        infos = [r[4] for r in results]
        out: dict[str, Any] = {
            "reward_terms": {
                key: np.concatenate([i["reward_terms"][key] for i in infos])
                for key in infos[0]["reward_terms"]
            },
            "waiting": np.concatenate([i["waiting"] for i in infos]),
        }
        if any("final_obs" in i for i in infos):
            # A city whose period did not end has no done row: its current rows fill the gap.
            out["final_obs"] = np.concatenate(
                [i.get("final_obs", r[0]) for i, r in zip(infos, results, strict=True)]
            )
        return obs, reward, terminated, truncated, out

    def close(self) -> None:
        self._ray.get([w.close.remote() for w in self.workers])


def start_city_workers(
    cities: int,
    net: Path,
    config: SimConfig,
    rsu_junction: str,
    detector_path: Path | None = None,
    ray_address: str | None = None,
) -> list[Any]:
    """``cities`` Ray actors of `CityWorker`, one CPU each; starts a local Ray with ``cities``
    CPUs unless Ray is running, or joins the cluster at ``ray_address`` (``ray.init(address=
    ...)``: a head's ``HOST:PORT``, or ``auto``)."""
    from racooper_sumo.ray_cluster import ensure_ray

    ray = ensure_ray(cities, ray_address)
    actor = ray.remote(num_cpus=1)(CityWorker)
    return [actor.remote(net, config, rsu_junction, detector_path) for _ in range(cities)]


def train_city(
    config: SimConfig,
    net: Path,
    rsu_junction: str,
    episodes: int,
    out: Path,
    log_dir: Path,
    val_periods: int = 5,
    val_every: int = 100,
    hppo: Any = None,
    resume: bool = False,
    detector_path: Path | None = None,
    cities: int = 1,
    backend: str = "local",
    ray_address: str | None = None,
    log: Any = print,
):
    """Train one set of HPPO weights on every RSU of the city on ``net``, live: each episode
    is one RSU's period, so a city period gives one episode per RSU. ``backend="local"`` runs
    one city (``cities`` = 1) in this process; ``"ray"`` runs ``cities`` copies of the city,
    each on its own SUMO run in a Ray actor (`start_city_workers`), their rows side by side
    (`CitiesVectorEnv`). Validation: the greedy policy's mean return over ``val_periods`` city
    periods of the first validation seed (`protocol.VALIDATION_SEEDS`, disjoint from every
    test seed), Random's on the same as the reference, in this process; with the local
    backend SUMO of the training city is closed while the validation city runs (libsumo: one
    simulation per process) and the next block restarts it from its seed. Returns the agent
    (also saved at ``out``)."""
    from racooper_sumo.protocol import VALIDATION_SEEDS
    from racooper_sumo.rl.train import check_resume, train_loop

    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r} must be one of {', '.join(BACKENDS)}")
    if backend == "local" and (cities != 1 or ray_address is not None):
        raise ValueError(
            f"cities={cities}, ray_address={ray_address!r} need backend='ray' (libsumo runs "
            "one simulation per process: each further city is a Ray worker)"
        )
    if cities < 1:
        raise ValueError(f"cities={cities} must be >= 1")
    check_resume(log_dir, resume)
    workers: list[Any] = []
    if backend == "ray":
        workers = start_city_workers(cities, net, config, rsu_junction, detector_path, ray_address)
        train_env: Any = CitiesVectorEnv(workers)
        before_validation = None
    else:
        train_env = CityVectorEnv(CityParallelEnv(net, config, rsu_junction, detector_path))
        before_validation = train_env.close
    val_env = CityVectorEnv(CityParallelEnv(net, config, rsu_junction, detector_path))
    num_rsus = val_env.num_envs
    try:
        return train_loop(
            config,
            train_env,
            val_env,
            val_periods * num_rsus,
            episodes,
            out,
            log_dir,
            val_every=val_every,
            hppo=hppo,
            resume=resume,
            log=log,
            before_validation=before_validation,
            after_validation=val_env.close,
            val_seed=VALIDATION_SEEDS[0],
        )
    finally:
        train_env.close()
        val_env.close()
        if workers:
            import ray

            for worker in workers:
                ray.kill(worker)
