"""Named tasks: a shipped file of configuration values, a net and a test protocol.

A task is ``racooper_sumo/tasks/<name>.toml`` (package data), so a new one needs no code:

    [task]
    description = "one line"
    net = "intersection"        # a bundled net (`scenario.BUNDLED_NETS`) or a path
    rsu_junction = "all"        # optional: one id, "all" or a comma list (default: main one)
    reference_methods = ["random", "max_rate", ...]
    policy = "racooper_paper.pt"   # optional: the task's own `racooper` file in racooper_sumo/data
    policies = { other = "racooper_other.pt" }   # optional: more shipped HPPO files, by name
    notes = "which open values decide an outcome, sources"
    [protocol]                  # optional: the test protocol (defaults 0 / 10 / 60)
    first_seed = 0
    seeds = 10
    episodes = 60               # live periods a seed
    [config.channel]            # optional: SimConfig overrides, the --config schema
    rate_model = "shannon"

Every key is checked: an unknown one is refused with its dotted path (``task.desciption:
unknown key; known: ...``), the config tables as ``--config`` refuses them. A relative ``net``
path is read from the task file's folder. A task's configuration is the defaults, then the
task's overrides (and its ``rsu_junction`` as ``traffic.rsu_junction``), then a ``--config``
file on top (`Task.config`); the command line's own options go last.
"""

from __future__ import annotations

import copy
import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from racooper_sumo.config import ConfigError, SimConfig, config_overrides, with_overrides
from racooper_sumo.scenario import BUNDLED_NETS, bundled_net

DEFAULT_TASK = "default"
"""The task of a command without ``--task``: today's defaults on the bundled intersection."""

TASK_SUFFIX = ".toml"

NAME_PATTERN = re.compile(r"[a-z][a-z0-9_]*")
"""A shipped task's name (its file's stem): lower case, digits and underscores."""

TASK_KEYS = ("description", "net", "rsu_junction", "reference_methods", "policy", "policies",
             "notes")  # fmt: skip
"""Keys of a task file's ``[task]`` table."""

REQUIRED_TASK_KEYS = ("description", "net", "reference_methods")


@dataclass(frozen=True)
class Protocol:
    """A task's test protocol: seeds ``first_seed .. first_seed + seeds - 1``, ``episodes``
    live periods a seed (the leaderboard's and the sweeps' protocol)."""

    first_seed: int = 0
    seeds: int = 10
    episodes: int = 60

    @property
    def seed_list(self) -> list[int]:
        return list(range(self.first_seed, self.first_seed + self.seeds))


@dataclass(frozen=True)
class Task:
    """One named task (see the module docstring for its file)."""

    name: str
    description: str
    net: Path
    """Resolved path of the net (a bundled name in the file is the package's copy)."""
    rsu_junction: str | None
    """None: the net's main junction; ``all``: an RSU at every crossing (a city); or ids."""
    overrides: dict = field(default_factory=dict)
    """SimConfig overrides, the nested schema of a ``--config`` TOML file."""
    protocol: Protocol = field(default_factory=Protocol)
    reference_methods: tuple[str, ...] = ()
    """The methods of the task's shipped reference leaderboard."""
    policy: str | None = None
    """File name in racooper_sumo/data of the task's own shipped `racooper` policy (None: the
    default shipped one)."""
    policies: dict[str, str] = field(default_factory=dict)
    """More shipped HPPO policies of the task, method name -> file name in racooper_sumo/data
    (a candidate the task's selection did not choose keeps its rows under its name)."""
    notes: str = ""
    source: Path | None = None
    """The task file."""

    @property
    def sim_overrides(self) -> dict:
        """The task's overrides with its ``rsu_junction`` as ``traffic.rsu_junction``."""
        if self.rsu_junction is None:
            return merge_overrides({}, self.overrides)
        return merge_overrides(self.overrides, {"traffic": {"rsu_junction": self.rsu_junction}})

    def base_overrides(self, config_file: Path | None = None) -> dict:
        """`sim_overrides`, then those of the TOML file ``config_file`` on top (checked and
        refused naming the file, as ``--config``)."""
        if config_file is None:
            return self.sim_overrides
        return merge_overrides(self.sim_overrides, config_overrides(config_file))

    def config(self, config_file: Path | None = None) -> SimConfig:
        """The defaults, then the task's overrides, then the ``--config`` file's."""
        return with_overrides(SimConfig(), self.base_overrides(config_file))

    @property
    def policy_path(self) -> Path | None:
        """The shipped file of `policy`, or None."""
        if self.policy is None:
            return None
        return _data_file(self.policy)

    @property
    def policy_paths(self) -> dict[str, Path]:
        """Every shipped policy of the task by method name: `policy` as ``racooper``, then
        `policies`."""
        named = {} if self.policy is None else {"racooper": self.policy}
        return {name: _data_file(file) for name, file in {**named, **self.policies}.items()}

    @property
    def env_id(self) -> str:
        """This task's gymnasium id, ``racooper_sumo/RACooper-<Name>-v0``."""
        return env_id_of(self.name)


