"""Baseline allocators against brute force and their definitions."""

import itertools

import numpy as np
import pytest

from racooper_sumo.config import LinkModel
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.phy.units import dbm_to_w
from racooper_sumo.rl.allocators import (
    BASELINES,
    EXHAUSTIVE_MAX_ACTIONS,
    NO_RB,
    AllocationContext,
    MaxFeaturesAllocator,
    MaxRateAllocator,
    MaxValueAllocator,
    RandomAllocator,
    ValueWeightedMaxRateAllocator,
    coordinate_ascent,
    joint_actions,
)

SHANNON = LinkModel("shannon")  # Eq. (12) as written: these tests hold the SINR algebra

POWERS_W = dbm_to_w(np.array([23.0, 10.5, -100.0]))
NOISE_W = float(dbm_to_w(-114.0))
RB_HZ = 1.5e6


def _context(gain_lin, remaining=None, mask=None, own_cells=None):
    num_links = gain_lin.shape[0]
    return AllocationContext(
        gain_lin=gain_lin,
        large_scale_gain_db=np.zeros(num_links),
        remaining_value=np.ones(num_links) if remaining is None else remaining,
        link_mask=np.ones(num_links, bool) if mask is None else mask,
        power_levels_w=POWERS_W,
        noise_w=NOISE_W,
        rb_bandwidth_hz=RB_HZ,
        link=SHANNON,
        own_untransmitted_cells=(
            np.full(num_links, 10) if own_cells is None else np.asarray(own_cells)
        ),
    )


def _sum_rate_by_hand(gain_lin, rbs, powers_w):
    """Eq. (10)-(12) written out link by link, independent of phy.rates."""
    total = 0.0
    for m, (k, p) in enumerate(zip(rbs, powers_w, strict=True)):
        interference = sum(
            powers_w[j] * gain_lin[j, k] for j in range(len(rbs)) if j != m and rbs[j] == k
        )
        total += RB_HZ * np.log2(1 + p * gain_lin[m, k] / (interference + NOISE_W))
    return total


def test_joint_actions_enumerates_every_choice():
    rb, power = joint_actions(4, 2, 3)
    assert rb.shape == (1296, 4)
    assert len({tuple(r) + tuple(p) for r, p in zip(rb, power, strict=True)}) == 1296


@pytest.mark.parametrize("seed", range(6))
def test_max_rate_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    num_links, num_rbs = 4, 2
    gain_lin = 10 ** (rng.uniform(-115, -85, size=(num_links, num_rbs)) / 10)
    best = -1.0
    per_link = list(itertools.product(range(num_rbs), range(len(POWERS_W))))
    for choice in itertools.product(per_link, repeat=num_links):
        rbs = [c[0] for c in choice]
        powers = [POWERS_W[c[1]] for c in choice]
        best = max(best, _sum_rate_by_hand(gain_lin, rbs, powers))
    allocation = MaxRateAllocator().allocate(_context(gain_lin))
    achieved = _sum_rate_by_hand(gain_lin, allocation.rb_index, POWERS_W[allocation.power_index])
    assert achieved == pytest.approx(best, rel=1e-9)


def test_max_rate_silences_padded_links():
    gain_lin = np.full((4, 2), 1e-10)
    gain_lin[2:] = 0.0
    mask = np.array([True, True, False, False])
    allocation = MaxRateAllocator().allocate(_context(gain_lin, mask=mask))
    assert list(allocation.rb_index[2:]) == [NO_RB, NO_RB]
    # Two real links and two RBs: the best is one link per RB at full power.
    assert sorted(allocation.rb_index[:2]) == [0, 1]
    assert list(allocation.power_index[:2]) == [0, 0]


