"""Command line: parse, build the configuration, call library functions, report.

Bad input (a missing file, an out-of-range value, an unknown config key) ends with one line
``racooper-sumo: error: ...`` on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from racooper_sumo.config import ConfigError, SimConfig, load_config, with_overrides
from racooper_sumo.scenario import BUNDLED_NET, ScenarioError


class UsageError(Exception):
    """Wrong command-line usage; the message is the one line the user sees."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not argparse's usage block
        raise UsageError(f"{message} (see {self.prog} --help)")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} must be >= 1")
    return value


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _add_sim_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--net",
        type=Path,
        default=BUNDLED_NET,
        help="SUMO .net.xml with one four-way junction (default: the bundled intersection)",
    )
    parser.add_argument("--config", type=Path, help="TOML file overriding configuration fields")
    parser.add_argument(
        "--density", type=_float, help="traffic demand per approach [veh/h] (default 600)"
    )
    parser.add_argument(
        "--speed", type=_float, help="maximum vehicle speed [km/h] (Table I: 0-25; default 25)"
    )
    parser.add_argument("--bandwidth-mhz", type=_float, help="total bandwidth B [MHz] (default 3)")
    parser.add_argument(
        "--period-ms", type=_positive_int, help="perception period [ms] (default 200)"
    )
    parser.add_argument(
        "--fading", choices=("doppler", "iid"), help="small-scale fading model (default doppler)"
    )
    parser.add_argument("--seed", type=int, help="seed of every random stream (default 0)")


def _sim_config(args: argparse.Namespace) -> SimConfig:
    config = load_config(args.config)
    overrides: dict[str, Any] = {}
    if args.density is not None:
        overrides.setdefault("traffic", {})["density_veh_per_h"] = args.density
    if args.speed is not None:
        overrides.setdefault("traffic", {})["max_speed_kmh"] = args.speed
    if args.bandwidth_mhz is not None:
        overrides.setdefault("channel", {})["bandwidth_hz"] = args.bandwidth_mhz * 1e6
    if args.fading is not None:
        overrides.setdefault("channel", {})["fading_mode"] = args.fading
    if args.period_ms is not None:
        overrides.setdefault("timing", {})["period_ms"] = args.period_ms
    if args.seed is not None:
        overrides["seed"] = args.seed
    return with_overrides(config, overrides)


def _check_net(path: Path) -> None:
    if not path.is_file():
        raise ScenarioError(f"net file {path}: not found; pass --net PATH to a SUMO .net.xml")


