"""Conversions between decibel and linear quantities; the only place such factors appear."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Offset between dBm and dBW [dB]: 1 W = 30 dBm.
DBM_PER_DBW = 30.0


def db_to_lin(x_db: ArrayLike) -> NDArray[np.float64]:
    """Power ratio from decibels: ``10 ** (x_db / 10)``. Any shape; ``-inf`` dB gives exactly 0."""
    return np.power(10.0, np.asarray(x_db, dtype=np.float64) / 10.0)


def lin_to_db(x_lin: ArrayLike) -> NDArray[np.float64]:
    """Decibels from a power ratio: ``10 log10(x_lin)``. Any shape; 0 gives ``-inf``.

    Raises ValueError for a negative ratio (a power ratio cannot be negative).
    """
    x = np.asarray(x_lin, dtype=np.float64)
    if np.any(x < 0):
        raise ValueError(
            f"lin_to_db: expected a power ratio >= 0, got min {np.min(x)}; "
            "pass |amplitude|**2 or a power, not an amplitude or a dB value"
        )
    # log10(0) = -inf is the right answer for a silent link, not a warning.
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(x)


def dbm_to_w(p_dbm: ArrayLike) -> NDArray[np.float64]:
    """Power [W] from [dBm]. Any shape. E.g. 23 dBm -> 0.1995 W, -114 dBm -> 3.98e-15 W."""
    return db_to_lin(np.asarray(p_dbm, dtype=np.float64) - DBM_PER_DBW)


def w_to_dbm(p_w: ArrayLike) -> NDArray[np.float64]:
    """Power [dBm] from [W]. Any shape; 0 W gives ``-inf`` dBm."""
    return lin_to_db(p_w) + DBM_PER_DBW
