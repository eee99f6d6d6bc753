"""``policy inspect``: what a trained HPPO policy does on the states it visits itself."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from racooper_sumo.cli.arguments import (
    add_data_arguments,
    positive_int,
    resolve_data_arguments,
    whole_number,
)
from racooper_sumo.cli.options import reads, refuse_unread
from racooper_sumo.cli.output import check_output_file
from racooper_sumo.config import load_config, with_overrides
from racooper_sumo.scenario import BUNDLED_NET

POLICY_READS = (
    reads(
        "policy inspect",
        "policy states config weights seed out data",
        refused="split val_frames test_frames",
    ),
    reads(
        "policy inspect --data",
        "policy states config weights seed out data split val_frames test_frames",
    ),
)
"""The options `policy inspect` reads live and on ``--data`` (`cli.options`)."""


def _cmd_policy_inspect(args: argparse.Namespace) -> int:
    """``policy inspect``: what an HPPO policy does with the states it visits itself."""
    refuse_unread(args, POLICY_READS[args.data is not None], POLICY_READS)
    config = load_config(args.config)
    if args.seed is not None:
        config = with_overrides(config, {"seed": args.seed})
    resolve_data_arguments(args)
    if not args.policy.is_file():
        raise ValueError(f"--policy {args.policy}: not found; pass a file written by `train`")
    if args.data is not None and not args.data.is_dir():
        raise ValueError(f"--data {args.data}: not a folder; pass a recording or V2X-Sim root")
    if args.out is not None:
        check_output_file(args.out, "--out")
    from racooper_sumo.rl.inspection import inspect_policy, policy_states
    from racooper_sumo.rl.policies import check_spec, load_hppo_policy

    try:
        agent, spec = load_hppo_policy(args.policy)
        note = check_spec(
            spec, config.channel, str(args.policy), "pass a --config with its M, K and levels"
        )
    except ValueError as exc:
        raise ValueError(f"--policy {exc}") from None
    if note is not None:
        print(f"racooper-sumo: note: {note}", file=sys.stderr)
    source, indices, where = "live", None, f"live SUMO on {BUNDLED_NET.name}"
    if args.data is not None:
        from racooper_sumo.perception.v2xsim import V2XSimDataset
        from racooper_sumo.recorded import split_frames

        dataset = V2XSimDataset(args.data, config.perception.grid_half_extent_m)
        indices = split_frames(dataset, args.split, args.val_frames, args.test_frames)
        source, where = args.data, f"split {args.split} ({len(indices)} frames) of {args.data}"
    states = policy_states(
        agent, config, args.states, source, indices, args.weights, seed=config.seed
    )
    result = inspect_policy(agent, states, spec.power_levels_dbm, seed=config.seed)
    print(
        f"{args.policy} ({agent.config.network} network): {len(states)} states it visited "
        f"greedily on {where}"
    )
    for line in result.describe():
        print(line)
    if args.out is not None:
        import pandas as pd

        from racooper_sumo.io import write_csv_atomic

        row = {"policy": str(args.policy), "network": agent.config.network, **result.as_row()}
        write_csv_atomic(pd.DataFrame([row]), args.out)
        print(f"wrote {args.out}")
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``policy inspect`` to the subcommands."""
    policy = commands.add_parser("policy", help="look into a trained HPPO policy")
    policy_commands = policy.add_subparsers(dest="policy_command", required=True)
    inspect = policy_commands.add_parser(
        "inspect",
        help="joint actions, slots served and whether the choices follow the links, on states "
        "the policy visits itself (greedy)",
        description="Served: a present link given a power level above the lowest one. Follows "
        "the links: with the slots of a state reversed or randomly permuted, every present "
        "link keeps its (RB, power).",
    )
    inspect.add_argument("--policy", type=Path, required=True, help="HPPO policy file")
    inspect.add_argument("--states", type=positive_int, default=200, help="states to collect (200)")
    inspect.add_argument("--config", type=Path, help="TOML file overriding configuration fields")
    inspect.add_argument("--weights", type=Path, help="detector weights (default: shipped)")
    inspect.add_argument(
        "--seed", type=whole_number, help="seed of the env and the permutations (default 0)"
    )
    inspect.add_argument("--out", type=Path, help="also write the figures to this CSV file")
    add_data_arguments(inspect)
    inspect.set_defaults(func=_cmd_policy_inspect)