def _cmd_scenario_info(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import load_scenario

    _check_net(args.net)
    info = load_scenario(args.net)
    print(f"net           {info.net_path}")
    print(f"junction      {info.junction_id}")
    print(f"RSU position  x={info.rsu_xy_m[0]:.1f} m, y={info.rsu_xy_m[1]:.1f} m")
    print(f"edges         {info.num_edges}")
    for edge in info.incoming_edges:
        lanes = info.lanes_per_edge[edge]
        length = info.approach_lengths_m.get(edge, float("nan"))
        print(f"  in  {edge:<12} {lanes} lanes, {length:.0f} m")
    for edge in info.outgoing_edges:
        print(f"  out {edge:<12} {info.lanes_per_edge[edge]} lanes")
    print(f"buildings     {len(info.buildings)}")
    for building in info.buildings:
        print(f"  {building.id:<12} height {building.height_m:.1f} m")
    return 0


def _cmd_scenario_build(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import build_net

    out = build_net(args.sources, args.out)
    print(f"wrote {out}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from racooper_sumo.io import write_csv_atomic
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.evaluate import make_allocators, run_episodes, summarize

    config = _sim_config(args)
    _resolve_data_arguments(args)
    frames = None
    if args.data is None:
        _check_net(args.net)
    else:
        frames = _data_frames(args, config)
    from racooper_sumo.rl.policies import learned_allocators

    learned = learned_allocators(args.policy, args.flat_policy)
    if args.methods is None:
        methods = ["random", "max_rate", "max_features", *learned, "rsu_alone", "all_features"]
    else:
        methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for name in ("racooper", "flat_ppo"):
        if name in methods and name not in learned:
            raise ValueError(
                f"method {name}: no trained policy found; train one with `racooper-sumo train`"
                f"{' --algo flat_ppo' if name == 'flat_ppo' else ''} or pass its file"
            )
    make_allocators(methods, learned)
    detector = load_detector(args.weights, config.perception, config.features)
    if frames is not None:
        return _run_data(args, config, frames, methods, learned, detector)
    episodes = LIVE_EPISODES if args.episodes is None else args.episodes
    with tqdm(total=episodes, desc="periods", unit="period", disable=None, file=sys.stderr) as bar:
        result = run_episodes(
            config,
            args.net,
            methods,
            episodes,
            detector,
            extra_allocators=learned,
            on_episode=lambda _: bar.update(),
            gap_s=args.gap_s,
        )
    summary = summarize(result)
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(result.episodes, args.out / "episodes.csv")
    write_csv_atomic(summary, args.out / "summary.csv")
    channel = config.channel
    print(
        f"{episodes} periods of {config.timing.period_ms} ms on {args.net.name}: "
        f"{channel.bandwidth_hz / 1e6:g} MHz over {channel.num_rbs} RBs, "
        f"{config.traffic.density_veh_per_h:g} veh/h/approach, "
        f"max {config.traffic.max_speed_kmh:g} km/h, fading {channel.fading_mode}"
    )
    _print_summary(summary)
    print(f"wrote {args.out / 'summary.csv'} and {args.out / 'episodes.csv'}")
    return 0


def _print_summary(summary) -> None:
    table = summary.copy()
    for column in ("ap50", "ap70"):
        table[column] = 100 * table[column]
    shown = [
        c
        for c in (
            "method",
            "ap50",
            "ap70",
            "sum_rate_mbps",
            "episode_return",
            "delivered_cells",
            "wanted_delivered_fraction",
            "det_loss",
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
    from racooper_sumo.perception.datasets import V2XSimDataset
    from racooper_sumo.recorded import split_frames

    _check_data_run(args)
    dataset = V2XSimDataset(args.data, grid_half_extent_m=config.perception.grid_half_extent_m)
    indices = split_frames(dataset, args.split, args.val_frames, args.test_frames)
    return dataset, indices[: args.episodes] if args.episodes is not None else indices


def _check_data_run(args: argparse.Namespace) -> None:
    """``run --data``: the root exists and no live-traffic option is given."""
    from racooper_sumo.rl.evaluate import EPISODE_GAP_S

    for name, flag in LIVE_ONLY_RUN_OPTIONS:
        value = getattr(args, name)
        if value is not None and not (name == "net" and value == BUNDLED_NET):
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
        f"seed {traffic.sumo_seed}); {shown}"
    )


def _run_data(
    args: argparse.Namespace, config: SimConfig, frames, methods, learned, detector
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
        f"{channel.fading_mode}"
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
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(result.episodes, args.out / "episodes.csv")
    write_csv_atomic(summary, args.out / "summary.csv")
    write_json_atomic(description, args.out / "data.json")
    _print_summary(summary)
    written = ", ".join(str(args.out / name) for name in ("summary.csv", "episodes.csv"))
    print(f"wrote {written} and {args.out / 'data.json'}")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from racooper_sumo.perception.datasets import record

    config = _sim_config(args)
    _check_net(args.net)
    with tqdm(total=args.frames, desc="frames", unit="frame", disable=None, file=sys.stderr) as bar:

        def progress(state) -> None:
            bar.update(state.frames_done - bar.n)

        out = record(
            config,
            args.net,
            args.frames,
            args.out,
            scene_frames=args.scene_frames,
            gap_periods=args.gap_periods,
            progress=progress,
        )
    print(f"wrote {args.frames} frames to {out}")
    return 0


def _load_split(args: argparse.Namespace, config: SimConfig):
    from racooper_sumo.perception.datasets import V2XSimDataset
    from racooper_sumo.perception.detector import load_samples, split_by_scene

    dataset = V2XSimDataset(args.data, grid_half_extent_m=config.perception.grid_half_extent_m)
    split = split_by_scene(dataset, val_frames=args.val_frames, test_frames=args.test_frames)
    return dataset, split, load_samples


def _cmd_perception_train(args: argparse.Namespace) -> int:
    from racooper_sumo.perception.detector import DEFAULT_WEIGHTS, train_detector
    from racooper_sumo.perception.model import BevDetector

    config = load_config(args.config)
    dataset, split, load_samples = _load_split(args, config)
    print(
        f"{args.data}: {len(dataset)} frames in {len(dataset.scenes)} scenes; "
        f"train {len(split.train)}, val {len(split.val)}, test {len(split.test)} frames"
    )
    train = load_samples(dataset, split.train, config.perception)
    val = load_samples(dataset, split.val, config.perception)
    import torch

    # Seed the initial weights without touching the global RNG of the caller.
    with torch.random.fork_rng():
        torch.manual_seed(config.seed)
        model = BevDetector(config.perception, config.features)
    out = args.out or DEFAULT_WEIGHTS
    train_detector(
        model,
        train,
        val,
        epochs=args.epochs,
        checkpoint_path=out,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=config.seed,
        resume=args.resume,
    )
    print(f"wrote {out}")
    return 0


def _cmd_perception_eval(args: argparse.Namespace) -> int:
    from racooper_sumo.perception.detector import evaluate_bounds, load_detector

    config = load_config(args.config)
    dataset, split, load_samples = _load_split(args, config)
    model = load_detector(args.weights, config.perception, config.features)
    test = load_samples(dataset, split.test, config.perception)
    results = evaluate_bounds(model, test)
    print(f"{len(test)} test frames of {args.data}")
    print(f"{'setting':<12} {'AP@0.5':>8} {'AP@0.7':>8} {'L_det':>8}")
    for r in results:
        print(f"{r.setting:<12} {100 * r.ap50:>8.1f} {100 * r.ap70:>8.1f} {r.det_loss:>8.3f}")
    return 0


def _hppo_config(args: argparse.Namespace, seed: int):
    """HPPOConfig of ``--preset``, then ``--entropy-coef``, then every ``--hppo FIELD=VALUE``."""
    import dataclasses

    from racooper_sumo.rl.hppo import HPPOConfig, hppo_preset

    fields = {f.name: f for f in dataclasses.fields(HPPOConfig) if f.name != "seed"}
    values: dict = {"seed": seed, "entropy_coef": args.entropy_coef}
    for item in args.hppo:
        name, sep, text = item.partition("=")
        if not sep or name not in fields:
            raise ValueError(
                f"--hppo {item}: expected FIELD=VALUE with FIELD one of {', '.join(fields)}"
            )
        default = fields[name].default
        try:
            if isinstance(default, tuple):
                values[name] = tuple(int(v) for v in text.split(","))
            else:
                values[name] = type(default)(text)
        except ValueError:
            raise ValueError(f"--hppo {item}: {text!r} is not a {type(default).__name__}") from None
    return hppo_preset(args.preset, **values)


def _cmd_train(args: argparse.Namespace) -> int:
    from racooper_sumo.rl.train import DEFAULT_FLAT_POLICY, DEFAULT_POLICY, train_racooper

    config = _sim_config(args)
    hppo = _hppo_config(args, config.seed)
    dataset, split, _ = _load_split(args, config)
    if args.algo == "flat_ppo":
        from racooper_sumo.rl.flat_ppo import train_flat_ppo

        out = args.out or DEFAULT_FLAT_POLICY
        print(f"training flat PPO for {args.episodes} episodes on {len(split.train)} frames")
        train_flat_ppo(
            config,
            args.data,
            split.train,
            args.episodes,
            out,
            num_envs=args.envs,
            detector_path=args.weights,
            entropy_coef=args.entropy_coef,
        )
        print(f"wrote {out}")
        return 0
    out = args.out or DEFAULT_POLICY
    print(
        f"training HPPO for {args.episodes} episodes on {len(split.train)} frames of {args.data} "
        f"({config.channel.bandwidth_hz / 1e6:g} MHz, {args.envs} envs), validating on "
        f"{len(split.val)} frames every {args.val_every} episodes"
    )
    train_racooper(
        config,
        args.data,
        split.train,
        split.val,
        args.episodes,
        out,
        args.log_dir,
        num_envs=args.envs,
        val_every=args.val_every,
        hppo=hppo,
        resume=args.resume,
        detector_path=args.weights,
    )
    print(f"wrote {out}; logs in {args.log_dir}")
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from racooper_sumo import experiments as ex
    from racooper_sumo.io import write_csv_atomic

    _check_net(args.net)
    out = args.out
    _resolve_data_arguments(args)
    data = _experiment_data(args)
    if args.name == "convergence":
        logs = args.log_dir or [Path("runs/hppo")]
        png = ex.plot_convergence([d / "validation.csv" for d in logs], out)
        print(f"wrote {png} and {out / 'convergence.csv'}")
        return 0
    if args.name == "report":
        print(ex.markdown_tables(out), end="")
        return 0
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if args.name in ("case_study", "all"):
        config = load_config(None)
        if args.quick:
            warmup = ex.QUICK_WARMUP_SHARE * config.traffic.warmup_s
            config = with_overrides(config, {"traffic": {"warmup_s": warmup}})
        for png in ex.case_study(config, args.net, out, methods):
            print(f"wrote {png}")
        if args.name == "case_study":
            return 0
    available = ex.experiments(args.quick)
    names = list(available) if args.name == "all" else [args.name]
    seeds = list(range(args.seeds if args.seeds else (1 if args.quick else 3)))
    episodes = args.episodes if args.episodes else (3 if args.quick else 60)
    for name in names:
        experiment = available[name]
        if data is not None:
            experiment = ex.on_data(experiment, data)
            name = experiment.name
        path = ex.run_sweep(
            experiment,
            out,
            seeds,
            episodes,
            methods,
            args.net,
            workers=args.workers,
            backend=args.backend,
            quick_warmup=args.quick,
            data=data,
        )
        table = ex.confidence_table(path)
        write_csv_atomic(table, out / f"{name}_summary.csv")
        paired = ex.paired_table(path)
        write_csv_atomic(paired, out / f"{name}_paired.csv")
        if not paired.empty:
            ex.plot_paired(experiment, paired, out / f"{name}_paired.png")
        png = ex.plot_sweep(experiment, table, out / f"{name}.png")
        shown = ["x", "method", "seeds", *[m for m in experiment.metrics if m in table]]
        print(table[shown].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        print(f"wrote {path}, {out / f'{name}_summary.csv'}, {out / f'{name}_paired.csv'}, {png}")
    return 0


def _experiment_data(args: argparse.Namespace):
    """`experiments.DataFrames` of ``experiment --data``, None for a live sweep."""
    from racooper_sumo import experiments as ex

    if args.data is None:
        return None
    if args.name not in ex.DATA_EXPERIMENTS:
        raise UsageError(
            f"experiment {args.name} cannot run on recorded frames; with --data: "
            f"{', '.join(ex.DATA_EXPERIMENTS)}"
        )
    if not args.data.is_dir():
        raise UsageError(
            f"--data {args.data}: not a folder; pass a recording (`racooper-sumo record`) or a "
            "V2X-Sim 2.0 copy"
        )
    from racooper_sumo.perception.datasets import V2XSimDataset
    from racooper_sumo.recorded import split_frames

    # Refuse a bad root or split here, in one line, before any worker starts.
    split_frames(V2XSimDataset(args.data), args.split, args.val_frames, args.test_frames)
    frames = args.episodes if args.episodes else (3 if args.quick else None)
    return ex.DataFrames(str(args.data), args.split, args.val_frames, args.test_frames, frames)


def _cmd_bench(args: argparse.Namespace) -> int:
    from racooper_sumo.bench import run_benchmarks

    config = _sim_config(args)
    _check_net(args.net)
    run_benchmarks(config, args.net, seconds=args.seconds)
    if not args.channel_only:
        import torch

        from racooper_sumo.bench import run_rl_benchmarks

        torch.set_num_threads(args.threads)
        run_rl_benchmarks(config, args.net, args.data)
    return 0


DATA_SPLITS = ("test", "val", "train", "all")
"""``--split`` choices (`racooper_sumo.recorded.SPLITS`, not imported here: it loads torch)."""

DATA_DEFAULTS = {"split": "test", "val_frames": 15, "test_frames": 300}
"""Defaults of the ``--data`` options, as `train` splits (Table II: 15 validation, 300 test)."""


def _add_data_arguments(parser: argparse.ArgumentParser) -> None:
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
        "--val-frames", type=_positive_int, help="validation frames of the split (15)"
    )
    parser.add_argument("--test-frames", type=_positive_int, help="test frames of the split (300)")


def _resolve_data_arguments(args: argparse.Namespace) -> None:
    """Fill the ``--data`` options' defaults, or refuse them without ``--data``."""
    for name, default in DATA_DEFAULTS.items():
        if getattr(args, name) is None:
            setattr(args, name, default)
        elif args.data is None:
            flag = "--" + name.replace("_", "-")
            raise UsageError(f"{flag} chooses frames of --data ROOT; pass --data or drop {flag}")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="racooper-sumo",
        description="RACooper co-simulator: SUMO mobility, V2I channel, resource allocation.",
    )
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    scenario = commands.add_parser("scenario", help="inspect or rebuild a SUMO scenario")
    scenario_commands = scenario.add_subparsers(dest="scenario_command", required=True)
    info = scenario_commands.add_parser("info", help="junction, lanes, buildings, RSU position")
    info.add_argument("--net", type=Path, default=BUNDLED_NET, help="SUMO .net.xml")
    info.set_defaults(func=_cmd_scenario_info)
    build = scenario_commands.add_parser(
        "build", help="rebuild a .net.xml from .nod.xml/.edg.xml sources with netconvert"
    )
    build.add_argument(
        "--sources", type=Path, default=BUNDLED_NET.parent, help="folder with the sources"
    )
    build.add_argument("--out", type=Path, help="output .net.xml (default: beside the sources)")
    build.set_defaults(func=_cmd_scenario_build)

    run = commands.add_parser(
        "run", help="live SUMO periods (or recorded frames) through every allocation method"
    )
    _add_sim_arguments(run)
    run.add_argument(
        "--episodes",
        type=_positive_int,
        help=f"periods (default {LIVE_EPISODES}; with --data: the first N frames, default all)",
    )
    run.add_argument(
        "--methods",
        help="comma-separated methods among random, max_rate, max_features, racooper, "
        "flat_ppo, rsu_alone, all_features (default: all whose weights exist)",
    )
    run.add_argument("--policy", type=Path, help="HPPO policy (default: the shipped one)")
    run.add_argument(
        "--gap-s",
        type=_float,
        default=2.0,
        help="simulated seconds between evaluated episodes (default 2; whole SUMO steps)",
    )
    run.add_argument("--flat-policy", type=Path, help="flat PPO policy (default: shipped)")
    run.add_argument("--weights", type=Path, help="detector weights (default: the shipped ones)")
    run.add_argument("--out", type=Path, default=Path("results/run"), help="output folder")
    _add_data_arguments(run)
    run.set_defaults(func=_cmd_run)

    record = commands.add_parser(
        "record", help="record SUMO periods with synthetic LiDAR in the V2X-Sim 2.0 layout"
    )
    _add_sim_arguments(record)
    record.add_argument("--frames", type=_positive_int, required=True, help="frames to record")
    record.add_argument("--out", type=Path, required=True, help="new (or empty) output folder")
    record.add_argument(
        "--scene-frames", type=_positive_int, default=100, help="frames per scene (default 100)"
    )
    record.add_argument(
        "--gap-periods", type=int, default=25, help="SUMO periods between scenes (default 25)"
    )
    record.set_defaults(func=_cmd_record)

    perception = commands.add_parser("perception", help="train or evaluate the BEV detector")
    perception_commands = perception.add_subparsers(dest="perception_command", required=True)
    for name, func, helptext in (
        ("train", _cmd_perception_train, "train the detector on a recording"),
        ("eval", _cmd_perception_eval, "AP of the bounds on the test split"),
    ):
        sub = perception_commands.add_parser(name, help=helptext)
        sub.add_argument("--data", type=Path, required=True, help="recording / V2X-Sim root")
        sub.add_argument("--config", type=Path, help="TOML file overriding configuration fields")
        sub.add_argument("--val-frames", type=int, default=15, help="validation frames (15)")
        sub.add_argument("--test-frames", type=int, default=300, help="test frames (300)")
        sub.set_defaults(func=func)
        if name == "train":
            sub.add_argument("--epochs", type=_positive_int, default=8, help="epochs (default 8)")
            sub.add_argument("--batch-size", type=_positive_int, default=8, help="frames a step")
            sub.add_argument("--lr", type=_float, default=2e-3, help="peak learning rate")
            sub.add_argument("--out", type=Path, help="weights file (default: the shipped one)")
            sub.add_argument("--resume", action="store_true", help="continue a checkpoint")
        else:
            sub.add_argument("--weights", type=Path, help="weights (default: the shipped ones)")

    train = commands.add_parser("train", help="train the RACooper (HPPO) policy on a recording")
    _add_sim_arguments(train)
    train.add_argument("--data", type=Path, required=True, help="recording / V2X-Sim root")
    train.add_argument(
        "--episodes", type=_positive_int, default=20000, help="training episodes (20000)"
    )
    train.add_argument("--envs", type=_positive_int, default=10, help="batched envs (10)")
    train.add_argument(
        "--algo", choices=("hppo", "flat_ppo"), default="hppo", help="learner (default hppo)"
    )
    train.add_argument(
        "--val-every", type=_positive_int, default=100, help="validate every N episodes (100)"
    )
    train.add_argument("--val-frames", type=int, default=15, help="validation frames (15)")
    train.add_argument("--test-frames", type=int, default=300, help="test frames (300)")
    train.add_argument("--out", type=Path, help="policy file (default: the shipped one)")
    train.add_argument("--log-dir", type=Path, default=Path("runs/hppo"), help="logs, state")
    train.add_argument("--resume", action="store_true", help="continue from --log-dir's state")
    train.add_argument("--weights", type=Path, help="detector weights (default: shipped)")
    train.add_argument(
        "--entropy-coef",
        type=_float,
        default=0.01,
        help="entropy bonus weight of each actor (0.01); higher keeps exploring longer",
    )
    train.add_argument(
        "--preset",
        choices=("large_batch", "paper"),
        default="large_batch",
        help="HPPO hyper-parameters: large_batch (shipped policy) or paper (Table II as written)",
    )
    train.add_argument(
        "--hppo",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override an HPPOConfig field, e.g. --hppo gamma=0.9 --hppo update_every_episodes=50",
    )
    train.set_defaults(func=_cmd_train)

    experiment = commands.add_parser("experiment", help="run one of the paper's experiments")
    experiment.add_argument(
        "name",
        choices=(
            "convergence",
            "ap",
            "bandwidth",
            "period",
            "case_study",
            "density",
            "speed",
            "fading",
            "low_bandwidth",
            "all",
            "report",
        ),
    )
    experiment.add_argument("--net", type=Path, default=BUNDLED_NET, help="SUMO .net.xml")
    experiment.add_argument("--quick", action="store_true", help="few points, 1 seed, 3 periods")
    experiment.add_argument("--seeds", type=_positive_int, help="seeds per point (default 3)")
    experiment.add_argument(
        "--episodes",
        type=_positive_int,
        help="periods per point and seed (default 60; with --data: the first N frames, default "
        "all)",
    )
    experiment.add_argument(
        "--methods",
        default="racooper,max_rate,max_features,random,weighted_max_rate,flat_ppo,rsu_alone,"
        "all_features",
        help="methods (those without trained weights are skipped)",
    )
    experiment.add_argument("--workers", type=_positive_int, default=2, help="processes (2)")
    experiment.add_argument("--backend", choices=("local", "ray"), default="local")
    experiment.add_argument("--out", type=Path, default=Path("results/experiments"))
    experiment.add_argument(
        "--log-dir",
        type=Path,
        action="append",
        help="training log folder for convergence, repeatable (default runs/hppo)",
    )
    _add_data_arguments(experiment)
    experiment.set_defaults(func=_cmd_experiment)

    bench = commands.add_parser("bench", help="print throughput figures")
    _add_sim_arguments(bench)
    bench.add_argument(
        "--seconds", type=_float, default=2.0, help="time budget per figure [s] (default 2)"
    )
    bench.add_argument("--data", type=Path, help="recording to time environment steps on")
    bench.add_argument("--threads", type=_positive_int, default=2, help="torch threads (2)")
    bench.add_argument(
        "--channel-only", action="store_true", help="skip the perception and env figures"
    )
    bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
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


if __name__ == "__main__":
    sys.exit(main())
