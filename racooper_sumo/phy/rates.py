"""Uplink SINR and rate of M V2I links sharing K RBs at one RSU (paper Eq. 10-12).

An RB choice is an integer per link, ``rb_index`` in [0, K) or ``NO_RB`` (-1) for a silent link.
Every function broadcasts over leading batch axes (time, environments, candidate allocations),
so the Max Rate search evaluates all (K * levels)^M combinations in one call.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from racooper_sumo.phy.link import LinkModel, spectral_efficiency

#: ``rb_index`` value of a link that transmits on no RB (silent; causes no interference).
NO_RB = -1


def received_sinr(
    gain_lin: ArrayLike,
    rb_index: ArrayLike,
    power_w: ArrayLike,
    noise_w: ArrayLike,
    external_interference_w: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """SINR at the RSU of each link on the RB it uses (linear), paper Eq. (11)-(12).

    ``SINR_m = P_m g_m^{k_m} / (I_m + E^{k_m} + sigma^2)`` with
    ``I_m = sum_{j != m, k_j = k_m} P_j g_j^{k_m}`` (Eq. 11): every other link on the same RB
    interferes with the gain of its own uplink to the RSU on that RB (one receiver). ``E^k``
    is the power arriving at this RSU on RB k from links outside the M (the CAVs of other RSUs
    on the same band, `phy.interference.inter_cell_interference_w`); without it, E = 0 and the
    SINR is Eq. (11)-(12) as written.

    Args:
        gain_lin: channel power gain ``g_m^k = alpha_m |h_m^k|^2`` (Eq. 10, antenna gains and
            the RSU noise figure included), linear, shape [..., M, K].
        rb_index: RB of each link, integer, shape [..., M], in [0, K) or -1 (silent).
        power_w: transmit power of each link [W], shape [..., M] (or broadcastable).
        noise_w: noise power sigma^2 per RB [W], > 0, scalar or broadcastable to [..., M].
        external_interference_w: E^k [W] >= 0, shape [..., K] (broadcastable with the leading
            axes), or None for none.

    Returns:
        SINR, linear, shape [..., M] (leading axes of all inputs broadcast); 0 for a silent link.
    """
    gain_lin = np.asarray(gain_lin, dtype=np.float64)
    rb_index = np.asarray(rb_index)
    power_w = np.asarray(power_w, dtype=np.float64)
    noise_w = np.asarray(noise_w, dtype=np.float64)
    _check_inputs(gain_lin, rb_index, power_w, noise_w)
    num_rbs = gain_lin.shape[-1]
    if power_w.ndim == 0:
        # One power for every link: give it the link axis the pairwise products index.
        power_w = power_w[np.newaxis]

    # One-hot over RBs turns the per-link gather "gain on my RB" into a matrix product that
    # broadcasts over any batch axes; a silent link's row is all zeros.
    uses_rb = (rb_index[..., np.newaxis] == np.arange(num_rbs)).astype(np.float64)  # [..., M, K]
    # gain_on_rb_of[..., m, j] = g_j^{k_m}: link j's gain on the RB that link m uses.
    gain_on_rb_of = uses_rb @ np.swapaxes(gain_lin, -1, -2)  # [..., M, M]
    active = rb_index != NO_RB
    same_rb_other = (
        (rb_index[..., :, np.newaxis] == rb_index[..., np.newaxis, :])
        & active[..., np.newaxis, :]
        & ~np.eye(rb_index.shape[-1], dtype=bool)
    )
    received_w = power_w[..., np.newaxis, :] * gain_on_rb_of  # [..., m, j]: P_j g_j^{k_m}
    interference_w = np.sum(np.where(same_rb_other, received_w, 0.0), axis=-1)
    signal_w = np.diagonal(received_w, axis1=-2, axis2=-1)
    if external_interference_w is not None:
        external_w = np.asarray(external_interference_w, dtype=np.float64)
        if external_w.ndim < 1 or external_w.shape[-1] != num_rbs or np.any(~(external_w >= 0)):
            raise ValueError(
                f"received_sinr: expected external_interference_w >= 0 [W] of shape [..., "
                f"{num_rbs}] (one value per RB), got shape {external_w.shape}; pass "
                "phy.interference.inter_cell_interference_w(...) for this RSU"
            )
        # uses_rb's rows pick E^{k_m} for each link (0 for a silent one).
        interference_w = interference_w + (uses_rb @ external_w[..., np.newaxis])[..., 0]
    sinr = signal_w / (interference_w + noise_w)
    return np.where(active, sinr, 0.0)


def link_rates_bps(
    gain_lin: ArrayLike,
    rb_index: ArrayLike,
    power_w: ArrayLike,
    noise_w: ArrayLike,
    rb_bandwidth_hz: ArrayLike,
    *,
    link: LinkModel,
    external_interference_w: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Rate of each link [bit/s], ``R_m = W_B SE(SINR_m)``, paper Eq. (12).

    ``SE`` is the link abstraction ``link`` (`phy.link.spectral_efficiency`; pass
    ``ChannelConfig.link_model``): ``log2(1 + SINR)`` under ``shannon``, Eq. (12) as written.
    Each link uses at most one RB, so Eq. (12)'s sum over k has one term. Arguments as in
    ``received_sinr`` (``external_interference_w``: the other RSUs' CAVs on each RB [W], shape
    [..., K]); ``rb_bandwidth_hz`` is W_B = B / K [Hz], > 0, scalar or broadcastable.

    Returns:
        Rate [bit/s], shape [..., M]; 0 for a silent link.
    """
    rb_bandwidth_hz = np.asarray(rb_bandwidth_hz, dtype=np.float64)
    if np.any(~(rb_bandwidth_hz > 0)):
        raise ValueError(
            f"link_rates_bps: expected rb_bandwidth_hz > 0, got {rb_bandwidth_hz}; "
            "pass ChannelConfig.rb_bandwidth_hz (B / K, e.g. 1.5e6)"
        )
    sinr = received_sinr(gain_lin, rb_index, power_w, noise_w, external_interference_w)
    return rb_bandwidth_hz * spectral_efficiency(sinr, link)


