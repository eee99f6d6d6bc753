"""Rayleigh small-scale fading per link and RB, time-correlated by the vehicle's Doppler shift.

The process is first-order Gauss-Markov (AR(1)) in complex baseband,
``h' = rho h + sqrt(1 - rho^2) w`` with ``w ~ CN(0, 1)`` and Jakes' lag-one correlation
``rho = J0(2 pi f_d dt)``. It keeps ``E|h|^2 = 1`` and Rayleigh marginals at every sub-step;
``rho = 0`` is the paper's text's iid redraw every sub-step.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import j0

#: Speed of light in vacuum [m/s].
SPEED_OF_LIGHT_MPS = 299_792_458.0


def doppler_correlation(
    speed_mps: ArrayLike, carrier_hz: float = 5.9e9, interval_s: float = 1e-3
) -> NDArray[np.float64]:
    """Lag-one fading correlation ``rho = J0(2 pi f_d dt)``, ``f_d = v f_c / c`` (Jakes).

    Args:
        speed_mps: vehicle speed [m/s], any shape, >= 0.
        carrier_hz: carrier frequency f_c [Hz] (5.9 GHz, paper Table I).
        interval_s: time between two fading samples dt [s] (the 1 ms sub-step).

    Returns:
        rho, same shape as ``speed_mps``; 1 for a standing vehicle, about 0.97 at 10 km/h
        and 0.82 at 25 km/h with the defaults.
    """
    speed_mps = np.asarray(speed_mps, dtype=np.float64)
    if np.any(speed_mps < 0):
        raise ValueError(
            f"doppler_correlation: expected speed_mps >= 0, got min {np.min(speed_mps)}; "
            "pass the speed magnitude in m/s (km/h / 3.6)"
        )
    if not (carrier_hz > 0 and interval_s > 0):
        raise ValueError(
            f"doppler_correlation: expected carrier_hz > 0 and interval_s > 0, got "
            f"carrier_hz={carrier_hz}, interval_s={interval_s}; use e.g. 5.9e9 and 1e-3"
        )
    doppler_hz = speed_mps * carrier_hz / SPEED_OF_LIGHT_MPS
    return j0(2.0 * np.pi * doppler_hz * interval_s)


def _complex_normal(
    shape: tuple[int, ...], rng: np.random.Generator, draws: tuple[int, ...] = ()
) -> NDArray[np.complex128]:
    """CN(0, 1) samples of ``shape``: real and imaginary parts each N(0, 1/2), so E|w|^2 = 1;
    the real parts drawn first, then the imaginary ones. ``draws``: leading axes of as many
    such draws in one call, shape [*draws, *shape], the numbers of as many calls one after
    the other (numpy's Generator fills an array with the draws it would give one by one)."""
    normal = rng.standard_normal((*draws, 2, *shape))
    real, imaginary = np.moveaxis(normal, len(draws), 0)
    return (real + 1j * imaginary) / np.sqrt(2.0)


def initial_fading(
    shape: int | tuple[int, ...], rng: np.random.Generator
) -> NDArray[np.complex128]:
    """Fresh small-scale coefficients h ~ CN(0, 1) (E|h|^2 = 1), e.g. shape [M, K]."""
    return _complex_normal(tuple(np.atleast_1d(shape).tolist()), rng)


def _rho_per_coefficient(
    h: NDArray[np.complex128], rho: ArrayLike, where: str
) -> NDArray[np.float64]:
    """``rho`` [..., M] aligned to ``h`` [..., M, K] by a trailing RB axis.

    NumPy aligns shapes from the right, so a per-link rho [M] against h [M, K] would meet the
    RB axis K: an error when M != K, and a silent mix-up of links and RBs when M == K. Adding
    the trailing axis makes every RB of link m use link m's rho.
    """
    rho = np.asarray(rho, dtype=np.float64)
    if rho.ndim == 0:
        rho_full = rho
    elif h.ndim >= 2:
        try:
            np.broadcast_shapes(rho.shape, h.shape[:-1])
        except ValueError:
            rho_full = None
        else:
            rho_full = rho[..., np.newaxis]
    else:
        rho_full = None
    if rho_full is None:
        raise ValueError(
            f"{where}: expected rho broadcastable with h.shape[:-1] = {h.shape[:-1]} (one "
            f"value per link, h being [..., links, RBs]) or a scalar, got rho of shape "
            f"{rho.shape} with h of shape {h.shape}; "
            "pass doppler_correlation(speed_mps) with speed_mps of shape [..., links]"
        )
    if np.any(np.abs(rho_full) > 1):
        raise ValueError(
            f"{where}: expected |rho| <= 1, got max {np.max(np.abs(rho_full))}; "
            "rho is a correlation coefficient (doppler_correlation's output)"
        )
    return rho_full


def advance_fading(
    h: ArrayLike, rho: ArrayLike, rng: np.random.Generator
) -> NDArray[np.complex128]:
    """One sub-step of the Gauss-Markov fading: ``h' = rho h + sqrt(1 - rho^2) w``, w ~ CN(0,1).

    Args:
        h: current coefficients, complex, shape [..., M, K] (links, RBs).
        rho: lag-one correlation per link, shape [..., M] broadcastable with ``h.shape[:-1]``
            (or a scalar). It is applied to all K RBs of its link: ``rho`` is expanded with a
            trailing axis, never broadcast from the right against the RB axis. ``rho = 0`` gives
            the iid mode, ``rho = 1`` freezes h.
        rng: the environment's generator.

    Returns:
        h', the broadcast shape of ``h`` and ``rho[..., None]`` (that of ``h`` when rho is
        [..., M] with h's leading axes); ``E|h'|^2 = E|h|^2`` = 1 and ``E[h' conj(h)] = rho``.
    """
    h = np.asarray(h, dtype=np.complex128)
    rho_full = _rho_per_coefficient(h, rho, "advance_fading")
    shape = np.broadcast_shapes(h.shape, rho_full.shape)
    innovation_scale = np.sqrt(1.0 - rho_full**2)
    return rho_full * h + innovation_scale * _complex_normal(shape, rng)


def fading_sequence(
    h0: ArrayLike, rho: ArrayLike, num_substeps: int, rng: np.random.Generator
) -> NDArray[np.complex128]:
    """The coefficients of ``num_substeps`` successive sub-steps after ``h0``.

    Element ``i`` is h after ``i + 1`` calls of ``advance_fading`` from ``h0`` (``h0`` itself
    is not included; the last element is the state to continue from).

    Args:
        h0: starting coefficients, complex, shape [..., M, K].
        rho: lag-one correlation per link, shape [..., M] or a scalar (see ``advance_fading``).
        num_substeps: number of sub-steps n >= 0.
        rng: the environment's generator.

    Returns:
        Complex array of shape [n, ..., M, K] (leading axes broadcast with rho's).
    """
    if isinstance(num_substeps, bool) or not isinstance(num_substeps, (int, np.integer)):
        raise ValueError(
            f"fading_sequence: expected an int num_substeps, got {num_substeps!r}; "
            "pass TimingConfig.substeps_per_step"
        )
    if num_substeps < 0:
        raise ValueError(
            f"fading_sequence: expected num_substeps >= 0, got {num_substeps}; "
            "pass TimingConfig.substeps_per_step"
        )
    h = np.asarray(h0, dtype=np.complex128)
    rho_full = _rho_per_coefficient(h, rho, "fading_sequence")
    shape = np.broadcast_shapes(h.shape, rho_full.shape)
    innovation_scale = np.sqrt(1.0 - rho_full**2)
    # Same draws, in the same order, as num_substeps calls of advance_fading with this rng.
    innovation = innovation_scale * _complex_normal(shape, rng, draws=(num_substeps,))
    sequence = np.empty((num_substeps, *shape), dtype=np.complex128)
    for i in range(num_substeps):
        h = np.add(rho_full * h, innovation[i], out=sequence[i])
    return sequence