def test_max_value_picks_two_most_remaining_on_different_rbs_at_max_power():
    gain_lin = np.array([[1e-10, 2e-10], [3e-10, 1e-10], [1e-10, 1e-10], [5e-10, 5e-10]])
    remaining = np.array([10.0, 500.0, 300.0, 0.0])
    allocation = MaxValueAllocator().allocate(_context(gain_lin, remaining))
    assert allocation.rb_index[1] == 0  # most remaining takes its better RB
    assert allocation.rb_index[2] == 1  # next takes the other RB
    assert allocation.rb_index[0] == NO_RB and allocation.rb_index[3] == NO_RB
    assert np.all(POWERS_W[allocation.power_index[[1, 2]]] == POWERS_W.max())


def test_max_value_never_selects_links_with_nothing_left():
    gain_lin = np.ones((4, 2)) * 1e-10
    remaining = np.array([0.0, 0.0, 4.0, 0.0])
    allocation = MaxValueAllocator().allocate(_context(gain_lin, remaining))
    assert list(allocation.rb_index) == [NO_RB, NO_RB, 0, NO_RB]


def test_max_features_ranks_by_own_cells_not_by_value():
    """The paper's Max Features: the K CAVs with most untransmitted cells of their own, on
    different RBs at max power, whatever the RSU's request (v_m) says."""
    gain_lin = np.array([[1e-10, 2e-10], [3e-10, 1e-10], [1e-10, 1e-10], [5e-10, 5e-10]])
    remaining = np.array([500.0, 0.1, 0.2, 300.0])  # Max Value's pick: links 0 and 3
    own = np.array([5, 40, 30, 0])
    allocation = MaxFeaturesAllocator().allocate(_context(gain_lin, remaining, own_cells=own))
    assert allocation.rb_index.tolist() == [NO_RB, 0, 1, NO_RB]
    assert np.all(POWERS_W[allocation.power_index[[1, 2]]] == POWERS_W.max())
    # Nothing of its own left: never selected, even as the only candidate; padded slots never.
    lone = MaxFeaturesAllocator().allocate(
        _context(gain_lin, remaining, mask=np.array([1, 1, 0, 1], bool), own_cells=[0, 0, 9, 0])
    )
    assert lone.rb_index.tolist() == [NO_RB] * 4
    with pytest.raises(ValueError, match="own_untransmitted_cells"):
        MaxFeaturesAllocator().allocate(_context(gain_lin)._replace(own_untransmitted_cells=None))


def _hand_made_period():
    """A period of 4 CAVs whose selection state and RSU confidence are set by hand: CAV 0 has
    40 confident cells of which 38 were sent, CAV 1 20 cells, both where the RSU is already
    sure (confidence 0.99); CAVs 2 and 3 have 4 and 3 cells where the RSU sees nothing."""
    from grid32 import config_32m

    from racooper_sumo.perception.detector import EncodedBatch
    from racooper_sumo.perception.model import BevDetector
    from racooper_sumo.perception.selection import SelectionState
    from racooper_sumo.rl.period import CollaborativePeriods, PeriodChannel

    torch = pytest.importorskip("torch")
    config = config_32m()
    torch.manual_seed(0)
    detector = BevDetector(config.perception, config.features).eval()
    m, k, t, ts = 4, 2, config.timing.steps_per_period, config.timing.substeps_per_step
    gain = np.ones((t, ts, m, k)) * 1e-10
    gain[..., 1, 0] = 3e-10  # CAV 1's better RB is 0
    channel = PeriodChannel(
        csi_gain_lin=gain[:, 0].copy(), gain_lin=gain, large_scale_gain_db=np.full(m, -100.0),
        fading_power=np.ones((t, m, k)), link_mask=np.ones(m, dtype=bool),
    )  # fmt: skip
    periods = CollaborativePeriods(config, detector, 1, POWERS_W, NOISE_W)
    c = config.features.values_per_cell
    encoded = EncodedBatch(
        torch.zeros(1, c, 32, 32), torch.zeros(1, m, c, 32, 32), torch.ones(1, m, dtype=bool)
    )
    periods.start([0], [channel], encoded, [np.zeros((0, 5))])
    confidence = torch.zeros(1, m, 32, 32)
    sent = torch.zeros(1, m, 32, 32, dtype=torch.bool)
    confidence[0, 0].view(-1)[:40] = 0.9
    sent[0, 0].view(-1)[:38] = True
    confidence[0, 1].view(-1)[100:120] = 0.9
    confidence[0, 2].view(-1)[600:604] = 0.9
    confidence[0, 3].view(-1)[700:703] = 0.9
    rsu = torch.zeros(1, 32, 32)
    rsu.view(-1)[:400] = 0.99
    periods.selection = SelectionState(confidence, sent, periods.cav_mask.clone())
    periods.rsu_confidence = rsu
    periods._value = None  # the state was set by hand: v_m from it, not from the start
    return periods


