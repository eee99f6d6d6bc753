"""Link abstraction: the spectral efficiency a link achieves at an SINR [bit/s/Hz].

Eq. (12) of the paper is uncapped Shannon, ``log2(1 + SINR)``; at this link budget (68-75 dB
SNR) it gives 20-27 bit/s/Hz, which no radio reaches. Three models, chosen by
``ChannelConfig.rate_model``:

- ``shannon``: ``log2(1 + SINR)``, Eq. (12) as written.
- ``nr_cqi``: the SINR picks the highest CQI whose threshold it reaches, and the link runs at
  that CQI's spectral efficiency from TS 38.214 Table 5.2.2.1-3 (256QAM, CQI 15 = 7.4063) or
  Table 5.2.2.1-2 (64QAM, CQI 15 = 5.5547); below CQI 1 it sends nothing (outage). The
  thresholds are the SINR [dB] at which each CQI reaches 10% BLER:
  * 256QAM table: the uplink SINR-to-CQI table of MathWorks' 5G Toolbox system-level examples
    ("UplinkSINR90pc", link-level BLER curves at 0.1 BLER for Table 5.2.2.1-3);
  * 64QAM table: M. T. Kawser et al., "Downlink SNR to CQI Mapping for Different Multiple
    Antenna Techniques in LTE", IJIEE 2(5), 2012 (SISO, AWGN, 10% BLER; the LTE 4-bit CQI
    table of TS 36.213 Table 7.2.3-1 is 38.214's Table 5.2.2.1-2 entry by entry).
- ``truncated_shannon``: TR 36.942 Annex A.2: 0 below SINR_min, ``alpha log2(1 + SINR)``
  up to SE_max, SE_max above. The defaults are its uplink parameters (Table A.2: alpha 0.4,
  SINR_min -10 dB, 2.0 bit/s/Hz); the downlink's are alpha 0.6, 4.4 bit/s/Hz.

Every rate in the project goes through `spectral_efficiency` (via `phy.rates.link_rates_bps`):
the period, every allocator's search, the oracle, the reward and ``bench``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from racooper_sumo.config import CQI_TABLES, RATE_MODELS, LinkModel
from racooper_sumo.phy.units import db_to_lin

__all__ = [
    "CQI_TABLES",
    "CQI_TABLE_256QAM",
    "CQI_TABLE_64QAM",
    "RATE_MODELS",
    "CqiTable",
    "LinkModel",
    "cqi_index",
    "cqi_table",
    "describe",
    "peak_efficiency",
    "spectral_efficiency",
]


class CqiTable(NamedTuple):
    """One 4-bit CQI table: per CQI 1..15 its modulation order, code rate x 1024, spectral
    efficiency [bit/s/Hz] and the SINR [dB] at which it reaches 10% BLER."""

    modulation_order: tuple[int, ...]
    code_rate_x1024: tuple[int, ...]
    efficiency_bps_hz: tuple[float, ...]
    sinr_threshold_db: tuple[float, ...]


# fmt: off
#: TS 38.214 Table 5.2.2.1-3 (256QAM); thresholds: MathWorks 5G Toolbox, uplink, 0.1 BLER.
CQI_TABLE_256QAM = CqiTable(
    modulation_order=(2, 2, 2, 4, 4, 4, 6, 6, 6, 6, 6, 8, 8, 8, 8),
    code_rate_x1024=(78, 193, 449, 378, 490, 616, 466, 567, 666, 772, 873, 711, 797, 885, 948),
    efficiency_bps_hz=(
        0.1523, 0.3770, 0.8770, 1.4766, 1.9141, 2.4063, 2.7305, 3.3223,
        3.9023, 4.5234, 5.1152, 5.5547, 6.2266, 6.9141, 7.4063,
    ),
    sinr_threshold_db=(
        -5.46, -0.46, 4.54, 9.05, 11.54, 14.04, 15.54, 18.04,
        20.04, 22.43, 24.93, 25.43, 27.43, 30.43, 33.43,
    ),
)

#: TS 38.214 Table 5.2.2.1-2 (64QAM); thresholds: Kawser et al. 2012, SISO AWGN, 10% BLER.
CQI_TABLE_64QAM = CqiTable(
    modulation_order=(2, 2, 2, 2, 2, 2, 4, 4, 4, 6, 6, 6, 6, 6, 6),
    code_rate_x1024=(78, 120, 193, 308, 449, 602, 378, 490, 616, 466, 567, 666, 772, 873, 948),
    efficiency_bps_hz=(
        0.1523, 0.2344, 0.3770, 0.6016, 0.8770, 1.1758, 1.4766, 1.9141,
        2.4063, 2.7305, 3.3223, 3.9023, 4.5234, 5.1152, 5.5547,
    ),
    sinr_threshold_db=(
        -6.7, -4.7, -2.3, 0.2, 2.4, 4.3, 5.9, 8.1, 10.3, 11.7, 14.1, 16.3, 18.7, 21.0, 22.7,
    ),
)
# fmt: on

_CQI_TABLES = {"256qam": CQI_TABLE_256QAM, "64qam": CQI_TABLE_64QAM}

# The lookups of `cqi_index` and `spectral_efficiency`, built once: every rate of the period and
# of Max Rate's search goes through them. Efficiency index 0 is the outage below CQI 1.
_THRESHOLDS_LIN = {
    name: db_to_lin(np.asarray(table.sinr_threshold_db)) for name, table in _CQI_TABLES.items()
}
_EFFICIENCY_WITH_OUTAGE = {
    name: np.concatenate([[0.0], table.efficiency_bps_hz]) for name, table in _CQI_TABLES.items()
}


def peak_efficiency(link: LinkModel) -> float:
    """The highest spectral efficiency ``link`` gives [bit/s/Hz] (inf under Shannon)."""
    if link.rate_model == "nr_cqi":
        return cqi_table(link.cqi_table).efficiency_bps_hz[-1]
    if link.rate_model == "truncated_shannon":
        return link.se_max_bps_hz
    return float("inf")


def describe(link: LinkModel) -> str:
    """One line for a run's header, e.g. ``nr_cqi (TS 38.214 Table 5.2.2.1-3, 256QAM, ...)``."""
    if link.rate_model == "nr_cqi":
        number = "5.2.2.1-3" if link.cqi_table == "256qam" else "5.2.2.1-2"
        return (
            f"nr_cqi (TS 38.214 Table {number}, {link.cqi_table.upper()}, "
            f"peak {peak_efficiency(link):.4f} bit/s/Hz)"
        )
    if link.rate_model == "truncated_shannon":
        return (
            f"truncated_shannon (TR 36.942 A.2: alpha {link.alpha:g}, SINR_min "
            f"{link.sinr_min_db:g} dB, SE_max {link.se_max_bps_hz:g} bit/s/Hz)"
        )
    return "shannon (Eq. 12, uncapped)"


