"""`racooper_sumo.city.parallel_env`: PettingZoo's parallel API, one agent per RSU with the
single-RSU spaces, interference between the agents, and the same seed giving the same steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from racooper_sumo.config import load_config, with_overrides

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"


def _config(overrides: dict | None = None):
    # Short warm-up and 50 ms periods (10 decision steps) keep the episodes cheap.
    base = {"traffic": {"warmup_s": 60.0}, "timing": {"period_ms": 50}}
    return with_overrides(with_overrides(load_config(None), base), overrides or {})


@pytest.fixture
def env():
    from racooper_sumo.city import parallel_env

    city = parallel_env(net=GRID_NET, config=_config(), rsu_junction="N,NE")
    yield city
    city.close()


@pytest.fixture
def shannon_env():
    """Eq. 12's uncapped rate: any interference lowers it (under nr_cqi a link at CQI 15 keeps
    the table's peak through a little interference)."""
    from racooper_sumo.city import parallel_env

    # A dense confidence map: every CAV has cells to send (and so transmits) in every step,
    # whatever the detector finds in this traffic.
    dense = {"perception": {"sparse_confidence_threshold": 0.0}}
    config = _config({**dense, "channel": {"rate_model": "shannon"}})
    city = parallel_env(net=GRID_NET, config=config, rsu_junction="N,NE")
    yield city
    city.close()


def test_parallel_api(env):
    assert env.possible_agents == ["N", "NE"]
    m, k, p = 4, 2, 3
    assert env.observation_space("N").shape == (3 * m + m * k + 1,)
    assert env.action_space("NE").nvec.tolist() == [k] * m + [p] * m
    parallel_api_test(env, num_cycles=12)


@pytest.mark.slow
def test_pettingzoos_seed_test_makes_two_cities_in_one_process():
    """`parallel_seed_test` makes two envs in this process, resets both with one seed and steps
    them side by side: the second's SUMO runs in a worker process and gives the same steps."""
    from racooper_sumo.city import parallel_env

    made = []

    def make():
        made.append(parallel_env(net=GRID_NET, config=_config(), rsu_junction="N,NE"))
        return made[-1]

    try:
        parallel_seed_test(make, num_cycles=4)
    finally:
        for city in made:
            city.close()
    assert len(made) == 2


@pytest.mark.slow
def test_two_cities_step_side_by_side_in_one_process():
    """Both open at once: the first runs SUMO here, the second in a worker process; the same seed
    gives them the same observations and rewards to the bit, and a reset of the second with
    another seed (its worker restarted) gives other traffic while the first goes on."""
    from racooper_sumo.city import CityScansWorker, parallel_env
    from racooper_sumo.mobility import sumo_running_here

    first = parallel_env(net=GRID_NET, config=_config(), rsu_junction="N,NE")
    second = parallel_env(net=GRID_NET, config=_config(), rsu_junction="N,NE")
    try:
        obs_a, _ = first.reset(seed=3)
        obs_b, _ = second.reset(seed=3)
        assert sumo_running_here() and isinstance(second._city, CityScansWorker)
        worker_pid = second._city._process.pid
        for agent in first.possible_agents:
            np.testing.assert_array_equal(obs_a[agent], obs_b[agent])
        rng = np.random.default_rng(1)
        for _ in range(3):
            actions = {a: rng.integers(0, first.action_space(a).nvec) for a in first.agents}
            step_a = first.step(actions)
            step_b = second.step({a: actions[a] for a in second.agents})
            assert step_a[1] == step_b[1]  # rewards, to the bit
            for agent in step_a[0]:
                np.testing.assert_array_equal(step_a[0][agent], step_b[0][agent])
        other, _ = second.reset(seed=4)
        assert second._city._process.pid == worker_pid  # the same worker, restarted
        assert any(not np.array_equal(other[a], obs_a[a]) for a in obs_a)
        first.step({a: rng.integers(0, first.action_space(a).nvec) for a in first.agents})
    finally:
        first.close()
        second.close()
    assert not sumo_running_here()


@pytest.mark.slow
def test_a_bad_net_in_a_city_worker_is_refused_as_it_is_here(tmp_path):
    """The worker's ScenarioError comes back as a ScenarioError naming the net (one line in the
    CLI), and the worker stays usable."""
    from racooper_sumo.city import CityScansWorker
    from racooper_sumo.scenario import ScenarioError

    config = _config({"traffic": {"warmup_s": 0.0}})
    worker = CityScansWorker()
    try:
        missing = tmp_path / "missing.net.xml"
        with pytest.raises(ScenarioError, match=f"SUMO net {missing}: not found"):
            worker.start(config, missing, ("N",), 1, [np.random.default_rng(0)])
        worker.start(config, GRID_NET, ("N",), 1, [np.random.default_rng(0)])
        assert worker.rsu_xy_m.tolist() == [[0.0, 200.0]]
    finally:
        worker.close()


def test_same_seed_same_steps_and_the_other_rsu_interferes(shannon_env):
    env = shannon_env

    def episode(silence_ne: bool):
        obs, _ = env.reset(seed=3)  # N and NE each hold a CAV in this traffic
        rates = []
        rng = np.random.default_rng(0)
        while "N" in env.agents:
            # Full power on a drawn RB for every link of both RSUs.
            actions = {
                a: np.concatenate([rng.integers(0, 2, 4), np.zeros(4, dtype=int)])
                for a in env.agents
            }
            if silence_ne:
                actions.pop("NE", None)  # NE's CAVs send nothing
            _, _, _, _, infos = env.step(actions)
            rates.append(infos["N"]["reward_terms"]["rate"])
        return obs, np.array(rates)

    obs_a, rates_a = episode(silence_ne=True)
    obs_b, rates_b = episode(silence_ne=True)
    assert set(obs_a) == {"N", "NE"}
    np.testing.assert_array_equal(obs_a["N"], obs_b["N"])
    np.testing.assert_array_equal(rates_a, rates_b)
    _, rates_loud = episode(silence_ne=False)
    # N's own choices and channel are the same; NE's CAVs can only take rate away from N.
    steps = min(len(rates_a), len(rates_loud))
    assert rates_a[0] > 0
    assert np.all(rates_loud[:steps] <= rates_a[:steps])
    assert np.any(rates_loud[:steps] < rates_a[:steps])