def test_max_features_and_max_value_differ_on_a_hand_made_period():
    """Many own cells the RSU already sees against few it wants: Max Features takes CAVs 1
    and 2 (20 and 4 unsent cells of their own; CAV 0 has sent 38 of its 40), Max Value
    CAVs 2 and 3 (v = 3.6 and 2.7 against 0.018 and 0.18)."""
    periods = _hand_made_period()
    context = periods.contexts()[0]
    assert context.own_untransmitted_cells.tolist() == [2, 20, 4, 3]
    np.testing.assert_allclose(
        context.remaining_value, [2 * 0.9 * 0.01, 20 * 0.9 * 0.01, 4 * 0.9, 3 * 0.9], rtol=1e-5
    )
    features = MaxFeaturesAllocator().allocate(context)
    value = MaxValueAllocator().allocate(context)
    assert features.rb_index.tolist() == [NO_RB, 0, 1, NO_RB]
    assert sorted(np.flatnonzero(value.rb_index != NO_RB)) == [2, 3]


def test_random_is_uniform_and_seeded():
    gain_lin = np.ones((4, 2)) * 1e-10
    allocator = RandomAllocator()
    allocator.reset(np.random.default_rng(3))
    draws = np.array([allocator.allocate(_context(gain_lin)).rb_index for _ in range(4000)])
    assert abs(draws.mean() - 0.5) < 0.03
    allocator.reset(np.random.default_rng(3))
    again = np.array([allocator.allocate(_context(gain_lin)).rb_index for _ in range(4000)])
    assert np.array_equal(draws, again)


@pytest.mark.parametrize("seed", range(4))
def test_value_weighted_max_rate_equals_brute_force(seed):
    rng = np.random.default_rng(100 + seed)
    gain_lin = 10 ** (rng.uniform(-115, -85, size=(4, 2)) / 10)
    value = rng.uniform(0, 10, size=4)
    per_link = list(itertools.product(range(2), range(len(POWERS_W))))

    def weighted(rbs, powers_w):
        total = 0.0
        for m, (k, p) in enumerate(zip(rbs, powers_w, strict=True)):
            interference = sum(
                powers_w[j] * gain_lin[j, k] for j in range(4) if j != m and rbs[j] == k
            )
            total += value[m] * RB_HZ * np.log2(1 + p * gain_lin[m, k] / (interference + NOISE_W))
        return total

    best = max(
        weighted([c[0] for c in choice], [POWERS_W[c[1]] for c in choice])
        for choice in itertools.product(per_link, repeat=4)
    )
    allocation = ValueWeightedMaxRateAllocator().allocate(_context(gain_lin, remaining=value))
    achieved = weighted(allocation.rb_index, POWERS_W[allocation.power_index])
    assert achieved == pytest.approx(best, rel=1e-9)


SEARCH_SIZES = [(4, 2), (5, 2), (4, 3), (3, 8)]


