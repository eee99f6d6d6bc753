"""racooper-sumo: RSU-assisted resource allocation for V2I collaborative perception on SUMO.

Importing the package registers the gymnasium environments by name only (torch, SUMO and the
detector load when one is made): ``racooper_sumo/RACooper-v0`` (`rl.env.RACooperEnv`) and, for
every shipped task (`racooper_sumo.tasks`), ``racooper_sumo/RACooper-<Name>-v0``
(`task_env.make_task_env`): ``-Default-v0`` (the same as ``RACooper-v0``), ``-Paper-v0``,
``-City-v0``.
"""

__version__ = "0.1.0"


def _register_envs() -> None:
    import gymnasium

    from racooper_sumo.tasks import env_id_of, task_names

    if "racooper_sumo/RACooper-v0" not in gymnasium.registry:
        gymnasium.register(
            id="racooper_sumo/RACooper-v0", entry_point="racooper_sumo.rl.env:RACooperEnv"
        )
    for name in task_names():
        if env_id_of(name) not in gymnasium.registry:
            gymnasium.register(
                id=env_id_of(name),
                entry_point="racooper_sumo.task_env:make_task_env",
                kwargs={"task": name},
            )


_register_envs()