def cqi_table(name: str) -> CqiTable:
    """The CQI table called ``name`` (one of `CQI_TABLES`)."""
    if name not in _CQI_TABLES:
        raise ValueError(f"cqi_table={name!r}: unknown; known: {', '.join(CQI_TABLES)}")
    return _CQI_TABLES[name]


def cqi_index(sinr_lin: ArrayLike, table: str = "256qam") -> NDArray[np.int64]:
    """CQI 0..15 the SINR supports: the highest whose 10% BLER threshold it reaches
    (0: below CQI 1, outage). ``sinr_lin`` linear, any shape; same shape out."""
    cqi_table(table)  # refuses an unknown name in one line
    sinr_lin = np.asarray(sinr_lin, dtype=np.float64)
    return np.searchsorted(_THRESHOLDS_LIN[table], sinr_lin, side="right").astype(np.int64)


def spectral_efficiency(sinr_lin: ArrayLike, link: LinkModel) -> NDArray[np.float64]:
    """Spectral efficiency [bit/s/Hz] of a link at SINR ``sinr_lin`` (linear, any shape).

    Multiply by the RB bandwidth W_B [Hz] for the rate of Eq. (12). 0 at SINR 0 (a silent link)
    under every model."""
    sinr_lin = np.asarray(sinr_lin, dtype=np.float64)
    if link.rate_model == "shannon":
        return np.log2(1.0 + sinr_lin)
    if link.rate_model == "nr_cqi":
        return _EFFICIENCY_WITH_OUTAGE[link.cqi_table][cqi_index(sinr_lin, link.cqi_table)]
    if link.rate_model == "truncated_shannon":
        below = sinr_lin < db_to_lin(link.sinr_min_db)
        shaped = np.minimum(link.alpha * np.log2(1.0 + sinr_lin), link.se_max_bps_hz)
        return np.where(below, 0.0, shaped)
    raise ValueError(f"rate_model={link.rate_model!r}: unknown; known: {', '.join(RATE_MODELS)}")
