"""Simulation configuration: frozen dataclasses holding the paper's Table I/II defaults.

Every physical quantity carries its unit in its name and is stored in SI (or in the unit its
name says, e.g. ``_dbm``, ``_ms``). Values are checked when a dataclass is built, so an
inconsistent configuration fails at load time with a message naming the field and the fix.

A TOML file can override any field; its tables mirror the dataclass tree::

    [channel]
    bandwidth_hz = 2.5e6

    [timing]
    period_ms = 100

An unknown key is refused with its dotted path and the keys that are known.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

from racooper_sumo.ranges import MAX_CHANNEL_BANDWIDTH_HZ


class ConfigError(ValueError):
    """A configuration value or file is invalid; the message names the field and the fix."""


def _require(condition: bool, message: str) -> None:
    if not condition:
        raise ConfigError(message)


def _require_finite(config: Any, prefix: str = "") -> None:
    """Refuse NaN and infinities in every number of ``config`` and its nested sections.

    ``inf > 0`` passes a range check (an infinite demand never leaves SUMO's warm-up, an
    infinite bandwidth reports an infinite sum rate), so every float is checked once here.
    """
    for item in dataclasses.fields(config):
        value = getattr(config, item.name)
        path = f"{prefix}{item.name}"
        if dataclasses.is_dataclass(value):
            _require_finite(value, f"{path}.")
            continue
        values = value if isinstance(value, tuple) else (value,)
        for number in values:
            _require(
                not isinstance(number, float) or math.isfinite(number),
                f"{path}={value!r} must be a finite number (no nan or inf)",
            )


@dataclass(frozen=True)
class TimingConfig:
    """One clock: a perception period of T decision steps, each of T_s fading sub-steps.

    Table I: period 200 ms, step 5 ms, small-scale fading update (sub-step) 1 ms.
    """

    period_ms: int = 200
    step_ms: int = 5
    substep_ms: int = 1

    def __post_init__(self) -> None:
        for name in ("period_ms", "step_ms", "substep_ms"):
            value = getattr(self, name)
            _require(
                isinstance(value, int) and not isinstance(value, bool) and value > 0,
                f"timing.{name}={value!r} must be a positive whole number of milliseconds",
            )
        _require(
            self.period_ms % self.step_ms == 0,
            f"timing.period_ms={self.period_ms} must be a multiple of "
            f"timing.step_ms={self.step_ms}",
        )
        _require(
            self.step_ms % self.substep_ms == 0,
            f"timing.step_ms={self.step_ms} must be a multiple of "
            f"timing.substep_ms={self.substep_ms}",
        )

    @property
    def steps_per_period(self) -> int:
        """T: decision steps in one period (40 at the defaults)."""
        return self.period_ms // self.step_ms

    @property
    def substeps_per_step(self) -> int:
        """T_s: fading sub-steps in one decision step (5 at the defaults)."""
        return self.step_ms // self.substep_ms

    @property
    def period_s(self) -> float:
        return self.period_ms / 1e3

    @property
    def substep_s(self) -> float:
        return self.substep_ms / 1e3


VEHICLE_TYPE_SETS = ("v2x_sim", "tr37885")
"""`TrafficConfig.vehicle_types` choices (bodies in `mobility.VEHICLE_TYPE_SETS`)."""

RATE_MODELS = ("nr_cqi", "truncated_shannon", "shannon")
"""`ChannelConfig.rate_model` choices (`phy.link`)."""

CQI_TABLES = ("256qam", "64qam")
"""`ChannelConfig.cqi_table` choices: TS 38.214 Table 5.2.2.1-3 and Table 5.2.2.1-2."""


class LinkModel(NamedTuple):
    """The link abstraction's parameters (`ChannelConfig.link_model`, `phy.link`)."""

    rate_model: str = "nr_cqi"
    cqi_table: str = "256qam"
    alpha: float = 0.4
    sinr_min_db: float = -10.0
    se_max_bps_hz: float = 2.0


