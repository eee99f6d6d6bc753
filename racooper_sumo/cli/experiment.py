"""``experiment NAME``: one of the paper's sweeps, the regime, the convergence plot or the
report."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import (
    UsageError,
    add_data_arguments,
    add_rsu_junction,
    add_task_argument,
    backend_of,
    check_net,
    named_policies,
    positive_int,
    resolve_data_arguments,
    task_of,
    whole_number,
)
from racooper_sumo.cli.options import Reads, reads, refuse_unread
from racooper_sumo.cli.output import OutputFolder
from racooper_sumo.config import with_overrides
from racooper_sumo.protocol import CROWDING_SEEDS, MAP_SEEDS
from racooper_sumo.tasks import DEFAULT_TASK, Task, load_task

CITY_SWEEPS = ("ap", "bandwidth", "period", "density", "speed", "fading", "low_bandwidth")
"""The sweeps that run a city (``--rsu-junction all`` or a list) on its live SUMO run."""

SWEEP_OPTIONS = (
    "config task net rsu_junction quick seeds episodes methods x policy reference first_seed "
    "workers backend ray_address out"
)
"""What every sweep of `experiments.experiments` reads (``--data`` and its split options too
where it can run on recorded frames, `experiments.DATA_EXPERIMENTS`)."""

EXPERIMENT_READS = {
    "convergence": reads(
        "experiment convergence", "log_dir out", "it plots earlier training runs' logs",
        refused="weights",
    ),
    "report": reads(
        "experiment report", "out", "it prints the tables earlier experiments wrote to --out",
        refused="weights",
    ),
    "regime": reads(
        "experiment regime",
        "config task net rsu_junction weights quick seeds episodes workers out",
        "it measures the delivery regime with its own methods on seeds 0 .. --seeds - 1",
        refused="data first_seed",
    ),
    "regime-map": reads(
        "experiment regime-map",
        "net weights first_seed quick seeds episodes workers out",
        "it maps every scene lever, rate model and bandwidth itself, with its own methods",
        refused="data config task",
    ),
    "case_study": reads(
        "experiment case_study",
        "config task net rsu_junction quick methods policy out",
        "it plays one period, at the configuration's seed",
        refused="weights data",
    ),
    "crowding": reads(
        "experiment crowding",
        "config task net rsu_junction quick seeds episodes methods x policy first_seed workers "
        "backend ray_address out",
        "it sweeps the link slots M x bandwidth x period against each point's best heuristic, "
        "with the shipped detector",
        refused="data reference",
    ),
    "all": reads(
        "experiment all",
        "config task net rsu_junction quick seeds episodes methods policy reference first_seed "
        "workers backend ray_address out",
        "it runs case_study and every sweep on all of its points",
        refused="weights data",
    ),
}  # fmt: skip
"""The options each experiment other than a sweep reads (`experiment_reads`)."""


def experiment_reads(name: str) -> Reads:
    """The options ``experiment name`` reads (`cli.options`): its own, or a sweep's."""
    from racooper_sumo.experiments import DATA_EXPERIMENTS, experiments

    if name in EXPERIMENT_READS:
        return EXPERIMENT_READS[name]
    if name not in experiments():
        raise KeyError(f"experiment {name}: declare the options it reads in EXPERIMENT_READS")
    if name in DATA_EXPERIMENTS:
        return reads(f"experiment {name}", SWEEP_OPTIONS + " data split val_frames test_frames",
                     refused="weights")  # fmt: skip
    return reads(f"experiment {name}", SWEEP_OPTIONS, refused="weights data")


