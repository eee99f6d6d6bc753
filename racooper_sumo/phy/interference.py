"""Inter-cell interference of a city of RSUs: who shares a band, and what the other cells'
CAVs put on each RB at every RSU.

Layout, for R RSUs of M link slots each and K RBs: a city link ``l = r M + m`` is slot m of
RSU r (L = R M links); ``cell[l] = l // M`` is its serving RSU. ``band[r]`` is RSU r's band
of the reuse plan (`reuse_bands`): RSUs of one band use the same K RBs (reuse 1: all of them),
RSUs of different bands disjoint spectrum, so only co-band cells interfere.

The uplink SINR at RSU r (paper Eq. 11 widened to the city) is
``P_m g_{m,r}^{k_m} / (I_m + E_r^{k_m} + sigma^2)``: ``I_m`` the other links of r on the RB
(`phy.rates.received_sinr`) and ``E_r^k = sum_{l: cell[l] != r, band[cell[l]] = band[r],
k_l = k} P_l g_{l,r}^k`` the CAVs of the other co-band RSUs, each with its own gain toward r
(path loss and shadowing per CAV-RSU pair, fading per pair and RB: `CrossChannels`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from racooper_sumo.config import ChannelConfig
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.phy.rates import NO_RB


def reuse_bands(rsu_xy_m: ArrayLike, reuse_factor: int) -> NDArray[np.int64]:
    """Band of each RSU under a reuse-N plan, shape [R], values in [0, N).

    Greedy, in the RSUs' order: each takes the band whose nearest RSU already on it is
    farthest (an empty band counts as infinitely far; ties: the lowest band), which spreads
    co-band RSUs apart. ``reuse_factor = 1``: every RSU on band 0 (the default, full reuse).
    ``rsu_xy_m`` [m], shape [R, 2].
    """
    xy = np.asarray(rsu_xy_m, dtype=np.float64).reshape(-1, 2)
    if isinstance(reuse_factor, bool) or not isinstance(reuse_factor, (int, np.integer)):
        raise ValueError(f"reuse_factor={reuse_factor!r} must be a whole number >= 1")
    if reuse_factor < 1:
        raise ValueError(f"reuse_factor={reuse_factor} must be >= 1 (1: every RSU on one band)")
    bands = np.zeros(len(xy), dtype=np.int64)
    for r in range(len(xy)):
        nearest_m = np.full(reuse_factor, np.inf)
        for b in range(reuse_factor):
            members = np.flatnonzero(bands[:r] == b)
            if members.size:
                nearest_m[b] = np.min(np.hypot(*(xy[members] - xy[r]).T))
        bands[r] = int(np.argmax(nearest_m))  # first maximum: the lowest band on ties
    return bands


def interfering_links(cell: ArrayLike, band: ArrayLike) -> NDArray[np.bool_]:
    """``mask[r, l]``: city link l interferes at RSU r (another RSU's link on r's band).
    ``cell`` [L] int (serving RSU of each link), ``band`` [R] int. Shape [R, L], bool."""
    cell = np.asarray(cell, dtype=np.int64)
    band = np.asarray(band, dtype=np.int64)
    rsu = np.arange(len(band))
    return (cell[np.newaxis, :] != rsu[:, np.newaxis]) & (
        band[cell][np.newaxis, :] == band[:, np.newaxis]
    )


def inter_cell_interference_w(
    cross_gain_lin: ArrayLike,
    rb_index: ArrayLike,
    power_w: ArrayLike,
    interferes: ArrayLike,
) -> NDArray[np.float64]:
    """E_r^k [W]: power the other co-band cells' links put on RB k at RSU r.

    Args:
        cross_gain_lin: ``g_{l,r}^k``, linear gain of city link l toward RSU r on RB k
            (antenna gains and r's noise figure included, as `V2IChannel.gain_lin`), shape
            [..., R, L, K]; only entries where ``interferes`` is True are read.
        rb_index: RB of each city link, int, shape [..., L], in [0, K) or -1 (silent).
        power_w: transmit power of each city link [W], shape [..., L].
        interferes: `interfering_links`, bool, shape [R, L].

    Returns:
        Shape [..., R, K], >= 0.
    """
    gain = np.asarray(cross_gain_lin, dtype=np.float64)
    rb_index = np.asarray(rb_index)
    power_w = np.asarray(power_w, dtype=np.float64)
    num_rbs = gain.shape[-1]
    uses_rb = (rb_index[..., np.newaxis] == np.arange(num_rbs)) & (
        rb_index[..., np.newaxis] != NO_RB
    )  # [..., L, K]
    on_rb_w = np.where(uses_rb, power_w[..., np.newaxis], 0.0)  # [..., L, K]: P_l on its RB
    received_w = (
        np.where(np.asarray(interferes, dtype=bool)[..., np.newaxis], gain, 0.0)
        * on_rb_w[..., np.newaxis, :, :]
    )  # [..., R, L, K]
    return received_w.sum(axis=-2)


class CrossChannels:
    """The channels of every city link toward every RSU other than its own, one
    `V2IChannel` per receiving RSU over all L city links (the same path loss, Gudmundson
    shadowing and Doppler fading as a serving link), so each CAV-RSU pair has its own
    shadowing and each pair and RB its own fading, remembered per vehicle id while the pair
    interferes (a CAV that hands over between two other RSUs keeps its channel toward this
    one). Only the co-band pairs (`interfering_links`) are drawn; the serving links are the
    RSUs' own channels.

    Args:
        config: the serving links' channel parameters (``num_links`` = M per RSU).
        num_rsus: R.
        band: `reuse_bands`, shape [R].
        substep_s: fading interval [s].
        rngs: one generator per receiving RSU (R of them), the channels' only randomness.
    """

    def __init__(
        self,
        config: ChannelConfig,
        num_rsus: int,
        band: ArrayLike,
        substep_s: float,
        rngs: list[np.random.Generator],
    ) -> None:
        if len(rngs) != num_rsus:
            raise ValueError(f"CrossChannels: expected {num_rsus} generators, got {len(rngs)}")
        self.num_rsus = num_rsus
        self.num_slots = config.num_links
        city = dataclasses.replace(config, num_links=num_rsus * config.num_links)
        self.channels = [V2IChannel(city, substep_s, rng) for rng in rngs]
        cell = np.repeat(np.arange(num_rsus), config.num_links)
        self.interferes = interfering_links(cell, band)
        """[R, L] bool: link l interferes at RSU r."""

    def begin_period(
        self,
        vehicle_ids: list[str],
        x_m: ArrayLike,
        y_m: ArrayLike,
        speed_mps: ArrayLike,
        link_mask: ArrayLike,
        rsu_xy_m: ArrayLike,
    ) -> None:
        """Set the period's city links: ``vehicle_ids`` [L] ('' padded), positions [m],
        speeds [m/s] and ``link_mask`` [L] bool, RSU r's slots at ``r M .. r M + M - 1``;
        ``rsu_xy_m`` [R, 2] [m]."""
        mask = np.asarray(link_mask, dtype=bool)
        rsu_xy_m = np.asarray(rsu_xy_m, dtype=np.float64)
        for r, channel in enumerate(self.channels):
            active = mask & self.interferes[r]
            ids = [v if a else "" for v, a in zip(vehicle_ids, active, strict=True)]
            channel.begin_period(ids, x_m, y_m, speed_mps, rsu_xy_m[r], active)

    def draw_period(self, steps: int, substeps: int) -> NDArray[np.float64]:
        """``g_{l,r}^k`` of every sub-step of the period, linear, shape [T, T_s, R, L, K]
        (0 where the pair does not interfere); the channels move on by T T_s sub-steps."""
        per_rsu = []
        for channel in self.channels:
            per_rsu.append(np.stack([channel.advance(substeps) for _ in range(steps)]))
        return np.stack(per_rsu, axis=2)
