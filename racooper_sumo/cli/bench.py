"""``bench``: the channel, perception and environment throughput figures."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import (
    add_sim_arguments,
    check_net,
    finite_float,
    positive_int,
    sim_config,
)


def _cmd_bench(args: argparse.Namespace) -> int:
    from racooper_sumo.bench import run_benchmarks

    config = sim_config(args)
    check_net(args.net, config.traffic.rsu_junction)
    if args.data is not None and not args.data.is_dir():
        raise ValueError(f"--data {args.data}: not a folder; pass a recording or leave it out")
    if args.city:
        from racooper_sumo.bench import run_city_benchmarks

        run_city_benchmarks(config, args.net)
        return 0
    run_benchmarks(config, args.net, seconds=args.seconds)
    if not args.channel_only:
        import torch

        from racooper_sumo.bench import run_rl_benchmarks

        torch.set_num_threads(args.threads)
        run_rl_benchmarks(config, args.net, args.data)
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``bench`` to the subcommands."""
    bench = commands.add_parser("bench", help="print throughput figures")
    add_sim_arguments(bench)
    bench.add_argument(
        "--seconds", type=finite_float, default=2.0, help="time budget per figure [s] (default 2)"
    )
    bench.add_argument("--data", type=Path, help="recording to time environment steps on")
    bench.add_argument(
        "--threads", type=positive_int, default=1, help="torch threads (1, as `train` runs)"
    )
    bench.add_argument(
        "--channel-only", action="store_true", help="skip the perception and env figures"
    )
    bench.add_argument(
        "--city",
        action="store_true",
        help="only the cost of a period against the number of RSUs (1, 4, 9) on --net's "
        "crossings, e.g. sumo_scenarios/grid/grid.net.xml",
    )
    bench.set_defaults(func=_cmd_bench)
