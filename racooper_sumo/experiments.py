"""The paper's experiments (Section V) and the ones beyond it, each a CSV and a PNG.

A sweep experiment is a list of points (configuration overrides) run for several seeds; every
(point, seed) runs `rl.evaluate.run_episodes` with every method on the same live SUMO periods
and appends one row per method to ``<out>/<name>.csv`` as soon as it finishes, so an
interrupted sweep resumes without redoing or losing points. Points run in parallel processes
(spawned: libsumo allows one simulation per process), or on Ray with ``backend="ray"``.

With ``data`` (`DataFrames`), the channel-side sweeps (`DATA_EXPERIMENTS`) run on the frames of
a split of a recording or a V2X-Sim copy instead (`rl.evaluate.run_frames`, one period a frame,
the same frames for every point and seed; the seed changes the channel and the methods' draws),
into ``<out>/<name>_<split>.csv``.

Confidence intervals: mean over seeds +- t_{0.975, n-1} s / sqrt(n).
"""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pandas as pd

from racooper_sumo.config import SimConfig, with_overrides
from racooper_sumo.io import write_csv_atomic
from racooper_sumo.reporting import mean_ci95, save_figure

PAPER_METHODS = ("racooper", "max_rate", "max_features", "random")


DATA_EXPERIMENTS = ("ap", "bandwidth", "period", "low_bandwidth", "fading")
"""Sweeps that only change the channel or the period, so they can run on recorded frames."""


class DataFrames(NamedTuple):
    """Frames a sweep runs on instead of live SUMO: a split of a dataset folder."""

    root: str
    split: str = "test"
    val_frames: int = 15
    test_frames: int = 300
    frames: int | None = None
    """The first this many frames of the split (None: all)."""


class Point(NamedTuple):
    """One setting of a sweep: its x value and the configuration overrides it applies."""

    x: float | str
    overrides: dict[str, Any]
    skips: tuple[str, ...] = ()
    """Methods this point does not run (too costly there: `crowding.lookahead_affordable`)."""


class Experiment(NamedTuple):
    name: str
    x_label: str
    points: list[Point]
    metrics: tuple[str, ...]
    """Columns of the summary plotted against x, one panel each."""
    description: str
    shares_scenes: bool = False
    """Points whose overrides differ only in ``channel.bandwidth_hz`` run on one SUMO run per
    seed (`run_points_on_bandwidths`): the scenes do not depend on the bandwidth."""


def _bandwidth(mhz: float) -> dict:
    return {"channel": {"bandwidth_hz": round(mhz * 1e6)}}


PERIOD_SUMO_STEP_MS = 10
"""SUMO step of the period sweep: divides 100, 150, 180 and 200 ms, so the scenes of every
period length are taken at the same simulated times."""

QUICK_WARMUP_SHARE = 0.75
"""Quick runs warm up for this share of a point's warm-up."""


def _speed(kmh: float) -> dict:
    """Overrides of one speed point: the cap (the warm-up lengthens with it,
    `TrafficConfig.effective_warmup_s`)."""
    return {"traffic": {"max_speed_kmh": float(kmh)}}