@dataclass(frozen=True)
class ChannelConfig:
    """V2I channel of Table I (TR 36.885-style urban V2I link budget).

    ``noise_power_dbm`` is the paper's fixed -114 dBm; with ``noise_from_psd`` the noise is
    ``sigma^2 = N0 W_B`` from ``noise_psd_dbm_per_hz`` instead (the text's Eq. 12 reading).

    ``rate_model`` is the link abstraction (`phy.link`): ``nr_cqi`` (default: SINR -> CQI ->
    TS 38.214 spectral efficiency, ``cqi_table`` 256qam or 64qam), ``truncated_shannon``
    (TR 36.942 A.2 with ``truncated_alpha``, ``truncated_sinr_min_db``,
    ``truncated_se_max_bps_hz``; defaults its uplink values) or ``shannon`` (Eq. 12 as written,
    uncapped: 20-27 bit/s/Hz at this link budget, which no radio reaches).

    Many RSUs (``--rsu-junction all``): ``reuse_factor`` N splits the RSUs into N bands
    (`phy.interference.reuse_bands`; 1: every RSU on the same K RBs), and with
    ``inter_cell_interference`` each RSU's SINR counts the CAVs of the other RSUs of its band
    on each RB; off, the cells are independent (each RSU's numbers as if alone).
    """

    num_links: int = 4
    num_rbs: int = 2
    carrier_hz: float = 5.9e9
    bandwidth_hz: float = 3.0e6
    rsu_height_m: float = 25.0
    vehicle_height_m: float = 1.5
    rsu_antenna_gain_dbi: float = 8.0
    rsu_noise_figure_db: float = 5.0
    vehicle_antenna_gain_dbi: float = 3.0
    vehicle_noise_figure_db: float = 9.0
    noise_power_dbm: float = -114.0
    noise_from_psd: bool = False
    noise_psd_dbm_per_hz: float = -174.0
    power_levels_dbm: tuple[float, ...] = (23.0, 10.5, -100.0)
    shadowing_std_db: float = 8.0
    shadowing_decorrelation_m: float = 50.0
    fading_mode: str = "doppler"
    rate_model: str = "nr_cqi"
    cqi_table: str = "256qam"
    truncated_alpha: float = 0.4
    truncated_sinr_min_db: float = -10.0
    truncated_se_max_bps_hz: float = 2.0
    inter_cell_interference: bool = True
    reuse_factor: int = 1

    def __post_init__(self) -> None:
        _require(
            isinstance(self.reuse_factor, int)
            and not isinstance(self.reuse_factor, bool)
            and self.reuse_factor >= 1,
            f"channel.reuse_factor={self.reuse_factor!r} must be a whole number >= 1 "
            "(1: every RSU on the same RBs)",
        )
        _require(
            isinstance(self.inter_cell_interference, bool),
            f"channel.inter_cell_interference={self.inter_cell_interference!r} must be true "
            "or false",
        )
        _require(
            self.rate_model in RATE_MODELS,
            f"channel.rate_model={self.rate_model!r}: unknown; known: {', '.join(RATE_MODELS)}",
        )
        _require(
            self.cqi_table in CQI_TABLES,
            f"channel.cqi_table={self.cqi_table!r}: unknown; known: {', '.join(CQI_TABLES)}",
        )
        _require(
            0 < self.truncated_alpha <= 1,
            f"channel.truncated_alpha={self.truncated_alpha} must be in (0, 1] "
            "(TR 36.942 A.2's attenuation; 0.4 uplink, 0.6 downlink)",
        )
        _require(
            self.truncated_se_max_bps_hz > 0,
            f"channel.truncated_se_max_bps_hz={self.truncated_se_max_bps_hz} must be > 0 "
            "(TR 36.942 A.2: 2.0 uplink, 4.4 downlink)",
        )
        _require(self.num_links >= 1, f"channel.num_links={self.num_links} must be >= 1 (M CAVs)")
        _require(self.num_rbs >= 1, f"channel.num_rbs={self.num_rbs} must be >= 1 (K RBs)")
        _require(self.carrier_hz > 0, f"channel.carrier_hz={self.carrier_hz} must be > 0")
        _require(
            self.bandwidth_hz > 0,
            f"channel.bandwidth_hz={self.bandwidth_hz} must be > 0 (e.g. 3e6 for 3 MHz)",
        )
        _require(  # a band as wide as its carrier: no radio model describes it
            self.bandwidth_hz < self.carrier_hz,
            f"channel.bandwidth_hz={self.bandwidth_hz:g} ({self.bandwidth_hz / 1e6:g} MHz) must "
            f"be below the carrier, channel.carrier_hz={self.carrier_hz:g}: a band as wide as "
            "its carrier is no radio channel; V2X channels at 5.9 GHz are up to "
            f"{MAX_CHANNEL_BANDWIDTH_HZ / 1e6:g} MHz (racooper_sumo.ranges)",
        )
        _require(self.rsu_height_m > 0, f"channel.rsu_height_m={self.rsu_height_m} must be > 0")
        _require(
            self.vehicle_height_m > 0,
            f"channel.vehicle_height_m={self.vehicle_height_m} must be > 0",
        )
        _require(
            len(self.power_levels_dbm) >= 1,
            "channel.power_levels_dbm must list at least one power level",
        )
        _require(
            all(p <= 33.0 for p in self.power_levels_dbm),
            f"channel.power_levels_dbm={list(self.power_levels_dbm)} must each be <= 33 dBm "
            "(a V2X UE's maximum)",
        )
        _require(
            self.shadowing_std_db >= 0,
            f"channel.shadowing_std_db={self.shadowing_std_db} must be >= 0",
        )
        _require(
            self.shadowing_decorrelation_m > 0,
            f"channel.shadowing_decorrelation_m={self.shadowing_decorrelation_m} must be > 0",
        )
        _require(
            self.fading_mode in ("doppler", "iid"),
            f"channel.fading_mode={self.fading_mode!r} must be 'doppler' or 'iid'",
        )

    @property
    def rb_bandwidth_hz(self) -> float:
        """W_B = B / K: bandwidth of one resource block [Hz]."""
        return self.bandwidth_hz / self.num_rbs

    @property
    def link_model(self) -> LinkModel:
        """The link abstraction every rate goes through (`phy.rates.link_rates_bps`)."""
        return LinkModel(
            self.rate_model,
            self.cqi_table,
            self.truncated_alpha,
            self.truncated_sinr_min_db,
            self.truncated_se_max_bps_hz,
        )

    @property
    def noise_dbm(self) -> float:
        """sigma^2 [dBm] per RB: Table I's fixed value, or N0 W_B when ``noise_from_psd``."""
        if self.noise_from_psd:
            import math

            return self.noise_psd_dbm_per_hz + 10.0 * math.log10(self.rb_bandwidth_hz)
        return self.noise_power_dbm