def _cmd_experiment(args: argparse.Namespace) -> int:
    from racooper_sumo.experiments import experiments
    from racooper_sumo.scenario import names_city

    family = [experiment_reads(name) for name in (*EXPERIMENT_READS, *experiments())]
    refuse_unread(args, experiment_reads(args.name), family)
    _apply_task(args)
    spec = args.rsu_junction
    if names_city(spec):
        from racooper_sumo.cli.arguments import check_net_rsus

        if args.name not in CITY_SWEEPS or args.data is not None:
            raise UsageError(
                f"--rsu-junction {spec}: a city runs the live sweeps ({', '.join(CITY_SWEEPS)}), "
                "not experiment "
                + (f"{args.name}" if args.data is None else "--data")
                + "; pass one junction id"
            )
        check_net_rsus(args.net, spec)
    else:
        check_net(args.net, args.rsu_junction)
    if args.name == "report":
        return _run_experiment(args)
    with OutputFolder(args.out):
        return _run_experiment(args)


def _run_experiment(args: argparse.Namespace) -> int:
    from racooper_sumo import experiments as ex
    from racooper_sumo.io import write_csv_atomic

    out = args.out
    if args.methods is None:  # each experiment's own default
        args.methods = _default_methods(args.name)
    resolve_data_arguments(args)
    data = _experiment_data(args)
    if args.name in ("convergence", "report") and args.weights is not None:
        raise UsageError(
            f"--weights {args.weights}: experiment {args.name} reads what earlier runs wrote and "
            "runs no detector; drop --weights"
        )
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
    if args.name == "regime-map":
        return _experiment_regime_map(args, out)
    if args.name == "crowding":
        return _experiment_crowding(args, out)
    from racooper_sumo.rl.plugins import parse_methods

    policies = named_policies(args.policy or [])
    # Plug-ins resolved and tried once here (a bad one refused before any point runs); the
    # sweep sends their specs, text, to the processes that run the points.
    config = _task(args).config(args.config)
    specs = parse_methods(args.methods, config, reserved=policies)
    added = [name for name in policies if name not in [s.name for s in specs]]
    names, methods = [s.name for s in specs] + added, [s.spec for s in specs] + added
    reference = args.reference or "racooper"
    if args.reference is not None and args.reference not in names:
        raise UsageError(
            f"--reference {args.reference}: not among the methods ({', '.join(names)}); "
            "pass one of them, or add it to --methods or as --policy NAME=FILE"
        )
    base = _task(args).base_overrides(args.config)
    backend = backend_of(args)
    if args.weights is not None:
        raise UsageError(
            f"--weights {args.weights}: the sweeps run the shipped detector; drop --weights "
            "(experiment regime takes it)"
        )
    # `ap` runs at the configured bandwidth (the task's under --config; 3 MHz in default).
    available = ex.experiments(args.quick, config.channel.bandwidth_hz / 1e6)
    chosen = {"case_study": [], "all": list(available.values())}.get(
        args.name, [available.get(args.name)]
    )
    _check_points(args, base, methods, [_chosen_points(e, args.x) for e in chosen])
    if args.name in ("case_study", "all"):
        if args.rsu_junction:
            config = with_overrides(config, {"traffic": {"rsu_junction": args.rsu_junction}})
        if args.quick:
            warmup = ex.QUICK_WARMUP_SHARE * config.traffic.warmup_s
            config = with_overrides(config, {"traffic": {"warmup_s": warmup}})
        for png in ex.case_study(config, args.net, out, methods, policies):
            print(f"wrote {png}")
        if args.name == "case_study":
            return 0
    names = list(available) if args.name == "all" else [args.name]
    first = args.first_seed or 0
    seeds = list(range(first, first + (args.seeds if args.seeds else (1 if args.quick else 3))))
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
            backend=backend,
            quick_warmup=args.quick,
            data=data,
            policies=policies,
            base_overrides=base,
            ray_address=args.ray_address,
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