def experiments(quick: bool = False, ap_bandwidth_mhz: float = 3.0) -> dict[str, Experiment]:
    """Every sweep experiment; ``quick`` keeps fewer points (for CI and the notebook).
    ``ap`` runs at ``ap_bandwidth_mhz``: the CLI passes the configuration's bandwidth (the
    task's, under ``--config``), 3 MHz in the default, so that ``experiment ap --task NAME``
    measures the task's world rather than 3 MHz in it."""
    bandwidths = [2.5, 3.0, 3.5] if quick else [round(2.5 + 0.1 * i, 1) for i in range(11)]
    low_bandwidths = [0.5, 1.5] if quick else [0.5, 1.0, 1.5, 2.0]
    periods = [100, 200] if quick else [100, 150, 180, 200]
    densities = [300, 900] if quick else [200, 400, 600, 800, 1000]
    speeds = [10, 25] if quick else [5, 10, 15, 20, 25]
    return {
        "ap": Experiment(
            "ap",
            "bandwidth [MHz]",
            [Point(ap_bandwidth_mhz, _bandwidth(ap_bandwidth_mhz))],
            ("ap50", "ap70"),
            f"AP@0.5/0.7 of every method at {ap_bandwidth_mhz:g} MHz, the configured bandwidth "
            "(3 MHz: paper Table III / Fig. 5)",
        ),
        "bandwidth": Experiment(
            "bandwidth",
            "bandwidth [MHz]",
            [Point(b, _bandwidth(b)) for b in bandwidths],
            ("ap50", "ap70", "det_loss", "cls_loss", "sum_rate_mbps"),
            "AP, detection/classification loss and sum rate versus bandwidth, policy trained at "
            "3 MHz (paper Fig. 6-8)",
        ),
        "low_bandwidth": Experiment(
            "low_bandwidth",
            "bandwidth [MHz]",
            [Point(b, _bandwidth(b)) for b in low_bandwidths],
            ("ap50", "ap70", "sum_rate_mbps"),
            "AP and sum rate below the paper's range, where the CAVs deliver far less than the "
            "RSU wants (beyond the paper; policy trained at 3 MHz)",
        ),
        "period": Experiment(
            "period",
            "period [ms]",
            [
                Point(
                    p,
                    {"timing": {"period_ms": p}, "traffic": {"sumo_step_ms": PERIOD_SUMO_STEP_MS}},
                )
                for p in periods
            ],
            ("ap50", "ap70"),
            "AP versus perception period (paper Fig. 9); SUMO at 10 ms steps so every period "
            "length sees the same scenes",
        ),
        "density": Experiment(
            "density",
            "density [veh/h/approach]",
            [Point(d, {"traffic": {"density_veh_per_h": float(d)}}) for d in densities],
            ("ap50", "ap70", "sum_rate_mbps"),
            "AP versus traffic density (beyond the paper)",
        ),
        "speed": Experiment(
            "speed",
            "max speed [km/h]",
            [Point(v, _speed(v)) for v in speeds],
            ("ap50", "ap70", "sum_rate_mbps"),
            "AP versus maximum speed (beyond the paper); the warm-up scales as 1/speed so the "
            "approaches fill as at 25 km/h",
        ),
        "fading": Experiment(
            "fading",
            "fading model",
            [Point(mode, {"channel": {"fading_mode": mode}}) for mode in ("doppler", "iid")],
            ("ap50", "ap70", "sum_rate_mbps"),
            "Doppler (Gauss-Markov) versus iid fading",
        ),
    }


def crowding_experiment(quick: bool = False) -> Experiment:
    """``experiment crowding``: every method at M link slots x bandwidth x period, the
    connected share filling the slots (`crowding.points`; ``quick``: its few points). The
    points of one (M, period) differ only in bandwidth, so they share a SUMO run per seed
    (``shares_scenes``); ``oracle_lookahead`` runs only where `crowding.lookahead_affordable`."""
    from racooper_sumo import crowding

    lookahead = ("oracle_lookahead",)
    return Experiment(
        "crowding",
        "link slots M",
        [
            Point(p.name, p.overrides(), () if crowding.lookahead_affordable(p) else lookahead)
            for p in crowding.points(quick)
        ],
        ("ap50", "ap70", "sum_rate_mbps"),
        f"AP at M link slots x bandwidth x period, K = {crowding.NUM_RBS}, penetration "
        "min(1, 0.15 M/4) (beyond the paper; chooses task crowded)",
        shares_scenes=True,
    )


def _merge(base: dict, extra: dict) -> dict:
    out = json.loads(json.dumps(base))
    for key, value in extra.items():
        if isinstance(value, dict):
            out[key] = _merge(out.get(key, {}), value)
        else:
            out[key] = value
    return out


def run_point(
    overrides: dict,
    seed: int,
    episodes: int,
    methods: Sequence[str],
    net: str,
    quick_warmup: bool,
    data: DataFrames | None = None,
    policies: Mapping[str, str] | None = None,
) -> list[dict]:
    """One (point, seed): every method over ``episodes`` live periods, or over the frames of
    ``data``; one summary row each. ``methods``: built-in names and plug-in specs
    (`rl.plugins.MethodSpec.spec`, text, imported here: this may be a worker process);
    ``policies``: more HPPO policies, method name -> file."""
    import torch

    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.evaluate import run_episodes, run_frames, summarize

    torch.set_num_threads(1)  # one process per core
    config = _point_config(overrides, seed, quick_warmup)
    detector = load_detector(None, config.perception, config.features)
    learned, chosen = _method_factories(methods, policies, config)
    if data is not None:
        from racooper_sumo.recorded import RecordedScenes, split_frames

        scenes = RecordedScenes(config, data.root, detector)
        indices = split_frames(scenes.dataset, data.split, data.val_frames, data.test_frames)
        indices = indices[: data.frames] if data.frames else indices
        result = run_frames(config, scenes, indices, chosen, detector, extra_allocators=learned)
        return summarize(result).to_dict("records")
    junctions = city_junctions(net, config.traffic.rsu_junction)
    if len(junctions) > 1:
        from racooper_sumo.rl.city_evaluate import run_city_episodes, summarize_city

        city = run_city_episodes(
            config, net, junctions, chosen, episodes, detector, extra_allocators=learned
        )
        return summarize_city(city).to_dict("records")
    result = run_episodes(config, net, chosen, episodes, detector, extra_allocators=learned)
    return summarize(result).to_dict("records")


