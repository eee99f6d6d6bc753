"""Physical layer of the V2I uplink: path loss, shadowing, fading, SINR/rates, feature counts.

Pure numpy, batched over leading axes, randomness only from a passed ``numpy.random.Generator``.
"""

from racooper_sumo.phy.channel import PADDED_GAIN_DB, V2IChannel
from racooper_sumo.phy.fading import (
    SPEED_OF_LIGHT_MPS,
    advance_fading,
    doppler_correlation,
    fading_sequence,
    initial_fading,
)
from racooper_sumo.phy.features import features_per_step, features_per_substep
from racooper_sumo.phy.pathloss import v2i_pathloss_db
from racooper_sumo.phy.rates import NO_RB, link_rates_bps, received_sinr
from racooper_sumo.phy.shadowing import initial_shadowing_db, update_shadowing_db
from racooper_sumo.phy.units import db_to_lin, dbm_to_w, lin_to_db, w_to_dbm

__all__ = [
    "NO_RB",
    "PADDED_GAIN_DB",
    "SPEED_OF_LIGHT_MPS",
    "V2IChannel",
    "advance_fading",
    "db_to_lin",
    "dbm_to_w",
    "doppler_correlation",
    "fading_sequence",
    "features_per_step",
    "features_per_substep",
    "initial_fading",
    "initial_shadowing_db",
    "lin_to_db",
    "link_rates_bps",
    "received_sinr",
    "update_shadowing_db",
    "v2i_pathloss_db",
    "w_to_dbm",
]
