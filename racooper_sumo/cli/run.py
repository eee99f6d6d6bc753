"""``run``: every allocation method on live SUMO periods or on recorded frames."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from racooper_sumo.cli.arguments import (
    UsageError,
    add_data_arguments,
    add_sim_arguments,
    check_net_rsus,
    finite_float,
    positive_int,
    resolve_data_arguments,
    sim_config,
    task_of,
)
from racooper_sumo.cli.options import reads, refuse_unread
from racooper_sumo.cli.output import OutputFolder
from racooper_sumo.config import SimConfig, with_overrides
from racooper_sumo.phy.link import describe as describe_link
from racooper_sumo.tasks import DEFAULT_TASK, load_task


def _whole_sumo_steps(gap_s: float, config: SimConfig) -> float:
    """``--gap-s`` rounded to whole SUMO steps (the period, or ``traffic.sumo_step_ms``), at
    least one: 2 s is 13.3 periods of 150 ms, run as 13 (1.95 s)."""
    if gap_s <= 0:
        raise ValueError(f"--gap-s {gap_s:g}: must be > 0 seconds of simulated time")
    step_ms = config.traffic.sumo_step_ms or config.timing.period_ms
    return max(1, round(gap_s * 1e3 / step_ms)) * step_ms / 1e3


def _learned_methods(args: argparse.Namespace, config: SimConfig, methods: list[str] | None):
    """Load the learned policies the run needs, checked against the configuration; the
    shipped ones that cannot run are left out of a default method list with a note."""
    from racooper_sumo.rl.policies import load_learned

    wanted = ("racooper", "flat_ppo") if methods is None else methods
    learned = load_learned(args.policy, args.flat_policy, config.channel, wanted)
    for name, why in learned.left_out.items():
        if methods is not None and name in methods:
            raise ValueError(f"--methods {name}: {why}")
        print(f"racooper-sumo: note: {name} left out: {why}", file=sys.stderr)
    for note in learned.notes.values():
        print(f"racooper-sumo: note: {note}", file=sys.stderr)
    if methods is not None:
        for name in ("racooper", "flat_ppo"):
            if name in methods and name not in learned.factories:
                raise ValueError(
                    f"--methods {name}: no trained policy found; train one with "
                    f"`racooper-sumo train{' --algo flat_ppo' if name == 'flat_ppo' else ''}` "
                    "or pass its file"
                )
    return learned.factories


RUN_READS = (
    reads(
        "run",
        "net task config density speed bandwidth_mhz period_ms fading seed rsu_junction "
        "episodes methods policy gap_s flat_policy weights out data",
        refused="split val_frames test_frames",
    ),
    reads(
        "run --data",
        "task config bandwidth_mhz period_ms fading seed episodes methods policy flat_policy "
        "weights out data split val_frames test_frames",
        "every frame is one period, with the recording's own traffic and RSU",
        refused="density speed",
    ),
)
"""The options `run` reads live and on ``--data`` (`cli.options`)."""

DEFAULT_PERIOD_METHODS = ("random", "max_rate", "max_features", "racooper", "flat_ppo")
"""The allocating methods of `run` without ``--methods`` (at most), for its memory estimate."""


def _check_run_memory(args: argparse.Namespace, config: SimConfig, rsus: int) -> None:
    """Refuse a run whose periods cannot fit this machine's memory, before SUMO starts."""
    from racooper_sumo import memory
    from racooper_sumo.cli.checks import check_memory

    names = DEFAULT_PERIOD_METHODS
    if args.methods is not None:
        names = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    envs = memory.period_envs(names)
    where = f" at each of {rsus} RSUs" if rsus > 1 else ""
    check_memory(
        config, f"run ({envs} allocating methods{where})", envs=envs * rsus, frames=rsus,
        oracle=memory.runs_oracle(names),
    )  # fmt: skip