QUANTISATION_BITS = (32, 16, 8)
"""Q values with a quantiser (`perception.quantise`): what is charged is what is fused."""


@dataclass(frozen=True)
class FeatureConfig:
    """Size of what a CAV sends for one BEV cell (Eq. 13: C values of Q bits), which is what the
    RSU fuses for it.

    Cells are the 2 m cells of the 64 x 64 confidence grid that selection works on (the heads'
    resolution, V2X-Sim's coperception cell size over the +-64 m default range; V2X-Sim's own
    maps are 32 x 32 over +-32 m). Fusion runs on a finer map of ``channels`` channels,
    ``positions_per_cell`` positions under each cell (4: a 1 m map, 128 x 128); a cell
    carries exactly its block of that map, ``values_per_cell`` = 128 x 4 = 512 values of
    ``bits_per_value`` Q = 32 bits (float32; 16 and 8 quantise what is sent and fused), so
    C Q = 16,384 bits a cell. The fine map and its width are what the RSU's max fusion reads,
    position by position and channel by channel (`perception.model`); a test holds the bits
    charged equal to the bits of the tensor block fused for a cell. The choice of this size
    from measurements of the regime is in docs/perception.md ("What a cell costs").

    ``carry_partial_cells``: the part of B_m(t) below a whole cell is kept and added to the next
    step's budget (a cell may take several steps to send). The paper floors B_m(t) every step
    (Eq. 6), under which a link carrying less than one cell per step never sends anything; set
    this False for the literal reading.
    """

    grid_cells_x: int = 64
    grid_cells_y: int = 64
    channels: int = 128
    positions_per_cell: int = 4
    bits_per_value: int = 32
    carry_partial_cells: bool = True

    def __post_init__(self) -> None:
        for name in (
            "grid_cells_x",
            "grid_cells_y",
            "channels",
            "positions_per_cell",
            "bits_per_value",
        ):
            value = getattr(self, name)
            _require(
                isinstance(value, int) and value >= 1,
                f"features.{name}={value!r} must be a whole number >= 1",
            )
        _require(
            self.bits_per_value in QUANTISATION_BITS,
            f"features.bits_per_value={self.bits_per_value} must be one of "
            f"{', '.join(map(str, QUANTISATION_BITS))} (float32, float16 or 8-bit)",
        )

    @property
    def values_per_cell(self) -> int:
        """C of Eq. (13): values sent for one cell (channels x positions)."""
        return self.channels * self.positions_per_cell

    @property
    def bits_per_cell(self) -> int:
        """C * Q: bits to send one BEV cell."""
        return self.values_per_cell * self.bits_per_value

    @property
    def num_cells(self) -> int:
        """H * W: cells of the fusion map."""
        return self.grid_cells_x * self.grid_cells_y