def _check_points(args: argparse.Namespace, base: dict, methods: list[str], sweeps) -> None:
    """The configuration of every point of ``sweeps`` (`experiments.Experiment`) warned about
    where beyond its models' ranges, and refused where the workers' periods cannot fit this
    machine's memory, before any point runs."""
    from racooper_sumo import memory
    from racooper_sumo.cli.arguments import check_net_rsus
    from racooper_sumo.cli.checks import check_memory, warn_ranges
    from racooper_sumo.config import SimConfig
    from racooper_sumo.scenario import names_city

    start = with_overrides(SimConfig(), base)  # case_study's, and every point's base
    points = [point for sweep in sweeps for point in sweep.points]
    configs = [with_overrides(start, point.overrides) for point in points] or [start]
    warn_ranges(configs, args)
    rsus = len(check_net_rsus(args.net, args.rsu_junction)) if names_city(args.rsu_junction) else 1
    envs, workers = memory.period_envs(methods) * rsus, args.workers
    what = f"experiment {args.name} ({workers} workers of {envs} period envs)"
    for config in configs:
        check_memory(
            config, what, envs=envs * workers, frames=rsus * workers, processes=workers,
            oracle=memory.runs_oracle(methods),
        )  # fmt: skip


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


SWEEP_METHODS = (
    "racooper,max_rate,max_features,random,weighted_max_rate,flat_ppo,rsu_alone,all_features"
)
"""The sweeps' default ``--methods``."""

CROWDING_EPISODES = 10
"""Live periods a seed of ``experiment crowding`` (docs/results.md, the rule of task crowded)."""


def _default_methods(name: str) -> str:
    """``--methods`` where it is not given: the crowding sweep's own (every baseline, both
    yardsticks and both bounds), else `SWEEP_METHODS`."""
    from racooper_sumo import crowding

    return ",".join(crowding.METHODS) if name == "crowding" else SWEEP_METHODS


def _experiment_crowding(args: argparse.Namespace, out: Path) -> int:
    """`experiment crowding`: every method at M link slots x bandwidth x period on the
    crowding seeds (`protocol.CROWDING_SEEDS`, `CROWDING_EPISODES` periods each); each point's
    lead of the yardstick over the best heuristic, and the point the committed rule chooses
    for task crowded (`crowding.choose`)."""
    import pandas as pd

    from racooper_sumo import crowding
    from racooper_sumo import experiments as ex
    from racooper_sumo.io import write_csv_atomic, write_text_atomic

    if args.reference is not None:
        raise UsageError(
            f"experiment crowding --reference {args.reference}: its paired table subtracts "
            "each point's best heuristic, the rule's reference; drop --reference"
        )
    policies = named_policies(args.policy or [])
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    methods += [name for name in policies if name not in methods]
    experiment = _chosen_points(ex.crowding_experiment(args.quick), args.x)
    _check_points(args, _task(args).base_overrides(args.config), methods, [experiment])
    if args.rsu_junction:
        experiment = experiment._replace(
            points=[
                point._replace(overrides=_with_rsu_junction(point.overrides, args.rsu_junction))
                for point in experiment.points
            ]
        )
    first = CROWDING_SEEDS[0] if args.first_seed is None else args.first_seed
    count = args.seeds or (1 if args.quick else len(CROWDING_SEEDS))
    if not methods:
        raise UsageError("--methods: no method given; e.g. --methods max_value,oracle")
    # The look-ahead last, once every other method has run everywhere (docs/crowding.md).
    late = [m for m in methods if m in crowding.LATE_METHODS]
    for phase in ([m for m in methods if m not in late], late):
        if not phase:
            continue
        path = ex.run_sweep(
            experiment,
            out,
            list(range(first, first + count)),
            args.episodes or (2 if args.quick else CROWDING_EPISODES),
            phase,
            args.net,
            workers=args.workers,
            backend=backend_of(args),
            quick_warmup=args.quick,
            on_point=lambda line: print(line, flush=True),
            policies=policies,
            base_overrides=_task(args).base_overrides(args.config),
            ray_address=args.ray_address,
        )
    frame = pd.read_csv(path)
    write_csv_atomic(ex.confidence_table(path), out / "crowding_summary.csv")
    write_csv_atomic(crowding.paired_against_best(frame), out / "crowding_paired.csv")
    leads = crowding.leads(frame)
    write_csv_atomic(leads, out / "crowding_leads.csv")
    write_text_atomic(crowding.leads_markdown(leads), out / "crowding_leads.md")
    png = crowding.plot(frame, out / "crowding.png")
    lines = crowding.summary_lines(leads)
    summary = write_text_atomic("\n".join(lines) + "\n", out / "crowding_choice.txt")
    written = [path.name, "crowding_summary.csv", "crowding_paired.csv", "crowding_leads.csv",
               "crowding_leads.md", png.name, summary.name]  # fmt: skip
    if not leads.empty:  # the task file of the rule's choice (racooper_sumo/tasks/crowded.toml)
        task = crowding.task_toml(crowding.choose(leads))
        written.append(write_text_atomic(task, out / "crowding_task.toml").name)
    print("\n".join(lines))
    print(f"wrote {', '.join(written)} in {out}")
    return 0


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
    config = _task(args).config(args.config)
    if args.rsu_junction:
        config = with_overrides(config, {"traffic": {"rsu_junction": args.rsu_junction}})
    if args.weights is not None and not Path(args.weights).is_file():
        raise ValueError(f"--weights {args.weights}: not found; pass an existing detector file")
    seeds = list(range(args.seeds if args.seeds else (1 if args.quick else 3)))
    episodes = args.episodes if args.episodes else (3 if args.quick else 60)
    if args.first_seed is not None:
        raise UsageError(
            "--first-seed: experiment regime uses seeds 0 .. --seeds - 1; drop --first-seed"
        )
    if args.quick:
        warmup = ex.QUICK_WARMUP_SHARE * config.traffic.warmup_s
        config = with_overrides(config, {"traffic": {"warmup_s": warmup}})
    _check_regime(args, config)
    tables = regime.run_regime(config, args.net, args.weights, seeds, episodes, args.workers)
    for name, table in tables.items():
        write_csv_atomic(table, out / f"regime_{name}.csv")
    png = regime.plot_regime(tables, out / "regime.png")
    lines = regime.summary_lines(tables)
    summary = write_text_atomic("\n".join(lines) + "\n", out / "regime_summary.txt")
    print("\n".join(lines))
    print(f"wrote {png}, {summary} and regime_*.csv in {out}")
    return 0