def _cmd_run(args: argparse.Namespace) -> int:
    refuse_unread(args, RUN_READS[args.data is not None], RUN_READS)
    config = sim_config(args)
    task = task_of(args)
    if args.policy is None and task is not None:
        args.policy = task.policy_path  # the task's own shipped `racooper`, if it names one
    resolve_data_arguments(args)
    frames = None
    junction_ids: tuple[str, ...] = ()
    if args.data is None:
        junction_ids = check_net_rsus(args.net, config.traffic.rsu_junction)
        if len(junction_ids) == 1:
            config = with_overrides(config, {"traffic": {"rsu_junction": junction_ids[0]}})
        gap_s = _whole_sumo_steps(args.gap_s, config)
    else:
        frames = _data_frames(args, config)
    _check_run_memory(args, config, len(junction_ids) or 1)
    methods, plugins = None, {}
    if args.methods is not None:
        from racooper_sumo.rl.plugins import parse_methods, plugin_factories

        # Plug-ins resolved and tried once here: a bad one is refused before anything runs.
        specs = parse_methods(args.methods, config)
        methods, plugins = [s.name for s in specs], plugin_factories(specs)
    with OutputFolder(args.out) as out:
        from tqdm import tqdm

        from racooper_sumo.io import write_csv_atomic
        from racooper_sumo.perception.detector import load_detector
        from racooper_sumo.rl.evaluate import make_allocators, run_episodes, summarize

        learned = {**_learned_methods(args, config, methods), **plugins}
        if methods is None:
            methods = ["random", "max_rate", "max_features", *learned, "rsu_alone", "all_features"]
        make_allocators(methods, learned)
        detector = load_detector(args.weights, config.perception, config.features)
        if frames is not None:
            return _run_data(args, out, config, frames, methods, learned, detector)
        episodes = LIVE_EPISODES if args.episodes is None else args.episodes
        if len(junction_ids) > 1:
            return _run_city(
                args, out, config, junction_ids, methods, learned, detector, episodes, gap_s
            )
        with tqdm(
            total=episodes, desc="periods", unit="period", disable=None, file=sys.stderr
        ) as bar:
            result = run_episodes(
                config,
                args.net,
                methods,
                episodes,
                detector,
                extra_allocators=learned,
                on_episode=lambda _: bar.update(),
                gap_s=gap_s,
            )
        if not result.episodes["num_gt"].any():
            raise ValueError(
                f"no vehicle entered the RSU's grid in any of the {episodes} periods "
                f"(max {config.traffic.max_speed_kmh:g} km/h, "
                f"{config.traffic.density_veh_per_h:g} veh/h, warm-up "
                f"{config.traffic.effective_warmup_s:g} s), so AP is undefined; raise --speed "
                "or --density, or traffic.warmup_s in a --config file"
            )
        summary = summarize(result)
        result.episodes.insert(0, "rsu", junction_ids[0])
        summary.insert(0, "rsu", junction_ids[0])
        write_csv_atomic(result.episodes, out / "episodes.csv")
        write_csv_atomic(summary, out / "summary.csv")
    print(_live_header(args, config, episodes, gap_s))
    _print_summary(summary)
    print(f"wrote {args.out / 'summary.csv'} and {args.out / 'episodes.csv'}")
    return 0


def _live_header(args: argparse.Namespace, config: SimConfig, episodes: int, gap_s: float) -> str:
    channel = config.channel
    gap_note = "" if gap_s == args.gap_s else f" (--gap-s {args.gap_s:g} in whole SUMO steps)"
    return (
        f"{episodes} periods of {config.timing.period_ms} ms on {args.net.name}, "
        f"{gap_s:g} s apart{gap_note}: "
        f"{channel.bandwidth_hz / 1e6:g} MHz over {channel.num_rbs} RBs, "
        f"{config.traffic.density_veh_per_h:g} veh/h/approach, "
        f"max {config.traffic.max_speed_kmh:g} km/h, fading {channel.fading_mode}, "
        f"rate model {describe_link(channel.link_model)}"
    )


