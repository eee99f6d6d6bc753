"""Resource allocators: the interface every method implements, and the paper's baselines.

An allocator sees the channel state at decision time (the CSI of the step's first sub-step)
and each link's remaining value, and returns one RB and one power level per link. The
RACooper agent implements the same interface, so every method runs through one evaluation loop.

Baselines (paper Section V-A):
- Random: each link draws an RB and a power level uniformly.
- Max Rate: exhaustive search over every RB x power choice of every link, (K P)^M joint
  actions (1296 at M=4, K=2, P=3), all evaluated in one vectorised call of Eq. (12), while
  that is cheap (`EXHAUSTIVE_MAX_ACTIONS`); beyond (M up to 16, K up to 8), coordinate ascent
  from several starts (`coordinate_ascent`, its gap to the optimum measured in the tests).
- Max Features: the K links whose CAVs have the most untransmitted sparse features of their
  own (cells of their sparse confidence map not yet sent), blind to the RSU's request, one per
  RB, at the maximum power; the other links stay silent.

Beyond the paper: Max Value (the K links of most remaining value v_m, Eq. 19, which weighs the
RSU's request), value-weighted Max Rate, and two yardsticks on the ground truth: the oracle
(each step's least true L_det; exhaustive while (K P)^M is small, `oracle_search` beyond) and
the look-ahead oracle (the oracle's best few actions weighed by their continuations to the
period's end).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from functools import lru_cache
from typing import NamedTuple, Protocol

import numpy as np

from racooper_sumo.config import LinkModel
from racooper_sumo.phy.link import spectral_efficiency
from racooper_sumo.phy.rates import link_rates_bps

NO_RB = -1
"""RB index of a silent link (transmits nothing, interferes with nobody)."""


class AllocationContext(NamedTuple):
    """What an allocator knows at the start of a decision step (one environment). Public API,
    field by field in docs/allocators.md; plug-ins get its arrays read-only (`rl.plugins`)."""

    gain_lin: np.ndarray
    """alpha_m |h_m^k|^2 at decision time: the CSI of the step's first sub-step, linear
    (received power [W] = transmit power [W] x gain), path loss, shadowing, antenna gains and
    fading included. Shape [M, K], float."""
    large_scale_gain_db: np.ndarray
    """alpha_m [dB] (path loss, shadowing, antennas; no fading). Shape [M], float."""
    remaining_value: np.ndarray
    """v_m^t (Eq. 19): value the RSU still expects from link m, dimensionless: the sum of the
    gains G_m^t (Eq. 5, each in [0, 1]) of its unsent cells. Shape [M], float."""
    link_mask: np.ndarray
    """True where the link has a CAV behind it (False: padded slot). Shape [M], bool."""
    power_levels_w: np.ndarray
    """Selectable transmit powers [W], indexed by `Allocation.power_index`. Shape [P], float."""
    noise_w: float
    """Noise power sigma^2 per RB [W]."""
    rb_bandwidth_hz: float
    """W_B = B / K, one RB's bandwidth [Hz]."""
    step_index: int = 0
    """t - 1: decision steps already taken in this period (0 at the first)."""
    num_steps: int = 1
    """T: decision steps in the period."""
    det_loss_after: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    """Ground-truth look-ahead, for the oracle only: maps joint actions (RB [N, M], power
    index [N, M]) to L_det (Eq. 16) after this step were each taken, with the step's true
    sub-step channel; ``inf`` where an action was not evaluated (see `CollaborativePeriods`).
    None where the environment offers none."""
    link: LinkModel = LinkModel()
    """The link abstraction every rate of the search goes through (`ChannelConfig.link_model`)."""
    own_untransmitted_cells: np.ndarray | None = None
    """Cells of each CAV's own sparse confidence map (Where2comm's: confidence at or above
    ``perception.sparse_confidence_threshold``) that it has not sent yet in this period: what
    it has left of its own, whatever the RSU already sees. Shape [M], int (0 for a padded
    slot). None where the environment does not count them (`max_features` then refuses)."""
    budgets_after: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    """Ground-truth look-ahead, for the oracle only: maps joint actions (RB [N, M], power
    index [N, M]) to the cells each link would send in this step (floor B_m(t), Eq. 13-14,
    on the step's true sub-step channel, capped at what the link still has to send) [N, M].
    Two actions of equal budgets have equal L_det after the step. None where the
    environment offers none."""
    rollout_losses: Callable[[np.ndarray, np.ndarray, Allocator], np.ndarray] | None = None
    """Ground-truth continuations, for the look-ahead oracle only: maps C joint actions (RB
    [C, M], power index [C, M]) taken at this step, then an allocator deciding every later
    step, to L_det (Eq. 16) at the end of the period [C], on the period's true channel
    (`CollaborativePeriods.rollout_losses`). None where the environment offers none."""


