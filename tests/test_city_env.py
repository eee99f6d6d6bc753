"""`racooper_sumo.city.parallel_env`: PettingZoo's parallel API, one agent per RSU with the
single-RSU spaces, interference between the agents, and the same seed giving the same steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test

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
