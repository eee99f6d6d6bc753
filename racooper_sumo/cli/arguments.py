"""What several commands parse alike: the one-line-error parser, argument types, the
simulation and ``--data`` options, and the configuration they set."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from racooper_sumo.config import SimConfig, with_overrides
from racooper_sumo.scenario import ScenarioError
from racooper_sumo.tasks import DEFAULT_TASK, Task, load_task, task_names


class UsageError(Exception):
    """Wrong command-line usage; the message is the one line the user sees."""


class Parser(argparse.ArgumentParser):
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        from racooper_sumo.cli.options import track_given

        track_given(self)  # which options were given: `options.refuse_unread`

    def error(self, message: str) -> None:  # one line, not argparse's usage block
        raise UsageError(f"{message} (see {self.prog} --help)")


def int_at_least(low: int) -> Callable[[str], int]:
    """An argparse type: a whole number >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} must be >= {low}")
        return value

    return parse


positive_int = int_at_least(1)
whole_number = int_at_least(0)


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def add_task_argument(parser: argparse.ArgumentParser) -> None:
    """``--task NAME``: a named task's configuration, net and protocol (`racooper_sumo.tasks`)."""
    parser.add_argument(
        "--task",
        metavar="NAME",
        help=f"named task ({', '.join(task_names())}, or a task .toml file): its configuration "
        "under --config and the options, its net unless --net (default: default, today's "
        "defaults; `racooper-sumo task list`)",
    )


def task_of(args: argparse.Namespace) -> Task | None:
    """The task of ``--task`` (None without it); ValueError in one line for an unknown one."""
    name = getattr(args, "task", None)
    return None if name is None else load_task(name)


def add_sim_arguments(
    parser: argparse.ArgumentParser, many_rsus: bool = False, channel: bool = True
) -> None:
    """The simulation's options; ``channel``: also ``--bandwidth-mhz`` and ``--fading`` (not
    for a command that draws no channel)."""
    parser.add_argument(
        "--net",
        type=Path,
        help="SUMO .net.xml, any net with a junction (default: the task's, the bundled "
        "four-way intersection); the RSU stands at the junction with most incoming edges",
    )
    add_task_argument(parser)
    parser.add_argument(
        "--config", type=Path, help="TOML file overriding configuration fields (over --task's)"
    )
    parser.add_argument(
        "--density", type=finite_float, help="traffic demand per approach [veh/h] (default 600)"
    )
    parser.add_argument(
        "--speed",
        type=finite_float,
        help="maximum vehicle speed [km/h], > 0 (Table I: up to 25; default 25)",
    )
    if channel:
        parser.add_argument(
            "--bandwidth-mhz", type=finite_float, help="total bandwidth B [MHz] (default 3)"
        )
    parser.add_argument(
        "--period-ms", type=positive_int, help="perception period [ms] (default 200)"
    )
    if channel:
        parser.add_argument(
            "--fading", choices=("doppler", "iid"), help="small-scale fading (default doppler)"
        )
    parser.add_argument(
        "--seed", type=whole_number, help="seed of every random stream, >= 0 (default 0)"
    )
    add_rsu_junction(parser, many=many_rsus)


def add_rsu_junction(parser: argparse.ArgumentParser, many: bool = False) -> None:
    parser.add_argument(
        "--rsu-junction",
        metavar="IDS" if many else "ID",
        help="junction the RSU stands at (default: the one with most incoming edges; "
        "`scenario info` lists them)"
        + ("; `all` (an RSU at every crossing) or a comma list (C,N) for a city" if many else ""),
    )


def sim_config(args: argparse.Namespace) -> SimConfig:
    """The configuration of the options: the task's (``--task``, default `default`), the
    ``--config`` file on top, then each explicit option. Without ``--net``, ``args.net`` becomes
    the task's net."""
    task = task_of(args) or load_task(DEFAULT_TASK)
    if args.net is None:
        args.net = task.net
    config = task.config(args.config)
    overrides: dict[str, Any] = {}
    if args.density is not None:
        overrides.setdefault("traffic", {})["density_veh_per_h"] = args.density
    if args.speed is not None:
        overrides.setdefault("traffic", {})["max_speed_kmh"] = args.speed
    if getattr(args, "bandwidth_mhz", None) is not None:
        overrides.setdefault("channel", {})["bandwidth_hz"] = args.bandwidth_mhz * 1e6
    if getattr(args, "fading", None) is not None:
        overrides.setdefault("channel", {})["fading_mode"] = args.fading
    if args.period_ms is not None:
        overrides.setdefault("timing", {})["period_ms"] = args.period_ms
    if args.seed is not None:
        overrides["seed"] = args.seed
    if args.rsu_junction is not None:
        overrides.setdefault("traffic", {})["rsu_junction"] = args.rsu_junction
    if getattr(args, "reward", None) is not None:
        overrides.setdefault("reward", {})["kind"] = args.reward
    config = with_overrides(config, overrides)
    from racooper_sumo.cli.checks import warn_ranges

    warn_ranges([config], args)  # one line a value beyond its model's range
    return config


