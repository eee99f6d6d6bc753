"""Resource allocators: the interface every method implements, and the paper's baselines.

An allocator sees the channel state at decision time (the CSI of the step's first sub-step)
and each link's remaining value, and returns one RB and one power level per link. The
RACooper agent implements the same interface, so every method runs through one evaluation loop.

Baselines (paper Section V-A):
- Random: each link draws an RB and a power level uniformly.
- Max Rate: exhaustive search over every RB x power choice of every link, (K P)^M joint
  actions (1296 at M=4, K=2, P=3), all evaluated in one vectorised call of Eq. (12).
- Max Features: the K links with most remaining value, one per RB, at the maximum power;
  the other links stay silent.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from functools import lru_cache
from typing import NamedTuple, Protocol

import numpy as np

from racooper_sumo.phy.rates import link_rates_bps

NO_RB = -1
"""RB index of a silent link (transmits nothing, interferes with nobody)."""


class AllocationContext(NamedTuple):
    """What an allocator knows at the start of a decision step (one environment)."""

    gain_lin: np.ndarray
    """alpha_m |h_m^k|^2 at decision time, linear, antenna gains included. Shape [M, K]."""
    large_scale_gain_db: np.ndarray
    """alpha_m [dB] (path loss, shadowing, antennas). Shape [M]."""
    remaining_value: np.ndarray
    """v_m^t (Eq. 19): value the RSU still expects from link m. Shape [M]."""
    link_mask: np.ndarray
    """True where the link has a CAV behind it (False: padded slot). Shape [M], bool."""
    power_levels_w: np.ndarray
    """Selectable transmit powers [W]. Shape [P]."""
    noise_w: float
    """Noise power per RB [W]."""
    rb_bandwidth_hz: float
    """W_B [Hz]."""
    step_index: int = 0
    """t - 1: decision steps already taken in this period."""
    num_steps: int = 1
    """T: decision steps in the period."""
    det_loss_after: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None
    """Ground-truth look-ahead, for the oracle only: maps joint actions (RB [N, M], power
    index [N, M]) to L_det (Eq. 16) after this step were each taken, with the step's true
    sub-step channel; ``inf`` where an action was not evaluated (see `CollaborativePeriods`).
    None where the environment offers none."""


class Allocation(NamedTuple):
    """One decision: RB per link (``NO_RB`` for silent) and an index into the power levels."""

    rb_index: np.ndarray
    """Shape [M], int, in [0, K) or NO_RB."""
    power_index: np.ndarray
    """Shape [M], int, in [0, P)."""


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
    rates_bps = link_rates_bps(
        context.gain_lin[None],
        rb_index,
        context.power_levels_w[power_index],
        context.noise_w,
        context.rb_bandwidth_hz,
    )
    return rates_bps, rb_index, power_index


def _best_joint(context: AllocationContext, score: np.ndarray, rb_index, power_index) -> Allocation:
    best = int(np.argmax(score))
    allocation = Allocation(rb_index=rb_index[best].copy(), power_index=power_index[best].copy())
    return _silence_padded(allocation, context.link_mask)


class MaxRateAllocator:
    """Max Rate: the joint RB x power choice of highest sum rate on the decision-time CSI."""

    name = "max_rate"

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        rates_bps, rb_index, power_index = joint_rates_bps(context)
        return _best_joint(context, rates_bps.sum(axis=-1), rb_index, power_index)


class ValueWeightedMaxRateAllocator:
    """Value-weighted Max Rate: the joint choice maximising sum_m v_m R_m on decision-time CSI.

    A stronger heuristic than Max Rate: the same exhaustive search, but each link's rate counts
    as much as the value v_m^t (Eq. 19) the RSU still expects from it.
    """

    name = "weighted_max_rate"

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        rates_bps, rb_index, power_index = joint_rates_bps(context)
        value = np.where(context.link_mask, context.remaining_value, 0.0)
        return _best_joint(context, rates_bps @ value, rb_index, power_index)


class MaxFeaturesAllocator:
    """Max Features: the K links with most remaining value, on different RBs, at max power.

    The paper leaves open which selected link gets which RB; here the link with most remaining
    value takes its better RB (by decision-time CSI), the next takes the best RB still free, and
    so on. Links with nothing left are never selected; unselected links stay silent.
    """

    name = "max_features"

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        num_links, num_rbs = context.gain_lin.shape
        value = np.where(context.link_mask, context.remaining_value, 0.0)
        # Stable sort on -value: ties go to the lower link index, so the choice is reproducible.
        order = np.argsort(-value, kind="stable")[:num_rbs]
        rb_index = np.full(num_links, NO_RB, dtype=np.int64)
        free = np.ones(num_rbs, dtype=bool)
        for link in order:
            if value[link] <= 0:
                break
            rb = int(np.argmax(np.where(free, context.gain_lin[link], -np.inf)))
            rb_index[link] = rb
            free[rb] = False
        max_power = int(np.argmax(context.power_levels_w))
        return Allocation(rb_index=rb_index, power_index=np.full(num_links, max_power))


ORACLE_MAX_JOINT_ACTIONS = 4096
"""The oracle looks at every joint action; beyond this many ((K P)^M) it refuses to run."""


class OracleAllocator:
    """Oracle (beyond the paper; uses the ground truth): each step, the joint action whose step
    lowers the true L_det (Eq. 16) the most, on the step's true sub-step channel (myopic).

    A yardstick for how much any allocator can win by choosing who sends, not a method an RSU
    could run: it needs the ground truth and the channel of the coming 5 ms. Among actions of
    equal loss it takes the one of highest sum rate on the decision-time CSI (so, with nothing
    left to send, it acts as Max Rate).
    """

    name = "oracle"

    def reset(self, rng: np.random.Generator) -> None:
        del rng

    def allocate(self, context: AllocationContext) -> Allocation:
        if context.det_loss_after is None:
            raise ValueError(
                "the oracle needs the ground-truth look-ahead (AllocationContext.det_loss_after); "
                "run it through CollaborativePeriods (racooper-sumo run --methods oracle)"
            )
        rates_bps, rb_index, power_index = joint_rates_bps(context)
        if len(rb_index) > ORACLE_MAX_JOINT_ACTIONS:
            raise ValueError(
                f"the oracle searches every joint action; (K P)^M = {len(rb_index)} exceeds "
                f"{ORACLE_MAX_JOINT_ACTIONS}; use fewer links, RBs or power levels"
            )
        loss = np.asarray(context.det_loss_after(rb_index, power_index), dtype=np.float64)
        score = np.where(loss <= loss.min(), rates_bps.sum(axis=-1), -np.inf)
        return _best_joint(context, score, rb_index, power_index)


BASELINES: dict[str, type] = {
    RandomAllocator.name: RandomAllocator,
    MaxRateAllocator.name: MaxRateAllocator,
    MaxFeaturesAllocator.name: MaxFeaturesAllocator,
    ValueWeightedMaxRateAllocator.name: ValueWeightedMaxRateAllocator,
    OracleAllocator.name: OracleAllocator,
}
"""Baseline allocators by their method name (the ``method`` column of the results)."""
