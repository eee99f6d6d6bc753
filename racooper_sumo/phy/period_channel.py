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
    """Advance ``channel`` through one period (after ``begin_period``) and keep every gain."""
    csi, gains, fading = [], [], []
    for _ in range(steps):
        csi.append(channel.gain_lin.copy())
        fading.append(np.abs(channel.fading) ** 2)
        gains.append(channel.advance(substeps))
    return PeriodChannel(
        csi_gain_lin=np.stack(csi),
        gain_lin=np.stack(gains),
        large_scale_gain_db=channel.large_scale_gain_db.copy(),
        fading_power=np.stack(fading),
        link_mask=np.asarray(link_mask, dtype=bool).copy(),
    )
