"""One period's channel, drawn once from a `V2IChannel` and kept whole, so that every method
run on the period sees the same gains at every step and sub-step."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from racooper_sumo.phy.channel import V2IChannel


class PeriodChannel(NamedTuple):
    """One period's channel, drawn once and shared by every method."""

    csi_gain_lin: np.ndarray
    """Decision-time gains per step. Shape [T, M, K]."""
    gain_lin: np.ndarray
    """Gains during each step's sub-steps. Shape [T, T_s, M, K]."""
    large_scale_gain_db: np.ndarray
    """alpha_m [dB]. Shape [M]."""
    fading_power: np.ndarray
    """|h_m^k|^2 at decision time per step. Shape [T, M, K]."""
    link_mask: np.ndarray
    """Shape [M], bool."""


def draw_period_channel(
    channel: V2IChannel, link_mask: np.ndarray, steps: int, substeps: int
) -> PeriodChannel:
    """Advance ``channel`` through one period (after ``begin_period``) and keep every gain:
    the period's sub-steps in one `V2IChannel.advance_fading`, the same draws as one
    ``advance(substeps)`` a step."""
    fading = channel.advance_fading(steps * substeps)
    fading = fading.reshape(steps, substeps, *fading.shape[1:])
    gains = channel.gains_of(fading)
    return PeriodChannel(
        csi_gain_lin=gains[:, 0].copy(),
        gain_lin=gains,
        large_scale_gain_db=channel.large_scale_gain_db.copy(),
        fading_power=np.abs(fading[:, 0]) ** 2,
        link_mask=np.asarray(link_mask, dtype=bool).copy(),
    )
