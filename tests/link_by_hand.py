"""The default link abstraction written out by hand for the tests: TS 38.214 Table 5.2.2.1-3's
spectral efficiencies at the 10% BLER SINR thresholds (`phy.link`'s sources), independent of
the library's table."""

import numpy as np

THRESHOLDS_DB = [-5.46, -0.46, 4.54, 9.05, 11.54, 14.04, 15.54, 18.04, 20.04, 22.43,
                 24.93, 25.43, 27.43, 30.43, 33.43]  # fmt: skip
EFFICIENCY_BPS_HZ = [0.0, 0.1523, 0.3770, 0.8770, 1.4766, 1.9141, 2.4063, 2.7305, 3.3223,
                     3.9023, 4.5234, 5.1152, 5.5547, 6.2266, 6.9141, 7.4063]  # fmt: skip


def efficiency_by_hand(sinr: float, rate_model: str = "nr_cqi") -> float:
    """bit/s/Hz of one link at linear SINR ``sinr``: ``nr_cqi`` or Eq. 12's ``shannon``."""
    if rate_model == "shannon":
        return float(np.log2(1 + sinr))
    sinr_db = 10 * np.log10(sinr) if sinr > 0 else -np.inf
    return EFFICIENCY_BPS_HZ[sum(sinr_db >= t for t in THRESHOLDS_DB)]