@pytest.mark.parametrize("num_links, num_rbs", SEARCH_SIZES)
def test_coordinate_ascent_finds_the_exhaustive_optimum_on_small_cases(num_links, num_rbs):
    """The documented bound of the search used beyond the exhaustive range: on 60 draws per
        size the exhaustive optimum in at least 95% and within 1% of it in every one (measured on
    300 draws per size: 99-100% exact, worst 0.994)."""
    draws, exact, worst = 60, 0, 1.0
    for seed in range(draws):
        rng = np.random.default_rng(seed)
        gain_lin = 10 ** (rng.uniform(-115, -85, size=(num_links, num_rbs)) / 10)
        weight = np.ones(num_links) if seed % 2 else rng.uniform(0, 10, num_links)
        # Reference: every joint action through phy.rates (not the search's own scorer).
        rb_all, power_all = joint_actions(num_links, num_rbs, len(POWERS_W))
        best = (
            link_rates_bps(
                gain_lin[None], rb_all, POWERS_W[power_all], NOISE_W, RB_HZ, link=SHANNON
            )
            @ weight
        ).max()
        rb, power = coordinate_ascent(
            gain_lin, POWERS_W, NOISE_W, RB_HZ, weight, np.random.default_rng(seed), link=SHANNON
        )
        got = float(
            link_rates_bps(gain_lin, rb, POWERS_W[power], NOISE_W, RB_HZ, link=SHANNON) @ weight
        )
        exact += got >= best * (1 - 1e-6)
        worst = min(worst, got / best)
    assert exact >= 0.95 * draws
    assert worst >= 0.99


def test_max_rate_switches_to_the_search_beyond_the_exhaustive_range():
    rng = np.random.default_rng(7)
    gain_lin = 10 ** (rng.uniform(-115, -85, size=(16, 8)) / 10)
    assert (8 * 3) ** 16 > EXHAUSTIVE_MAX_ACTIONS
    allocator = MaxRateAllocator()
    allocator.reset(np.random.default_rng(0))
    allocation = allocator.allocate(_context(gain_lin))
    achieved = _sum_rate_by_hand(gain_lin, allocation.rb_index, POWERS_W[allocation.power_index])
    # A local optimum: no single link does better by changing its RB or power alone.
    for m in range(16):
        for k in range(8):
            for p in range(3):
                rb, power = allocation.rb_index.copy(), allocation.power_index.copy()
                rb[m], power[m] = k, p
                assert _sum_rate_by_hand(gain_lin, rb, POWERS_W[power]) <= achieved * (1 + 1e-9)
    # Every link at full power on its best RB (one of the starts) does no better.
    start = _sum_rate_by_hand(gain_lin, gain_lin.argmax(axis=1), np.full(16, POWERS_W[0]))
    assert achieved >= start


@pytest.mark.parametrize(
    "name", ["random", "max_rate", "max_features", "max_value", "weighted_max_rate"]
)
def test_every_baseline_allocates_at_sixteen_cavs_and_eight_rbs(name):
    rng = np.random.default_rng(3)
    gain_lin = 10 ** (rng.uniform(-115, -85, size=(16, 8)) / 10)
    mask = np.ones(16, bool)
    mask[[3, 11]] = False
    allocator = BASELINES[name]()
    allocator.reset(np.random.default_rng(0))
    allocation = allocator.allocate(_context(gain_lin, rng.uniform(0, 50, 16), mask))
    assert allocation.rb_index.shape == allocation.power_index.shape == (16,)
    assert set(allocation.rb_index[~mask]) == {NO_RB}
    assert ((allocation.rb_index >= NO_RB) & (allocation.rb_index < 8)).all()
    assert ((allocation.power_index >= 0) & (allocation.power_index < 3)).all()


def test_max_rate_takes_the_unique_best_not_a_runner_up():
    """Two links, each strong on its own RB, no near-silent power level: the best joint action
    (each on its own RB at full power) beats every other by a wide margin."""
    gain_lin = np.array([[1e-9, 1e-12], [1e-12, 1e-9]])
    context = AllocationContext(
        gain_lin=gain_lin,
        large_scale_gain_db=np.zeros(2),
        remaining_value=np.ones(2),
        link_mask=np.ones(2, bool),
        power_levels_w=np.array([0.2, 0.01]),
        noise_w=NOISE_W,
        rb_bandwidth_hz=RB_HZ,
    )
    allocation = MaxRateAllocator().allocate(context)
    assert allocation.rb_index.tolist() == [0, 1]
    assert allocation.power_index.tolist() == [0, 0]
