"""Command line: parse, build the configuration, call library functions, report.

Bad input (a missing file, an out-of-range value, an unknown config key) ends with one line
``racooper-sumo: error: ...`` on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from racooper_sumo.config import (
    REWARD_KINDS,
    ConfigError,
    SimConfig,
    load_config,
    with_overrides,
)
from racooper_sumo.scenario import BUNDLED_NET, ScenarioError


class UsageError(Exception):
    """Wrong command-line usage; the message is the one line the user sees."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, not argparse's usage block
        raise UsageError(f"{message} (see {self.prog} --help)")


def _int_at_least(low: int) -> Callable[[str], int]:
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


_positive_int = _int_at_least(1)
_whole_number = _int_at_least(0)


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


class _OutputFolder:
    """An output folder claimed before any simulation starts.

    Entering creates the folder (and missing parents), proves it writable, and, with ``lock``,
    holds an exclusive lock on a file in it so that two commands never write into one folder
    at once (the second is refused). Leaving removes the lock file, and, when the command
    failed, the folders it created (when empty), so a refused or failed command leaves nothing.
    """

    LOCK_NAME = ".racooper-sumo.lock"

    def __init__(self, path: Path, option: str = "--out", lock: bool = True) -> None:
        self.path, self.option, self.lock = path, option, lock
        self._created: list[Path] = []
        self._handle = None

    def _refuse(self, why: str) -> ValueError:
        return ValueError(f"{self.option} {self.path}: {why}")

    def __enter__(self) -> Path:
        import fcntl
        import tempfile

        path = self.path
        try:
            if path.exists() and not path.is_dir():
                raise self._refuse("exists and is not a folder; pass a folder path")
            probe = path
            while not probe.exists() and probe != probe.parent:
                self._created.append(probe)
                probe = probe.parent
            path.mkdir(parents=True, exist_ok=True)
            fd, name = tempfile.mkstemp(prefix=".write-test-", dir=path)
            os.close(fd)
            os.unlink(name)
            if self.lock:
                self._handle = open(path / self.LOCK_NAME, "a")  # noqa: SIM115 (held open)
        except OSError as exc:
            self._remove_created()
            raise self._refuse(
                f"cannot write there ({exc.strerror or exc}); pass a writable folder"
            ) from None
        except ValueError:
            self._remove_created()
            raise
        if self._handle is not None:
            try:
                fcntl.flock(self._handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                self._handle.close()
                self._handle = None
                raise self._refuse(
                    "another racooper-sumo command is writing into it; wait for it to end or "
                    "pass another folder"
                ) from None
        return path

    def probe(self) -> None:
        """Check the folder could be written now, and leave nothing behind."""
        self.__enter__()
        self._remove_created()

    def __exit__(self, exc_type, exc, traceback) -> None:
        if self._handle is not None:
            (self.path / self.LOCK_NAME).unlink(missing_ok=True)
            self._handle.close()
            self._handle = None
        if exc_type is not None:
            self._remove_created()

    def _remove_created(self) -> None:
        for folder in self._created:  # deepest first
            try:
                folder.rmdir()
            except OSError:
                break


def _check_output_file(path: Path, option: str) -> None:
    """Refuse an output file path that could not be written, leaving nothing behind."""
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a folder; pass a file path")
    _OutputFolder(path.parent, option, lock=False).probe()
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"{option} {path}: not writable; pass a writable file path")


def _whole_sumo_steps(gap_s: float, config: SimConfig) -> float:
    """``--gap-s`` rounded to whole SUMO steps (the period, or ``traffic.sumo_step_ms``), at
    least one: 2 s is 13.3 periods of 150 ms, run as 13 (1.95 s)."""
    if gap_s <= 0:
        raise ValueError(f"--gap-s {gap_s:g}: must be > 0 seconds of simulated time")
    step_ms = config.traffic.sumo_step_ms or config.timing.period_ms
    return max(1, round(gap_s * 1e3 / step_ms)) * step_ms / 1e3


