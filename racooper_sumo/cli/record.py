"""``record``: SUMO periods with synthetic LiDAR, written in the V2X-Sim 2.0 layout."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from racooper_sumo.cli.arguments import (
    add_sim_arguments,
    check_net,
    check_net_rsus,
    positive_int,
    sim_config,
)
from racooper_sumo.cli.checks import check_memory
from racooper_sumo.cli.options import reads, refuse_unread
from racooper_sumo.cli.output import OutputFolder

RECORD_READS = (
    reads(
        "record",
        "net task config density speed period_ms seed rsu_junction frames out scene_frames points",
        "a recording holds LiDAR frames and traffic; the channel is drawn when it is played, "
        "by run --data or train --data",
    ),
)
"""The options `record` reads (`cli.options`): not the channel's."""


def _cmd_record(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from racooper_sumo.city_recording import record_city
    from racooper_sumo.perception.recording import record
    from racooper_sumo.scenario import names_city

    refuse_unread(args, RECORD_READS[0], RECORD_READS)
    config = sim_config(args)
    junctions: tuple[str, ...] = ()
    if names_city(config.traffic.rsu_junction):
        junctions = check_net_rsus(args.net, config.traffic.rsu_junction)
    else:
        check_net(args.net, config.traffic.rsu_junction)
    rsus = max(1, len(junctions))
    what = f"record ({rsus} RSUs)" if rsus > 1 else "record"
    check_memory(config, what, envs=0, frames=rsus, encode=False)
    OutputFolder(args.out, lock=False).probe()
    if args.out.is_dir() and any(args.out.iterdir()):
        raise ValueError(f"--out {args.out}: exists and is not empty; pass a new folder")
    with tqdm(total=args.frames, desc="frames", unit="frame", disable=None, file=sys.stderr) as bar:

        def progress(state) -> None:
            bar.update(state.frames_done - bar.n)

        options = {"scene_frames": args.scene_frames, "progress": progress, "points": args.points}
        if len(junctions) > 1:
            out = record_city(config, args.net, junctions, args.frames, args.out, **options)
        else:
            out = record(config, args.net, args.frames, args.out, **options)
    if len(junctions) > 1:
        print(
            f"wrote {args.frames} periods x {len(junctions)} RSUs = "
            f"{args.frames * len(junctions)} frames to {out}"
        )
    else:
        print(f"wrote {args.frames} frames to {out}")
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``record`` to the subcommands."""
    record = commands.add_parser(
        "record", help="record SUMO periods with synthetic LiDAR in the V2X-Sim 2.0 layout"
    )
    add_sim_arguments(record, many_rsus=True, channel=False)
    record.add_argument(
        "--frames",
        type=positive_int,
        required=True,
        help="frames to record; with --rsu-junction all or a list, periods (each gives a "
        "frame per RSU)",
    )
    record.add_argument("--out", type=Path, required=True, help="new (or empty) output folder")
    record.add_argument(
        "--scene-frames", type=positive_int, default=100, help="frames per scene (default 100)"
    )
    record.add_argument(
        "--points",
        action="store_true",
        help="also write every LiDAR cloud (sweeps/*.pcd.bin, a full V2X-Sim copy, about 20x "
        "the size); by default only the tables and each scene's packed voxels",
    )
    record.set_defaults(func=_cmd_record)