def _point_config(overrides: dict, seed: int, quick_warmup: bool) -> SimConfig:
    """A point's configuration at ``seed`` (quick: a shorter warm-up)."""
    config = with_overrides(SimConfig(), _merge(overrides, {"seed": seed}))
    if quick_warmup:
        warmup = QUICK_WARMUP_SHARE * config.traffic.warmup_s
        config = with_overrides(config, {"traffic": {"warmup_s": warmup}})
    return config


def _method_factories(
    methods: Sequence[str], policies: Mapping[str, str] | None, config: SimConfig
) -> tuple[dict[str, Callable], list[str]]:
    """The allocator factories beyond the baselines (learned, ``--policy`` files checked
    against ``config``, plug-ins imported from their specs' text: this may be a worker
    process) and the names of ``methods`` to run (a learned method without its shipped
    weights is skipped)."""
    from racooper_sumo.rl.plugins import parse_method_items, plugin_factories
    from racooper_sumo.rl.policies import learned_allocators

    learned = learned_allocators()
    learned.update(named_policies(policies or {}, config))
    specs = parse_method_items(methods, reserved=policies or {})
    learned.update(plugin_factories(specs))
    names = [s.name for s in specs]
    return learned, [m for m in names if m in learned or m not in ("racooper", "flat_ppo")]


def run_points_on_bandwidths(
    overrides: Sequence[dict],
    seed: int,
    episodes: int,
    methods: Sequence[Sequence[str]],
    net: str,
    quick_warmup: bool,
    policies: Mapping[str, str] | None = None,
) -> list[list[dict]]:
    """`run_point` of several live single-RSU points of one seed whose configurations differ
    only in ``channel.bandwidth_hz``, on one SUMO run (`rl.evaluate.run_episodes_on_bandwidths`),
    ``methods[i]`` at point i; each point's rows equal those of its own `run_point`."""
    import torch

    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.rl.evaluate import run_episodes_on_bandwidths, summarize

    torch.set_num_threads(1)  # one process per core
    configs = [_point_config(o, seed, quick_warmup) for o in overrides]
    detector = load_detector(None, configs[0].perception, configs[0].features)
    learned, chosen = {}, []
    for config, texts in zip(configs, methods, strict=True):  # each checked at its point
        factories, names = _method_factories(texts, policies, config)
        learned.update(factories)
        chosen.append(names)
    results = run_episodes_on_bandwidths(
        configs, net, chosen, episodes, detector, extra_allocators=learned
    )
    return [summarize(result).to_dict("records") for result in results]


def city_junctions(net: str | Path, rsu_junction: str) -> tuple[str, ...]:
    """The RSU junctions of ``traffic.rsu_junction`` when it names a city (``all`` on a net of
    several crossings, or a comma list), else ``()``: the single-RSU run."""
    from racooper_sumo.scenario import names_city, rsu_junction_ids

    if not names_city(rsu_junction):
        return ()

    junctions = rsu_junction_ids(Path(net), rsu_junction)
    return junctions if len(junctions) > 1 else ()


def on_data(experiment: Experiment, data: DataFrames) -> Experiment:
    """``experiment`` on the frames of ``data``: named ``<name>_<split>``, its description
    naming the frames. Only `DATA_EXPERIMENTS` can."""
    if experiment.name not in DATA_EXPERIMENTS:
        raise ValueError(
            f"experiment {experiment.name} changes the live traffic and cannot run on recorded "
            f"frames; with --data: {', '.join(DATA_EXPERIMENTS)}"
        )
    return experiment._replace(
        name=f"{experiment.name}_{data.split}",
        description=f"{experiment.description}; {data.split} frames of {Path(data.root).name}",
    )


def _check_same_data(path: Path, data: DataFrames) -> None:
    """A sweep on frames resumes only on the same frames: ``path`` keeps what they were."""
    wanted = {**data._asdict(), "root": str(Path(data.root).resolve())}
    _check_same(path, wanted, "on other frames")


def _check_same(path: Path, wanted: dict, what: str, rows: Path | None = None) -> None:
    """Keep ``wanted`` in ``path``, or refuse when ``path`` keeps something else. ``rows``:
    the sweep's CSV, whose rows written before ``path`` existed ran with ``{}``."""
    from racooper_sumo.io import write_json_atomic

    if path.is_file():
        kept = json.loads(path.read_text())
    elif rows is not None and rows.is_file():
        kept = {}
    else:
        kept = wanted
    if kept != wanted:
        raise ValueError(
            f"{path.parent}: this sweep ran {what} ({kept}); use another --out or remove the "
            "sweep's files"
        )
    if not path.is_file():
        write_json_atomic(wanted, path)


