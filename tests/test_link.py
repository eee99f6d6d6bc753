"""Link abstraction (phy.link) against TS 38.214's CQI tables, TR 36.942 A.2 and hand cases."""

import numpy as np
import pytest

from racooper_sumo.config import ConfigError, LinkModel, SimConfig, with_overrides
from racooper_sumo.phy.link import (
    CQI_TABLE_64QAM,
    CQI_TABLE_256QAM,
    cqi_index,
    describe,
    peak_efficiency,
    spectral_efficiency,
)
from racooper_sumo.phy.rates import link_rates_bps
from racooper_sumo.phy.units import db_to_lin

NR_256 = LinkModel("nr_cqi", "256qam")
NR_64 = LinkModel("nr_cqi", "64qam")
TRUNCATED_UL = LinkModel("truncated_shannon", alpha=0.4, sinr_min_db=-10.0, se_max_bps_hz=2.0)

# TS 38.214 Table 5.2.2.1-3, rows (CQI, modulation, code rate x 1024, efficiency) typed from
# the standard, independent of the module's table.
TABLE_3_ROWS = [
    (1, "QPSK", 78, 0.1523), (2, "QPSK", 193, 0.3770), (3, "QPSK", 449, 0.8770),
    (4, "16QAM", 378, 1.4766), (5, "16QAM", 490, 1.9141), (6, "16QAM", 616, 2.4063),
    (7, "64QAM", 466, 2.7305), (8, "64QAM", 567, 3.3223), (9, "64QAM", 666, 3.9023),
    (10, "64QAM", 772, 4.5234), (11, "64QAM", 873, 5.1152), (12, "256QAM", 711, 5.5547),
    (13, "256QAM", 797, 6.2266), (14, "256QAM", 885, 6.9141), (15, "256QAM", 948, 7.4063),
]  # fmt: skip
TABLE_2_ROWS = [
    (1, "QPSK", 78, 0.1523), (2, "QPSK", 120, 0.2344), (3, "QPSK", 193, 0.3770),
    (4, "QPSK", 308, 0.6016), (5, "QPSK", 449, 0.8770), (6, "QPSK", 602, 1.1758),
    (7, "16QAM", 378, 1.4766), (8, "16QAM", 490, 1.9141), (9, "16QAM", 616, 2.4063),
    (10, "64QAM", 466, 2.7305), (11, "64QAM", 567, 3.3223), (12, "64QAM", 666, 3.9023),
    (13, "64QAM", 772, 4.5234), (14, "64QAM", 873, 5.1152), (15, "64QAM", 948, 5.5547),
]  # fmt: skip
BITS = {"QPSK": 2, "16QAM": 4, "64QAM": 6, "256QAM": 8}


@pytest.mark.parametrize(
    "table, rows", [(CQI_TABLE_256QAM, TABLE_3_ROWS), (CQI_TABLE_64QAM, TABLE_2_ROWS)]
)
def test_cqi_tables_are_the_standards_rows(table, rows):
    for cqi, modulation, rate, efficiency in rows:
        i = cqi - 1
        assert table.modulation_order[i] == BITS[modulation]
        assert table.code_rate_x1024[i] == rate
        assert table.efficiency_bps_hz[i] == efficiency
        # 38.214 defines the efficiency as Q_m R / 1024, printed to four decimals.
        assert efficiency == pytest.approx(BITS[modulation] * rate / 1024, abs=5e-5)
    assert np.all(np.diff(table.sinr_threshold_db) > 0)


@pytest.mark.parametrize("link, table", [(NR_256, CQI_TABLE_256QAM), (NR_64, CQI_TABLE_64QAM)])
def test_nr_cqi_runs_at_the_highest_cqi_whose_threshold_is_reached(link, table):
    thresholds = np.array(table.sinr_threshold_db)
    efficiency = np.array(table.efficiency_bps_hz)
    at = db_to_lin(thresholds)
    just_below = db_to_lin(thresholds - 0.01)
    np.testing.assert_array_equal(spectral_efficiency(at, link), efficiency)
    np.testing.assert_array_equal(
        spectral_efficiency(just_below, link), np.concatenate([[0.0], efficiency[:-1]])
    )
    np.testing.assert_array_equal(cqi_index(at, link.cqi_table), np.arange(1, 16))
    # Far above the last threshold the link stays at the table's peak; SINR 0 (silent) sends 0.
    assert spectral_efficiency(db_to_lin(75.0), link) == efficiency[-1]
    assert spectral_efficiency(0.0, link) == 0.0


def test_nr_cqi_hand_cases():
    # 10 dB: above 256QAM CQI 4 (9.05 dB), below CQI 5 (11.54): 16QAM 378/1024 = 1.4766.
    assert spectral_efficiency(10.0, NR_256) == 1.4766
    # 10 dB on the 64QAM table: above CQI 8 (8.1 dB), below CQI 9 (10.3): 1.9141.
    assert spectral_efficiency(10.0, NR_64) == 1.9141
    # The paper's link budget, 70 dB: the tables' peaks, not Shannon's 23.25 bit/s/Hz.
    assert spectral_efficiency(1e7, NR_256) == 7.4063
    assert spectral_efficiency(1e7, NR_64) == 5.5547
    assert spectral_efficiency(1e7, LinkModel("shannon")) == pytest.approx(np.log2(1 + 1e7))