WARMUP_REFERENCE_KMH = 25.0
"""Speed cap [km/h] at and above which the warm-up is ``TrafficConfig.warmup_s`` itself."""


@dataclass(frozen=True)
class TrafficConfig:
    """SUMO traffic around the bundled intersection.

    ``density_veh_per_h`` is the demand of each approach (vehicles per hour entering on each of
    the four incoming roads), drawn as a Poisson process. ``max_speed_kmh`` caps every vehicle's
    speed (Table I: 0-25 km/h). ``warmup_s`` of simulated time run before the first period so
    the network is in steady traffic, at caps of 25 km/h and above; slower caps warm up longer,
    ``effective_warmup_s = warmup_s * sqrt(25 km/h / cap)``. Measured (grid vehicle count's
    60 s mean reaching 95% of its mean over 1000-1500 s, 3 seeds each, 300/600/1200 veh/h):
    at most 424 s at 25 km/h, 389 s at 15, 387 s at 10 and 513 s at 5 km/h; 450 s scaled so
    covers every case (1006 s at 5 km/h). The earlier 60 s left the grid at about half its
    steady count. ``cav_penetration`` is the share of vehicles that are connected and
    ``cav_rule`` how the M link slots are filled (`mobility.CavSlots`). ``vehicle_types`` picks
    the vehicles' bodies (`mobility.VEHICLE_TYPE_SETS`: ``v2x_sim``, or ``tr37885``, 3GPP
    TR 37.885's passenger 5 x 2 x 1.6 m and bus/truck 13 x 2.6 x 3 m), ``truck_share`` and
    ``bus_share`` how many of them are tall (the rest are cars). ``sumo_step_ms`` is
    SUMO's step length: 0 runs one step per period; a divisor of every period compared (the
    period sweep uses 10 ms) lets scenes be taken at the same simulated times whatever the
    period.
    """

    density_veh_per_h: float = 600.0
    max_speed_kmh: float = 25.0
    warmup_s: float = 450.0
    turn_left_share: float = 0.25
    turn_right_share: float = 0.25
    truck_share: float = 0.1
    bus_share: float = 0.05
    cav_range_m: float = 100.0
    cav_penetration: float = 0.15
    cav_rule: str = "connected"
    vehicle_types: str = "v2x_sim"
    sumo_step_ms: int = 0
    rsu_junction: str = ""
    """Id of the junction the RSU stands at; "" for the one with most incoming edges; ``all``
    (an RSU at every crossing) or a comma-separated list of ids for a city of RSUs."""
    handover_margin_db: float = 3.0
    """Hysteresis of a CAV's association with many RSUs [dB]: it hands over when another RSU's
    median large-scale gain beats its serving RSU's by this margin (`mobility.Association`)."""

    def __post_init__(self) -> None:
        _require(
            isinstance(self.sumo_step_ms, int) and self.sumo_step_ms >= 0,
            f"traffic.sumo_step_ms={self.sumo_step_ms!r} must be a whole number of ms >= 0 "
            "(0: one SUMO step per period)",
        )
        _require(
            self.density_veh_per_h > 0,
            f"traffic.density_veh_per_h={self.density_veh_per_h} must be > 0 "
            "(vehicles per hour per approach)",
        )
        _require(
            0 < self.max_speed_kmh <= 200,
            f"traffic.max_speed_kmh={self.max_speed_kmh} must be in (0, 200] km/h",
        )
        _require(self.warmup_s >= 0, f"traffic.warmup_s={self.warmup_s} must be >= 0")
        _require(
            self.handover_margin_db >= 0,
            f"traffic.handover_margin_db={self.handover_margin_db} must be >= 0 [dB]",
        )
        for name in ("turn_left_share", "turn_right_share", "truck_share", "bus_share"):
            value = getattr(self, name)
            _require(0 <= value <= 1, f"traffic.{name}={value} must be in [0, 1]")
        _require(
            self.turn_left_share + self.turn_right_share <= 1,
            "traffic.turn_left_share + traffic.turn_right_share must be <= 1",
        )
        _require(
            self.truck_share + self.bus_share <= 1,
            "traffic.truck_share + traffic.bus_share must be <= 1",
        )
        _require(self.cav_range_m > 0, f"traffic.cav_range_m={self.cav_range_m} must be > 0")
        _require(
            0 < self.cav_penetration <= 1,
            f"traffic.cav_penetration={self.cav_penetration} must be in (0, 1] "
            "(the share of vehicles that are connected)",
        )
        _require(
            self.vehicle_types in VEHICLE_TYPE_SETS,
            f"traffic.vehicle_types={self.vehicle_types!r}: unknown; known: "
            f"{', '.join(VEHICLE_TYPE_SETS)}",
        )
        _require(
            self.cav_rule in ("connected", "nearest"),
            f"traffic.cav_rule={self.cav_rule!r} must be 'connected' or 'nearest'",
        )

    @property
    def max_speed_mps(self) -> float:
        return self.max_speed_kmh / 3.6

    @property
    def effective_warmup_s(self) -> float:
        """Warm-up [s] at this speed cap: ``warmup_s``, longer below 25 km/h (see above)."""
        return self.warmup_s * max(1.0, WARMUP_REFERENCE_KMH / self.max_speed_kmh) ** 0.5