def _key(x: Any, seed: int) -> str:
    return f"{x}|{seed}"


def _done_methods(path: Path) -> dict[str, set[str]]:
    """The methods already in ``path`` for each (point, seed) key."""
    done: dict[str, set[str]] = {}
    if not path.is_file():
        return done
    frame = pd.read_csv(path)
    for x, seed, method in zip(frame["x"], frame["seed"], frame["method"], strict=True):
        done.setdefault(_key(x, seed), set()).add(method)
    return done


def _append_rows(path: Path, rows: list[dict]) -> None:
    """Append rows and fsync, so a finished point survives an interrupted sweep."""
    new = not path.is_file()
    with path.open("a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), extrasaction="ignore")
        if new:
            writer.writeheader()
        writer.writerows(rows)
        handle.flush()
        os.fsync(handle.fileno())


def _columns(path: Path) -> list[str] | None:
    if not path.is_file():
        return None
    with path.open() as handle:
        return next(csv.reader(handle))


def named_policies(policies: Mapping[str, str], config: SimConfig) -> dict[str, Callable]:
    """Allocator factories of HPPO policy files under method names (``--policy NAME=FILE``),
    each checked against the configuration it runs under."""
    from racooper_sumo.rl.policies import RACooperAllocator, check_spec, load_hppo_policy

    factories = {}
    for name, path in policies.items():
        agent, spec = load_hppo_policy(Path(path))
        check_spec(spec, config.channel, f"--policy {name}={path}")
        factories[name] = lambda agent=agent: RACooperAllocator(agent)
    return factories


def run_sweep(
    experiment: Experiment,
    out_dir: Path,
    seeds: Sequence[int],
    episodes: int,
    methods: Sequence[str],
    net: Path,
    workers: int = 2,
    backend: str = "local",
    quick_warmup: bool = False,
    on_point: Callable[[str], None] = print,
    data: DataFrames | None = None,
    policies: Mapping[str, str] | None = None,
    base_overrides: Mapping[str, Any] | None = None,
    ray_address: str | None = None,
) -> Path:
    """Run every (point, seed, method) not yet in ``<out_dir>/<name>.csv``; returns that CSV.
    A method added to a finished sweep runs alone: its rows equal those of a run with every
    method (each method's streams are keyed by its name, not by the others). With
    ``data``, on its frames (``experiment`` as `on_data` names it). ``base_overrides`` (a
    ``--config`` file's) apply under every point's own; ``<name>_config.json`` keeps them, so
    a sweep resumes only under the same ones. A point whose ``traffic.rsu_junction`` names a
    city (`city_junctions`) runs every method at every RSU on one SUMO run: the ``city`` rows
    (AP over every RSU's frames) go to the CSV, every RSU's rows to ``<name>_rsu.csv``
    (column ``rsu``). ``backend="ray"`` starts a local Ray with
    ``workers`` CPUs, or joins the cluster at ``ray_address`` (``ray.init(address=...)``: a
    head's ``HOST:PORT``, or ``auto``) and takes as many of its CPUs as it offers.

    ``methods``: built-in names and plug-in specs (`rl.plugins.MethodSpec.spec`), resolved
    here to learn their names and again, from the text, in the process running each point.
    A sweep that fails before any point is recorded leaves none of its files."""
    from racooper_sumo.rl.plugins import parse_method_items

    specs = {s.name: s.spec for s in parse_method_items(methods, reserved=policies or {})}
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{experiment.name}.csv"
    kept = [out_dir / f"{experiment.name}_{part}.json" for part in ("data", "config")]
    fresh = [keeper for keeper in kept if not keeper.exists()]
    try:
        return _run_points(
            experiment, out_dir, path, seeds, episodes, specs, net, workers, backend,
            quick_warmup, on_point, data, policies, base_overrides, ray_address,
        )  # fmt: skip
    except BaseException:
        if not path.is_file():  # nothing recorded: leave nothing
            for keeper in fresh:
                keeper.unlink(missing_ok=True)
        raise


def _run_points(
    experiment: Experiment,
    out_dir: Path,
    path: Path,
    seeds: Sequence[int],
    episodes: int,
    specs: Mapping[str, str],
    net: Path,
    workers: int,
    backend: str,
    quick_warmup: bool,
    on_point: Callable[[str], None],
    data: DataFrames | None,
    policies: Mapping[str, str] | None,
    base_overrides: Mapping[str, Any] | None,
    ray_address: str | None,
) -> Path:
    """`run_sweep`'s work once the methods are known: ``specs`` {name: spec}."""
    if data is not None:
        _check_same_data(out_dir / f"{experiment.name}_data.json", data)
    base = dict(base_overrides or {})
    _check_same(out_dir / f"{experiment.name}_config.json", base, "under another --config", path)
    if base:
        experiment = experiment._replace(
            points=[p._replace(overrides=_merge(base, p.overrides)) for p in experiment.points]
        )
    done = _done_methods(path)
    todo, missing = [], []
    for p in experiment.points:
        for s in seeds:
            left = [m for m in specs if m not in done.get(_key(p.x, s), set()) | set(p.skips)]
            if left:
                todo.append((p, s))
                missing.append(left)
    if not todo:
        on_point(f"{experiment.name}: every point and method already in {path}")
        return path
    header = _columns(path)
    rsu_path = out_dir / f"{experiment.name}_rsu.csv"

    def record(point: Point, seed: int, rows: list[dict]) -> None:
        nonlocal header
        if rows and "rsu" in rows[0]:  # a city: its rows per RSU beside, the city rows here
            _append_rows(rsu_path, [{"x": point.x, "seed": seed, **row} for row in rows])
            rows = [{k: v for k, v in r.items() if k != "rsu"} for r in rows if r["rsu"] == "city"]
        tagged = [{"x": point.x, "seed": seed, **row} for row in rows]
        if header is None:
            header = list(tagged[0])
        _append_rows(path, [{k: r.get(k, "") for k in header} for r in tagged])
        on_point(f"{experiment.name}: x={point.x} seed={seed} done")

    args = [
        (p.overrides, s, episodes, [specs[m] for m in left], str(net), quick_warmup, data, policies)
        for (p, s), left in zip(todo, missing, strict=True)
    ]
    groups = _groups(experiment, args, todo, data)
    if backend == "ray":
        from racooper_sumo.ray_cluster import ensure_ray

        ray = ensure_ray(workers, ray_address)
        remote = ray.remote(num_cpus=1)(_run_group)
        futures = {remote.remote(g): keys for g, keys in groups}
        pending = list(futures)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            results = _ray_result(ray, ready[0])
            for (point, seed), rows in zip(futures[ready[0]], results, strict=True):
                record(point, seed, rows)
    elif ray_address is not None:
        raise ValueError(f"ray_address={ray_address!r} needs backend='ray'")
    elif backend == "local":
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            futures = {pool.submit(_run_group, g): keys for g, keys in groups}
            try:
                for future in as_completed(futures):
                    for (point, seed), rows in zip(futures[future], future.result(), strict=True):
                        record(point, seed, rows)
            except BaseException:
                for future in futures:  # a failed point (a bad plug-in) ends the sweep now
                    future.cancel()
                raise
    else:
        raise ValueError(f"backend={backend!r} must be 'local' or 'ray'")
    return path


def _ray_result(ray, ref):
    """``ray.get(ref)``; a plug-in's error raised as itself, one line, not as Ray's wrapper
    (whose message carries the worker's traceback)."""
    from racooper_sumo.rl.plugins import PluginError

    try:
        return ray.get(ref)
    except Exception as exc:
        cause = getattr(exc, "cause", None)
        if isinstance(cause, PluginError):
            raise PluginError(cause.where, cause.what) from None
        raise


def _groups(
    experiment: Experiment, args: list[tuple], todo: list[tuple[Point, int]], data
) -> list[tuple[list[tuple], list[tuple[Point, int]]]]:
    """The sweep's jobs: each a list of `run_point` argument tuples and their (point, seed).
    One (point, seed) a job, or, where ``experiment.shares_scenes`` (live single-RSU points),
    every point of a seed whose overrides differ only in ``channel.bandwidth_hz``."""
    from racooper_sumo.scenario import names_city

    groups: dict[object, tuple[list[tuple], list[tuple[Point, int]]]] = {}
    for index, (a, (point, seed)) in enumerate(zip(args, todo, strict=True)):
        key: object = index
        traffic = point.overrides.get("traffic", {})
        city = names_city(str(traffic.get("rsu_junction", "")))
        if experiment.shares_scenes and data is None and not city:
            channel = {k: v for k, v in point.overrides.get("channel", {}).items()
                       if k != "bandwidth_hz"}  # fmt: skip
            key = (seed, json.dumps({**point.overrides, "channel": channel}, sort_keys=True))
        group = groups.setdefault(key, ([], []))
        group[0].append(a)
        group[1].append((point, seed))
    return list(groups.values())


def _run_group(group: list[tuple]) -> list[list[dict]]:
    """The rows of each `run_point` argument tuple of ``group`` (`_groups`): one alone, several
    on one SUMO run (`run_points_on_bandwidths`)."""
    if len(group) == 1:
        return [run_point(*group[0])]
    _, seed, episodes, _, net, quick_warmup, _, policies = group[0]
    overrides, methods = [a[0] for a in group], [a[3] for a in group]
    return run_points_on_bandwidths(overrides, seed, episodes, methods, net, quick_warmup, policies)


def confidence_table(path: Path) -> pd.DataFrame:
    """Mean and 95% t-interval half-width over seeds per (x, method) of every metric."""
    frame = pd.read_csv(path)
    # A run's own within-run interval is not a metric: the interval here is over seeds.
    metrics = [
        c
        for c in frame.columns
        if c not in ("x", "seed", "method", "episodes") and not c.endswith("_ci95")
    ]
    rows = []
    for (x, method), group in frame.groupby(["x", "method"], sort=False):
        row = {"x": x, "method": method, "seeds": len(group)}
        for metric in metrics:
            row[metric], row[f"{metric}_ci95"] = mean_ci95(group[metric], len(group))
        rows.append(row)
    return pd.DataFrame(rows)


PAIRED_METRICS = ("ap50", "ap70", "sum_rate_mbps")


def paired_table(path: Path, reference: str = "racooper") -> pd.DataFrame:
    """``reference`` minus every other method, paired by (x, seed): within a seed both saw the
    same SUMO periods, channel draws and features, so the traffic's seed-to-seed spread cancels.
    Mean difference and 95% t-interval half-width over the seeds both ran; empty when
    ``reference`` is not in the sweep."""
    frame = pd.read_csv(path)
    metrics = [m for m in PAIRED_METRICS if m in frame]
    ref = frame[frame["method"] == reference].set_index(["x", "seed"])
    rows = []
    for (x, method), group in frame[frame["method"] != reference].groupby(
        ["x", "method"], sort=False
    ):
        other = group.set_index(["x", "seed"])
        common = other.index.intersection(ref.index)
        if len(common) == 0:
            continue
        row = {"x": x, "method": method, "reference": reference, "seeds": len(common)}
        for metric in metrics:
            diff = ref.loc[common, metric].astype(float) - other.loc[common, metric].astype(float)
            row[metric], row[f"{metric}_ci95"] = mean_ci95(diff, len(common))
        rows.append(row)
    columns = ["x", "method", "reference", "seeds"]
    columns += [c for m in metrics for c in (m, f"{m}_ci95")]
    return pd.DataFrame(rows, columns=columns)


def _errorbar_panels(
    table: pd.DataFrame,
    metrics: Sequence[str],
    x_label: str,
    y_label: Callable[[str], str],
    title: str,
    png: Path,
    label: Callable[[str], str] = str,
    zero_line: bool = False,
) -> Path:
    """One panel per metric, one errorbar line per method (mean and ``<metric>_ci95``) against
    x; numeric x sorted, other x as categories in order. Written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.4), squeeze=False)
    categorical = not pd.api.types.is_numeric_dtype(table["x"])
    # One colour per method in every panel, also where a method has no value (the bounds'
    # sum rate): matplotlib's own cycle would shift.
    colours = {method: f"C{i % 10}" for i, method in enumerate(table["method"].unique())}
    for ax, metric in zip(axes[0], metrics, strict=True):
        scale = 100.0 if metric.startswith("ap") else 1.0
        for method, group in table.groupby("method", sort=False):
            if not categorical:
                group = group.sort_values("x")
            if group[metric].isna().all():
                continue
            x = np.arange(len(group)) if categorical else group["x"].astype(float)
            ax.errorbar(
                x,
                scale * group[metric],
                yerr=scale * group[f"{metric}_ci95"],
                marker="o",
                capsize=3,
                color=colours[method],
                label=label(method),
            )
            if categorical:
                ax.set_xticks(np.arange(len(group)), group["x"])
        if zero_line:
            ax.axhline(0.0, color="black", linewidth=0.8)
        ax.set_xlabel(x_label)
        ax.set_ylabel(y_label(metric))
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, png)


def _ap_name(metric: str) -> str:
    return metric.replace("ap50", "AP@0.5").replace("ap70", "AP@0.7")


def plot_sweep(experiment: Experiment, table: pd.DataFrame, png: Path) -> Path:
    """Every metric of ``experiment`` against x, mean +- 95% t-interval over seeds."""
    return _errorbar_panels(
        table,
        [m for m in experiment.metrics if m in table],
        experiment.x_label,
        lambda m: f"{_ap_name(m)} [%]" if m.startswith("ap") else m,
        experiment.description,
        png,
    )


def plot_paired(experiment: Experiment, paired: pd.DataFrame, png: Path) -> Path:
    """RACooper minus every allocating method versus x (AP@0.5, AP@0.7), with the paired 95%
    t-intervals and a line at 0: where an interval clears 0, the difference is real."""
    from racooper_sumo.rl.evaluate import BOUNDS

    reference = paired["reference"].iloc[0] if len(paired) else "racooper"
    return _errorbar_panels(
        paired[~paired["method"].isin(BOUNDS)],
        [m for m in ("ap50", "ap70") if m in paired],
        experiment.x_label,
        lambda m: f"{reference} minus method, {_ap_name(m)} [points]",
        f"{experiment.name}: paired over seeds (same periods)",
        png,
        label=lambda method: f"minus {method}",
        zero_line=True,
    )


def plot_forest(paired: pd.DataFrame, png: Path, title: str = "") -> Path:
    """A forest plot of a paired table: one row per (x, method), the reference minus that
    method in AP@0.5 and AP@0.7 [points] with its paired 95% t-interval, a line at 0; an
    interval clear of 0 is a real difference. Bounds are left out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from racooper_sumo.rl.evaluate import BOUNDS

    rows = paired[~paired["method"].isin(BOUNDS)].reset_index(drop=True)
    metrics = [m for m in ("ap50", "ap70") if m in rows]
    several_x = rows["x"].nunique() > 1
    labels = [
        f"{r.method} (x={r.x}, {r.seeds} seeds)" if several_x else f"{r.method} ({r.seeds} seeds)"
        for r in rows.itertuples()
    ]
    reference = rows["reference"].iloc[0] if len(rows) else "racooper"
    height = 1.0 + 0.32 * max(len(rows), 1)
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.4 * len(metrics), height), sharey=True,
                             squeeze=False)  # fmt: skip
    y = np.arange(len(rows))[::-1]
    for ax, metric in zip(axes[0], metrics, strict=True):
        mean, half = 100.0 * rows[metric], 100.0 * rows[f"{metric}_ci95"]
        clear = ((mean - half) > 0) | ((mean + half) < 0)
        for row, (m, h, c) in enumerate(zip(mean, half, clear, strict=True)):
            ax.errorbar(m, y[row], xerr=h, fmt="o", markersize=4, capsize=3,
                        color="C0" if c else "C7")  # fmt: skip
        ax.axvline(0.0, color="black", linewidth=0.8)
        ax.set_xlabel(f"{reference} minus method, {_ap_name(metric)} [points]")
        ax.grid(alpha=0.3, axis="x")
    axes[0][0].set_yticks(y, labels, fontsize=8)
    fig.suptitle(title or f"paired differences against {reference} (95% t-intervals)", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, png)