def _check_regime(args: argparse.Namespace, config) -> None:
    """`experiment regime`'s configuration: its ranges warned about, its memory checked."""
    from racooper_sumo import memory
    from racooper_sumo.cli.checks import check_memory, warn_ranges
    from racooper_sumo.regime import REGIME_METHODS

    warn_ranges([config], args)
    envs = memory.period_envs(REGIME_METHODS)
    check_memory(
        config, f"experiment regime ({args.workers} workers of {envs} period envs)",
        envs=envs * args.workers, frames=args.workers, processes=args.workers, oracle=True,
    )  # fmt: skip


def _experiment_regime_map(args: argparse.Namespace, out: Path) -> int:
    """`experiment regime-map`: the map of scene levers x rate model x bandwidth, the rule's
    verdict on every candidate, and the default it chooses."""
    from racooper_sumo import regime_map
    from racooper_sumo.io import write_csv_atomic, write_text_atomic

    if args.data is not None:
        raise UsageError(
            "experiment regime-map --data: the map is measured on live scenes; drop --data"
        )
    if args.config is not None or args.task is not None:
        flag = "--config" if args.config is not None else "--task"
        raise UsageError(
            f"experiment regime-map {flag}: the map sets every lever itself "
            f"(regime_map.LEVERS); drop {flag}"
        )
    if args.weights is not None and not Path(args.weights).is_file():
        raise UsageError(f"--weights {args.weights}: not found; pass an existing detector file")
    first = MAP_SEEDS[0] if args.first_seed is None else args.first_seed
    seeds = list(range(first, first + (args.seeds or (1 if args.quick else len(MAP_SEEDS)))))
    episodes = args.episodes or (1 if args.quick else 4)
    result = regime_map.run_map(
        args.net, args.weights, seeds, episodes, out, workers=args.workers,
        log=lambda line: print(line, flush=True),
    )  # fmt: skip
    for name, table in result.items():
        write_csv_atomic(table, out / f"regime_map_{name}.csv")
    png = regime_map.plot_map(result, out / "regime_map.png")
    lines = regime_map.summary_lines(result)
    summary = write_text_atomic("\n".join(lines) + "\n", out / "regime_map_summary.txt")
    print("\n".join(lines))
    print(f"wrote {png}, {summary} and regime_map_*.csv in {out}")
    return 0