@dataclass(frozen=True)
class PerceptionConfig:
    """Sensors, BEV grid and detector settings (DESIGN.md "Perception defaults").

    The default range, +-64 m (V2X-Sim's vehicle-ego maps are +-32 m), is the regime map's
    choice by the rule committed before it ran (docs/results.md, "the regime map and the rule
    that chooses the default"): at +-32 m the CAVs added 4-7 AP@0.5 to the RSU alone, at +-64 m
    19.7 +- 7.5.

    The grid is centred on the RSU: x, y in [-grid_half_extent_m, grid_half_extent_m] in the
    RSU frame (world axes, origin at the junction centre, z above the ground). Points are
    voxelised at ``voxel_xy_m`` x ``voxel_z_m`` over [z_min_m, z_max_m]; the encoder reduces the
    voxel grid to the fusion map of ``FeatureConfig.grid_cells_x`` x ``grid_cells_y`` cells.

    The RSU's LiDAR stands on a pole ``rsu_lidar_offset_m`` (x, y) [m] from the junction centre
    (world axes; (0, 0): the centre itself), ``rsu_lidar_height_m`` above the ground; the grid
    is centred on it (the RSU frame is the sensor's pose on the ground, as in a V2X-Sim or
    DAIR-V2X infrastructure frame). The channel's RSU antenna stays at the junction centre.
    """

    grid_half_extent_m: float = 64.0
    z_min_m: float = -0.5
    z_max_m: float = 4.5
    voxel_xy_m: float = 0.5
    voxel_z_m: float = 0.5
    rsu_lidar_height_m: float = 2.2
    rsu_lidar_offset_m: tuple[float, ...] = (0.0, 0.0)
    cav_lidar_mount_m: float = 0.3
    lidar_beams: int = 32
    lidar_upper_fov_deg: float = 10.0
    lidar_lower_fov_deg: float = -30.0
    lidar_azimuth_steps: int = 1024
    lidar_range_m: float = 70.0
    lidar_range_noise_std_m: float = 0.02
    fusion: str = "max"
    head_channels: int = 64
    sparse_confidence_threshold: float = 0.1
    score_threshold: float = 0.3
    nms_iou_threshold: float = 0.1
    max_detections: int = 100
    focal_alpha: float = 0.25
    focal_gamma: float = 2.0
    loss_cls_weight: float = 1.0
    loss_loc_weight: float = 2.0
    loss_dir_weight: float = 0.2

    def __post_init__(self) -> None:
        _require(
            self.grid_half_extent_m > 0,
            f"perception.grid_half_extent_m={self.grid_half_extent_m} must be > 0",
        )
        _require(
            self.z_max_m > self.z_min_m,
            f"perception.z_max_m={self.z_max_m} must exceed z_min_m={self.z_min_m}",
        )
        for name in ("voxel_xy_m", "voxel_z_m", "lidar_range_m", "rsu_lidar_height_m"):
            _require(
                getattr(self, name) > 0, f"perception.{name}={getattr(self, name)} must be > 0"
            )
        _require(
            len(self.rsu_lidar_offset_m) == 2,
            f"perception.rsu_lidar_offset_m={list(self.rsu_lidar_offset_m)} must be [x, y] in "
            "metres from the junction centre",
        )
        cells = 2 * self.grid_half_extent_m / self.voxel_xy_m
        _require(
            abs(cells - round(cells)) < 1e-9,
            f"perception.voxel_xy_m={self.voxel_xy_m} must divide the grid width "
            f"{2 * self.grid_half_extent_m} m into whole voxels",
        )
        depth = (self.z_max_m - self.z_min_m) / self.voxel_z_m
        _require(
            abs(depth - round(depth)) < 1e-9,
            f"perception.voxel_z_m={self.voxel_z_m} must divide z_max_m - z_min_m "
            "into whole voxels",
        )
        _require(
            self.fusion in ("max", "attention"),
            f"perception.fusion={self.fusion!r} must be 'max' or 'attention'",
        )
        _require(
            isinstance(self.head_channels, int) and self.head_channels >= 1,
            f"perception.head_channels={self.head_channels!r} must be a whole number >= 1 "
            "(the heads' width after the per-cell reduction)",
        )
        _require(
            0 <= self.sparse_confidence_threshold < 1,
            f"perception.sparse_confidence_threshold={self.sparse_confidence_threshold} must be "
            "in [0, 1) (0: a dense confidence map)",
        )
        _require(
            0 <= self.score_threshold < 1,
            f"perception.score_threshold={self.score_threshold} must be in [0, 1)",
        )
        _require(
            0 < self.nms_iou_threshold <= 1,
            f"perception.nms_iou_threshold={self.nms_iou_threshold} must be in (0, 1]",
        )

    @property
    def voxels_xy(self) -> int:
        """Voxels along x (and y) of the BEV input."""
        return round(2 * self.grid_half_extent_m / self.voxel_xy_m)

    @property
    def voxels_z(self) -> int:
        """Height bins of the BEV input (its input channels)."""
        return round((self.z_max_m - self.z_min_m) / self.voxel_z_m)


