"""The ranges the models were written for, with their sources, and the notes a configuration
outside them gets.

A value outside these ranges still runs (the formulas compute something), but what comes out
is no longer what the model describes: `range_notes` lists, for a configuration, each value
beyond its model's range with the range and its source, and the command line prints each as
one warning. Values from which nothing sensible can come out at all are refused where the
configuration is checked (`config.ChannelConfig`: a band at least as wide as its carrier).
"""

from __future__ import annotations

from typing import Any, NamedTuple

SPEED_OF_LIGHT_MPS = 299_792_458.0

MAX_CHANNEL_BANDWIDTH_HZ = 40e6
"""The widest V2X channel at 5.9 GHz: NR V2X channels of 10-40 MHz (TS 38.101-1, band n47,
5,855-5,925 MHz; LTE-V2X: 10 and 20 MHz, TS 36.101 band 47). The paper's range is 2.5-3.5 MHz
(Table I), the project's sweeps go down to 0.5 MHz."""

MIN_RB_BANDWIDTH_HZ = 180e3
"""The narrowest resource block the link abstraction describes: one NR physical resource block,
12 subcarriers of 15 kHz (TS 38.211 4.4.4.1); the CQI table's spectral efficiencies (TS 38.214
Table 5.2.2.1-3) are those of a scheduled block."""

URBAN_MAX_SPEED_KMH = 60.0
"""The fastest vehicles of an urban scenario: TR 37.885 Table 6.1.2-1, urban grid at 15 and
60 km/h (freeway: 70-140 km/h); the paper's Table I: up to 25 km/h."""

COHERENCE_TIME_FACTOR = 0.423
"""Coherence time T_c = 0.423 / f_d (Clarke's model, the time over which the envelope's
correlation stays above 0.5; Rappaport, Wireless Communications, Eq. 5.40c). The fading
sub-step is the channel's coherence interval (Table I: 1 ms), which holds while T_c >= it."""

SATURATION_FLOW_VEH_PER_H = 1900.0
"""A lane's base saturation flow, 1,900 vehicles per hour of green (HCM 2010, Chapter 18): a
signalised approach of the bundled nets (2 lanes, about half the cycle green) carries about
this much, and SUMO holds back what it cannot insert, so a higher demand is not realised."""

PATHLOSS_MAX_DISTANCE_M = 1000.0
"""The farthest link the V2I path loss describes: TR 36.885 A.1.4's 128.1 + 37.6 log10(R / km)
is TR 36.942's macro-cell model, evaluated on layouts of 500-1,732 m between sites (TR 36.814
Table A.2.1.1-2), so links of up to about 1 km."""


MAX_GRID_HALF_EXTENT_M = 100.8
"""The widest perception grid of a V2I benchmark: DAIR-V2X evaluates x in [-100.8, 100.8] m
(Where2comm's setting; V2X-Sim's vehicle-ego maps: +-32 m; the default here: +-64 m)."""


class RangeNote(NamedTuple):
    """A value beyond what its model was written for."""

    fields: tuple[str, ...]
    """The configuration fields it concerns, dotted (``channel.bandwidth_hz``), the one most
    likely set first."""
    text: str
    """What is out of range, the range the model was written for and its source."""


def doppler_hz(speed_mps: float, carrier_hz: float) -> float:
    """Maximum Doppler shift f_d = v f_c / c [Hz]."""
    return speed_mps * carrier_hz / SPEED_OF_LIGHT_MPS


