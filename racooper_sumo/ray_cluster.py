"""Joining Ray, for the work that spreads over it (sweeps' points, a city's training rollouts)."""

from __future__ import annotations


def ensure_ray(num_cpus: int, address: str | None = None):
    """The ``ray`` module, initialised: unchanged if Ray is already running here; else the
    cluster at ``address`` (``ray.init(address=...)``: a head's ``HOST:PORT``, or ``auto``),
    taking as many of its CPUs as it offers; else a local Ray of ``num_cpus`` CPUs."""
    import ray

    if not ray.is_initialized():
        if address is not None:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=num_cpus, include_dashboard=False, log_to_driver=False)
    return ray
