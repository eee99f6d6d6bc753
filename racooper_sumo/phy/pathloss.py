"""V2I path loss between an RSU and a vehicle (3GPP TR 36.885 urban V2I model, paper Table I)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Path loss at 1 km [dB] and slope [dB/decade] of TR 36.885's V2I (UMa-like) model.
V2I_PL_AT_1KM_DB = 128.1
V2I_PL_SLOPE_DB_PER_DECADE = 37.6


def v2i_pathloss_db(
    distance_2d_m: ArrayLike,
    rsu_height_m: float = 25.0,
    vehicle_height_m: float = 1.5,
) -> NDArray[np.float64]:
    """V2I path loss [dB], same shape as ``distance_2d_m`` (a scalar gives a 0-d value).

    ``PL_dB = 128.1 + 37.6 log10(d_3d / 1 km)`` with
    ``d_3d = sqrt(d_2d^2 + (h_rsu - h_vehicle)^2)`` (TR 36.885 Table A.1.4-1, paper Table I).
    The antenna-height term keeps the loss finite under the RSU: at ``d_2d = 0`` the
    defaults give ``128.1 + 37.6 log10(0.0235)`` = 66.8 dB.

    Args:
        distance_2d_m: horizontal RSU-vehicle distance [m], any shape, >= 0.
        rsu_height_m: RSU antenna height [m].
        vehicle_height_m: vehicle antenna height [m].
    """
    distance_2d_m = np.asarray(distance_2d_m, dtype=np.float64)
    if np.any(distance_2d_m < 0):
        raise ValueError(
            f"v2i_pathloss_db: expected distance_2d_m >= 0, got min {np.min(distance_2d_m)}; "
            "pass the horizontal distance (a norm), not a signed coordinate"
        )
    if rsu_height_m <= 0 or vehicle_height_m <= 0:
        raise ValueError(
            f"v2i_pathloss_db: expected antenna heights > 0 m, got rsu_height_m={rsu_height_m}, "
            f"vehicle_height_m={vehicle_height_m}; use ChannelConfig's 25.0 and 1.5"
        )
    height_diff_m = rsu_height_m - vehicle_height_m
    distance_3d_m = np.sqrt(distance_2d_m**2 + height_diff_m**2)
    if np.any(distance_3d_m == 0):
        raise ValueError(
            "v2i_pathloss_db: expected a non-zero 3-D distance, got 0 (equal antenna heights "
            "and d_2d = 0); give the RSU a height above the vehicle antenna"
        )
    return V2I_PL_AT_1KM_DB + V2I_PL_SLOPE_DB_PER_DECADE * np.log10(distance_3d_m / 1e3)