REWARD_KINDS = ("paper", "normalised", "value_rate", "det_drop")
"""`RewardConfig.kind` choices; see `RewardConfig`."""


@dataclass(frozen=True)
class RewardConfig:
    """The reward of one step. ``kind`` chooses it (R_m in Mbit/s, the mean over the step's
    sub-steps; dL = L_det before the step minus after it):

    - ``paper`` (default), Eq. (21): lambda_rate sum_m R_m + lambda_det dL.
    - ``normalised``: (sum_m R_m / R_max) / T + dL / L_0, each term's period sum about 0..1:
      R_max is the step's sum over RBs of the best link's rate alone on that RB at the highest
      power level, T the steps of a period and L_0 the period's L_det before its first step.
    - ``value_rate``: lambda_rate sum_m w_m R_m + lambda_det dL, the rate weighted by what is
      left to send, w_m = M v_m^t / sum_j v_j^1 (v_m^t of Eq. 19 before the step, v^1 at the
      period's start; every w_m is 1 while all CAVs hold equal value and nothing is sent).
    - ``det_drop``: lambda_det dL alone.

    The text gives lambda_rate = 0.025 (per Mbit/s), lambda_det = 20; Table II prints them the
    other way round. Set them here to choose."""

    lambda_rate: float = 0.025
    lambda_det: float = 20.0
    kind: str = "paper"

    def __post_init__(self) -> None:
        _require(
            self.kind in REWARD_KINDS,
            f"reward.kind={self.kind!r}: unknown; known: {', '.join(REWARD_KINDS)}",
        )


