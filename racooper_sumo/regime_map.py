"""The regime map: over the scene levers, the rate model and the bandwidth, what the CAVs and
the allocation are worth (``racooper-sumo experiment regime-map``).

A *scene* is one value of each lever (`LEVERS`): the RSU-centred perception range, the vehicle
bodies, and where the RSU's LiDAR is mounted. Stage 1 measures every scene's bounds (the RSU
alone, all features fused, every sendable cell fused) on live SUMO periods, without a channel.
Stage 2 runs the allocating methods on the same perceived periods under each rate model and
bandwidth (`conditions`) and a 100 ms period at 3 MHz, for the scenes the rule reaches
(docs/results.md, "the regime map and the rule that chooses the default"): those that pass
the bounds, in the rule's order, until a candidate meets the whole rule (`evaluate_rule`).

Every number equals what ``run`` prints for the same configuration, seed and gap: one SUMO run
per (scene, seed, period), perceived once, then each channel condition replays those scenes
with the run's own channel and method streams (`rl.evaluate._evaluate`).
"""

from __future__ import annotations

import dataclasses
import multiprocessing
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd
import torch

from racooper_sumo.config import SimConfig, with_overrides
from racooper_sumo.reporting import mean_ci95, save_figure

LEVERS: dict[str, tuple[tuple[str, dict], ...]] = {
    "range": (
        ("32m", {"perception": {"grid_half_extent_m": 32.0},
                 "features": {"grid_cells_x": 32, "grid_cells_y": 32}}),
        ("64m", {"perception": {"grid_half_extent_m": 64.0},
                 "features": {"grid_cells_x": 64, "grid_cells_y": 64}}),
    ),
    "vehicles": (
        ("v2x_sim", {"traffic": {"vehicle_types": "v2x_sim"}}),
        ("tr37885", {"traffic": {"vehicle_types": "tr37885"}}),
    ),
    "mount": (
        ("centre_2.2m", {"perception": {"rsu_lidar_offset_m": [0.0, 0.0],
                                        "rsu_lidar_height_m": 2.2}}),
        ("corner_5m", {"perception": {"rsu_lidar_offset_m": [-8.0, -8.0],
                                      "rsu_lidar_height_m": 5.0}}),
    ),
}  # fmt: skip
"""Each lever's values, the first the paper's / V2X-Sim's setting, and their overrides.

- range: V2X-Sim's vehicle-ego +-32 m, or +-64 m (2 m cells either way) toward the V2I
  datasets' RSU-side ranges (DAIR-V2X: [-100.8, 100.8] x [-40, 40] m); the bundled net's
  arms are 200 m long.
- vehicles: V2X-Sim/CARLA-like bodies or 3GPP TR 37.885's (passenger 5 x 2 x 1.6 m, bus/truck
  13 x 2.6 x 3 m), at the configured share of trucks and buses (15%).
- mount: a 2.2 m mast at the junction centre, or a 5 m traffic-signal pole on the sidewalk
  of the bundled net's south-west corner (carriageway edge at 6.4 m, buildings from 10 m)."""

RATE_MODELS = ("nr_cqi", "truncated_shannon", "shannon")
REALISABLE = RATE_MODELS[:2]
"""Rate models whose links stay at or below TS 38.214's peak (7.4063 bit/s/Hz)."""
BANDWIDTHS_MHZ = (1.0, 2.0, 2.5, 3.0, 3.5, 5.0)
BASELINES = ("max_rate", "random", "max_features")
ALL_METHODS = ("oracle", "max_rate", "weighted_max_rate", "max_features", "random")


class Condition(NamedTuple):
    """One channel condition of stage 2: rate model, bandwidth, period and the methods run."""

    rate_model: str
    bandwidth_mhz: float
    period_ms: int
    methods: tuple[str, ...]


def conditions() -> list[Condition]:
    """Stage 2's conditions. Under each realisable rate model: every bandwidth of
    `BANDWIDTHS_MHZ` with the oracle and Max Rate, Random and Max Features beside them from 2.5
    to 3.5 MHz, weighted Max Rate at 3 MHz, and 100 ms at 3 MHz with them all; under Eq. 12's
    Shannon, 3 MHz at 200 ms only (what the link abstraction changes)."""
    out = []
    for model in REALISABLE:
        for mhz in BANDWIDTHS_MHZ:
            methods: tuple[str, ...] = ("oracle", "max_rate")
            if 2.5 <= mhz <= 3.5:
                methods += ("random", "max_features")
            if mhz == 3.0:
                methods += ("weighted_max_rate",)
            out.append(Condition(model, mhz, 200, methods))
        out.append(Condition(model, 3.0, 100, ALL_METHODS))
    out.append(Condition("shannon", 3.0, 200, ALL_METHODS))
    return out


