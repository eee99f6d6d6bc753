"""Command line: parse, build the configuration, call library functions, report.

Bad input (a missing file, an out-of-range value, an unknown config key) ends with one line
``racooper-sumo: error: ...`` on stderr and exit status 2, never a traceback. Each command
family parses and runs in its own module; this one assembles the parser and runs a command.
"""

from __future__ import annotations

import argparse
import os
import sys

from racooper_sumo.cli import (
    bench,
    experiment,
    leaderboard,
    perception,
    policy,
    record,
    run,
    scenario,
    task,
    train,
)
from racooper_sumo.cli.arguments import DATA_DEFAULTS, DATA_SPLITS, Parser, UsageError
from racooper_sumo.config import ConfigError
from racooper_sumo.scenario import BUNDLED_NET, ScenarioError

__all__ = ["BUNDLED_NET", "DATA_DEFAULTS", "DATA_SPLITS", "build_parser", "main"]

COMMAND_FAMILIES = (
    scenario,
    task,
    run,
    record,
    perception,
    train,
    policy,
    experiment,
    leaderboard,
    bench,
)
"""Modules adding their subcommands, in the order ``--help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="racooper-sumo",
        description="RACooper co-simulator: SUMO mobility, V2I channel, resource allocation.",
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for family in COMMAND_FAMILIES:
        family.add_parser(commands)
    return parser


def _exit_on_sigterm(signum: int, frame: object) -> None:
    """SIGTERM ends the command like an exception: with-blocks close SUMO, temporary route
    folders and claimed output folders are cleaned up, atexit handlers run."""
    raise SystemExit(128 + signum)


def main(argv: list[str] | None = None) -> int:
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _exit_on_sigterm)
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except (UsageError, ConfigError, ScenarioError, ValueError, FileNotFoundError) as exc:
        if os.environ.get("RACOOPER_DEBUG"):
            raise  # developers: the full traceback instead of the one-line message
        print(f"racooper-sumo: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("racooper-sumo: interrupted", file=sys.stderr)
        return 130