@dataclass(frozen=True)
class SimConfig:
    """The whole simulation configuration."""

    timing: TimingConfig = field(default_factory=TimingConfig)
    channel: ChannelConfig = field(default_factory=ChannelConfig)
    features: FeatureConfig = field(default_factory=FeatureConfig)
    traffic: TrafficConfig = field(default_factory=TrafficConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    seed: int = 0

    def __post_init__(self) -> None:
        _require_finite(self)
        _require(
            isinstance(self.seed, int) and not isinstance(self.seed, bool) and self.seed >= 0,
            f"seed={self.seed!r} must be a whole number >= 0",
        )
        features, perception = self.features, self.perception
        for cells, name in (
            (features.grid_cells_x, "grid_cells_x"),
            (features.grid_cells_y, "grid_cells_y"),
        ):
            ratio = perception.voxels_xy / cells
            _require(
                abs(ratio - round(ratio)) < 1e-9 and ratio >= 1,
                f"features.{name}={cells} must divide the {perception.voxels_xy} BEV voxels "
                "of the perception grid",
            )


def _coerce(value: Any, annotation: Any, path: str) -> Any:
    """Convert a TOML value to the field's declared type, or refuse it naming the path."""
    origin = typing.get_origin(annotation)
    if annotation is bool:
        _require(isinstance(value, bool), f"{path}={value!r} must be true or false")
        return value
    if annotation is int:
        _require(
            isinstance(value, int) and not isinstance(value, bool),
            f"{path}={value!r} must be a whole number",
        )
        return value
    if annotation is float:
        _require(
            isinstance(value, (int, float)) and not isinstance(value, bool),
            f"{path}={value!r} must be a number",
        )
        return float(value)
    if annotation is str:
        _require(isinstance(value, str), f"{path}={value!r} must be a string")
        return value
    if origin is tuple:
        _require(isinstance(value, list), f"{path}={value!r} must be a list")
        (item_type, _) = typing.get_args(annotation)
        return tuple(_coerce(v, item_type, f"{path}[{i}]") for i, v in enumerate(value))
    raise ConfigError(f"{path}: unsupported field type {annotation!r}")


def _apply(obj: Any, overrides: dict[str, Any], prefix: str) -> Any:
    hints = typing.get_type_hints(type(obj))
    known = [f.name for f in dataclasses.fields(obj)]
    changes: dict[str, Any] = {}
    for key, value in overrides.items():
        path = f"{prefix}{key}"
        if key not in known:
            raise ConfigError(f"config.{path}: unknown key; known: {', '.join(known)}")
        current = getattr(obj, key)
        if dataclasses.is_dataclass(current):
            _require(isinstance(value, dict), f"config.{path} must be a table")
            changes[key] = _apply(current, value, f"{path}.")
        else:
            _require(not isinstance(value, dict), f"config.{path} is a value, not a table")
            changes[key] = _coerce(value, hints[key], f"config.{path}")
    return dataclasses.replace(obj, **changes)


def with_overrides(config: SimConfig, overrides: dict[str, Any]) -> SimConfig:
    """Return ``config`` with a nested dict of overrides applied (strict: unknown keys refused)."""
    return _apply(config, overrides, "")


def load_config(path: str | Path | None = None, base: SimConfig | None = None) -> SimConfig:
    """Defaults, overridden by the TOML file at ``path`` when given."""
    config = base if base is not None else SimConfig()
    if path is None:
        return config
    return with_overrides(config, config_overrides(path))


def config_overrides(path: str | Path) -> dict[str, Any]:
    """The nested overrides of the TOML file at ``path``, checked against the defaults (an
    unknown key or a bad value is refused here, naming the file)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"config file {path}: not found; pass an existing .toml file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {path}: not valid TOML ({exc})") from None
    with_overrides(SimConfig(), data)
    return data