def _data_file(name: str) -> Path:
    """The shipped file ``name`` of the package's data folder (rl.policies.PACKAGE_DATA), read
    without importing rl: the package's __init__ imports this module to register the gymnasium
    ids."""
    return Path(str(resources.files("racooper_sumo") / "data")) / name


def merge_overrides(base: dict, top: dict) -> dict:
    """Nested overrides ``top`` applied over ``base`` (tables merged key by key, values of
    ``top`` winning); neither input is changed."""
    merged = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = merge_overrides(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def env_id_of(name: str) -> str:
    """The gymnasium id of task ``name``: ``paper`` -> ``racooper_sumo/RACooper-Paper-v0``."""
    return f"racooper_sumo/RACooper-{''.join(p.capitalize() for p in name.split('_'))}-v0"


def _task_folder():
    return resources.files("racooper_sumo") / "tasks"


def task_names() -> tuple[str, ...]:
    """The shipped tasks, ``default`` first, then by name."""
    stems = (entry.name.removesuffix(TASK_SUFFIX) for entry in _task_folder().iterdir()
             if entry.name.endswith(TASK_SUFFIX))  # fmt: skip
    names = [stem for stem in stems if NAME_PATTERN.fullmatch(stem)]
    return tuple(sorted(names, key=lambda name: (name != DEFAULT_TASK, name)))


def load_task(name: str) -> Task:
    """The shipped task ``name``, or the task file at the path ``name`` (ending in .toml).
    ValueError in one line for an unknown name (listing the known ones) or a bad file."""
    if name.endswith(TASK_SUFFIX) or "/" in name:
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f"--task {name}: not found; pass a task name or a task .toml file")
        return parse_task(path.stem, path.read_text(), path)
    names = task_names()
    if name not in names:
        raise ValueError(
            f"--task {name}: unknown task; known: {', '.join(names)} (or a path to a task "
            ".toml file)"
        )
    entry = _task_folder() / f"{name}{TASK_SUFFIX}"
    with resources.as_file(entry) as path:
        return parse_task(name, entry.read_text(), Path(path))


