"""The oracle beyond the exhaustive range and the look-ahead oracle, against what they promise:
the scalable search finds the exhaustive oracle's loss, the continuations step as the period
does, and the look-ahead takes the continuation of least final loss."""

import copy
import functools

import numpy as np
import pytest

from racooper_sumo.config import LinkModel
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.phy.units import dbm_to_w
from racooper_sumo.rl.allocators import (
    NO_RB,
    ORACLE_MAX_JOINT_ACTIONS,
    AllocationContext,
    MaxRateAllocator,
    MaxValueAllocator,
    OracleAllocator,
    OracleLookaheadAllocator,
    joint_actions,
    oracle_candidates,
)

POWERS_W = dbm_to_w(np.array([23.0, 10.5, -100.0]))
NOISE_W = float(dbm_to_w(-114.0))
RB_HZ = 1.5e6
CELL_BITS = 16_384.0
"""512 values of 32 bits: what a cell costs at the defaults."""
STEP_S = 5e-3


class FakeLookAhead:
    """A step's ground truth without perception: budgets from Eq. 12 on the given gains
    (one sub-step of 5 ms), capped at each link's sendable cells, and an L_det that is an
    independent non-separable function of the budgets, decreasing in each.
    ``det_loss_after`` follows the period's convention: only the budget vectors no other of
    the call covers are evaluated, the rest read inf."""

    def __init__(self, rng: np.random.Generator, num_links: int, num_rbs: int):
        self.gain_lin = 10 ** (rng.uniform(-11.5, -8.5, size=(num_links, num_rbs)))
        self.sendable = rng.integers(0, 6, size=num_links).astype(float)
        self.weight = rng.uniform(0.2, 1.0, size=num_links)
        self.scale = rng.uniform(1.0, 4.0, size=num_links)
        # Small enough that every link's cells lower the loss whatever the others send
        # (as max fusion mostly does): the least loss is then among the budgets no other
        # action covers, where the oracle looks.
        self.pair = rng.uniform(-0.05, 0.05, size=(num_links, num_links)) / num_links
        self.link = LinkModel()

    def budgets(self, rb: np.ndarray, power: np.ndarray) -> np.ndarray:
        rates = link_rates_bps(
            self.gain_lin[None], rb, POWERS_W[power], NOISE_W, RB_HZ, link=self.link
        )
        return np.minimum(np.floor(rates * STEP_S / CELL_BITS), self.sendable)

    def loss_of(self, budget: np.ndarray) -> np.ndarray:
        gain = 1.0 - np.exp(-budget / self.scale)
        return 1.0 - gain @ self.weight + np.einsum("nm,mk,nk->n", gain, self.pair, gain)

    def det_loss_after(self, rb: np.ndarray, power: np.ndarray) -> np.ndarray:
        vectors, inverse = np.unique(self.budgets(rb, power), axis=0, return_inverse=True)
        covers = (vectors[:, None, :] >= vectors[None, :, :]).all(axis=-1)
        losses = np.where(covers.sum(axis=0) > 1, np.inf, self.loss_of(vectors))
        return losses[inverse.reshape(-1)]

    def context(self) -> AllocationContext:
        num_links = self.gain_lin.shape[0]
        return AllocationContext(
            gain_lin=self.gain_lin,
            large_scale_gain_db=np.full(num_links, -100.0),
            remaining_value=np.ones(num_links),
            link_mask=np.ones(num_links, dtype=bool),
            power_levels_w=POWERS_W,
            noise_w=NOISE_W,
            rb_bandwidth_hz=RB_HZ,
            det_loss_after=self.det_loss_after,
            link=self.link,
            budgets_after=self.budgets,
        )


def test_oracle_search_finds_the_exhaustive_loss_on_synthetic_steps():
    """40 random steps at M = 4 and 5 (K = 2): the search's loss is the exhaustive oracle's
    on at least 95% (measured on 200 draws: every one), and never above it."""
    same, worst = 0, -np.inf
    draws = 0
    for num_links in (4, 5):
        for seed in range(20):
            fake = FakeLookAhead(np.random.default_rng(seed), num_links, 2)
            context = fake.context()
            exhaustive = OracleAllocator().allocate(context)
            search = OracleAllocator(search=True).allocate(context)
            losses = [
                float(fake.loss_of(fake.budgets(a.rb_index[None], a.power_index[None]))[0])
                for a in (exhaustive, search)
            ]
            same += abs(losses[1] - losses[0]) <= 1e-12
            worst = max(worst, losses[1] - losses[0])
            draws += 1
    assert same >= 0.95 * draws
    assert worst <= 1e-9