class Allocation(NamedTuple):
    """One decision: RB per link (``NO_RB`` for silent) and an index into the power levels.
    Public API (docs/allocators.md); `rl.plugins.check_allocation` checks one."""

    rb_index: np.ndarray
    """The RB each link sends on, in [0, K), or NO_RB (silent: sends nothing, interferes with
    nobody); links sharing an RB interfere. Shape [M], integer numpy array."""
    power_index: np.ndarray
    """Index into `AllocationContext.power_levels_w`, in [0, P) for every link, silent ones
    included. Shape [M], integer numpy array."""


class Allocator(Protocol):
    """Interface shared by the baselines and the learned agents."""

    name: str

    def reset(self, rng: np.random.Generator) -> None:
        """Start of an episode; ``rng`` is this method's own stream for the episode."""

    def allocate(self, context: AllocationContext) -> Allocation:
        """Pick the allocation for one decision step."""


def _silence_padded(allocation: Allocation, link_mask: np.ndarray) -> Allocation:
    rb_index = np.where(link_mask, allocation.rb_index, NO_RB)
    return Allocation(rb_index=rb_index.astype(np.int64), power_index=allocation.power_index)


class RandomAllocator:
    """Random: an RB and a power level drawn uniformly per link, every step."""

    name = "random"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def allocate(self, context: AllocationContext) -> Allocation:
        num_links, num_rbs = context.gain_lin.shape
        allocation = Allocation(
            rb_index=self._rng.integers(0, num_rbs, size=num_links),
            power_index=self._rng.integers(0, len(context.power_levels_w), size=num_links),
        )
        return _silence_padded(allocation, context.link_mask)


@lru_cache(maxsize=16)
def joint_actions(num_links: int, num_rbs: int, num_powers: int) -> tuple[np.ndarray, np.ndarray]:
    """Every joint (RB, power) choice of every link: two int arrays [(K P)^M, M]."""
    per_link = list(itertools.product(range(num_rbs), range(num_powers)))
    combos = np.array(list(itertools.product(per_link, repeat=num_links)), dtype=np.int64)
    rb_index, power_index = combos[..., 0], combos[..., 1]
    rb_index.setflags(write=False)
    power_index.setflags(write=False)
    return rb_index, power_index