def plot_convergence(validation_csvs: Path | Sequence[Path], out_dir: Path) -> Path:
    """Validation return every 100 episodes with Random as reference (paper Fig. 4), one curve
    per training log (labelled by its log folder's name); ``convergence.csv`` holds them all."""
    if isinstance(validation_csvs, str | Path):
        validation_csvs = [validation_csvs]
    frames = []
    for path in map(Path, validation_csvs):
        if not path.is_file():
            raise ValueError(
                f"{path}: not found; it is written by `racooper-sumo train --log-dir DIR`"
            )
        frames.append(pd.read_csv(path).assign(run=path.parent.name))
    frame = pd.concat(frames, ignore_index=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv_atomic(frame, out_dir / "convergence.csv")
    return save_figure(convergence_figure(frame), out_dir / "convergence.png")


def convergence_figure(frame: pd.DataFrame):
    """The convergence plot of `plot_convergence`'s table. Runs whose Random returns differ
    (another reward, other validation frames) each get their own dashed Random line in their
    colour; runs that share it, one."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = list(frame.groupby("run", sort=False))
    first = runs[0][1]
    shared = all(
        len(group) == len(first)
        and np.allclose(group["random_return"].to_numpy(), first["random_return"].to_numpy())
        for _, group in runs
    )
    fig, ax = plt.subplots(figsize=(5, 3.4) if shared else (8, 3.4))
    for run, group in runs:
        (line,) = ax.plot(
            group["episodes"], group["racooper_return"], label=f"RACooper (HPPO, {run})"
        )
        if not shared:
            ax.plot(group["episodes"], group["random_return"], "--", color=line.get_color(),
                    label=f"Random ({run})")  # fmt: skip
    if shared:
        ax.plot(first["episodes"], first["random_return"], "--", color="0.4", label="Random")
    ax.set_xlabel("training episodes")
    ax.set_ylabel("validation return")
    ax.grid(alpha=0.3)
    if shared:
        ax.legend(fontsize=8)
    else:  # beside the axes: a line per curve and per Random would cover the curves
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


def case_study(
    config: SimConfig,
    net: Path,
    out_dir: Path,
    methods: Sequence[str],
    policies: Mapping[str, str] | None = None,
) -> list[Path]:
    """One intersection period (paper Fig. 10-11): per-CAV rate and remaining value over the T
    steps for every method, and a BEV picture of each method's detections against the truth.
    ``methods`` as `run_point` takes them (names and plug-in specs), ``policies`` too."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from racooper_sumo.perception.boxes import box_corners
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.perception.metrics import ap_at
    from racooper_sumo.rl.evaluate import run_episodes
    from racooper_sumo.rl.plugins import parse_method_items, plugin_factories
    from racooper_sumo.rl.policies import learned_allocators

    detector = load_detector(None, config.perception, config.features)
    learned = learned_allocators()
    learned.update(named_policies(policies or {}, config))
    specs = parse_method_items(methods, reserved=policies or {})
    learned.update(plugin_factories(specs))
    names = [s.name for s in specs]
    chosen = [m for m in names if m in learned or m not in ("racooper", "flat_ppo")]
    trace: list[dict] = []
    result = run_episodes(config, net, chosen, 1, detector, extra_allocators=learned, trace=trace)
    out_dir.mkdir(parents=True, exist_ok=True)
    steps = pd.DataFrame(trace)
    steps.to_csv(out_dir / "case_study_steps.csv", index=False)
    allocating = list(dict.fromkeys(steps["method"]))
    fig, axes = plt.subplots(
        2, len(allocating), figsize=(3.6 * len(allocating), 5.6), squeeze=False, sharey="row"
    )
    for col, method in enumerate(allocating):
        group = steps[steps["method"] == method]
        for cav, cav_steps in group.groupby("cav"):
            axes[0][col].plot(cav_steps["step"], cav_steps["rate_mbps"], label=f"CAV {cav + 1}")
            axes[1][col].plot(cav_steps["step"], cav_steps["remaining_value"])
        axes[0][col].set_title(method)
        axes[1][col].set_xlabel("step")
    axes[0][0].set_ylabel("rate [Mbit/s]")
    axes[1][0].set_ylabel("remaining value v_m")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    curves = save_figure(fig, out_dir / "case_study_steps.png")

    shown = [m for m in chosen if m in result.detections]
    fig, axes = plt.subplots(1, len(shown), figsize=(3.4 * len(shown), 3.6), squeeze=False)
    half = config.perception.grid_half_extent_m
    gt = result.ground_truth[0]
    for ax, method in zip(axes[0], shown, strict=True):
        dets = result.detections[method][0]
        for corners in box_corners(gt):
            ax.add_patch(Polygon(corners, fill=False, edgecolor="green", linewidth=1.2))
        for corners in box_corners(dets[:, :5]) if len(dets) else []:
            ax.add_patch(Polygon(corners, fill=False, edgecolor="red", linewidth=0.9))
        ap = ap_at([dets], [gt])
        ax.plot(0, 0, "k^", markersize=6)
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ax.set_title(f"{method}\nAP@0.5 {100 * ap['ap50']:.0f}%", fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle("green: ground truth, red: detections, triangle: RSU", fontsize=8)
    fig.tight_layout()
    bev = save_figure(fig, out_dir / "case_study_bev.png")
    return [curves, bev]


def _markdown_table(
    title: str, table: pd.DataFrame, method_header: str, metrics: Sequence[str], signed: bool
) -> str:
    """A markdown table: x, method, seeds, then ``value ± ci`` per metric (AP in percent)."""
    header = ["x", method_header, "seeds", *metrics]
    lines = [f"### {title}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for _, row in table.iterrows():
        cells = [str(row["x"]), str(row["method"]), str(int(row["seeds"]))]
        for metric in metrics:
            scale = 100.0 if metric.startswith("ap") else 1.0
            value, ci = row[metric], row.get(f"{metric}_ci95", np.nan)
            sign = "+" if signed else ""
            cells.append("-" if pd.isna(value) else f"{scale * value:{sign}.2f} ± {scale * ci:.2f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown_tables(out_dir: Path) -> str:
    """Markdown tables (mean +- 95% CI over seeds) of every ``*_summary.csv`` in ``out_dir``,
    then the paired differences of every ``*_paired.csv``."""
    parts = []
    for summary in sorted(out_dir.glob("*_summary.csv")):
        table = pd.read_csv(summary)
        metrics = [
            m for m in ("ap50", "ap70", "sum_rate_mbps", "det_loss", "cls_loss") if m in table
        ]
        name = summary.name.removesuffix("_summary.csv")
        parts.append(_markdown_table(name, table, "method", metrics, signed=False))
    for paired in sorted(out_dir.glob("*_paired.csv")):
        table = pd.read_csv(paired)
        if table.empty:
            continue
        name = paired.name.removesuffix("_paired.csv")
        metrics = [m for m in PAIRED_METRICS if m in table]
        header = f"{table['reference'].iloc[0]} minus"
        parts.append(
            _markdown_table(f"{name}: paired differences", table, header, metrics, signed=True)
        )
    return "\n\n".join(parts) + "\n"