def scenes() -> list[tuple[str, dict]]:
    """Every scene (one value per lever): its name ``range/vehicles/mount`` and overrides, in
    the rule's order: fewest levers moved from the first values first, then mount before
    vehicles before range (the cheaper lever for the learner's step first)."""
    import itertools

    names = list(LEVERS)
    combos = list(itertools.product(*(range(len(LEVERS[n])) for n in names)))
    priority = {"mount": 0, "vehicles": 1, "range": 2}

    def order(combo: tuple[int, ...]) -> tuple:
        moved = [n for n, i in zip(names, combo, strict=True) if i]
        return (len(moved), sorted(priority[n] for n in moved))

    out = []
    for combo in sorted(combos, key=order):
        overrides: dict = {}
        for name, i in zip(names, combo, strict=True):
            for section, values in LEVERS[name][i][1].items():
                overrides.setdefault(section, {}).update(values)
        label = "/".join(LEVERS[n][i][0] for n, i in zip(names, combo, strict=True))
        out.append((label, overrides))
    return out


def _channel_overrides(condition: Condition) -> dict:
    return {
        "channel": {
            "rate_model": condition.rate_model,
            "bandwidth_hz": float(round(condition.bandwidth_mhz * 1e6)),
        },
        "timing": {"period_ms": condition.period_ms},
    }


@torch.no_grad()
def _sparse_bound(detector, config: SimConfig, encoded, gt: np.ndarray):
    """Detections and L_det with every cell of positive gain (Eq. 5, sparse confidence) fused:
    the best a sparse delivery can do, whatever the channel."""
    from racooper_sumo.regime import fused_outcomes, sendable_gain

    cavs, gain = sendable_gain(detector, config, encoded)
    loss, dets = fused_outcomes(detector, config, encoded, cavs, gain > 0, gt)
    return dets[0], float(loss[0])


def _scene_seed(
    scene: str, overrides: dict, net: str, detector_path: str | None, seed: int,
    episodes: int, stage_conditions: Sequence[Condition], gap_s: float,
) -> pd.DataFrame:  # fmt: skip
    """One (scene, seed) in its own process (libsumo: one simulation per process): stage 1's
    bounds, then every condition of ``stage_conditions`` on the same perceived periods."""
    torch.set_num_threads(1)
    from racooper_sumo.live import LiveScenes
    from racooper_sumo.mobility import sumo_seed_of
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.perception.metrics import ap_at
    from racooper_sumo.phy.channel import V2IChannel
    from racooper_sumo.rl.evaluate import (
        _evaluate,
        _streams,
        make_allocators,
        summarize,
    )

    base = dataclasses.replace(with_overrides(SimConfig(), overrides), seed=int(seed))
    detector = load_detector(detector_path, base.perception, base.features)
    streams = _streams(int(seed))
    sumo_seed = sumo_seed_of(streams.sumo)
    rows: list[pd.DataFrame] = []
    periods_ms = sorted({c.period_ms for c in stage_conditions} | {base.timing.period_ms})
    for period_ms in periods_ms:
        config = with_overrides(base, {"timing": {"period_ms": period_ms}})
        lidar_rng = np.random.default_rng(streams.lidar)
        with LiveScenes(config, net, detector, sumo_seed, lidar_rng) as live:
            collected = [live.next(gap_s if e else 0.0) for e in range(episodes)]
        if period_ms == base.timing.period_ms:
            bounds = make_allocators(["rsu_alone", "all_features"])
            channel = V2IChannel(config.channel, config.timing.substep_s, np.random.default_rng(0))
            result = _evaluate(
                config, detector, bounds, channel, streams.method,
                _replay(collected, channel), None, None,
            )  # fmt: skip
            summary = summarize(result)
            sparse = [_sparse_bound(detector, config, s.encoded, s.gt_boxes) for s in collected]
            ap = ap_at([d for d, _ in sparse], [s.gt_boxes for s in collected])
            sparse_row = {"method": "sparse_all", "episodes": len(collected), **ap,
                          "det_loss": float(np.mean([loss for _, loss in sparse]))}  # fmt: skip
            summary = pd.concat([summary, pd.DataFrame([sparse_row])], ignore_index=True)
            summary["num_gt"] = float(np.mean([len(s.gt_boxes) for s in collected]))
            rows.append(_label(summary, scene, seed, None))
        for condition in (c for c in stage_conditions if c.period_ms == period_ms):
            run_config = with_overrides(config, _channel_overrides(condition))
            channel = V2IChannel(
                run_config.channel, run_config.timing.substep_s,
                np.random.default_rng(streams.channel),
            )  # fmt: skip
            result = _evaluate(
                run_config, detector, make_allocators(list(condition.methods)), channel,
                streams.method, _replay(collected, channel), None, None,
            )  # fmt: skip
            summary = summarize(result)
            episodes_table = result.episodes
            wanted_bits = (
                episodes_table.groupby("episode")["wanted_cells"].first().mean()
                * run_config.features.bits_per_cell
            )
            summary["wanted_bits"] = wanted_bits
            summary["movable_bits"] = summary["sum_rate_mbps"] * 1e6 * run_config.timing.period_s
            rows.append(_label(summary, scene, seed, condition))
    return pd.concat(rows, ignore_index=True)


