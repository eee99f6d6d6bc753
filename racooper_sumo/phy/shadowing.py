"""Log-normal shadowing, spatially correlated along each vehicle's track (Gudmundson model)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _check_std(std_db: float, where: str) -> None:
    if not std_db >= 0:
        raise ValueError(
            f"{where}: expected std_db >= 0, got {std_db}; use ChannelConfig.shadowing_std_db "
            "(8.0 in Table I, 0.0 to switch shadowing off)"
        )


def initial_shadowing_db(
    shape: int | tuple[int, ...], rng: np.random.Generator, std_db: float = 8.0
) -> NDArray[np.float64]:
    """Fresh shadowing [dB] of the given shape, iid ``N(0, std_db^2)`` (paper Table I: 8 dB).

    Drawn for a vehicle the channel has not seen before, so its first value is already
    distributed like the stationary process of ``update_shadowing_db``.
    """
    _check_std(std_db, "initial_shadowing_db")
    return rng.normal(0.0, std_db, size=shape)


def update_shadowing_db(
    shadowing_db: ArrayLike,
    displacement_m: ArrayLike,
    rng: np.random.Generator,
    std_db: float = 8.0,
    decorrelation_m: float = 50.0,
) -> NDArray[np.float64]:
    """Shadowing [dB] after each vehicle moved ``displacement_m`` [m] (Gudmundson, 1991).

    ``S' = exp(-d/D) S + sqrt(1 - exp(-2 d/D)) N(0, std_db^2)``, D = ``decorrelation_m``
    (50 m in TR 36.885 / paper Table I). The process is stationary with std ``std_db``, and
    the correlation of S and S' is ``exp(-d/D)``; ``d = 0`` keeps S exactly.

    Args:
        shadowing_db: current shadowing [dB], shape [...].
        displacement_m: distance moved since ``shadowing_db`` was drawn [m], >= 0,
            broadcastable against ``shadowing_db``.
        rng: the environment's generator.
        std_db: stationary standard deviation [dB].
        decorrelation_m: decorrelation distance D [m], > 0.

    Returns:
        Updated shadowing [dB], the broadcast shape of the two inputs.
    """
    _check_std(std_db, "update_shadowing_db")
    if not decorrelation_m > 0:
        raise ValueError(
            f"update_shadowing_db: expected decorrelation_m > 0, got {decorrelation_m}; "
            "use ChannelConfig.shadowing_decorrelation_m (50.0 in Table I)"
        )
    shadowing_db = np.asarray(shadowing_db, dtype=np.float64)
    displacement_m = np.asarray(displacement_m, dtype=np.float64)
    if np.any(displacement_m < 0):
        raise ValueError(
            f"update_shadowing_db: expected displacement_m >= 0, got min "
            f"{np.min(displacement_m)}; pass the distance moved (a norm)"
        )
    shape = np.broadcast_shapes(shadowing_db.shape, displacement_m.shape)
    decay = np.exp(-displacement_m / decorrelation_m)
    # -expm1(-2d/D) = 1 - exp(-2d/D) without the cancellation at small d.
    innovation_scale = np.sqrt(-np.expm1(-2.0 * displacement_m / decorrelation_m))
    return decay * shadowing_db + innovation_scale * rng.normal(0.0, std_db, size=shape)
