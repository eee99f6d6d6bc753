"""racooper-sumo: RSU-assisted resource allocation for V2I collaborative perception on SUMO.

Importing the package registers the gymnasium environment ``racooper_sumo/RACooper-v0``
(`rl.env.RACooperEnv`) by name only: torch, SUMO and the detector load when one is made.
"""

__version__ = "0.1.0"


def _register_env() -> None:
    import gymnasium

    if "racooper_sumo/RACooper-v0" not in gymnasium.registry:
        gymnasium.register(
            id="racooper_sumo/RACooper-v0", entry_point="racooper_sumo.rl.env:RACooperEnv"
        )


_register_env()