def _replay(collected, channel):
    from racooper_sumo.rl.evaluate import PeriodScene, scene_columns

    for episode, scene in enumerate(collected):
        channel.begin_period(
            scene.ids, scene.x_m, scene.y_m, scene.speed_mps, scene.rsu_xy_m, scene.mask
        )
        yield PeriodScene(scene.mask, scene.encoded, scene.gt_boxes, scene_columns(episode, scene))


def _label(summary: pd.DataFrame, scene: str, seed: int, condition: Condition | None):
    summary = summary.copy()
    summary.insert(0, "scene", scene)
    summary.insert(1, "seed", int(seed))
    summary.insert(2, "rate_model", "" if condition is None else condition.rate_model)
    summary.insert(3, "bandwidth_mhz", np.nan if condition is None else condition.bandwidth_mhz)
    summary.insert(4, "period_ms", np.nan if condition is None else condition.period_ms)
    return summary


# -- the tables -------------------------------------------------------------------------------

BOUND_MIN_AP50 = 12.0
"""Criterion 2: the CAVs' worth, AP@0.5 points above the RSU alone."""

ORACLE_MAX_DELIVERY = 0.8
"""Criterion 3: the oracle's wanted-delivered fraction at 3 MHz and 200 ms at most this."""


def _paired(rows: pd.DataFrame, a: str, b: str, metric: str) -> tuple[float, float, int]:
    """a minus b in ``metric`` over the seeds both have: mean, 95% half-width, seeds."""
    by = rows.set_index(["method", "seed"])[metric]
    if a not in by.index.get_level_values(0) or b not in by.index.get_level_values(0):
        return np.nan, 0.0, 0
    diff = (by.loc[a] - by.loc[b]).dropna()
    mean, half = mean_ci95(diff, len(diff))
    return mean, half, int(len(diff))


def bounds_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per scene, in points: the RSU alone's AP and what all features / every sendable cell add
    (paired by seed)."""
    out = []
    base = rows[rows["rate_model"] == ""]
    for scene, group in base.groupby("scene", sort=False):
        row = {"scene": scene, "seeds": int(group["seed"].nunique())}
        alone = group[group["method"] == "rsu_alone"]
        row["rsu_alone_ap50"] = 100 * alone["ap50"].mean()
        row["rsu_alone_ap70"] = 100 * alone["ap70"].mean()
        row["num_gt"] = alone["num_gt"].mean()
        for bound in ("all_features", "sparse_all"):
            for metric in ("ap50", "ap70"):
                mean, half, _ = _paired(group, bound, "rsu_alone", metric)
                row[f"{bound}_minus_rsu_{metric}"] = 100 * mean
                row[f"{bound}_minus_rsu_{metric}_ci95"] = 100 * half
        out.append(row)
    return pd.DataFrame(out)


CONDITION_PAIRS = (
    ("oracle", "max_rate"),
    ("weighted_max_rate", "max_rate"),
    ("max_features", "oracle"),
    ("random", "max_rate"),
    ("max_rate", "random"),
    ("max_rate", "max_features"),
)


def condition_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per (scene, rate model, bandwidth, period): what the best allocation could move over
    the bits wanted, the oracle's and Max Rate's wanted-delivered fractions, each method's AP
    and the paired differences of `CONDITION_PAIRS` (points)."""
    out = []
    runs = rows[rows["rate_model"] != ""]
    keys = ["scene", "rate_model", "bandwidth_mhz", "period_ms"]
    for key, group in runs.groupby(keys, sort=False):
        row = dict(zip(keys, key, strict=True))
        row["seeds"] = int(group["seed"].nunique())
        max_rate = group[group["method"] == "max_rate"]
        row["capacity_ratio"] = (max_rate["movable_bits"] / max_rate["wanted_bits"]).mean()
        for method, part in group.groupby("method", sort=False):
            row[f"{method}_ap50"] = 100 * part["ap50"].mean()
            row[f"{method}_ap70"] = 100 * part["ap70"].mean()
            row[f"{method}_wanted_delivered"] = part["wanted_delivered_fraction"].mean()
            row[f"{method}_sum_rate_mbps"] = part["sum_rate_mbps"].mean()
        for a, b in CONDITION_PAIRS:
            for metric in ("ap50", "ap70"):
                mean, half, _ = _paired(group, a, b, metric)
                row[f"{a}_minus_{b}_{metric}"] = 100 * mean
                row[f"{a}_minus_{b}_{metric}_ci95"] = 100 * half
        out.append(row)
    return pd.DataFrame(out)


