"""Proportional fair (PF) scheduling, as a racooper-sumo allocator.

The classic wireless baseline: each RB goes to the link with the highest ratio of the rate it
could get now to the throughput it has had lately, so a link that waited gets its turn when
its channel is good (Jalali et al. 2000). The same rule as ns-3's PfFfMacScheduler
(src/lte/model/pf-ff-mac-scheduler.cc) and Sionna's sionna.sys.PFSchedulerSUMIMO, whose
discount factor (beta = 0.98) is the default here. Run it beside the built-ins:

    racooper-sumo run --methods max_rate,examples/allocators/proportional_fair.py:ProportionalFair
"""

import numpy as np

from racooper_sumo.rl.allocators import NO_RB, Allocation, AllocationContext


class ProportionalFair:
    name = "proportional_fair"  # the method's name in summary.csv and the key of its stream

    def __init__(self, beta: float = 0.98) -> None:
        self.beta = beta  # T_t = beta T_{t-1} + (1 - beta) R_t, as Sionna writes it
        self.average_bps: np.ndarray | None = None

    def reset(self, rng: np.random.Generator) -> None:
        del rng  # PF draws nothing
        self.average_bps = None  # an episode is one period: its links start with no history

    def allocate(self, context: AllocationContext) -> Allocation:
        num_links, num_rbs = context.gain_lin.shape
        top = int(np.argmax(context.power_levels_w))
        if self.average_bps is None:
            # ns-3 starts every flow's average at 1; any small equal value does: the first
            # step goes to the best channels, the later ones to whoever has had the least.
            self.average_bps = np.ones(num_links)
        # Achievable rate of each link alone on each RB at full power [bit/s], Shannon's
        # formula on the decision-time CSI (one link per RB: no interference in the cell).
        snr = context.power_levels_w[top] * context.gain_lin / context.noise_w
        rate_bps = context.rb_bandwidth_hz * np.log2(1.0 + snr)
        # Like ns-3, schedule only links with something to send (here: value left).
        eligible = context.link_mask & (context.remaining_value > 0)
        metric = np.where(eligible[:, None], rate_bps / self.average_bps[:, None], -np.inf)
        rb_index = np.full(num_links, NO_RB, dtype=np.int64)
        served_bps = np.zeros(num_links)
        for _ in range(min(num_rbs, num_links)):  # a link takes at most one RB
            link, rb = np.unravel_index(np.argmax(metric), metric.shape)
            if not np.isfinite(metric[link, rb]):
                break
            rb_index[link], served_bps[link] = rb, rate_bps[link, rb]
            metric[link, :] = -np.inf  # this link is served ...
            metric[:, rb] = -np.inf  # ... and this RB taken
        self.average_bps = self.beta * self.average_bps + (1.0 - self.beta) * served_bps
        return Allocation(rb_index=rb_index, power_index=np.full(num_links, top, dtype=np.int64))