def _task(args: argparse.Namespace) -> Task:
    """The task of ``--task`` (default: `default`)."""
    return task_of(args) or load_task(DEFAULT_TASK)


def _apply_task(args: argparse.Namespace) -> None:
    """The task's net and RSU junction where ``--net`` and ``--rsu-junction`` are not given
    (its overrides are the sweep's base, under --config: `_task`)."""
    task = _task(args)
    if args.net is None:
        args.net = task.net
    if args.rsu_junction is None:
        args.rsu_junction = task.rsu_junction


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
    from racooper_sumo.perception.v2xsim import V2XSimDataset
    from racooper_sumo.recorded import split_frames

    # Refuse a bad root or split here, in one line, before any worker starts.
    split_frames(V2XSimDataset(args.data), args.split, args.val_frames, args.test_frames)
    frames = args.episodes if args.episodes else (3 if args.quick else None)
    return ex.DataFrames(str(args.data), args.split, args.val_frames, args.test_frames, frames)


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``experiment`` to the subcommands."""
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
            "regime-map",
            "crowding",
            "all",
            "report",
        ),
    )
    experiment.add_argument(
        "--config",
        type=Path,
        help="TOML file overriding configuration fields, under each sweep point's own",
    )
    experiment.add_argument(
        "--weights", type=Path, help="detector weights (regime only; default: the shipped ones)"
    )
    experiment.add_argument(
        "--net", type=Path, help="SUMO .net.xml (default: the task's, the bundled intersection)"
    )
    add_task_argument(experiment)
    add_rsu_junction(experiment, many=True)
    experiment.add_argument("--quick", action="store_true", help="few points, 1 seed, 3 periods")
    experiment.add_argument("--seeds", type=positive_int, help="seeds per point (default 3)")
    experiment.add_argument(
        "--episodes",
        type=positive_int,
        help="periods per point and seed (default 60; with --data: the first N frames, default "
        "all)",
    )
    experiment.add_argument(
        "--methods",
        default=None,  # each experiment's own: _default_methods
        help="methods: built-in names (those without trained weights are skipped) and plug-in "
        "allocators, module:attr, path/to/file.py:attr or an entry point's name, each optionally "
        "ALIAS=SPEC (docs/allocators.md)",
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
    experiment.add_argument(
        "--first-seed",
        type=whole_number,
        help="the seeds are FIRST .. FIRST + --seeds - 1 (sweeps: default 0, the test "
        "protocol; regime-map: default 500; choosing a policy: 900, racooper_sumo.protocol)",
    )
    experiment.add_argument("--workers", type=positive_int, default=2, help="processes (2)")
    experiment.add_argument(
        "--backend",
        choices=("local", "ray"),
        help="local processes (default) or Ray: a local Ray of --workers CPUs, or the cluster "
        "of --ray-address",
    )
    experiment.add_argument(
        "--ray-address",
        metavar="ADDR",
        help="run the sweep's points on the Ray cluster at ADDR (HOST:PORT of its head, or "
        "auto); implies --backend ray",
    )
    experiment.add_argument("--out", type=Path, default=Path("results/experiments"))
    experiment.add_argument(
        "--log-dir",
        type=Path,
        action="append",
        help="training log folder for convergence, repeatable (default runs/hppo)",
    )
    add_data_arguments(experiment)
    experiment.set_defaults(func=_cmd_experiment)
