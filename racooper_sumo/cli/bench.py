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
from racooper_sumo.cli.checks import check_memory
from racooper_sumo.cli.options import reads, refuse_unread

SIM_OPTIONS = "net task config density speed bandwidth_mhz period_ms fading seed"

BENCH_READS = (
    reads("bench", SIM_OPTIONS + " rsu_junction seconds data threads channel_only city"),
    reads(
        "bench --channel-only",
        SIM_OPTIONS + " rsu_junction seconds channel_only city",
        "it times the channel, the Max Rate search and SUMO, no perception or env",
    ),
    reads(
        "bench --city",
        SIM_OPTIONS + " city",
        "it times a city period of Max Rate at 1, 4 and 9 of --net's crossings, each once",
    ),
)
"""The options `bench` reads, and with ``--channel-only`` or ``--city`` (`cli.options`)."""


def _cmd_bench(args: argparse.Namespace) -> int:
    from racooper_sumo.bench import CITY_RSU_COUNTS, run_benchmarks

    mode = BENCH_READS[2 if args.city else 1 if args.channel_only else 0]
    refuse_unread(args, mode, BENCH_READS)
    config = sim_config(args)
    check_net(args.net, config.traffic.rsu_junction)
    if args.city:
        rsus = max(CITY_RSU_COUNTS)
        check_memory(config, f"bench --city ({rsus} RSUs)", envs=rsus, frames=rsus)
    elif not args.channel_only:  # the fusion figure's 16 envs; bench --data trains 50
        check_memory(config, "bench (16 envs)", envs=16)
        if args.data is not None:
            sparse = config.perception.fusion != "attention"
            check_memory(config, "bench --data (50 envs in 2 processes)", envs=50, frames=2,
                         processes=3, dense_start=not sparse)  # fmt: skip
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