def _run_city(
    args: argparse.Namespace,
    out: Path,
    config: SimConfig,
    junction_ids: tuple[str, ...],
    methods: list[str],
    learned,
    detector,
    episodes: int,
    gap_s: float,
) -> int:
    """``run --rsu-junction all`` (or a list): every method at every RSU on one SUMO run."""
    from tqdm import tqdm

    from racooper_sumo.io import write_csv_atomic
    from racooper_sumo.rl.city_evaluate import run_city_episodes, summarize_city

    with tqdm(total=episodes, desc="periods", unit="period", disable=None, file=sys.stderr) as bar:
        result = run_city_episodes(
            config,
            args.net,
            junction_ids,
            methods,
            episodes,
            detector,
            extra_allocators=learned,
            on_episode=lambda _: bar.update(),
            gap_s=gap_s,
        )
    if not result.episodes["num_gt"].any():
        raise ValueError(
            f"no vehicle entered any RSU's grid in the {episodes} periods; raise --speed or "
            "--density, or traffic.warmup_s in a --config file"
        )
    summary = summarize_city(result)
    write_csv_atomic(result.episodes, out / "episodes.csv")
    write_csv_atomic(summary, out / "summary.csv")
    channel = config.channel
    print(_live_header(args, config, episodes, gap_s))
    bands = sorted(set(result.reuse_band.values()))
    interference = (
        "on" if channel.inter_cell_interference and len(bands) < len(junction_ids) else "off"
    )
    print(
        f"{len(junction_ids)} RSUs ({', '.join(junction_ids)}), {channel.num_links} CAV slots "
        f"each, reuse {channel.reuse_factor} ({len(bands)} band{'s' * (len(bands) > 1)} of "
        f"{channel.num_rbs} RBs), inter-cell interference {interference}, handover margin "
        f"{config.traffic.handover_margin_db:g} dB"
    )
    _print_summary(summary)
    print(f"wrote {args.out / 'summary.csv'} and {args.out / 'episodes.csv'}")
    return 0


def _print_summary(summary) -> None:
    print(
        "AP in percent here; summary.csv holds fractions (ap50 = 0.95 is 95.0); sum rate in "
        "Mbit/s, cells a period"
    )
    table = summary.copy()
    for column in ("ap50", "ap70"):
        table[column] = 100 * table[column]
    shown = [
        c
        for c in (
            "rsu",
            "method",
            "ap50",
            "ap70",
            "sum_rate_mbps",
            "episode_return",
            "delivered_cells",
            "wanted_delivered_fraction",
            "det_loss",
            "handovers",
        )
        if c in table
    ]
    print(table[shown].to_string(index=False, float_format=lambda v: f"{v:.2f}", na_rep="-"))


LIVE_EPISODES = 20
"""Periods of a live `run` without ``--episodes``."""


LIVE_ONLY_RUN_OPTIONS = (("net", "--net"), ("density", "--density"), ("speed", "--speed"))
"""`run` options that set the live SUMO traffic, refused with ``--data`` (the frames' traffic
is their own)."""


def _data_frames(args: argparse.Namespace, config: SimConfig):
    """``run --data``: the dataset and the frame indices to evaluate, refused in one line (no
    live-traffic option, a readable root, a split it has) before weights are loaded."""
    from racooper_sumo.perception.v2xsim import V2XSimDataset
    from racooper_sumo.recorded import split_frames

    _check_data_run(args)
    dataset = V2XSimDataset(args.data, grid_half_extent_m=config.perception.grid_half_extent_m)
    indices = split_frames(dataset, args.split, args.val_frames, args.test_frames)
    return dataset, indices[: args.episodes] if args.episodes is not None else indices


def _check_data_run(args: argparse.Namespace) -> None:
    """``run --data``: the root exists and no live-traffic option is given."""
    from racooper_sumo.rl.evaluate import EPISODE_GAP_S

    task_net = (task_of(args) or load_task(DEFAULT_TASK)).net  # --net's default
    for name, flag in LIVE_ONLY_RUN_OPTIONS:
        value = getattr(args, name)
        if value is not None and not (name == "net" and value == task_net):
            raise UsageError(
                f"{flag} sets live SUMO traffic; with --data {args.data} the frames bring their "
                f"own: drop {flag}"
            )
    if args.gap_s != EPISODE_GAP_S:
        raise UsageError(
            "--gap-s spaces live periods; with --data every frame is one period: drop --gap-s"
        )
    if not args.data.is_dir():
        raise UsageError(
            f"--data {args.data}: not a folder; pass a recording (`racooper-sumo record`) or a "
            "V2X-Sim 2.0 copy"
        )


