"""``scenario info`` and ``scenario build``: inspect or rebuild a SUMO net."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import add_rsu_junction, check_net
from racooper_sumo.cli.output import check_output_file
from racooper_sumo.scenario import BUNDLED_NET


def _cmd_scenario_info(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import load_scenario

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

    out = args.out or Path("build") / f"{args.sources.resolve().name}.net.xml"
    check_output_file(out, "--out")
    out = build_net(args.sources, out)
    print(f"wrote {out}")
    return 0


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