def check_net(path: Path, rsu_junction: str | None = None) -> None:
    """Read the net now (a fraction of a second) so a bad one, or a junction it lacks, is
    refused before anything runs."""
    from racooper_sumo.scenario import load_scenario

    if not path.is_file():
        raise ScenarioError(f"--net {path}: not found; pass --net PATH to a SUMO .net.xml")
    load_scenario(path, rsu_junction=rsu_junction or None)


def check_net_rsus(path: Path, rsu_junction: str | None = None) -> tuple[str, ...]:
    """`check_net` for a command that runs many RSUs: the junction ids of ``rsu_junction``
    (one id, ``all`` or a comma list; `scenario.rsu_junction_ids`), checked against the net."""
    from racooper_sumo.scenario import rsu_junction_ids

    if not path.is_file():
        raise ScenarioError(f"--net {path}: not found; pass --net PATH to a SUMO .net.xml")
    return rsu_junction_ids(path, rsu_junction)


DATA_SPLITS = ("test", "val", "train", "all")
"""``--split`` choices (`racooper_sumo.recorded.SPLITS`, not imported here: it loads torch)."""


DATA_DEFAULTS = {"split": "test", "val_frames": 15, "test_frames": 300}
"""Defaults of the ``--data`` options, as `train` splits (Table II: 15 validation, 300 test)."""


def backend_of(args: argparse.Namespace) -> str:
    """``local`` or ``ray`` from ``--backend`` and ``--ray-address``; refuses a local backend
    with an address and Ray where it is not installed."""
    if args.ray_address is not None and args.backend == "local":
        raise UsageError(
            f"--ray-address {args.ray_address} runs on Ray; drop --backend local (or the address)"
        )
    backend = "ray" if args.ray_address is not None else (args.backend or "local")
    if backend == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise UsageError(
                "--backend ray: Ray is not installed; pip install 'racooper-sumo[ray]' (or "
                "ray), or drop the option"
            )
    return backend


def add_data_arguments(parser: argparse.ArgumentParser) -> None:
    """``--data ROOT --split ...``: evaluate on a recording's or V2X-Sim copy's frames."""
    parser.add_argument(
        "--data",
        type=Path,
        help="recording / V2X-Sim 2.0 root: evaluate on its frames (one period each) instead "
        "of live SUMO",
    )
    parser.add_argument(
        "--split",
        choices=DATA_SPLITS,
        help="frames of --data: the train/val/test split by scene that `train` uses, or all "
        "(default test)",
    )
    parser.add_argument(
        "--val-frames", type=positive_int, help="validation frames of the split (15)"
    )
    parser.add_argument("--test-frames", type=positive_int, help="test frames of the split (300)")


def resolve_data_arguments(args: argparse.Namespace) -> None:
    """Fill the ``--data`` options' defaults, or refuse them without ``--data``."""
    for name, default in DATA_DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, default)
        elif args.data is None:
            flag = "--" + name.replace("_", "-")
            raise UsageError(f"{flag} chooses frames of --data ROOT; pass --data or drop {flag}")


def load_split(args: argparse.Namespace, config: SimConfig):
    from racooper_sumo.perception.detector import load_samples, split_by_scene
    from racooper_sumo.perception.v2xsim import V2XSimDataset

    dataset = V2XSimDataset(args.data, grid_half_extent_m=config.perception.grid_half_extent_m)
    split = split_by_scene(dataset, val_frames=args.val_frames, test_frames=args.test_frames)
    for option, asked, got in (
        ("--val-frames", args.val_frames, len(split.val)),
        ("--test-frames", args.test_frames, len(split.test)),
    ):
        if got != asked:
            print(
                f"racooper-sumo: note: {option} {asked}: the split by whole scenes of "
                f"{args.data} ({len(dataset)} frames) gives {got}",
                file=sys.stderr,
            )
    return dataset, split, load_samples


def named_policies(items: list[str], taken: tuple[str, ...] = ()) -> dict[str, str]:
    """``--policy NAME=FILE`` options as {name: file}: each an HPPO policy run as method NAME
    (`experiment`, `leaderboard`); a name of a built-in, of ``taken`` or given twice is
    refused, as is a file that is not a readable HPPO policy."""
    from racooper_sumo.rl.allocators import BASELINES
    from racooper_sumo.rl.evaluate import BOUNDS
    from racooper_sumo.rl.policies import FlatPPOAllocator, RACooperAllocator, load_hppo_policy

    reserved = {*BASELINES, *BOUNDS, RACooperAllocator.name, FlatPPOAllocator.name, *taken}
    policies: dict[str, str] = {}
    for item in items:
        name, sep, path = item.partition("=")
        name = name.strip()
        if not sep or not name or not path:
            raise UsageError(f"--policy {item!r}: expected NAME=FILE, e.g. --policy set=set.pt")
        if name in reserved or name in policies:
            raise UsageError(
                f"--policy {item!r}: the name {name} is taken; choose another method name"
            )
        if not Path(path).is_file():
            raise UsageError(f"--policy {item!r}: {path} not found; pass an HPPO policy file")
        try:
            load_hppo_policy(Path(path))
        except ValueError as exc:
            raise UsageError(f"--policy {item!r}: {exc}") from None
        policies[name] = path
    return policies
