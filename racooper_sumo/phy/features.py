"""Number of BEV feature cells a link's rate carries, per sub-step and per step (Eq. 13-14)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _check_sizes(substep_s: float, channels: int, bits_per_value: int, where: str) -> None:
    if not substep_s > 0:
        raise ValueError(
            f"{where}: expected substep_s > 0, got {substep_s}; "
            "pass TimingConfig.substep_s (1e-3 s)"
        )
    if not (channels >= 1 and bits_per_value >= 1):
        raise ValueError(
            f"{where}: expected channels >= 1 and bits_per_value >= 1, got channels={channels}, "
            f"bits_per_value={bits_per_value}; pass FeatureConfig.channels and .bits_per_value"
        )


def features_per_substep(
    rate_bps: ArrayLike, substep_s: float, channels: int, bits_per_value: int
) -> NDArray[np.float64]:
    """Feature cells sent in one sub-step, ``B_m = R_m dt_s / (C Q)``, paper Eq. (13).

    Fractional on purpose: a step sums its sub-steps first (Eq. 14) and the mask floors the
    total (Eq. 6), so flooring here would lose up to one cell per sub-step.

    Args:
        rate_bps: link rate [bit/s], any shape.
        substep_s: sub-step duration dt_s [s] (the 1 ms coherence time).
        channels: C, channels of one transmitted BEV cell.
        bits_per_value: Q, quantisation bits per value.

    Returns:
        Cells (float), shape of ``rate_bps``.
    """
    _check_sizes(substep_s, channels, bits_per_value, "features_per_substep")
    rate_bps = np.asarray(rate_bps, dtype=np.float64)
    return rate_bps * substep_s / (channels * bits_per_value)


def features_per_step(
    rate_bps_per_substep: ArrayLike,
    substep_s: float,
    channels: int,
    bits_per_value: int,
    axis: int = 0,
) -> NDArray[np.float64]:
    """Feature cells sent in one decision step, ``B_m(t) = sum_ts B_m(t, ts)``, paper Eq. (14).

    Args:
        rate_bps_per_substep: link rate [bit/s] of each sub-step, e.g. shape [Ts, ..., M].
        substep_s, channels, bits_per_value: as in ``features_per_substep``.
        axis: the sub-step axis, summed out.

    Returns:
        Cells (float, not floored), the input shape without ``axis``.
    """
    per_substep = features_per_substep(rate_bps_per_substep, substep_s, channels, bits_per_value)
    return np.sum(per_substep, axis=axis)