def _add_sim_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--net",
        type=Path,
        default=BUNDLED_NET,
        help="SUMO .net.xml, any net with a junction (default: the bundled four-way "
        "intersection); the RSU stands at the junction with most incoming edges",
    )
    parser.add_argument("--config", type=Path, help="TOML file overriding configuration fields")
    parser.add_argument(
        "--density", type=_float, help="traffic demand per approach [veh/h] (default 600)"
    )
    parser.add_argument(
        "--speed",
        type=_float,
        help="maximum vehicle speed [km/h], > 0 (Table I: up to 25; default 25)",
    )
    parser.add_argument("--bandwidth-mhz", type=_float, help="total bandwidth B [MHz] (default 3)")
    parser.add_argument(
        "--period-ms", type=_positive_int, help="perception period [ms] (default 200)"
    )
    parser.add_argument(
        "--fading", choices=("doppler", "iid"), help="small-scale fading model (default doppler)"
    )
    parser.add_argument(
        "--seed", type=_whole_number, help="seed of every random stream, >= 0 (default 0)"
    )
    _add_rsu_junction(parser)


def _add_rsu_junction(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--rsu-junction",
        metavar="ID",
        help="junction the RSU stands at (default: the one with most incoming edges; "
        "`scenario info` lists them)",
    )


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
    if args.rsu_junction is not None:
        overrides.setdefault("traffic", {})["rsu_junction"] = args.rsu_junction
    if getattr(args, "reward", None) is not None:
        overrides.setdefault("reward", {})["kind"] = args.reward
    return with_overrides(config, overrides)


def _check_net(path: Path, rsu_junction: str | None = None) -> None:
    """Read the net now (a fraction of a second) so a bad one, or a junction it lacks, is
    refused before anything runs."""
    from racooper_sumo.scenario import load_scenario

    if not path.is_file():
        raise ScenarioError(f"--net {path}: not found; pass --net PATH to a SUMO .net.xml")
    load_scenario(path, rsu_junction=rsu_junction or None)