def test_truncated_shannon_is_tr_36_942_annex_a():
    sinr_db = np.array([-20.0, -10.0, -5.0, 0.0, 10.0, 17.0, 30.0, 70.0])
    sinr = 10 ** (sinr_db / 10)
    # A.2: 0 below SINR_min, alpha log2(1 + SINR) up to Thr_max, Thr_max above.
    expected = np.where(sinr_db < -10.0, 0.0, np.minimum(0.4 * np.log2(1 + sinr), 2.0))
    np.testing.assert_allclose(spectral_efficiency(sinr, TRUNCATED_UL), expected, rtol=1e-12)
    # By hand: 10 dB -> 0.4 log2(11) = 1.38377 bit/s/Hz; 30 dB -> capped at 2.0.
    assert spectral_efficiency(10.0, TRUNCATED_UL) == pytest.approx(1.38377, abs=1e-5)
    assert spectral_efficiency(1000.0, TRUNCATED_UL) == 2.0
    downlink = TRUNCATED_UL._replace(alpha=0.6, se_max_bps_hz=4.4)
    assert spectral_efficiency(10.0, downlink) == pytest.approx(0.6 * np.log2(11.0))


def test_rates_are_the_rb_bandwidth_times_the_efficiency():
    gain = np.array([[1e-10, 7e-11], [4e-11, 9e-11]])
    power_w = np.array([0.2, 0.01])
    rb, noise_w, width_hz = np.array([0, 1]), 1e-13, 1.5e6
    sinr = power_w * np.array([1e-10, 9e-11]) / noise_w  # different RBs: no interference
    for link in (NR_256, NR_64, TRUNCATED_UL, LinkModel("shannon")):
        rates = link_rates_bps(gain, rb, power_w, noise_w, width_hz, link=link)
        np.testing.assert_array_equal(rates, width_hz * spectral_efficiency(sinr, link))
    # Link 0 by hand: 0.2 W x 1e-10 / 1e-13 W = 200 (23.0 dB): 256QAM CQI 10 (22.43 dB) but not
    # 11 (24.93 dB), 64QAM 772/1024 = 4.5234 bit/s/Hz: 6.7851 Mbit/s on 1.5 MHz.
    rate = link_rates_bps(gain, rb, power_w, noise_w, width_hz, link=NR_256)[0]
    assert rate == pytest.approx(6_785_100.0)


def test_peak_and_header_line():
    assert peak_efficiency(NR_256) == 7.4063
    assert peak_efficiency(NR_64) == 5.5547
    assert peak_efficiency(TRUNCATED_UL) == 2.0
    assert peak_efficiency(LinkModel("shannon")) == np.inf
    assert "5.2.2.1-3" in describe(NR_256) and "7.4063" in describe(NR_256)
    assert describe(LinkModel("shannon")).startswith("shannon")


def test_config_default_is_realisable_and_shannon_is_one_line_away():
    channel = SimConfig().channel
    assert channel.link_model == NR_256
    assert np.isfinite(peak_efficiency(channel.link_model))
    shannon = with_overrides(SimConfig(), {"channel": {"rate_model": "shannon"}})
    assert shannon.channel.link_model.rate_model == "shannon"
    with pytest.raises(ConfigError, match=r"channel.rate_model='cqi': unknown; known: nr_cqi"):
        with_overrides(SimConfig(), {"channel": {"rate_model": "cqi"}})
    with pytest.raises(ConfigError, match=r"channel.cqi_table='1024qam'"):
        with_overrides(SimConfig(), {"channel": {"cqi_table": "1024qam"}})
    with pytest.raises(ConfigError, match=r"channel.truncated_alpha=0.0"):
        with_overrides(SimConfig(), {"channel": {"truncated_alpha": 0.0}})


@pytest.mark.parametrize("rate_model, peak", [("nr_cqi", 7.4063), ("shannon", np.inf)])
def test_the_period_and_its_allocators_use_the_configured_link(rate_model, peak):
    import torch
    from grid32 import config_32m
    from test_regime import _tiny_periods  # a two-box period on random features

    from racooper_sumo.perception.model import BevDetector
    from racooper_sumo.rl.allocators import MaxRateAllocator

    torch.manual_seed(0)
    config = config_32m()
    detector = BevDetector(config.perception, config.features).eval()
    overrides = {"channel": {"rate_model": rate_model}}
    periods, _ = _tiny_periods(detector, num_envs=1, overrides=overrides)
    context = periods.contexts()[0]
    assert context.link == periods.config.channel.link_model
    assert context.link.rate_model == rate_model
    allocator = MaxRateAllocator()
    allocator.reset(np.random.default_rng(0))
    allocation = allocator.allocate(context)
    result = periods.step(allocation.rb_index[None], allocation.power_index[None])
    width_hz = periods.config.channel.rb_bandwidth_hz
    efficiency = result.rates_bps / width_hz
    assert efficiency.max() <= peak
    if rate_model == "shannon":
        assert efficiency.max() > 7.4063  # the paper's budget: far above any NR table