def _check_inputs(
    gain_lin: NDArray[np.float64],
    rb_index: NDArray,
    power_w: NDArray[np.float64],
    noise_w: NDArray[np.float64],
) -> None:
    if gain_lin.ndim < 2:
        raise ValueError(
            f"received_sinr: expected gain_lin of shape [..., links, RBs], got shape "
            f"{gain_lin.shape}; add the RB axis (e.g. gain_lin[:, None] for one RB)"
        )
    num_links, num_rbs = gain_lin.shape[-2:]
    if not np.issubdtype(rb_index.dtype, np.integer):
        raise ValueError(
            f"received_sinr: expected an integer rb_index, got dtype {rb_index.dtype}; "
            "cast with .astype(int) (-1 for a silent link)"
        )
    if rb_index.ndim < 1 or rb_index.shape[-1] != num_links:
        raise ValueError(
            f"received_sinr: expected rb_index of shape [..., {num_links}] (one RB per link), "
            f"got {rb_index.shape}; gain_lin is [..., links, RBs] = {gain_lin.shape}"
        )
    if np.any((rb_index < NO_RB) | (rb_index >= num_rbs)):
        raise ValueError(
            f"received_sinr: expected rb_index in [0, {num_rbs}) or -1, got values in "
            f"[{np.min(rb_index)}, {np.max(rb_index)}]; use -1 for a link without an RB"
        )
    if np.any(gain_lin < 0):
        raise ValueError(
            "received_sinr: expected gain_lin >= 0 (a linear power gain), got negative values; "
            "convert dB gains with db_to_lin"
        )
    if np.any(power_w < 0):
        raise ValueError(
            "received_sinr: expected power_w >= 0 [W], got negative values; "
            "convert dBm levels with dbm_to_w"
        )
    if np.any(~(noise_w > 0)):
        raise ValueError(
            f"received_sinr: expected noise_w > 0 [W], got {noise_w}; "
            "pass dbm_to_w(ChannelConfig.noise_dbm) (about 4e-15 W at -114 dBm)"
        )