def test_oracle_runs_at_sixteen_links_and_four_rbs_without_the_joint_actions():
    """(K P)^16 = 12^16: the exhaustive oracle would need 1.8e17 rows. The search returns a
    valid action, padded links silent, that no single-link change sends more than anywhere,
    of no more loss than Max Rate's, Max Value's or every link at full power on its best RB."""
    fake = FakeLookAhead(np.random.default_rng(3), 16, 4)
    mask = np.ones(16, dtype=bool)
    mask[[2, 9]] = False
    fake.sendable[~mask] = 0.0
    context = fake.context()._replace(link_mask=mask)
    assert 12**16 > ORACLE_MAX_JOINT_ACTIONS
    allocation = OracleAllocator().allocate(context)
    assert set(allocation.rb_index[~mask]) == {NO_RB}
    assert ((allocation.rb_index >= NO_RB) & (allocation.rb_index < 4)).all()
    assert ((allocation.power_index >= 0) & (allocation.power_index < 3)).all()
    mine = fake.budgets(allocation.rb_index[None], allocation.power_index[None])[0]
    for m in np.flatnonzero(mask):
        for k in [NO_RB, 0, 1, 2, 3]:
            for p in range(3):
                rb, power = allocation.rb_index.copy(), allocation.power_index.copy()
                rb[m], power[m] = k, p
                budget = fake.budgets(rb[None], power[None])[0]
                assert not ((budget >= mine).all() and (budget > mine).any()), (m, k, p)
    max_rate = MaxRateAllocator()
    max_rate.reset(np.random.default_rng(0))
    others = [max_rate.allocate(context), MaxValueAllocator().allocate(context)]
    best_rb = np.where(mask, fake.gain_lin.argmax(axis=1), NO_RB)
    others.append(type(allocation)(best_rb, np.zeros(16, dtype=np.int64)))
    for other in others:
        budget = fake.budgets(other.rb_index[None], other.power_index[None])
        assert fake.loss_of(mine[None])[0] <= fake.loss_of(budget)[0] + 1e-12


def test_oracle_candidates_are_ranked_by_loss_and_start_with_the_oracle():
    fake = FakeLookAhead(np.random.default_rng(0), 4, 2)
    context = fake.context()
    options = oracle_candidates(context, 3)
    oracle = OracleAllocator().allocate(context)
    assert options[0].rb_index.tolist() == oracle.rb_index.tolist()
    assert options[0].power_index.tolist() == oracle.power_index.tolist()
    losses = [
        float(fake.loss_of(fake.budgets(o.rb_index[None], o.power_index[None]))[0]) for o in options
    ]
    assert len(options) == 3 and losses == sorted(losses) and len(set(losses)) == 3
    rb_all, power_all = joint_actions(4, 2, 3)
    finite = fake.det_loss_after(rb_all, power_all)
    assert losses[0] == pytest.approx(finite.min(), abs=1e-12)


def test_lookahead_takes_the_continuation_of_least_final_loss():
    fake = FakeLookAhead(np.random.default_rng(0), 4, 2)
    options = oracle_candidates(fake.context(), 3)
    seen = {}

    def rollouts(final):
        def rollout_losses(rb, power, policy):
            seen["rows"], seen["policy"] = rb.copy(), policy
            return np.asarray(final, dtype=float)

        return fake.context()._replace(num_steps=40, rollout_losses=rollout_losses)

    lookahead = OracleLookaheadAllocator()
    choice = lookahead.allocate(rollouts([0.3, 0.1, 0.2]))
    assert choice.rb_index.tolist() == options[1].rb_index.tolist()
    assert seen["rows"].tolist() == [o.rb_index.tolist() for o in options]
    assert isinstance(seen["policy"], MaxValueAllocator)
    tie = lookahead.allocate(rollouts([0.2, 0.2, 0.2]))  # ties: the myopic oracle's
    assert tie.rb_index.tolist() == options[0].rb_index.tolist()
    last = lookahead.allocate(rollouts([0.3, 0.1, 0.2])._replace(step_index=39))
    assert last.rb_index.tolist() == options[0].rb_index.tolist()  # the last step: myopic
    with pytest.raises(ValueError, match="rollout_losses"):
        lookahead.allocate(fake.context())
    crowded = FakeLookAhead(np.random.default_rng(0), 12, 2).context()
    with pytest.raises(ValueError, match="up to 8 link slots"):
        lookahead.allocate(crowded._replace(rollout_losses=lambda r, p, policy: None))