def range_notes(config: Any) -> list[RangeNote]:
    """Each value of ``config`` (a `config.SimConfig`, which imports this module for its
    refusals) beyond the range its model was written for."""
    channel, traffic, timing = config.channel, config.traffic, config.timing
    perception, features = config.perception, config.features
    notes: list[RangeNote] = []
    mhz = channel.bandwidth_hz / 1e6
    if channel.bandwidth_hz > MAX_CHANNEL_BANDWIDTH_HZ:
        noise = (
            ""
            if channel.noise_from_psd
            else f", and Table I's noise ({channel.noise_power_dbm:g} dBm an RB) does not grow "
            "with the band (channel.noise_from_psd = true: N0 W_B)"
        )
        notes.append(RangeNote(
            ("channel.bandwidth_hz",),
            f"a {mhz:g} MHz band; the channel model was written for V2X channels at 5.9 GHz of "
            f"up to {MAX_CHANNEL_BANDWIDTH_HZ / 1e6:g} MHz (NR V2X, TS 38.101-1 band n47; the "
            f"paper: 2.5-3.5 MHz){noise}",
        ))  # fmt: skip
    if channel.rb_bandwidth_hz < MIN_RB_BANDWIDTH_HZ:
        notes.append(RangeNote(
            ("channel.bandwidth_hz", "channel.num_rbs"),
            f"RBs of {channel.rb_bandwidth_hz / 1e3:g} kHz ({mhz:g} MHz over {channel.num_rbs}); "
            f"the link abstraction was written for RBs of at least one NR resource block, "
            f"{MIN_RB_BANDWIDTH_HZ / 1e3:g} kHz (TS 38.211 4.4.4.1)",
        ))  # fmt: skip
    if traffic.max_speed_kmh > URBAN_MAX_SPEED_KMH:
        notes.append(RangeNote(
            ("traffic.max_speed_kmh",),
            f"{traffic.max_speed_kmh:g} km/h; the scenario was written for urban speeds of up "
            f"to {URBAN_MAX_SPEED_KMH:g} km/h (TR 37.885 Table 6.1.2-1; the paper: up to 25)",
        ))  # fmt: skip
    coherence_s = COHERENCE_TIME_FACTOR / doppler_hz(traffic.max_speed_mps, channel.carrier_hz)
    if coherence_s < timing.substep_s:
        notes.append(RangeNote(
            ("traffic.max_speed_kmh", "timing.substep_ms"),
            f"the coherence time at {traffic.max_speed_kmh:g} km/h, 0.423 / f_d = "
            f"{1e3 * coherence_s:.2g} ms, is shorter than the {timing.substep_ms} ms fading "
            "sub-step, which the fading model was written to be one coherence interval (Table "
            "I; Rappaport Eq. 5.40c)",
        ))  # fmt: skip
    if traffic.density_veh_per_h > SATURATION_FLOW_VEH_PER_H:
        notes.append(RangeNote(
            ("traffic.density_veh_per_h",),
            f"{traffic.density_veh_per_h:g} veh/h an approach; the demand model was written for "
            f"up to a lane's saturation flow, {SATURATION_FLOW_VEH_PER_H:g} veh/h (HCM 2010), "
            "about what a signalised approach of the bundled nets carries; SUMO holds back "
            "the vehicles it cannot insert",
        ))  # fmt: skip
    source = (
        f"the V2I path loss was written for links of up to {PATHLOSS_MAX_DISTANCE_M:,.0f} m (TR "
        "36.885 A.1.4; TR 36.942's macro cells, 500-1,732 m between sites)"
    )
    if traffic.cav_range_m > PATHLOSS_MAX_DISTANCE_M:
        notes.append(RangeNote(
            ("traffic.cav_range_m",),
            f"CAVs linked up to {traffic.cav_range_m:,.0f} m away; {source}",
        ))  # fmt: skip
    if perception.grid_half_extent_m > MAX_GRID_HALF_EXTENT_M:
        notes.append(RangeNote(
            ("perception.grid_half_extent_m",),
            f"a grid of +-{perception.grid_half_extent_m:g} m; the perception was written for "
            f"grids of up to +-{MAX_GRID_HALF_EXTENT_M:g} m (DAIR-V2X's, the widest V2I "
            f"benchmark; V2X-Sim: +-32 m), seen from at most {traffic.cav_range_m:g} m "
            f"(traffic.cav_range_m) + {perception.lidar_range_m:g} m (LiDAR range)",
        ))  # fmt: skip
    cell_m = 2 * perception.grid_half_extent_m / features.grid_cells_x
    moved_m = traffic.max_speed_mps * timing.period_s
    if moved_m > cell_m:
        notes.append(RangeNote(
            ("timing.period_ms", "traffic.max_speed_kmh"),
            f"a vehicle at {traffic.max_speed_kmh:g} km/h moves {moved_m:.3g} m in a "
            f"{timing.period_ms} ms period, more than a {cell_m:g} m BEV cell, while the "
            "period's scene stays frozen; periods were written for less than a cell of motion "
            "(the paper: 100-200 ms at up to 25 km/h)",
        ))  # fmt: skip
    return notes