def bandwidth_rise(rows: pd.DataFrame, low: float = 2.5, high: float = 3.5) -> pd.DataFrame:
    """Per (scene, rate model, method): AP at ``high`` MHz minus at ``low``, paired by seed
    (200 ms; points)."""
    out = []
    runs = rows[(rows["rate_model"] != "") & (rows["period_ms"] == 200)]
    for (scene, model, method), group in runs.groupby(["scene", "rate_model", "method"]):
        by = group.set_index(["bandwidth_mhz", "seed"])
        if low not in by.index.get_level_values(0) or high not in by.index.get_level_values(0):
            continue
        row = {"scene": scene, "rate_model": model, "method": method}
        for metric in ("ap50", "ap70"):
            diff = (by.loc[high][metric] - by.loc[low][metric]).dropna()
            mean, half = mean_ci95(diff, len(diff))
            row[metric], row[f"{metric}_ci95"] = 100 * mean, 100 * half
        out.append(row)
    return pd.DataFrame(out)


def _met(verdict) -> bool:
    """A criterion's verdict as a bool: True only where it was measured and holds."""
    return isinstance(verdict, (bool, np.bool_)) and bool(verdict)


def evaluate_rule(
    bounds: pd.DataFrame, conditions_: pd.DataFrame, rise: pd.DataFrame
) -> pd.DataFrame:
    """The rule of docs/results.md on every candidate (scene x realisable rate model), in the
    rule's order: each criterion's value and verdict (NaN / None where stage 2 did not run),
    the count met, and ``chosen`` on the first candidate meeting all four."""
    order = [name for name, _ in scenes()]
    rows = []
    for scene in order:
        bound = bounds[bounds["scene"] == scene]
        for model in REALISABLE:
            row = {"scene": scene, "rate_model": model, "c1_realisable": True}
            if len(bound):
                b = bound.iloc[0]
                best = max(
                    ("all_features", b["all_features_minus_rsu_ap50"]),
                    ("sparse_all", b["sparse_all_minus_rsu_ap50"]),
                    key=lambda item: item[1],
                )
                half = b[f"{best[0]}_minus_rsu_ap50_ci95"]
                row["bound_ap50"], row["bound_ap50_ci95"] = best[1], half
                row["c2_bounds"] = bool(best[1] >= BOUND_MIN_AP50 and best[1] - half > 0)
            at3 = (
                conditions_
                if conditions_.empty
                else conditions_[
                    (conditions_["scene"] == scene)
                    & (conditions_["rate_model"] == model)
                    & (conditions_["bandwidth_mhz"] == 3.0)
                    & (conditions_["period_ms"] == 200)
                ]
            )
            if len(at3) and "oracle_wanted_delivered" in at3:
                delivered = float(at3.iloc[0]["oracle_wanted_delivered"])
                row["oracle_wanted_delivered"] = delivered
                row["c3_capacity_bound"] = bool(delivered <= ORACLE_MAX_DELIVERY)
            mine = (
                rise
                if rise.empty
                else rise[
                    (rise["scene"] == scene)
                    & (rise["rate_model"] == model)
                    & rise["method"].isin(BASELINES)
                ].set_index("method")
            )
            if set(BASELINES) <= set(mine.index):
                for method in BASELINES:
                    row[f"rise_{method}_ap50"] = float(mine.loc[method, "ap50"])
                row["c4_bandwidth_binds"] = bool((mine.loc[list(BASELINES), "ap50"] > 0).all())
            rows.append(row)
    table = pd.DataFrame(rows)
    criteria = ["c1_realisable", "c2_bounds", "c3_capacity_bound", "c4_bandwidth_binds"]
    for column in criteria:
        if column not in table:
            table[column] = None
    table["criteria_met"] = table[criteria].apply(lambda r: sum(map(_met, r)), axis=1)
    table["chosen"] = False
    passing = table.index[table["criteria_met"] == len(criteria)]
    if len(passing):
        table.loc[passing[0], "chosen"] = True
    return table