@pytest.mark.slow
def test_run_allocates_a_crowded_rsu_with_every_method(tmp_path, capsys):
    """`run --config` at 12 link slots, 3 RBs and a connected share of 0.45: every baseline,
    the oracle (its search: 9^12 joint actions) and the bounds, one period; the oracle's L_det
    at the end is below Random's and Max Rate's."""
    import pandas as pd

    from racooper_sumo.cli import main

    config = tmp_path / "crowd.toml"
    config.write_text("[channel]\nnum_links = 12\nnum_rbs = 3\n[traffic]\ncav_penetration = 0.45\n")
    methods = (
        "random,max_rate,max_features,max_value,weighted_max_rate,oracle,rsu_alone,all_features"
    )
    out = tmp_path / "o"
    code = main(["run", "--config", str(config), "--methods", methods, "--episodes", "1",
                 "--out", str(out)])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    summary = pd.read_csv(out / "summary.csv").set_index("method")
    assert set(summary.index) == set(methods.split(","))
    assert summary.loc["oracle", "det_loss"] < summary.loc["random", "det_loss"]
    assert summary.loc["oracle", "det_loss"] < summary.loc["max_rate", "det_loss"]
    episodes = pd.read_csv(out / "episodes.csv")
    assert (episodes["num_cavs"] > 8).all()


# --- continuations on a real period --------------------------------------------------------


@pytest.fixture(scope="module")
def small_period():
    """Two envs of one period on the +-32 m grid with the shipped detector and random
    features and gains (cells worth sending), both a few steps in."""
    import torch
    from grid32 import config_32m

    from racooper_sumo.config import with_overrides
    from racooper_sumo.perception.detector import EncodedBatch, load_detector
    from racooper_sumo.rl.period import CollaborativePeriods, PeriodChannel

    config = with_overrides(config_32m(), {"features": {"bits_per_value": 32}})
    detector = load_detector(None, config.perception, config.features)
    rng = np.random.default_rng(0)
    m, k, t, ts = 4, 2, config.timing.steps_per_period, config.timing.substeps_per_step
    gain = 10 ** rng.uniform(-9, -6, size=(t, ts, m, k))
    channel = PeriodChannel(
        csi_gain_lin=gain[:, 0].copy(), gain_lin=gain, large_scale_gain_db=np.full(m, -80.0),
        fading_power=np.ones((t, m, k)), link_mask=np.ones(m, dtype=bool),
    )  # fmt: skip
    power_w = dbm_to_w(np.array(config.channel.power_levels_dbm))
    periods = CollaborativePeriods(
        config, detector, 2, power_w, float(dbm_to_w(config.channel.noise_dbm))
    )
    gen = torch.Generator().manual_seed(0)
    c = config.features.values_per_cell
    encoded = EncodedBatch(
        torch.rand(1, c, 32, 32, generator=gen).expand(2, -1, -1, -1).clone(),
        torch.rand(1, m, c, 32, 32, generator=gen).expand(2, -1, -1, -1, -1).clone(),
        torch.ones(2, m, dtype=torch.bool),
    )
    boxes = np.array([[3.0, 4.0, 4.5, 1.8, 0.1], [-10.0, 7.0, 4.5, 1.8, 1.5]])
    periods.start(range(2), [channel] * 2, encoded, [boxes] * 2)
    for _ in range(3):
        periods.step(rng.integers(0, 2, size=(2, m)), np.zeros((2, m), dtype=np.int64))
    return periods