def _cmd_scenario_info(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import load_scenario

    _check_net(args.net)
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

    from racooper_sumo.scenario import candidate_junctions

    candidates = candidate_junctions(sumolib.net.readNet(str(args.net)))
    print(f"candidates    {len(candidates)} junctions with incoming edges (most first):")
    for node in candidates[:20]:
        print(f"  {node.getID():<12} {len(node.getIncoming())} incoming edges")
    print(f"buildings     {len(info.buildings)}")
    for building in info.buildings:
        print(f"  {building.id:<12} height {building.height_m:.1f} m")
    return 0


def _cmd_scenario_build(args: argparse.Namespace) -> int:
    from racooper_sumo.scenario import build_net

    out = args.out or Path("build") / f"{args.sources.resolve().name}.net.xml"
    _check_output_file(out, "--out")
    out = build_net(args.sources, out)
    print(f"wrote {out}")
    return 0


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
    if methods is not None:
        for name in ("racooper", "flat_ppo"):
            if name in methods and name not in learned.factories:
                raise ValueError(
                    f"--methods {name}: no trained policy found; train one with "
                    f"`racooper-sumo train{' --algo flat_ppo' if name == 'flat_ppo' else ''}` "
                    "or pass its file"
                )
    return learned.factories


def _cmd_run(args: argparse.Namespace) -> int:
    config = _sim_config(args)
    _resolve_data_arguments(args)
    frames = None
    if args.data is None:
        _check_net(args.net, config.traffic.rsu_junction)
        gap_s = _whole_sumo_steps(args.gap_s, config)
    else:
        frames = _data_frames(args, config)
    methods = None
    if args.methods is not None:
        methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    with _OutputFolder(args.out) as out:
        from tqdm import tqdm

        from racooper_sumo.io import write_csv_atomic
        from racooper_sumo.perception.detector import load_detector
        from racooper_sumo.rl.evaluate import make_allocators, run_episodes, summarize

        learned = _learned_methods(args, config, methods)
        if methods is None:
            methods = ["random", "max_rate", "max_features", *learned, "rsu_alone", "all_features"]
        make_allocators(methods, learned)
        detector = load_detector(args.weights, config.perception, config.features)
        if frames is not None:
            return _run_data(args, out, config, frames, methods, learned, detector)
        episodes = LIVE_EPISODES if args.episodes is None else args.episodes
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
        write_csv_atomic(result.episodes, out / "episodes.csv")
        write_csv_atomic(summary, out / "summary.csv")
    channel = config.channel
    gap_note = "" if gap_s == args.gap_s else f" (--gap-s {args.gap_s:g} in whole SUMO steps)"
    print(
        f"{episodes} periods of {config.timing.period_ms} ms on {args.net.name}, "
        f"{gap_s:g} s apart{gap_note}: "
        f"{channel.bandwidth_hz / 1e6:g} MHz over {channel.num_rbs} RBs, "
        f"{config.traffic.density_veh_per_h:g} veh/h/approach, "
        f"max {config.traffic.max_speed_kmh:g} km/h, fading {channel.fading_mode}"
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
    write_csv_atomic(result.episodes, out / "episodes.csv")
    write_csv_atomic(summary, out / "summary.csv")
    write_json_atomic(description, out / "data.json")
    _print_summary(summary)
    written = ", ".join(str(args.out / name) for name in ("summary.csv", "episodes.csv"))
    print(f"wrote {written} and {args.out / 'data.json'}")
    return 0


def _cmd_record(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from racooper_sumo.perception.datasets import record

    config = _sim_config(args)
    _check_net(args.net, config.traffic.rsu_junction)
    _OutputFolder(args.out, lock=False).probe()
    if args.out.is_dir() and any(args.out.iterdir()):
        raise ValueError(f"--out {args.out}: exists and is not empty; pass a new folder")
    with tqdm(total=args.frames, desc="frames", unit="frame", disable=None, file=sys.stderr) as bar:

        def progress(state) -> None:
            bar.update(state.frames_done - bar.n)

        out = record(
            config,
            args.net,
            args.frames,
            args.out,
            scene_frames=args.scene_frames,
            progress=progress,
            points=args.points,
        )
    print(f"wrote {args.frames} frames to {out}")
    return 0


def _load_split(args: argparse.Namespace, config: SimConfig):
    from racooper_sumo.perception.datasets import V2XSimDataset
    from racooper_sumo.perception.detector import load_samples, split_by_scene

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


def _cmd_perception_train(args: argparse.Namespace) -> int:
    config = load_config(args.config)
    out = args.out or Path("runs/detector/detector.pt")
    _check_output_file(out, "--out")
    if args.resume and not out.with_suffix(".train_state.pt").is_file():
        raise ValueError(
            f"--resume: no training state {out.with_suffix('.train_state.pt')} to continue; "
            "run without --resume to start fresh, or pass the --out of the run to continue"
        )
    if args.init is not None and not args.init.is_file():
        raise ValueError(f"--init {args.init}: not found; pass an existing detector file")
    from racooper_sumo.perception.detector import train_detector, warm_start
    from racooper_sumo.perception.model import BevDetector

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
    if args.init is not None and not args.resume:
        copied = warm_start(model, args.init)
        print(f"--init {args.init}: {len(copied)} tensors of matching shape copied")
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
    config = _sim_config(args)
    hppo = _hppo_config(args, config.seed)
    log_dir = args.log_dir or Path("runs") / args.algo
    out = args.out or log_dir / ("flat_ppo.zip" if args.algo == "flat_ppo" else "racooper_hppo.pt")
    if args.episodes < args.envs:
        raise ValueError(
            f"--episodes {args.episodes} with --envs {args.envs}: the envs' episodes end "
            f"together, so at least {args.envs} are trained; pass --episodes >= {args.envs} "
            "or fewer --envs"
        )
    if args.algo == "flat_ppo" and args.resume:
        raise ValueError("--resume: flat PPO training cannot resume; drop --resume")
    if args.resume and not (log_dir / "training_state.pt").is_file():
        raise ValueError(
            f"--resume: no training state {log_dir / 'training_state.pt'} to continue; run "
            "without --resume to start fresh, or pass the --log-dir of the run to continue"
        )
    _check_output_file(out, "--out")
    if not args.data.is_dir():
        raise ValueError(f"--data {args.data}: not a folder; pass a recording or V2X-Sim root")
    from racooper_sumo.rl.train import train_racooper

    dataset, split, _ = _load_split(args, config)
    if args.algo == "flat_ppo":
        from racooper_sumo.rl.flat_ppo import train_flat_ppo

        print(f"training flat PPO for {args.episodes} episodes on {len(split.train)} frames")
        model = train_flat_ppo(
            config,
            args.data,
            split.train,
            args.episodes,
            out,
            num_envs=args.envs,
            detector_path=args.weights,
            entropy_coef=args.entropy_coef,
        )
        trained = model.num_timesteps // config.timing.steps_per_period
        print(f"trained {trained} episodes (whole rollouts); wrote {out}")
        return 0
    print(
        f"training HPPO for {args.episodes} episodes on {len(split.train)} frames of {args.data} "
        f"({config.channel.bandwidth_hz / 1e6:g} MHz, {args.envs} envs, reward "
        f"{config.reward.kind}), validating on "
        f"{len(split.val)} frames every {args.val_every} episodes"
    )
    agent = train_racooper(
        config,
        args.data,
        split.train,
        split.val,
        args.episodes,
        out,
        log_dir,
        num_envs=args.envs,
        val_every=args.val_every,
        hppo=hppo,
        resume=args.resume,
        detector_path=args.weights,
    )
    print(f"trained {agent.episodes_done} episodes; wrote {out}; logs in {log_dir}")
    return 0


def _cmd_policy_inspect(args: argparse.Namespace) -> int:
    """``policy inspect``: what an HPPO policy does with the states it visits itself."""
    config = load_config(args.config)
    if args.seed is not None:
        config = with_overrides(config, {"seed": args.seed})
    _resolve_data_arguments(args)
    if not args.policy.is_file():
        raise ValueError(f"--policy {args.policy}: not found; pass a file written by `train`")
    if args.data is not None and not args.data.is_dir():
        raise ValueError(f"--data {args.data}: not a folder; pass a recording or V2X-Sim root")
    if args.out is not None:
        _check_output_file(args.out, "--out")
    from racooper_sumo.rl.inspection import inspect_policy, policy_states
    from racooper_sumo.rl.policies import check_spec, load_hppo_policy

    try:
        agent, spec = load_hppo_policy(args.policy)
        check_spec(
            spec, config.channel, str(args.policy), "pass a --config with its M, K and levels"
        )
    except ValueError as exc:
        raise ValueError(f"--policy {exc}") from None
    source, indices, where = "live", None, f"live SUMO on {BUNDLED_NET.name}"
    if args.data is not None:
        from racooper_sumo.perception.datasets import V2XSimDataset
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


def _cmd_experiment(args: argparse.Namespace) -> int:
    _check_net(args.net, args.rsu_junction)
    if args.name == "report":
        return _run_experiment(args)
    with _OutputFolder(args.out):
        return _run_experiment(args)


def _run_experiment(args: argparse.Namespace) -> int:
    from racooper_sumo import experiments as ex
    from racooper_sumo.io import write_csv_atomic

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
    if args.name == "regime":
        return _experiment_regime(args, out)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    policies = _named_policies(args.policy or [])
    methods += [name for name in policies if name not in methods]
    reference = args.reference or "racooper"
    if args.reference is not None and args.reference not in methods:
        raise UsageError(
            f"--reference {args.reference}: not among the methods ({', '.join(methods)}); "
            "pass one of them, or add it to --methods or as --policy NAME=FILE"
        )
    if args.name in ("case_study", "all"):
        config = load_config(None)
        if args.rsu_junction:
            config = with_overrides(config, {"traffic": {"rsu_junction": args.rsu_junction}})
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
        experiment = _chosen_points(available[name], args.x)
        if args.rsu_junction:
            experiment = experiment._replace(
                points=[
                    point._replace(overrides=_with_rsu_junction(point.overrides, args.rsu_junction))
                    for point in experiment.points
                ]
            )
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
            policies=policies,
        )
        table = ex.confidence_table(path)
        write_csv_atomic(table, out / f"{name}_summary.csv")
        paired = ex.paired_table(path, reference)
        write_csv_atomic(paired, out / f"{name}_paired.csv")
        if not paired.empty:
            ex.plot_forest(paired, out / f"{name}_forest.png", experiment.description)
            if paired["x"].nunique() > 1:
                ex.plot_paired(experiment, paired, out / f"{name}_paired.png")
        png = ex.plot_sweep(experiment, table, out / f"{name}.png")
        shown = ["x", "method", "seeds", *[m for m in experiment.metrics if m in table]]
        print(table[shown].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
        print(f"wrote {path}, {out / f'{name}_summary.csv'}, {out / f'{name}_paired.csv'}, {png}")
    return 0


def _chosen_points(experiment, chosen: str | None):
    """``experiment`` with only the points whose x is in ``--x A,B`` (all without it)."""
    if chosen is None:
        return experiment
    known = {_point_key(point.x): point for point in experiment.points}
    keys = []
    for value in (value.strip() for value in chosen.split(",")):
        if not value:
            continue
        if _point_key(value) not in known:
            raise UsageError(
                f"--x {value}: not a point of experiment {experiment.name}; its points: "
                f"{', '.join(str(point.x) for point in experiment.points)}"
            )
        keys.append(_point_key(value))
    return experiment._replace(points=[known[key] for key in dict.fromkeys(keys)])


def _point_key(x: object) -> float | str:
    """A sweep point's x as --x compares it: a number by value (2.5 = 2.50), else its text."""
    try:
        return float(x)
    except ValueError:
        return str(x)


def _named_policies(items: list[str]) -> dict[str, str]:
    """``--policy NAME=FILE`` options as {name: file}: each an HPPO policy run as method NAME."""
    from racooper_sumo.rl.allocators import BASELINES
    from racooper_sumo.rl.evaluate import BOUNDS
    from racooper_sumo.rl.policies import FlatPPOAllocator, RACooperAllocator, load_hppo_policy

    reserved = {*BASELINES, *BOUNDS, RACooperAllocator.name, FlatPPOAllocator.name}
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


def _experiment_regime(args: argparse.Namespace, out: Path) -> int:
    """`experiment regime`: the delivery regime's tables (CSV), figure (PNG) and summary."""
    from racooper_sumo import experiments as ex
    from racooper_sumo import regime
    from racooper_sumo.io import write_csv_atomic, write_text_atomic

    if args.data is not None:
        raise ValueError(
            "experiment regime --data: the regime is measured on live scenes; drop --data "
            "(run --data evaluates the methods on recorded frames)"
        )
    config = load_config(args.config)
    if args.rsu_junction:
        config = with_overrides(config, {"traffic": {"rsu_junction": args.rsu_junction}})
    if args.weights is not None and not Path(args.weights).is_file():
        raise ValueError(f"--weights {args.weights}: not found; pass an existing detector file")
    seeds = list(range(args.seeds if args.seeds else (1 if args.quick else 3)))
    episodes = args.episodes if args.episodes else (3 if args.quick else 60)
    if args.quick:
        warmup = ex.QUICK_WARMUP_SHARE * config.traffic.warmup_s
        config = with_overrides(config, {"traffic": {"warmup_s": warmup}})
    tables = regime.run_regime(config, args.net, args.weights, seeds, episodes, args.workers)
    for name, table in tables.items():
        write_csv_atomic(table, out / f"regime_{name}.csv")
    png = regime.plot_regime(tables, out / "regime.png")
    lines = regime.summary_lines(tables)
    summary = write_text_atomic("\n".join(lines) + "\n", out / "regime_summary.txt")
    print("\n".join(lines))
    print(f"wrote {png}, {summary} and regime_*.csv in {out}")
    return 0


def _with_rsu_junction(overrides: dict, junction: str) -> dict:
    traffic = {**overrides.get("traffic", {}), "rsu_junction": junction}
    return {**overrides, "traffic": traffic}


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
    _check_net(args.net, config.traffic.rsu_junction)
    if args.data is not None and not args.data.is_dir():
        raise ValueError(f"--data {args.data}: not a folder; pass a recording or leave it out")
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
    _add_rsu_junction(info)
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
        help="comma-separated methods among random, max_rate, max_features, "
        "weighted_max_rate, racooper, flat_ppo, rsu_alone, all_features (default: all but "
        "weighted_max_rate, the learned ones where their shipped weights fit the configuration)",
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
        "--points",
        action="store_true",
        help="also write every LiDAR cloud (sweeps/*.pcd.bin, a full V2X-Sim copy, about 20x "
        "the size); by default only the tables and each scene's packed voxels",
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
        sub.add_argument(
            "--val-frames", type=_whole_number, default=15, help="validation frames (15)"
        )
        sub.add_argument("--test-frames", type=_whole_number, default=300, help="test frames (300)")
        sub.set_defaults(func=func)
        if name == "train":
            sub.add_argument("--epochs", type=_positive_int, default=8, help="epochs (default 8)")
            sub.add_argument("--batch-size", type=_positive_int, default=8, help="frames a step")
            sub.add_argument("--lr", type=_float, default=2e-3, help="peak learning rate")
            sub.add_argument(
                "--out",
                type=Path,
                help="weights file (default runs/detector/detector.pt); `--weights FILE` uses it",
            )
            sub.add_argument("--resume", action="store_true", help="continue a checkpoint")
            sub.add_argument(
                "--init",
                type=Path,
                help="start from the tensors of these detector weights whose shapes match",
            )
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
    train.add_argument(
        "--val-frames", type=_whole_number, default=15, help="validation frames (15)"
    )
    train.add_argument("--test-frames", type=_whole_number, default=300, help="test frames (300)")
    train.add_argument(
        "--out",
        type=Path,
        help="policy file (default: racooper_hppo.pt or flat_ppo.zip in --log-dir); "
        "`run --policy FILE` uses it",
    )
    train.add_argument(
        "--log-dir", type=Path, help="logs and training state (default runs/hppo or runs/flat_ppo)"
    )
    train.add_argument("--resume", action="store_true", help="continue from --log-dir's state")
    train.add_argument("--weights", type=Path, help="detector weights (default: shipped)")
    train.add_argument(
        "--entropy-coef",
        type=_float,
        default=0.01,
        help="entropy bonus weight of each actor (0.01); higher keeps exploring longer",
    )
    train.add_argument(
        "--reward",
        choices=REWARD_KINDS,
        help="reward of a step (reward.kind): paper (Eq. 21, default), normalised, value_rate "
        "or det_drop (see README, 'Reward variants')",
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
    inspect.add_argument(
        "--states", type=_positive_int, default=200, help="states to collect (200)"
    )
    inspect.add_argument("--config", type=Path, help="TOML file overriding configuration fields")
    inspect.add_argument("--weights", type=Path, help="detector weights (default: shipped)")
    inspect.add_argument(
        "--seed", type=_whole_number, help="seed of the env and the permutations (default 0)"
    )
    inspect.add_argument("--out", type=Path, help="also write the figures to this CSV file")
    _add_data_arguments(inspect)
    inspect.set_defaults(func=_cmd_policy_inspect)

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
            "regime",
            "all",
            "report",
        ),
    )
    experiment.add_argument(
        "--config", type=Path, help="TOML file overriding configuration fields (regime only)"
    )
    experiment.add_argument(
        "--weights", type=Path, help="detector weights (regime only; default: the shipped ones)"
    )
    experiment.add_argument("--net", type=Path, default=BUNDLED_NET, help="SUMO .net.xml")
    _add_rsu_junction(experiment)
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
    experiment.add_argument(
        "--x",
        metavar="A,B",
        help="run only these points of the sweep, e.g. bandwidth --x 2.5,3.5 or period --x 100",
    )
    experiment.add_argument(
        "--policy",
        action="append",
        metavar="NAME=FILE",
        help="also run the HPPO policy FILE as method NAME (repeatable)",
    )
    experiment.add_argument(
        "--reference",
        help="method the paired tables and the forest plot subtract the others from "
        "(default racooper)",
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


if __name__ == "__main__":
    sys.exit(main())