# -- running it -------------------------------------------------------------------------------


def _part_path(out: Path, scene: str, seed: int, stage: int) -> Path:
    return out / "parts" / f"stage{stage}_{scene.replace('/', '_')}_seed{seed}.csv"


def _run_jobs(jobs, net, detector_path, episodes, gap_s, workers, out) -> None:
    """Run (stage, scene, overrides, seed, conditions) jobs not yet on disk, ``workers`` at a
    time, each part written atomically as it ends (a rerun resumes)."""
    from racooper_sumo.io import write_csv_atomic

    todo = [j for j in jobs if not _part_path(out, j[1], j[3], j[0]).is_file()]
    if not todo:
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {
            pool.submit(
                _scene_seed, scene, overrides, str(net),
                None if detector_path is None else str(detector_path), seed, episodes,
                conditions_, gap_s,
            ): (stage, scene, seed)
            for stage, scene, overrides, seed, conditions_ in todo
        }  # fmt: skip
        for future, (stage, scene, seed) in futures.items():
            write_csv_atomic(future.result(), _part_path(out, scene, seed, stage))


def _load_parts(out: Path) -> pd.DataFrame:
    """Every part on disk; a scene's stage-2 parts replace its stage-1 parts (the same bounds,
    recomputed beside the conditions)."""
    parts = sorted((out / "parts").glob("stage*_seed*.csv"))
    if not parts:
        return pd.DataFrame()
    frames = []
    for path in parts:
        frame = pd.read_csv(path, keep_default_na=True)
        frame["rate_model"] = frame["rate_model"].fillna("")
        frame["stage"] = int(path.name[5])
        frames.append(frame)
    rows = pd.concat(frames, ignore_index=True)
    staged = rows.groupby(["scene", "seed"])["stage"].transform("max")
    return rows[rows["stage"] == staged].drop(columns="stage").reset_index(drop=True)


def run_map(
    net: str | Path,
    detector_path: str | Path | None,
    seeds: Sequence[int],
    episodes: int,
    out: Path,
    workers: int = 2,
    gap_s: float = 2.0,
    log=print,
) -> dict[str, pd.DataFrame]:
    """Stage 1 on every scene, then stage 2 on the scenes passing criterion 2 in the rule's
    order until a candidate meets the whole rule. Returns the tables (see `tables`)."""
    all_scenes = scenes()
    stage1 = [(1, name, overrides, int(s), ()) for name, overrides in all_scenes for s in seeds]
    log(f"stage 1: bounds of {len(all_scenes)} scenes x {len(seeds)} seeds")
    _run_jobs(stage1, net, detector_path, episodes, gap_s, workers, out)
    result = tables(_load_parts(out))
    passing = result["rule"].groupby("scene", sort=False)["c2_bounds"].first()
    for name, overrides in all_scenes:
        if not _met(passing.get(name)):
            continue
        if result["rule"]["chosen"].any():
            break
        log(f"stage 2: {name}, {len(conditions())} conditions x {len(seeds)} seeds")
        jobs = [(2, name, overrides, int(s), tuple(conditions())) for s in seeds]
        _run_jobs(jobs, net, detector_path, episodes, gap_s, workers, out)
        result = tables(_load_parts(out))
    return result


