"""Stateful V2I uplink channel of one environment: M CAV links to the RSU over K RBs.

Large-scale fading (path loss and shadowing) is set once per perception period from the
vehicles' positions; small-scale fading advances every sub-step. Both are remembered per
vehicle id, so a vehicle that stays a CAV keeps a continuous channel even when it moves to
another link slot, and the shadowing of a returning vehicle evolves by the distance it moved.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from racooper_sumo.config import ChannelConfig
from racooper_sumo.phy.fading import doppler_correlation, fading_sequence, initial_fading
from racooper_sumo.phy.pathloss import v2i_pathloss_db
from racooper_sumo.phy.shadowing import initial_shadowing_db, update_shadowing_db
from racooper_sumo.phy.units import db_to_lin, dbm_to_w

#: Large-scale gain of a padded (absent) link [dB]; its linear gain is exactly 0.
PADDED_GAIN_DB = -np.inf


class _VehicleMemory(NamedTuple):
    """What the channel remembers of a vehicle between periods."""

    shadowing_db: float
    x_m: float
    y_m: float
    slot: int  # link slot of the last period; its row of the live fading state is the vehicle's


class V2IChannel:
    """The V2I channel of M link slots (padded slots allowed) toward one RSU.

    Per period, ``begin_period`` sets the large-scale gain of each link [dB], paper Eq. (10)'s
    alpha_m, as ``-PL(d) - S + G_vehicle + G_rsu - NF_rsu`` (TR 36.885 V2I path loss,
    Gudmundson shadowing, Table I antenna gains and the RSU noise figure, the RSU being the
    receiver of the uplink). ``advance`` then steps the Rayleigh fading h_m^k one sub-step at a
    time, correlated by ``rho = J0(2 pi f_d dt)`` (``fading_mode = 'doppler'``) or redrawn
    (``'iid'``).

    Timing within a decision step of T_s sub-steps: ``gain_lin`` before ``advance(T_s)`` is the
    CSI the allocator sees, and it is also the channel of the step's first sub-step;
    ``advance(T_s)`` returns the gains of the T_s sub-steps (that one first) and leaves the
    channel at the first sub-step of the next decision step.

    Args:
        config: channel parameters (Table I).
        substep_s: sub-step duration dt [s] (``TimingConfig.substep_s``), the fading interval.
        rng: the environment's generator; the only source of randomness.
    """

    def __init__(self, config: ChannelConfig, substep_s: float, rng: np.random.Generator):
        if not isinstance(config, ChannelConfig):
            raise ValueError(
                f"V2IChannel: expected a ChannelConfig, got {type(config).__name__}; "
                "pass SimConfig.channel"
            )
        if not substep_s > 0:
            raise ValueError(
                f"V2IChannel: expected substep_s > 0 [s], got {substep_s}; "
                "pass TimingConfig.substep_s (1e-3)"
            )
        if not isinstance(rng, np.random.Generator):
            raise ValueError(
                f"V2IChannel: expected a numpy.random.Generator, got {type(rng).__name__}; "
                "pass numpy.random.default_rng(seed_sequence)"
            )
        self._config = config
        self._substep_s = float(substep_s)
        self._rng = rng
        self._memory: dict[str, _VehicleMemory] = {}
        self._vehicle_ids: tuple[str, ...] | None = None
        num_links, num_rbs = config.num_links, config.num_rbs
        self._link_mask = np.zeros(num_links, dtype=bool)
        self._large_scale_gain_db = np.full(num_links, PADDED_GAIN_DB)
        self._rho = np.ones(num_links)
        self._fading = np.zeros((num_links, num_rbs), dtype=np.complex128)

    # ----------------------------------------------------------------------------- period

    def begin_period(
        self,
        vehicle_ids: Sequence[str],
        x_m: ArrayLike,
        y_m: ArrayLike,
        speed_mps: ArrayLike,
        rsu_xy_m: ArrayLike,
        link_mask: ArrayLike,
    ) -> None:
        """Set the links of a new perception period from the CAVs' snapshot.

        Args:
            vehicle_ids: M SUMO ids, one per link slot ("" for a padded slot). A slot with
                ``link_mask`` False is padded whatever its id.
            x_m, y_m: vehicle positions [m], shape [M] (any value in padded slots).
            speed_mps: vehicle speeds [m/s], shape [M] (any value in padded slots).
            rsu_xy_m: RSU position [m], shape [2], in the same frame as x_m, y_m.
            link_mask: True where the slot holds a CAV, bool, shape [M].

        A vehicle seen in the previous period keeps its fading state and has its shadowing
        updated by its displacement since then; a new vehicle draws both fresh; vehicles absent
        from this period are forgotten. Padded slots get gain exactly 0 (``PADDED_GAIN_DB``).
        """
        config = self._config
        num_links, num_rbs = config.num_links, config.num_rbs
        ids, x_m, y_m, speed_mps, rsu_xy_m, link_mask = self._check_snapshot(
            vehicle_ids, x_m, y_m, speed_mps, rsu_xy_m, link_mask
        )
        active = np.flatnonzero(link_mask)
        returning = np.array([ids[i] in self._memory for i in active], dtype=bool)
        back, new = active[returning], active[~returning]
        previous = [self._memory[ids[i]] for i in back]

        shadowing_db = np.zeros(num_links)
        if back.size:
            last_x_m = np.array([m.x_m for m in previous])
            last_y_m = np.array([m.y_m for m in previous])
            displacement_m = np.hypot(x_m[back] - last_x_m, y_m[back] - last_y_m)
            shadowing_db[back] = update_shadowing_db(
                np.array([m.shadowing_db for m in previous]),
                displacement_m,
                self._rng,
                std_db=config.shadowing_std_db,
                decorrelation_m=config.shadowing_decorrelation_m,
            )
        shadowing_db[new] = initial_shadowing_db(new.size, self._rng, config.shadowing_std_db)

        # Padded slots hold h = 0 with rho = 1, so they stay exactly silent while advancing.
        fading = np.zeros((num_links, num_rbs), dtype=np.complex128)
        if back.size:
            fading[back] = self._fading[[m.slot for m in previous]]
        fading[new] = initial_fading((new.size, num_rbs), self._rng)

        distance_2d_m = np.hypot(x_m[active] - rsu_xy_m[0], y_m[active] - rsu_xy_m[1])
        pathloss_db = v2i_pathloss_db(distance_2d_m, config.rsu_height_m, config.vehicle_height_m)
        large_scale_gain_db = np.full(num_links, PADDED_GAIN_DB)
        large_scale_gain_db[active] = (
            -pathloss_db
            - shadowing_db[active]
            + config.vehicle_antenna_gain_dbi
            + config.rsu_antenna_gain_dbi
            - config.rsu_noise_figure_db
        )

        rho = np.ones(num_links)
        if config.fading_mode == "doppler":
            rho[active] = doppler_correlation(speed_mps[active], config.carrier_hz, self._substep_s)
        else:
            rho[active] = 0.0

        self._vehicle_ids = ids
        self._link_mask = link_mask
        self._large_scale_gain_db = large_scale_gain_db
        self._rho = rho
        self._fading = fading
        self._memory = {
            ids[i]: _VehicleMemory(float(shadowing_db[i]), float(x_m[i]), float(y_m[i]), int(i))
            for i in active
        }

    def advance(self, num_substeps: int) -> NDArray[np.float64]:
        """Gains of the next ``num_substeps`` sub-steps; fading moves on by as many sub-steps.

        Returns:
            ``g_m^k = alpha_m |h_m^k|^2`` (paper Eq. 10), linear, shape [num_substeps, M, K].
            Element 0 is the current ``gain_lin`` (the allocator's CSI); afterwards
            ``gain_lin`` is the channel one sub-step after the last returned one.
        """
        return self.gains_of(self.advance_fading(num_substeps, "advance"))

    def advance_fading(
        self, num_substeps: int, caller: str = "advance_fading"
    ) -> NDArray[np.complex128]:
        """The small-scale coefficients h_m^k of the next ``num_substeps`` sub-steps, shape
        [num_substeps, M, K] (element 0: the current ``fading``); fading moves on by as many
        sub-steps. `advance` is ``gains_of`` of these."""
        self._require_period(caller)
        if (
            isinstance(num_substeps, bool)
            or not isinstance(num_substeps, (int, np.integer))
            or num_substeps < 1
        ):
            raise ValueError(
                f"V2IChannel.{caller}: expected an int num_substeps >= 1, got {num_substeps!r}; "
                "pass TimingConfig.substeps_per_step"
            )
        following = fading_sequence(self._fading, self._rho, int(num_substeps), self._rng)
        used = np.concatenate([self._fading[np.newaxis], following[:-1]], axis=0)
        self._fading = following[-1]
        return used

    def gains_of(self, fading: NDArray[np.complex128]) -> NDArray[np.float64]:
        """``g_m^k = alpha_m |h_m^k|^2`` (Eq. 10) of coefficients ``fading`` [..., M, K]."""
        alpha_lin = db_to_lin(self._large_scale_gain_db)
        return alpha_lin[:, np.newaxis] * np.abs(fading) ** 2

    # ------------------------------------------------------------------------- properties

    @property
    def config(self) -> ChannelConfig:
        return self._config

    @property
    def num_links(self) -> int:
        """M: link slots (padded ones included)."""
        return self._config.num_links

    @property
    def num_rbs(self) -> int:
        """K: resource blocks."""
        return self._config.num_rbs

    @property
    def vehicle_ids(self) -> tuple[str, ...]:
        """SUMO id per link slot of this period ("" for padded slots)."""
        return self._require_period("vehicle_ids")

    @property
    def link_mask(self) -> NDArray[np.bool_]:
        """True where the slot holds a CAV, shape [M]."""
        return self._link_mask.copy()

    @property
    def large_scale_gain_db(self) -> NDArray[np.float64]:
        """alpha_m [dB] of this period (paper Eq. 10), shape [M]; ``-inf`` for padded slots."""
        self._require_period("large_scale_gain_db")
        return self._large_scale_gain_db.copy()

    @property
    def rho(self) -> NDArray[np.float64]:
        """Lag-one fading correlation per link, shape [M] (1 for padded slots, 0 in iid mode)."""
        return self._rho.copy()

    @property
    def fading(self) -> NDArray[np.complex128]:
        """Current small-scale coefficients h_m^k, complex, shape [M, K]; 0 for padded slots."""
        self._require_period("fading")
        return self._fading.copy()

    @property
    def gain_lin(self) -> NDArray[np.float64]:
        """Current ``g_m^k = alpha_m |h_m^k|^2`` (paper Eq. 10), linear, shape [M, K].

        Exactly 0 for padded slots. This is the CSI the allocator sees at decision time.
        """
        self._require_period("gain_lin")
        return self.gains_of(self._fading)

    @property
    def noise_w(self) -> float:
        """Noise power sigma^2 per RB [W] (``ChannelConfig.noise_dbm``; -114 dBm = 3.98e-15 W)."""
        return float(dbm_to_w(self._config.noise_dbm))

    @property
    def power_levels_w(self) -> NDArray[np.float64]:
        """Selectable transmit powers [W], shape [levels] (Table I: 23, 10.5, -100 dBm)."""
        return dbm_to_w(np.asarray(self._config.power_levels_dbm, dtype=np.float64))

    @property
    def rb_bandwidth_hz(self) -> float:
        """W_B = B / K [Hz]."""
        return self._config.rb_bandwidth_hz

    # ---------------------------------------------------------------------------- helpers

    def _require_period(self, what: str) -> tuple[str, ...]:
        if self._vehicle_ids is None:
            raise RuntimeError(
                f"V2IChannel.{what}: no period started; call begin_period(...) with the CAV "
                "snapshot first"
            )
        return self._vehicle_ids

    def _check_snapshot(
        self,
        vehicle_ids: Sequence[str],
        x_m: ArrayLike,
        y_m: ArrayLike,
        speed_mps: ArrayLike,
        rsu_xy_m: ArrayLike,
        link_mask: ArrayLike,
    ) -> tuple[
        tuple[str, ...],
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.float64],
        NDArray[np.bool_],
    ]:
        num_links = self._config.num_links
        if isinstance(vehicle_ids, str) or len(vehicle_ids) != num_links:
            raise ValueError(
                f"V2IChannel.begin_period: expected {num_links} vehicle ids (one per link "
                f"slot, '' for padded), got {vehicle_ids!r}; pad the CAV list to "
                "ChannelConfig.num_links"
            )
        ids = tuple(str(v) for v in vehicle_ids)
        arrays = {}
        for name, value in (("x_m", x_m), ("y_m", y_m), ("speed_mps", speed_mps)):
            array = np.asarray(value, dtype=np.float64)
            if array.shape != (num_links,):
                raise ValueError(
                    f"V2IChannel.begin_period: expected {name} of shape ({num_links},), got "
                    f"{array.shape}; pass one value per link slot (any value when padded)"
                )
            arrays[name] = array
        mask = np.asarray(link_mask)
        if mask.shape != (num_links,) or mask.dtype != np.bool_:
            raise ValueError(
                f"V2IChannel.begin_period: expected a bool link_mask of shape ({num_links},), "
                f"got dtype {mask.dtype}, shape {mask.shape}; True where a slot holds a CAV"
            )
        rsu = np.asarray(rsu_xy_m, dtype=np.float64)
        if rsu.shape != (2,) or not np.all(np.isfinite(rsu)):
            raise ValueError(
                f"V2IChannel.begin_period: expected a finite rsu_xy_m of shape (2,), got "
                f"{rsu_xy_m!r}; pass the RSU's (x, y) in metres"
            )
        active_ids = [ids[i] for i in np.flatnonzero(mask)]
        if "" in active_ids:
            raise ValueError(
                "V2IChannel.begin_period: expected a non-empty vehicle id on every active link, "
                f"got ids {ids} with link_mask {mask.tolist()}; set link_mask False on padded slots"
            )
        if len(set(active_ids)) != len(active_ids):
            raise ValueError(
                f"V2IChannel.begin_period: expected distinct vehicle ids on active links, got "
                f"{active_ids}; each CAV occupies one link slot"
            )
        for name in ("x_m", "y_m", "speed_mps"):
            values = arrays[name][mask]
            if not np.all(np.isfinite(values)):
                raise ValueError(
                    f"V2IChannel.begin_period: expected finite {name} on active links, got "
                    f"{values.tolist()}; check the mobility snapshot"
                )
        if np.any(arrays["speed_mps"][mask] < 0):
            raise ValueError(
                f"V2IChannel.begin_period: expected speed_mps >= 0 on active links, got "
                f"{arrays['speed_mps'][mask].tolist()}; pass speed magnitudes in m/s"
            )
        return ids, arrays["x_m"], arrays["y_m"], arrays["speed_mps"], rsu, mask.copy()