def _traffic_line(traffic) -> str:
    """The ``run --data`` header's traffic line (`recorded.DataTraffic`)."""
    import math

    speed = "-" if math.isnan(traffic.mean_speed_kmh) else f"{traffic.mean_speed_kmh:.1f}"
    shown = (
        f"frames show {traffic.vehicles_per_frame:.1f} annotated vehicles a frame, mean speed "
        f"{speed} km/h"
    )
    if traffic.recorded_density_veh_per_h is None:
        return f"traffic: {shown} (no recording provenance: a V2X-Sim copy)"
    return (
        f"traffic: recorded with {traffic.recorded_density_veh_per_h:g} veh/h/approach, max "
        f"{traffic.recorded_max_speed_kmh:g} km/h on {traffic.net} (seed {traffic.seed}, SUMO "
        f"seeds {', '.join(map(str, traffic.sumo_seeds or []))}); {shown}"
    )


def _run_data(
    args: argparse.Namespace, out: Path, config: SimConfig, frames, methods, learned, detector
) -> int:
    """``run --data``: every method on the frames of a split, one period each."""
    from tqdm import tqdm

    from racooper_sumo.io import write_csv_atomic, write_json_atomic
    from racooper_sumo.recorded import RecordedScenes, data_traffic, describe_data
    from racooper_sumo.rl.evaluate import run_frames, summarize

    dataset, indices = frames
    scenes = RecordedScenes(config, dataset, detector)
    traffic = data_traffic(dataset, indices)
    description = describe_data(
        dataset, args.split, indices, traffic, args.val_frames, args.test_frames
    )
    channel = config.channel
    sizes = description["split_sizes"]
    print(
        f"{len(indices)} frames (split {args.split}, {len(description['scenes'])} scenes"
        + (
            f"; by scene: train {sizes['train']}, val {sizes['val']}, test {sizes['test']}"
            if sizes
            else ""
        )
        + f") of {args.data}, one {config.timing.period_ms} ms period each: "
        f"{channel.bandwidth_hz / 1e6:g} MHz over {channel.num_rbs} RBs, fading "
        f"{channel.fading_mode}, rate model {describe_link(channel.link_model)}"
    )
    print(_traffic_line(traffic))
    with tqdm(
        total=len(indices), desc="frames", unit="frame", disable=None, file=sys.stderr
    ) as bar:
        result = run_frames(
            config,
            scenes,
            indices,
            methods,
            detector,
            extra_allocators=learned,
            on_episode=lambda _: bar.update(),
        )
    summary = summarize(result)
    write_csv_atomic(result.episodes, out / "episodes.csv")
    write_csv_atomic(summary, out / "summary.csv")
    write_json_atomic(description, out / "data.json")
    _print_summary(summary)
    written = ", ".join(str(args.out / name) for name in ("summary.csv", "episodes.csv"))
    print(f"wrote {written} and {args.out / 'data.json'}")
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``run`` to the subcommands."""
    run = commands.add_parser(
        "run", help="live SUMO periods (or recorded frames) through every allocation method"
    )
    add_sim_arguments(run, many_rsus=True)
    run.add_argument(
        "--episodes",
        type=positive_int,
        help=f"periods (default {LIVE_EPISODES}; with --data: the first N frames, default all)",
    )
    run.add_argument(
        "--methods",
        help="comma-separated methods: built-in (random, max_rate, max_features, "
        "weighted_max_rate, racooper, flat_ppo, rsu_alone, all_features, ...) or plug-in "
        "allocators, module:attr, path/to/file.py:attr, an installed entry point's name, each "
        "optionally ALIAS=SPEC (docs/allocators.md). Default: all but weighted_max_rate, the "
        "learned ones where their shipped weights fit the configuration",
    )
    run.add_argument(
        "--policy", type=Path, help="HPPO policy (default: the task's, else the shipped one)"
    )
    run.add_argument(
        "--gap-s",
        type=finite_float,
        default=2.0,
        help="simulated seconds between evaluated episodes (default 2; whole SUMO steps)",
    )
    run.add_argument("--flat-policy", type=Path, help="flat PPO policy (default: shipped)")
    run.add_argument("--weights", type=Path, help="detector weights (default: the shipped ones)")
    run.add_argument("--out", type=Path, default=Path("results/run"), help="output folder")
    add_data_arguments(run)
    run.set_defaults(func=_cmd_run)
