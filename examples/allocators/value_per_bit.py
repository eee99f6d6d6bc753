"""A greedy on the value of what each link can send now, as a racooper-sumo allocator.

Each step, the RSU still expects value v_m (`AllocationContext.remaining_value`, Eq. 19) from
link m, and link m could send at rate R_mk on RB k. The greedy gives the RBs one by one to the
(link, RB) pair of highest v_m x R_mk, each link at most one RB, every chosen link at full
power, the others silent: the value a link's next bits carry times how many it can send.
Run it beside the built-ins (an alias renames it in the tables):

    racooper-sumo run --methods max_features,greedy=examples/allocators/value_per_bit.py:ValuePerBit
"""

import numpy as np

from racooper_sumo.rl.allocators import NO_RB, Allocation, AllocationContext


class ValuePerBit:
    name = "value_per_bit"

    def reset(self, rng: np.random.Generator) -> None:
        del rng  # deterministic, and it keeps no state between steps

    def allocate(self, context: AllocationContext) -> Allocation:
        num_links, num_rbs = context.gain_lin.shape
        top = int(np.argmax(context.power_levels_w))
        # Rate of each link alone on each RB at full power [bit/s] (Shannon on the
        # decision-time CSI; one link per RB, so nobody interferes inside the cell).
        snr = context.power_levels_w[top] * context.gain_lin / context.noise_w
        rate_bps = context.rb_bandwidth_hz * np.log2(1.0 + snr)
        value = np.where(context.link_mask, context.remaining_value, 0.0)  # padded slots: 0
        score = value[:, None] * rate_bps  # [M, K]
        rb_index = np.full(num_links, NO_RB, dtype=np.int64)
        for _ in range(min(num_rbs, num_links)):
            link, rb = np.unravel_index(np.argmax(score), score.shape)
            if score[link, rb] <= 0:  # nothing of value left to send on any free RB
                break
            rb_index[link] = rb
            score[link, :] = -1.0  # one RB per link ...
            score[:, rb] = -1.0  # ... and one link per RB
        return Allocation(rb_index=rb_index, power_index=np.full(num_links, top, dtype=np.int64))