def parse_task(name: str, text: str, path: Path) -> Task:
    """A task from the text of its file at ``path``; ConfigError naming the file and the
    dotted key for anything unknown or malformed."""
    where = f"task {name} ({path})"
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{where}: not valid TOML ({exc})") from None
    _known(data, ("task", "protocol", "config"), "", where)
    table = _table(data, "task", where, required=True)
    _known(table, TASK_KEYS, "task.", where)
    for key in REQUIRED_TASK_KEYS:
        if key not in table:
            raise ConfigError(f"{where}: task.{key}: missing; add it to [task]")
    description = _string(table, "description", where)
    notes = _string(table, "notes", where, default="")
    rsu_junction = _string(table, "rsu_junction", where, default=None)
    policy = _string(table, "policy", where, default=None)
    policies = table.get("policies", {})
    if not isinstance(policies, dict) or not all(
        isinstance(n, str) and NAME_PATTERN.fullmatch(n) and n != "racooper"
        and isinstance(f, str) and f for n, f in policies.items()
    ):  # fmt: skip
        raise ConfigError(
            f"{where}: task.policies={policies!r} must be a table of method names (lower case, "
            'not racooper: that one is task.policy) to file names, e.g. { other = "other.pt" }'
        )
    methods = table["reference_methods"]
    if (
        not isinstance(methods, list)
        or not methods
        or not all(isinstance(m, str) and m for m in methods)
        or len(set(methods)) != len(methods)
    ):
        raise ConfigError(
            f"{where}: task.reference_methods={methods!r} must be a non-empty list of distinct "
            "method names"
        )
    net = _net(_string(table, "net", where), path, where)
    protocol_table = _table(data, "protocol", where)
    _known(protocol_table, ("first_seed", "seeds", "episodes"), "protocol.", where)
    values = {}
    for key, low in (("first_seed", 0), ("seeds", 1), ("episodes", 1)):
        if key in protocol_table:
            value = protocol_table[key]
            if not isinstance(value, int) or isinstance(value, bool) or value < low:
                raise ConfigError(
                    f"{where}: protocol.{key}={value!r} must be a whole number >= {low}"
                )
            values[key] = value
    overrides = _table(data, "config", where)
    if "rsu_junction" in overrides.get("traffic", {}):
        raise ConfigError(
            f"{where}: config.traffic.rsu_junction: set it as task.rsu_junction instead"
        )
    try:
        with_overrides(SimConfig(), overrides)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    task = Task(
        name=name,
        description=description,
        net=net,
        rsu_junction=rsu_junction,
        overrides=overrides,
        protocol=Protocol(**values),
        reference_methods=tuple(methods),
        policy=policy,
        policies=dict(policies),
        notes=notes.strip(),
        source=path,
    )
    if policy is not None and not task.policy_path.is_file():
        raise ConfigError(
            f"{where}: task.policy={policy!r}: no such file in racooper_sumo/data; name a "
            "shipped policy file or leave task.policy out"
        )
    for name, file in task.policies.items():
        if not task.policy_paths[name].is_file():
            raise ConfigError(
                f"{where}: task.policies.{name}={file!r}: no such file in racooper_sumo/data; "
                "name a shipped policy file"
            )
    return task


def _known(table: dict, keys: tuple[str, ...], prefix: str, where: str) -> None:
    for key in table:
        if key not in keys:
            raise ConfigError(f"{where}: {prefix}{key}: unknown key; known: {', '.join(keys)}")


def _table(data: dict, key: str, where: str, required: bool = False) -> dict[str, Any]:
    if key not in data:
        if required:
            raise ConfigError(f"{where}: [{key}]: missing; add the table")
        return {}
    if not isinstance(data[key], dict):
        raise ConfigError(f"{where}: {key} must be a table ([{key}])")
    return data[key]


_REQUIRED = object()


def _string(table: dict, key: str, where: str, default: Any = _REQUIRED) -> Any:
    """``table[key]``, a non-empty string (``notes`` may be empty), or ``default`` when absent."""
    if key not in table and default is not _REQUIRED:
        return default
    value = table[key]
    if not isinstance(value, str) or (key != "notes" and not value.strip()):
        raise ConfigError(f"{where}: task.{key}={value!r} must be a non-empty string")
    return value


def _net(value: str, path: Path, where: str) -> Path:
    """A bundled net's package path, or the path ``value`` (relative: to the task file)."""
    if value in BUNDLED_NETS:
        return bundled_net(value)
    net = Path(value).expanduser()
    if not net.is_absolute():
        net = path.parent / net
    if not net.is_file():
        raise ConfigError(
            f"{where}: task.net={value!r}: not found; name a bundled net "
            f"({', '.join(BUNDLED_NETS)}) or a SUMO .net.xml"
        )
    return net.resolve()