def joint_rates_bps(context: AllocationContext) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rates [N, M] of every joint action on the decision-time CSI, with its RB and power
    indices [N, M] (N = (K P)^M), in one vectorised call of Eq. (12)."""
    num_links, num_rbs = context.gain_lin.shape
    rb_index, power_index = joint_actions(num_links, num_rbs, len(context.power_levels_w))
    return _rates(context, rb_index, power_index), rb_index, power_index


EXHAUSTIVE_MAX_ACTIONS = 2000
"""Max Rate searches every joint action while (K P)^M_active is at most this (1296 at M = 4,
K = 2, P = 3: the paper's defaults, under 1 ms a decision), else `coordinate_ascent`."""

SEARCH_RESTARTS = 6
"""Starts of the coordinate ascent: two greedy ones and the rest drawn from the method's stream."""


def coordinate_ascent(
    gain_lin: np.ndarray,
    power_levels_w: np.ndarray,
    noise_w: float,
    rb_bandwidth_hz: float,
    weight: np.ndarray,
    rng: np.random.Generator,
    restarts: int = SEARCH_RESTARTS,
    max_sweeps: int = 50,
    *,
    link: LinkModel,
) -> tuple[np.ndarray, np.ndarray]:
    """Maximise sum_m weight_m R_m over every link's (RB, power) by coordinate ascent.

    From each start, links in turn take their best (RB, power) with the others fixed, until a
    whole sweep changes nothing: a local optimum in which no single link can do better. Starts:
    every link at maximum power on its best RB; the K strongest links (by weight x gain) alone
    on their own RBs at maximum power, the rest at minimum power; then random ones from ``rng``.
    Besides a link's own (RB, power), two compound moves escape the commonest traps: taking an
    RB while muting the links on it, and trading RBs with another link. All starts advance
    together, batched. Against the exhaustive search (300 random draws at each of M, K = 4, 2;
    5, 2; 4, 3; 6, 2; 3, 8): the same optimum in 99-100% of draws, never below 0.994 of it
    (the tests hold >= 95% and >= 0.99). About 9 ms a decision at M = 16, K = 8 (`bench`).
    Returns RB and power indices [M] of the best start's optimum.
    """
    num_links, num_rbs = gain_lin.shape
    num_powers = len(power_levels_w)
    top, low = int(np.argmax(power_levels_w)), int(np.argmin(power_levels_w))
    choice_rb = np.repeat(np.arange(num_rbs), num_powers)
    choice_power = np.tile(np.arange(num_powers), num_rbs)
    rb = rng.integers(0, num_rbs, size=(max(restarts, 2), num_links))
    power = rng.integers(0, num_powers, size=rb.shape)
    rb[0], power[0] = np.argmax(gain_lin, axis=1), top
    strength = weight[:, None] * gain_lin
    rb[1], power[1] = np.argmax(gain_lin, axis=1), low
    free = np.ones(num_rbs, dtype=bool)
    for i in np.argsort(-strength.max(axis=1), kind="stable")[:num_rbs]:
        k = int(np.argmax(np.where(free, strength[i], -np.inf)))
        rb[1, i], power[1, i], free[k] = k, top, False
    starts, choices = len(rb), len(choice_rb)

    # sum_m weight_m R_m (Eq. 11-12) of N joint actions [N, M] in O(N M): each RB's received
    # total once, a link's interference is that total less its own signal; the received
    # power of every (link, power, RB) is looked up in one table.
    signal_table = (power_levels_w[None, :, None] * gain_lin[:, None, :]).ravel()
    link_offset = np.arange(num_links) * num_powers * num_rbs

    def score(rb_index: np.ndarray, power_index: np.ndarray) -> np.ndarray:
        signal_w = signal_table[link_offset + power_index * num_rbs + rb_index]
        slot = (np.arange(len(rb_index)) * num_rbs)[:, None] + rb_index
        totals_w = np.bincount(slot.ravel(), signal_w.ravel(), minlength=len(rb_index) * num_rbs)
        interference_w = np.maximum(totals_w[slot] - signal_w, 0.0)
        sinr = signal_w / (interference_w + noise_w)
        return spectral_efficiency(sinr, link) @ weight * rb_bandwidth_hz

    current = score(rb, power)
    others = np.arange(num_links)
    plain = np.concatenate([choice_rb, choice_rb]), np.concatenate([choice_power, choice_power])
    live = np.arange(starts)  # starts not yet at a local optimum
    for _ in range(max_sweeps):
        moved = np.zeros(starts, dtype=bool)
        for i in range(num_links):
            r, p = rb[live], power[live]
            # Each (RB, power) of link i, alone, and evicting: the other links on that RB
            # at minimum power (an RB changes hands in one move).
            trial_rb = np.repeat(r[:, None, :], 2 * choices, axis=1)
            trial_power = np.repeat(p[:, None, :], 2 * choices, axis=1)
            trial_rb[:, :, i], trial_power[:, :, i] = plain
            evicted = trial_rb[:, choices:] == choice_rb[None, :, None]
            evicted[:, :, i] = False
            trial_power[:, choices:][evicted] = low
            # And link i trading RBs with each other link (powers kept).
            swap_rb = np.repeat(r[:, None, :], num_links, axis=1)
            swap_rb[:, :, i] = r
            swap_rb[:, others, others] = r[:, i, None]
            trial_rb = np.concatenate([trial_rb, swap_rb], axis=1)
            trial_power = np.concatenate(
                [trial_power, np.repeat(p[:, None, :], num_links, axis=1)], axis=1
            )
            trial = score(
                trial_rb.reshape(-1, num_links), trial_power.reshape(-1, num_links)
            ).reshape(len(live), -1)
            best = np.argmax(trial, axis=1)
            rows = np.arange(len(live))
            better = trial[rows, best] > current[live] * (1 + 1e-9)
            if better.any():
                ids = live[better]
                rb[ids] = trial_rb[rows, best][better]
                power[ids] = trial_power[rows, best][better]
                current[ids] = trial[rows, best][better]
                moved[ids] = True
        live = np.flatnonzero(moved)
        if live.size == 0:
            break
    winner = int(np.argmax(current))
    return rb[winner].copy(), power[winner].copy()


def _search(context: AllocationContext, weight: np.ndarray, rng: np.random.Generator):
    """The (RB, power) of every link maximising sum_m weight_m R_m on the decision-time CSI:
    exhaustive over the real links' joint actions while cheap, else `coordinate_ascent`.
    Padded links neither count nor interfere: they are left out and stay silent."""
    num_links, num_rbs = context.gain_lin.shape
    num_powers = len(context.power_levels_w)
    active = np.flatnonzero(context.link_mask)
    rb_out = np.full(num_links, NO_RB, dtype=np.int64)
    power_out = np.zeros(num_links, dtype=np.int64)
    if active.size == 0:
        return Allocation(rb_out, power_out)
    gain = context.gain_lin[active]
    if (num_rbs * num_powers) ** active.size <= EXHAUSTIVE_MAX_ACTIONS:
        rb_index, power_index = joint_actions(active.size, num_rbs, num_powers)
        rates_bps = link_rates_bps(
            gain[None],
            rb_index,
            context.power_levels_w[power_index],
            context.noise_w,
            context.rb_bandwidth_hz,
            link=context.link,
        )
        best = int(np.argmax(rates_bps @ weight[active]))
        rb, power = rb_index[best], power_index[best]
    else:
        rb, power = coordinate_ascent(
            gain,
            context.power_levels_w,
            context.noise_w,
            context.rb_bandwidth_hz,
            weight[active],
            rng,
            link=context.link,
        )
    rb_out[active], power_out[active] = rb, power
    return Allocation(rb_out, power_out)


class MaxRateAllocator:
    """Max Rate: the joint RB x power choice of highest sum rate on the decision-time CSI
    (exhaustive while (K P)^M is small, coordinate ascent beyond: see `_search`)."""

    name = "max_rate"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def allocate(self, context: AllocationContext) -> Allocation:
        return _search(context, np.ones(len(context.link_mask)), self._rng)


class ValueWeightedMaxRateAllocator:
    """Value-weighted Max Rate: the joint choice maximising sum_m v_m R_m on decision-time CSI.

    A stronger heuristic than Max Rate: the same search, but each link's rate counts as much as
    the value v_m^t (Eq. 19) the RSU still expects from it.
    """

    name = "weighted_max_rate"

    def __init__(self) -> None:
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def allocate(self, context: AllocationContext) -> Allocation:
        value = np.where(context.link_mask, context.remaining_value, 0.0)
        return _search(context, np.asarray(value, dtype=np.float64), self._rng)


def _top_links_on_free_rbs(context: AllocationContext, score: np.ndarray) -> Allocation:
    """The K links of highest ``score`` [M] (above 0, real links only), one per RB, at the
    maximum power; the rest silent. The link of highest score takes its better RB (by
    decision-time CSI), the next the best RB still free, and so on (the paper leaves open
    which selected link gets which RB). Ties go to the lower link index (a stable sort)."""
    num_links, num_rbs = context.gain_lin.shape
    score = np.where(context.link_mask, score, 0)
    order = np.argsort(-score, kind="stable")[:num_rbs]
    rb_index = np.full(num_links, NO_RB, dtype=np.int64)
    free = np.ones(num_rbs, dtype=bool)
    for link in order:
        if score[link] <= 0:
            break
        rb = int(np.argmax(np.where(free, context.gain_lin[link], -np.inf)))
        rb_index[link] = rb
        free[rb] = False
    max_power = int(np.argmax(context.power_levels_w))
    return Allocation(rb_index=rb_index, power_index=np.full(num_links, max_power))


class MaxFeaturesAllocator:
    """Max Features (the paper's): "the two CAVs with the most remaining features", i.e. the
    K links whose CAVs have the most untransmitted sparse features of their own
    (`AllocationContext.own_untransmitted_cells`), on different RBs, at maximum power.

    Blind to the RSU's request ("overly emphasizing local information"): a CAV with many
    cells the RSU already sees well outranks one with a few cells the RSU lacks. CAVs with
    nothing of their own left are never selected; unselected links stay silent.
    """

    name = "max_features"

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        cells = _period_field(
            context, "own_untransmitted_cells", "max_features", "each CAV's untransmitted cells"
        )
        return _top_links_on_free_rbs(context, np.asarray(cells))


class MaxValueAllocator:
    """Max Value (beyond the paper): the K links with most remaining value v_m^t (Eq. 19), on
    different RBs, at maximum power.

    Value-aware where Max Features is not: v_m sums the CAV's gain G_m = C_m (1 - C_0), so it
    counts only what the RSU still lacks. Links with no value left are never selected.
    """

    name = "max_value"

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        return _top_links_on_free_rbs(context, np.asarray(context.remaining_value, np.float64))


ORACLE_MAX_JOINT_ACTIONS = 4096
"""The oracle looks at every joint action of every link slot while (K P)^M is at most this
(1296 at the defaults), else at every joint action of the real links while (K P)^M_active
is; beyond, it searches (`oracle_search`)."""

ORACLE_TOLERANCE = 1e-9
"""A move of `oracle_search` must lower L_det by more than this (L_det is about 0.1-1): below
it the candidates' float32 heads do not tell two losses apart."""

ORACLE_STARTS = 3
"""Starts of `oracle_search` up to `ORACLE_WIDE_LINKS` real links: the links of least L_det
alone, each at its best (RB, power); each start is left both ways (`ORACLE_RULES`)."""

ORACLE_RULES = (False, True)
"""The two ways `oracle_search` leaves each start: to the best candidate, or growing (only to
candidates that cover the current action) until no candidate covers it."""

ORACLE_WIDE_LINKS = 6
"""Real links beyond which `oracle_search` makes one descent (the best link's start, to the
best candidate) instead of six: on live periods at M = 8 (80 steps) and 16 (40 steps at K = 2,
40 at K = 4) the one descent found the six's loss at every step, at 0.4x their cost; up to
6 links the extra descents find the exhaustive oracle's loss where one misses it (M = 4)."""

ORACLE_IDLE_MOVES = 2
"""Moves `oracle_search` makes past an action of no better candidate (to the best candidate
not yet visited, as a tabu search does) before it stops: how it leaves a local optimum that
one move cannot."""

ORACLE_MAX_MOVES = 200
"""Cap on the moves of each phase of `oracle_search` (each move strictly improves, so the
search stops on its own well before: a handful of moves a link)."""


def _period_field(context: AllocationContext, field: str, method: str, what: str):
    """``context.<field>``, which only `CollaborativePeriods` fills (ground truth, or what
    the period knows of the CAVs): refused, naming ``method`` and ``what`` it needs, when
    absent."""
    value = getattr(context, field)
    if value is None:
        raise ValueError(
            f"{method} needs {what} (AllocationContext.{field}); run it through "
            f"CollaborativePeriods (racooper-sumo run --methods {method})"
        )
    return value


def _loss_oracle_inputs(context: AllocationContext):
    return _period_field(context, "det_loss_after", "oracle", "the ground-truth look-ahead")


def _exhaustive_oracle(
    context: AllocationContext, active: np.ndarray, count: int = 1
) -> list[Allocation]:
    """The joint action of least L_det after the step over every (RB, power) of the links
    ``active`` (the others silent), ties to the highest sum rate on the decision-time CSI;
    then up to ``count - 1`` more, one for each next least L_det (its highest sum rate)."""
    num_links, num_rbs = context.gain_lin.shape
    det_loss_after = _loss_oracle_inputs(context)
    if active.size == num_links:
        rates_bps, rb_index, power_index = joint_rates_bps(context)
    else:
        rb_active, power_active = joint_actions(active.size, num_rbs, len(context.power_levels_w))
        rb_index = np.full((len(rb_active), num_links), NO_RB, dtype=np.int64)
        power_index = np.zeros_like(rb_index)
        rb_index[:, active], power_index[:, active] = rb_active, power_active
        rates_bps = _rates(context, rb_index, power_index)
    loss = np.asarray(det_loss_after(rb_index, power_index), dtype=np.float64)
    rate = rates_bps.sum(axis=-1)
    best = int(np.argmax(np.where(loss <= loss.min(), rate, -np.inf)))
    chosen = [best]
    for level in np.unique(loss[np.isfinite(loss) & (loss > loss[best])])[: count - 1]:
        chosen.append(int(np.argmax(np.where(loss == level, rate, -np.inf))))
    return [
        _silence_padded(Allocation(rb_index[i].copy(), power_index[i].copy()), context.link_mask)
        for i in chosen
    ]


def _rates(context: AllocationContext, rb_index: np.ndarray, power_index: np.ndarray):
    """Rates [N, M] of joint actions [N, M] on the decision-time CSI (Eq. 10-12)."""
    return link_rates_bps(
        context.gain_lin[None],
        rb_index,
        context.power_levels_w[power_index],
        context.noise_w,
        context.rb_bandwidth_hz,
        link=context.link,
    )


def _single_moves(
    rb: np.ndarray, power: np.ndarray, links: np.ndarray, num_rbs: int, num_powers: int,
    silent: bool = True,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Joint actions [N, M] one change from (``rb``, ``power``) [M]: each link of ``links``
    taking each (RB, power), and with ``silent`` going silent too (the unchanged action may
    be among them)."""
    choice_rb = np.repeat(np.arange(num_rbs), num_powers)
    choice_power = np.tile(np.arange(num_powers), num_rbs)
    if silent:
        choice_rb = np.append(choice_rb, NO_RB)
        choice_power = np.append(choice_power, 0)
    moved = np.repeat(links, len(choice_rb))
    rows = np.arange(len(moved))
    out_rb = np.repeat(rb[None], len(moved), axis=0)
    out_power = np.repeat(power[None], len(moved), axis=0)
    out_rb[rows, moved] = np.tile(choice_rb, len(links))
    out_power[rows, moved] = np.tile(choice_power, len(links))
    return out_rb, out_power


def _joining_moves(
    rb: np.ndarray, power: np.ndarray, links: np.ndarray, num_rbs: int, num_powers: int
) -> tuple[np.ndarray, np.ndarray]:
    """Joint actions [N, M]: a link of ``links`` taking an (RB, power) while the links already
    on that RB all fall silent, or while one of them changes its power (an RB changes hands,
    or is shared anew, in one move)."""
    taken_rb, taken_power = _single_moves(rb, power, links, num_rbs, num_powers, silent=False)
    mover = np.repeat(links, num_rbs * num_powers)
    rows = np.arange(len(mover))
    target = taken_rb[rows, mover]
    on_target = taken_rb == target[:, None]
    on_target[rows, mover] = False
    evict_rb = np.where(on_target, NO_RB, taken_rb)
    keep = on_target.any(axis=1)
    out_rb, out_power = [evict_rb[keep]], [taken_power[keep]]
    row, other = np.nonzero(on_target)
    for level in range(num_powers):
        shared_power = taken_power[row].copy()
        shared_power[np.arange(len(row)), other] = level
        out_rb.append(taken_rb[row])
        out_power.append(shared_power)
    return np.concatenate(out_rb), np.concatenate(out_power)


def _swaps(rb: np.ndarray, power: np.ndarray, links: np.ndarray):
    """Joint actions [N, M]: every pair of ``links`` trading their (RB, power)."""
    first, second = np.triu_indices(len(links), k=1)
    i, j = links[first], links[second]
    differ = (rb[i] != rb[j]) | (power[i] != power[j])
    i, j = i[differ], j[differ]
    rows = np.arange(len(i))
    out_rb = np.repeat(rb[None], len(i), axis=0)
    out_power = np.repeat(power[None], len(i), axis=0)
    out_rb[rows, i], out_rb[rows, j] = rb[j], rb[i]
    out_power[rows, i], out_power[rows, j] = power[j], power[i]
    return out_rb, out_power


def _row_keys(*arrays: np.ndarray) -> list[bytes]:
    """One bytes key per row of the int arrays [N, M] side by side (a row's identity)."""
    rows = np.ascontiguousarray(np.concatenate(arrays, axis=1).astype(np.int16))
    return [row.tobytes() for row in rows]


def _first_of_each(keys: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the first occurrence of each distinct key, in order, and each row's index
    among them: ``np.unique(..., return_index, return_inverse)`` without the sort."""
    slot: dict[bytes, int] = {}
    first: list[int] = []
    inverse = np.empty(len(keys), dtype=np.int64)
    for row, key in enumerate(keys):
        inverse[row] = index = slot.setdefault(key, len(first))
        if index == len(first):
            first.append(row)
    return np.array(first, dtype=np.int64), inverse


def oracle_search(context: AllocationContext, count: int = 1) -> list[Allocation]:
    """A joint action of low true L_det after the step, with O(M^2 K P) candidates a move
    instead of (K P)^M: the oracle's search beyond the exhaustive range.

    Its objective is the exhaustive oracle's: the least L_det among the actions that send
    the most, i.e. whose budgets (`AllocationContext.budgets_after`) no other action covers
    (at least as much on every link, more on one). Moves: a link's other RB, power or
    silence; a link taking an RB with the links on it silenced, or with one of them at
    another power; two links trading their (RB, power). Descents start from the
    `ORACLE_STARTS` links of least L_det alone, each at its best (RB, power) (one start
    beyond `ORACLE_WIDE_LINKS` links). While a candidate covers the current action, a move
    goes to the candidate of least L_det (or, growing, `ORACLE_RULES`, to the best of those
    covering it); at an action no candidate covers, to the candidate of least L_det where
    it is lower by more than `ORACLE_TOLERANCE`, else, at most `ORACLE_IDLE_MOVES` times in
    a row, to the best candidate of budgets not met yet (a short tabu walk). No action is
    visited twice; each descent keeps its best action that no candidate covers, and the
    best descent wins. Last, the exhaustive oracle's tie-break, locally: single-link changes
    to the same budgets (so the same L_det) that raise the sum rate on the decision-time
    CSI. Against the exhaustive oracle on real periods: tests/test_oracle_scaling.py.

    Returns the action found, then up to ``count - 1`` others of its last batch, one for each
    next least L_det (the look-ahead oracle's candidates).
    """
    det_loss_after = _loss_oracle_inputs(context)
    budgets_after = _period_field(context, "budgets_after", "oracle", "the ground-truth budgets")
    num_links, num_rbs = context.gain_lin.shape
    num_powers = len(context.power_levels_w)
    active = np.flatnonzero(context.link_mask)
    rb = np.full(num_links, NO_RB, dtype=np.int64)
    power = np.zeros(num_links, dtype=np.int64)
    if active.size == 0:
        return [Allocation(rb, power)]

    def batch(rb: np.ndarray, power: np.ndarray, visited: set):
        """The candidates one move from (rb, power) not yet visited, their budgets and
        L_det after the step, the current action first."""
        moves = (
            _single_moves(rb, power, active, num_rbs, num_powers),
            _joining_moves(rb, power, active, num_rbs, num_powers),
            _swaps(rb, power, active),
        )
        all_rb = np.concatenate([rb[None], *(m[0] for m in moves)])
        all_power = np.concatenate([power[None], *(m[1] for m in moves)])
        keys = _row_keys(all_rb, all_power)
        first, _ = _first_of_each(keys)
        keep = [0] + [i for i in first[1:] if keys[i] not in visited]
        all_rb, all_power = all_rb[keep], all_power[keep]
        return all_rb, all_power, *losses_of(all_rb, all_power)

    def losses_of(all_rb: np.ndarray, all_power: np.ndarray):
        """Budgets [N, M] and L_det [N] of joint actions, one look ahead per budget vector."""
        budgets = budgets_after(all_rb, all_power)
        first, inverse = _first_of_each(_row_keys(budgets))
        losses = det_loss_after(all_rb[first], all_power[first])
        return budgets, np.asarray(losses, dtype=np.float64)[inverse]

    def descend(rb: np.ndarray, power: np.ndarray, grow: bool):
        """The local search from (rb, power): (loss, rb, power) of the best action that no
        candidate covers, and its batch's others by loss. With ``grow``, until it first
        meets an action no candidate covers it moves only to candidates covering the
        current one (the start's links kept); else to the best candidate."""
        visited: set = set()
        seen: set = set()  # budget vectors of the actions visited
        kept, others, idle = None, [], 0
        for _ in range(ORACLE_MAX_MOVES):
            visited.add(_row_keys(rb[None], power[None])[0])
            all_rb, all_power, budgets, losses = batch(rb, power, visited)
            seen.add(budgets[0].tobytes())
            covering = (budgets[1:] >= budgets[0]).all(axis=1) & (budgets[1:] > budgets[0]).any(
                axis=1
            )
            best = 1 + int(np.argmin(losses[1:])) if len(losses) > 1 else 0
            if covering.any() and kept is None and grow:
                best = 1 + int(np.argmin(np.where(covering, losses[1:], np.inf)))
            if not covering.any():
                if kept is None or losses[0] < kept[0] - ORACLE_TOLERANCE:
                    kept, idle = (float(losses[0]), rb, power), 0
                    levels, first = np.unique(losses[1:], return_index=True)
                    useful = np.isfinite(levels) & (levels != losses[0])
                    others = list(zip(levels[useful], all_rb[1 + first[useful]],
                                      all_power[1 + first[useful]], strict=True))  # fmt: skip
                if best == 0 or not np.isfinite(losses[best]):
                    break
                if not losses[best] < kept[0] - ORACLE_TOLERANCE:
                    # Nothing better than the best kept: the best candidate of budgets not
                    # met yet (one of the same budgets has the same loss and leads nowhere).
                    idle += 1
                    new = np.array([b.tobytes() not in seen for b in budgets])
                    new[0] = False
                    if idle > ORACLE_IDLE_MOVES or not np.isfinite(losses[new]).any():
                        break
                    best = int(np.argmin(np.where(new, losses, np.inf)))
            rb, power = all_rb[best], all_power[best]
        return kept, others

    # Starts: the best first links (each alone, at its best RB and power).
    first_rb, first_power = _single_moves(rb, power, active, num_rbs, num_powers, False)
    _, first_losses = losses_of(first_rb, first_power)
    wide = active.size > ORACLE_WIDE_LINKS
    count_starts, rules = (1, ORACLE_RULES[:1]) if wide else (ORACLE_STARTS, ORACLE_RULES)
    starts: list[int] = []
    for row in np.argsort(first_losses, kind="stable"):
        link = int(np.flatnonzero(first_rb[row] != NO_RB)[0])
        taken = any(first_rb[start, link] != NO_RB for start in starts)
        if np.isfinite(first_losses[row]) and not taken and len(starts) < count_starts:
            starts.append(int(row))
    kept, others = None, []
    for start in starts:
        for grow in rules:
            found, near = descend(first_rb[start], first_power[start], grow)
            if found is not None and (kept is None or found[0] < kept[0] - ORACLE_TOLERANCE):
                kept, others = found, near
    if kept is None:
        return [Allocation(rb, power)]
    _, rb, power = kept
    # Tie-break: of the single-link changes to the same budgets, the highest sum rate.
    target = budgets_after(rb[None], power[None])[0]
    rate = float(_rates(context, rb[None], power[None]).sum())
    for _ in range(ORACLE_MAX_MOVES):
        cand_rb, cand_power = _single_moves(rb, power, active, num_rbs, num_powers)
        rates = _rates(context, cand_rb, cand_power).sum(axis=-1)
        same = (budgets_after(cand_rb, cand_power) == target).all(axis=1)
        eligible = same & (rates > rate * (1 + 1e-12))
        if not eligible.any():
            break
        best = int(np.argmax(np.where(eligible, rates, -np.inf)))
        rb, power, rate = cand_rb[best], cand_power[best], float(rates[best])
    found = [(rb, power)] + [(r, p) for _, r, p in others[: count - 1]]
    return [_silence_padded(Allocation(r.copy(), p.copy()), context.link_mask) for r, p in found]


def oracle_candidates(
    context: AllocationContext, count: int = 1, search: bool = False
) -> list[Allocation]:
    """The oracle's action first (exhaustive over every joint action while (K P)^M is at
    most `ORACLE_MAX_JOINT_ACTIONS`, of every slot, else of the real links; beyond, or with
    ``search``, `oracle_search`), then up to ``count - 1`` others, one for each next least
    L_det after the step (each of highest sum rate of its loss, or first found)."""
    _loss_oracle_inputs(context)
    num_links, num_rbs = context.gain_lin.shape
    choices = num_rbs * len(context.power_levels_w)
    active = np.flatnonzero(context.link_mask)
    if not search:
        if choices**num_links <= ORACLE_MAX_JOINT_ACTIONS:
            return _exhaustive_oracle(context, np.arange(num_links), count)
        if choices**active.size <= ORACLE_MAX_JOINT_ACTIONS:
            return _exhaustive_oracle(context, active, count)
    return oracle_search(context, count)


class OracleAllocator:
    """Oracle (beyond the paper; uses the ground truth): each step, the joint action whose step
    lowers the true L_det (Eq. 16) the most, on the step's true sub-step channel (myopic).

    A yardstick for how much any allocator can win by choosing who sends, not a method an RSU
    could run: it needs the ground truth and the channel of the coming 5 ms. Among actions of
    equal loss it takes the one of highest sum rate on the decision-time CSI (so, with nothing
    left to send, it acts as Max Rate). Exhaustive over every joint action while (K P)^M is at
    most `ORACLE_MAX_JOINT_ACTIONS` (of every slot, else of the real links), else
    `oracle_search` (greedy over links, then local improvement); ``search=True`` takes the
    search at any size (`oracle_candidates`).
    """

    name = "oracle"

    def __init__(self, search: bool = False) -> None:
        self.search = search

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        return oracle_candidates(context, 1, self.search)[0]


LOOKAHEAD_CANDIDATES = 3
"""Actions the look-ahead oracle weighs at each step: the myopic oracle's and the next best
two of its search."""

LOOKAHEAD_MAX_LINKS = 8
"""Link slots up to which the look-ahead oracle runs: its cost per period grows with the
myopic oracle's search and the continuations' steps (measured in docs/training.md)."""


class OracleLookaheadAllocator:
    """Look-ahead oracle (beyond the paper; uses the ground truth over the rest of the
    period): each step, of the myopic oracle's `LOOKAHEAD_CANDIDATES` best actions
    (`oracle_candidates`), the one whose continuation ends the period at the least true L_det,
    each continuation deciding its later steps by ``policy`` (default Max Value: cheap, and
    value-aware) on the period's true channel (`AllocationContext.rollout_losses`). A
    rollout of the myopic oracle's shortlist: non-myopic, it can give up the step's best drop
    for a later one (a CAV whose link fades soon sent first). Ties go to the myopic choice;
    the last step is the myopic oracle's. A yardstick, not a method an RSU could run.
    """

    name = "oracle_lookahead"
    max_links = LOOKAHEAD_MAX_LINKS

    @classmethod
    def links_refusal(cls, num_links: int) -> str | None:
        """Why it cannot run at ``num_links`` link slots, or None: the one check of its link
        limit, at its decisions and when a command's arguments name it (`rl.plugins`)."""
        if num_links <= cls.max_links:
            return None
        return (
            f"runs up to {cls.max_links} link slots (channel.num_links), got {num_links}: "
            "beyond, its continuations cost minutes a period; use oracle (myopic, any M)"
        )

    def __init__(
        self, candidates: int = LOOKAHEAD_CANDIDATES, policy: Allocator | None = None
    ) -> None:
        self.candidates = candidates
        self.policy = MaxValueAllocator() if policy is None else policy

    def reset(self, rng: np.random.Generator) -> None:
        self.policy.reset(rng)

    def allocate(self, context: AllocationContext) -> Allocation:
        rollout_losses = _period_field(
            context, "rollout_losses", self.name, "the ground-truth continuations"
        )
        refusal = self.links_refusal(len(context.link_mask))
        if refusal is not None:
            raise ValueError(f"{self.name} {refusal}")
        options = oracle_candidates(context, self.candidates)
        if len(options) == 1 or context.step_index >= context.num_steps - 1:
            return options[0]
        final = rollout_losses(
            np.stack([o.rb_index for o in options]),
            np.stack([o.power_index for o in options]),
            self.policy,
        )
        return options[int(np.argmin(final))]


BASELINES: dict[str, type] = {
    RandomAllocator.name: RandomAllocator,
    MaxRateAllocator.name: MaxRateAllocator,
    MaxFeaturesAllocator.name: MaxFeaturesAllocator,
    MaxValueAllocator.name: MaxValueAllocator,
    ValueWeightedMaxRateAllocator.name: ValueWeightedMaxRateAllocator,
    OracleAllocator.name: OracleAllocator,
    OracleLookaheadAllocator.name: OracleLookaheadAllocator,
}
"""Baseline allocators by their method name (the ``method`` column of the results)."""