def test_a_branch_steps_as_its_env_does_and_leaves_the_batch_alone(small_period):
    periods = small_period
    before = copy.deepcopy(periods)
    rb = np.array([[0, 1, 0, 1], [1, 0, 1, 0], [0, 0, 1, 1]])
    power = np.array([[0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 0]])
    branch = periods.branch(1, 3)
    result = branch.step(rb, power)
    for row in range(3):
        alone = copy.deepcopy(periods)
        actions = np.stack([rb[row], rb[row]]), np.stack([power[row], power[row]])
        expected = alone.step(*actions)
        assert result.det_loss[row] == pytest.approx(expected.det_loss[1], rel=1e-9, abs=1e-12)
        assert np.array_equal(result.cells_sent[row], expected.cells_sent[1])
        assert np.allclose(branch.rsu_confidence[row], alone.rsu_confidence[1])
    assert np.array_equal(periods.det_loss, before.det_loss)
    assert np.array_equal(periods.step_index, before.step_index)
    assert np.array_equal(periods.selection.sent, before.selection.sent)
    assert np.array_equal(periods.fused_cells, before.fused_cells)
    assert np.array_equal(periods.incremental.outputs, before.incremental.outputs)


def test_rollout_losses_are_the_periods_end_under_the_policy(small_period):
    periods = small_period
    rb = np.array([[0, 1, 0, 1], [1, 1, 0, 0]])
    power = np.zeros((2, 4), dtype=np.int64)
    got = periods.rollout_losses(0, rb, power, MaxValueAllocator())
    for row in range(2):
        alone = copy.deepcopy(periods)
        result = alone.step(np.stack([rb[row]] * 2), np.stack([power[row]] * 2))
        done = bool(result.terminated[0])
        while not done and alone.step_index[0] < alone.steps:
            choice = MaxValueAllocator().allocate(alone.contexts()[0])
            actions = np.stack([choice.rb_index] * 2), np.stack([choice.power_index] * 2)
            done = bool(alone.step(*actions).terminated[0])
        assert got[row] == pytest.approx(alone.det_loss[0], rel=1e-9, abs=1e-12)


# --- the search against the exhaustive oracle on real periods ------------------------------


class _Compare:
    """Follows the exhaustive oracle; at each step also runs the scalable search and keeps
    both actions' L_det after the step (each looked up alone)."""

    name = "compare"

    def __init__(self, records: list):
        self.records = records

    def reset(self, rng):
        del rng

    def allocate(self, context):
        exhaustive = OracleAllocator().allocate(context)
        search = OracleAllocator(search=True).allocate(context)
        loss = [
            float(context.det_loss_after(a.rb_index[None], a.power_index[None])[0])
            for a in (exhaustive, search)
        ]
        self.records.append(loss)
        return exhaustive


@pytest.mark.slow
@pytest.mark.parametrize(("num_links", "seeds", "episodes"), [(4, (0, 1, 4), 3), (5, (0,), 1)])
def test_oracle_search_matches_the_exhaustive_oracle_on_live_periods(
    bundled_net, num_links, seeds, episodes, single_torch_thread
):
    """Live periods of the default (shipped detector), the exhaustive oracle's trajectory:
    at M = 4 on 341 decision steps (3 seeds x 3 periods) and at M = 5 on 40, the search's
    L_det after the step equals the exhaustive oracle's on at least 99% of steps and is never
    above it by more than 1e-6. Measured (seeds 0-7, 3 periods each): at M = 4 the same on
    912 of 915 steps (K = 2) and 70 of 70 (K = 3); at M = 5 on 158 of 160, at M = 6 on 40 of
    40; lower on the others (actions the exhaustive oracle counts as covered), above on none."""
    from racooper_sumo.config import SimConfig, with_overrides
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.evaluate import run_episodes

    records: list = []
    for seed in seeds:
        config = with_overrides(SimConfig(seed=seed), {"channel": {"num_links": num_links}})
        detector = load_detector(None, config.perception, config.features)
        run_episodes(
            config, bundled_net, ["compare"], episodes, detector,
            extra_allocators={"compare": functools.partial(_Compare, records)},
        )  # fmt: skip
    loss = np.array(records)
    above = loss[:, 1] - loss[:, 0]
    assert len(loss) >= (300 if num_links == 4 else 40)
    assert np.mean(np.abs(above) <= 1e-9) >= 0.99
    assert above.max() <= 1e-6