def tables(rows: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """The map's tables from its rows: ``rows`` (one per scene, seed, condition and method),
    ``bounds``, ``conditions``, ``bandwidth_rise`` and ``rule``."""
    bounds = bounds_table(rows)
    conditions_ = condition_table(rows)
    rise = bandwidth_rise(rows)
    return {
        "rows": rows,
        "bounds": bounds,
        "conditions": conditions_,
        "bandwidth_rise": rise,
        "rule": evaluate_rule(bounds, conditions_, rise),
    }


def summary_lines(result: dict[str, pd.DataFrame]) -> list[str]:
    """The rule's verdict per candidate and the chosen default, as printed and saved."""
    lines = ["scene                              rate model          bound  oracle   rise(MR/R/MF)"
             "  met"]  # fmt: skip
    for _, r in result["rule"].iterrows():
        bound = f"{r.get('bound_ap50', np.nan):+5.1f}" if "bound_ap50" in r else "    -"
        delivered = r.get("oracle_wanted_delivered", np.nan)
        delivered = "    -" if pd.isna(delivered) else f"{delivered:5.2f}"
        rises = [r.get(f"rise_{m}_ap50", np.nan) for m in BASELINES]
        rise = "-" if any(pd.isna(v) for v in rises) else "/".join(f"{v:+.1f}" for v in rises)
        mark = "  <- default" if r["chosen"] else ""
        lines.append(
            f"{r['scene']:34s} {r['rate_model']:18s} {bound}  {delivered}  {rise:15s}"
            f" {r['criteria_met']}/4{mark}"
        )
    chosen = result["rule"][result["rule"]["chosen"]]
    if len(chosen):
        c = chosen.iloc[0]
        lines.append(f"default: {c['scene']} with {c['rate_model']}")
    else:
        best = result["rule"].sort_values("criteria_met", ascending=False, kind="stable")
        c = best.iloc[0]
        lines.append(
            f"no candidate meets the rule; closest: {c['scene']} with {c['rate_model']} "
            f"({c['criteria_met']}/4)"
        )
    return lines


def plot_map(result: dict[str, pd.DataFrame], png: Path) -> Path:
    """One figure: per scene (rows) the bounds, and per realisable rate model the oracle's and
    Max Rate's delivery, the capacity ratio and oracle minus Max Rate against the bandwidth."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bounds, conds = result["bounds"], result["conditions"]
    names = [name for name, _ in scenes() if name in set(bounds["scene"])]
    fig, axes = plt.subplots(1, 4, figsize=(17, 0.5 * len(names) + 3.2))
    y = np.arange(len(names))
    b = bounds.set_index("scene").loc[names]
    ax = axes[0]
    for offset, bound, colour in ((-0.2, "all_features", "C0"), (0.2, "sparse_all", "C1")):
        ax.barh(y + offset, b[f"{bound}_minus_rsu_ap50"], height=0.38, color=colour,
                xerr=b[f"{bound}_minus_rsu_ap50_ci95"], label=f"{bound} - rsu_alone")  # fmt: skip
    ax.axvline(BOUND_MIN_AP50, color="k", ls="--", lw=1, label=f"criterion 2 ({BOUND_MIN_AP50:g})")
    ax.set_yticks(y, names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("AP@0.5 points above the RSU alone")
    ax.set_title("what the CAVs add (stage 1)")
    ax.legend(fontsize=7)
    panels = (
        ("oracle_wanted_delivered", "oracle: wanted cells delivered", ORACLE_MAX_DELIVERY),
        ("capacity_ratio", "Max Rate's bits / wanted bits", 1.0),
        ("oracle_minus_max_rate_ap50", "oracle - Max Rate, AP@0.5", 0.0),
    )
    runs = conds[conds["period_ms"] == 200] if len(conds) else conds
    for ax, (column, title, line) in zip(axes[1:], panels, strict=True):
        for (scene, model), group in runs.groupby(["scene", "rate_model"], sort=False):
            if column not in group:
                continue
            group = group.sort_values("bandwidth_mhz")
            style = {"nr_cqi": "-o", "truncated_shannon": "--s", "shannon": ":^"}[model]
            ax.plot(group["bandwidth_mhz"], group[column], style, ms=4,
                    label=f"{scene}, {model}")  # fmt: skip
        ax.axhline(line, color="k", lw=0.8, ls="--")
        ax.set_xlabel("bandwidth [MHz]")
        ax.set_title(f"{title} (stage 2)")
    handles, labels = axes[1].get_legend_handles_labels()
    if handles:
        axes[3].legend(handles, labels, fontsize=6, loc="best")
    fig.suptitle("regime map: scene levers x rate model x bandwidth (200 ms; paired over seeds)")
    fig.tight_layout()
    return save_figure(fig, png)
