"""``task list`` and ``task show NAME``: the named tasks (`racooper_sumo.tasks`)."""

from __future__ import annotations

import argparse
import json

from racooper_sumo.tasks import Protocol, Task, load_task, task_names


def protocol_text(protocol: Protocol) -> str:
    """``seeds 0-9 x 60 periods``."""
    last = protocol.first_seed + protocol.seeds - 1
    seeds = f"seed {last}" if protocol.seeds == 1 else f"seeds {protocol.first_seed}-{last}"
    return f"{seeds} x {protocol.episodes} periods"


def _toml_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def overrides_toml(overrides: dict, prefix: str = "config") -> list[str]:
    """Nested overrides as the lines of TOML tables under ``[prefix]``."""
    values = {k: v for k, v in overrides.items() if not isinstance(v, dict)}
    lines = []
    if values:
        lines.append(f"[{prefix}]")
        lines += [f"{key} = {_toml_value(value)}" for key, value in values.items()]
    for key, value in overrides.items():
        if isinstance(value, dict):
            lines += overrides_toml(value, f"{prefix}.{key}")
    return lines


def _net_text(task: Task) -> str:
    junction = "" if task.rsu_junction is None else f", RSUs {task.rsu_junction}"
    return f"{task.net.name}{junction}"


def _cmd_task_list(args: argparse.Namespace) -> int:
    tasks = [load_task(name) for name in task_names()]
    width = max(len(task.name) for task in tasks)
    for task in tasks:
        print(
            f"{task.name:<{width}}  {task.description}; net {_net_text(task)}; "
            f"protocol {protocol_text(task.protocol)}"
        )
    return 0


def _cmd_task_show(args: argparse.Namespace) -> int:
    task = load_task(args.name)
    policy = task.policy or "the default shipped one (racooper_hppo.pt)"
    print(f"task {task.name}: {task.description}")
    print(f"file: {task.source}")
    print(f"net: {task.net}")
    junction = task.rsu_junction or "the net's main junction"
    print(f"RSU junction: {junction}")
    print(f"protocol: {protocol_text(task.protocol)} (first seed {task.protocol.first_seed})")
    print(f"reference methods: {', '.join(task.reference_methods)}")
    print(f"racooper policy: {policy}")
    print(f"gymnasium id: {task.env_id}")
    lines = overrides_toml(task.overrides)
    print("config overrides (TOML, the --config schema):")
    print("\n".join(lines) if lines else "(none: the defaults)")
    print("notes:")
    print(task.notes or "(none)")
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``task list`` and ``task show`` to the subcommands."""
    task = commands.add_parser("task", help="the named tasks (--task NAME)")
    task_commands = task.add_subparsers(dest="task_command", required=True)
    listing = task_commands.add_parser(
        "list", help="every shipped task: description, net, protocol"
    )
    listing.set_defaults(func=_cmd_task_list)
    show = task_commands.add_parser(
        "show", help="one task: its net, protocol, methods, config overrides and notes"
    )
    show.add_argument("name", help="task name (`task list`) or a task .toml file")
    show.set_defaults(func=_cmd_task_show)
