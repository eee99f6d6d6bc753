"""``scenario info`` and ``scenario build``: inspect or rebuild a SUMO net; ``scenario handovers``:
the handovers per minute of a city of RSUs against the vehicles' speed (SUMO alone)."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import UsageError, add_rsu_junction, check_net
from racooper_sumo.cli.options import given, reads, refuse_unread
from racooper_sumo.cli.output import check_output_file
from racooper_sumo.scenario import BUNDLED_NET

SCENARIO_READS = (
    reads("scenario info", "net rsu_junction"),
    reads("scenario build", "sources out"),
    reads(
        "scenario handovers",
        "net task config density speed period_ms seed rsu_junction speeds seeds minutes out",
        "it runs SUMO and the RSUs' association alone, with no channel draws",
    ),
)
"""The options each `scenario` subcommand reads (`cli.options`)."""


def _cmd_scenario_info(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import load_scenario

    refuse_unread(args, SCENARIO_READS[0], SCENARIO_READS)

    check_net(args.net)
    info = load_scenario(args.net, rsu_junction=args.rsu_junction)
    print(f"net           {info.net_path}")
    print(f"junction      {info.junction_id} (the RSU's; choose with --rsu-junction ID)")
    print(f"RSU position  x={info.rsu_xy_m[0]:.1f} m, y={info.rsu_xy_m[1]:.1f} m")
    print(f"edges         {info.num_edges}")
    for edge in info.incoming_edges:
        lanes = info.lanes_per_edge[edge]
        length = info.approach_lengths_m.get(edge, float("nan"))
        print(f"  in  {edge:<12} {lanes} lanes, {length:.0f} m")
    for edge in info.outgoing_edges:
        print(f"  out {edge:<12} {info.lanes_per_edge[edge]} lanes")
    import sumolib

    from racooper_sumo.scenario import candidate_junctions, rsu_junction_ids

    candidates = candidate_junctions(sumolib.net.readNet(str(args.net)))
    print(f"candidates    {len(candidates)} junctions with incoming edges (most first):")
    for node in candidates[:20]:
        print(f"  {node.getID():<12} {len(node.getIncoming())} incoming edges")
    city = rsu_junction_ids(args.net, "all")
    print(f"rsu sites     {len(city)} with --rsu-junction all (the crossings): {', '.join(city)}")
    print(f"buildings     {len(info.buildings)}")
    for building in info.buildings:
        print(f"  {building.id:<12} height {building.height_m:.1f} m")
    return 0


def _cmd_scenario_build(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import build_net

    refuse_unread(args, SCENARIO_READS[1], SCENARIO_READS)
    out = args.out or Path("build") / f"{args.sources.resolve().name}.net.xml"
    check_output_file(out, "--out")
    out = build_net(args.sources, out)
    print(f"wrote {out}")
    return 0


def _cmd_scenario_handovers(args: argparse.Namespace) -> int:
    import pandas as pd

    from racooper_sumo.city import count_handovers
    from racooper_sumo.cli.arguments import check_net_rsus, sim_config
    from racooper_sumo.config import with_overrides
    from racooper_sumo.io import write_csv_atomic

    refuse_unread(args, SCENARIO_READS[2], SCENARIO_READS)
    for one, many in (("speed", "speeds"), ("seed", "seeds")):  # --speed: the one --speeds
        if getattr(args, one) is not None and getattr(args, many) is not None:
            raise UsageError(
                f"{given(args).get(one, '--' + one)} with --{many}: the runs take --{many}; "
                f"drop --{one} (or add it to --{many})"
            )
    config = sim_config(args)
    spec = config.traffic.rsu_junction or "all"
    rsus = check_net_rsus(args.net, spec)
    if args.speeds is None:
        speeds = [args.speed] if args.speed is not None else [10.0, 25.0, 40.0]
    else:
        speeds = _numbers(args.speeds, "--speeds", float)
    if args.seeds is None:
        seeds = [args.seed] if args.seed is not None else [0, 1, 2]
    else:
        seeds = _numbers(args.seeds, "--seeds", int)
    if not all(0 < v < float("inf") for v in speeds) or any(s < 0 for s in seeds):
        raise ValueError("--speeds must be finite and > 0 km/h, --seeds whole numbers >= 0")
    if not args.minutes > 0:
        raise ValueError(f"--minutes {args.minutes:g}: must be > 0 simulated minutes")
    if args.out is not None:
        check_output_file(args.out, "--out")
    rows = []
    for speed in speeds:
        point = with_overrides(config, {"traffic": {"max_speed_kmh": speed}})
        for seed in seeds:
            count = count_handovers(point, args.net, spec, args.minutes, seed)
            rows.append(
                {
                    "speed_kmh": speed,
                    "seed": seed,
                    "minutes": count.minutes,
                    "handovers": count.handovers,
                    "connected_vehicle_minutes": round(count.vehicle_minutes, 4),
                    "per_minute": count.per_minute,
                    "per_vehicle_minute": count.per_vehicle_minute,
                }
            )
    table = pd.DataFrame(rows)
    print(
        f"handovers of the connected vehicles among {len(rsus)} RSUs ({', '.join(rsus)}), "
        f"margin {config.traffic.handover_margin_db:g} dB, {args.minutes:g} simulated minutes "
        f"after the warm-up, seeds {', '.join(map(str, seeds))}"
    )
    means = table.groupby("speed_kmh")[["per_minute", "per_vehicle_minute"]].mean()
    print("speed [km/h]  handovers/min  per connected vehicle and min")
    for speed, row in means.iterrows():
        print(f"{speed:>12g}  {row.per_minute:>13.2f}  {row.per_vehicle_minute:>29.3f}")
    if args.out is not None:
        write_csv_atomic(table, args.out)
        print(f"wrote {args.out}")
    return 0


def _numbers(text: str, name: str, kind):
    try:
        values = [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{name} {text}: expected a comma list of numbers, e.g. 10,25") from None
    if not values:
        raise ValueError(f"{name} {text}: expected a comma list of numbers, e.g. 10,25")
    return values


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``scenario info`` and ``scenario build`` to the subcommands."""
    scenario = commands.add_parser("scenario", help="inspect or rebuild a SUMO scenario")
    scenario_commands = scenario.add_subparsers(dest="scenario_command", required=True)
    info = scenario_commands.add_parser("info", help="junction, lanes, buildings, RSU position")
    info.add_argument("--net", type=Path, default=BUNDLED_NET, help="SUMO .net.xml")
    add_rsu_junction(info)
    info.set_defaults(func=_cmd_scenario_info)
    build = scenario_commands.add_parser(
        "build", help="rebuild a .net.xml from .nod.xml/.edg.xml sources with netconvert"
    )
    build.add_argument(
        "--sources", type=Path, default=BUNDLED_NET.parent, help="folder with the sources"
    )
    build.add_argument(
        "--out",
        type=Path,
        help="output .net.xml (default build/<sources folder>.net.xml, never the sources)",
    )
    build.set_defaults(func=_cmd_scenario_build)
    from racooper_sumo.cli.arguments import add_sim_arguments, finite_float

    handovers = scenario_commands.add_parser(
        "handovers",
        help="handovers per minute of a city of RSUs against speed (SUMO and association alone)",
    )
    add_sim_arguments(handovers, many_rsus=True, channel=False)
    handovers.add_argument(
        "--speeds", help="maximum speeds [km/h], a comma list (default --speed, else 10,25,40)"
    )
    handovers.add_argument("--seeds", help="seeds, a comma list (default --seed, else 0,1,2)")
    handovers.add_argument(
        "--minutes", type=finite_float, default=5.0, help="simulated minutes per run (5)"
    )
    handovers.add_argument("--out", type=Path, help="CSV of every (speed, seed)")
    handovers.set_defaults(func=_cmd_scenario_handovers)
