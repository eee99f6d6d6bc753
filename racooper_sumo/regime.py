"""Measurements of the delivery regime: does what the CAVs send change what the RSU detects?

`scene_measures` looks at one perceived scene without any channel: AP and L_det against the
number of cells each CAV sends (top-gain first, random cells, or only the two CAVs of the best
links), and each CAV's true value (the L_det drop when all of its cells reach the RSU, and no
other CAV's) beside its value signal v_m (Eq. 19). `measure_regime` runs those on the live
scenes of `run`, with the methods on the same periods (`rl.evaluate.run_episodes`);
`run_regime` does so for several seeds and bandwidths in processes and makes the tables of
``racooper-sumo experiment regime``.

Ranks: Spearman's rho between v_m and the true values of the CAVs of one scene (scenes with at
least three CAVs), averaged over scenes; the hit rate is how often argmax v_m is the CAV of
largest true value.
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
from scipy.stats import spearmanr

from racooper_sumo.config import SimConfig
from racooper_sumo.perception.loss import detection_loss, encode_targets
from racooper_sumo.perception.metrics import ap_at
from racooper_sumo.perception.model import BevDetector
from racooper_sumo.perception.postprocess import detect
from racooper_sumo.perception.quantise import quantise
from racooper_sumo.perception.selection import (
    gain_map,
    request_map,
    sparse_confidence,
    top_budget_masks,
)
from racooper_sumo.reporting import mean_ci95, save_figure

CELL_COUNTS = (0, 1, 2, 4, 8, 16, 32, 64, 128, 256)
"""Cells per CAV of the delivery curve (``all`` is added: every cell with positive gain)."""

CURVE_KINDS = ("top_gain", "random_cells", "two_cavs")
"""top_gain: each CAV its n cells of highest gain; random_cells: n of its sendable cells drawn
uniformly; two_cavs: top-gain, but only the two CAVs nearest the RSU (the strongest links on
average, those Max Rate serves most)."""

MIN_CAVS_FOR_RANK = 3


class SceneMeasures(NamedTuple):
    curve: list[dict]
    """One row per (kind, n): det_loss and the detections (for AP over scenes)."""
    cavs: list[dict]
    """One row per present CAV: v_m^1, true value, sendable cells, distance to the RSU."""


def received_and_confidences(detector: BevDetector, config: SimConfig, encoded):
    """The CAV features as the RSU receives them (quantised), C_0 [1, H, W] and the CAVs'
    dense confidence C_m [1, M, H, W], zero on padded slots."""
    rsu, mask = encoded.rsu_features, encoded.cav_mask
    cavs = quantise(encoded.cav_features, config.features.bits_per_value)
    rsu_conf = detector.confidence(rsu)
    cav_conf = detector.confidence(cavs.flatten(0, 1)).view(1, mask.shape[1], *rsu_conf.shape[-2:])
    return cavs, rsu_conf, cav_conf * mask[:, :, None, None]


def fused_outcomes(detector: BevDetector, config: SimConfig, encoded, cavs, sent, gt_boxes):
    """L_det [B] and detections of the RSU fusing the cells ``sent`` [B, M, H, W] of ``cavs``."""
    rsu, mask = encoded.rsu_features, encoded.cav_mask
    batch = len(sent)
    fused = detector.fuse(
        rsu.expand(batch, *rsu.shape[1:]),
        cavs.expand(batch, *cavs.shape[1:]),
        sent,
        mask.expand(batch, -1),
    )
    head = detector.heads(fused)
    targets = encode_targets([gt_boxes] * batch, config.perception, config.features)
    loss = detection_loss(head, targets, config.perception).total.numpy()
    return loss, detect(head, config.perception)


def sendable_gain(detector: BevDetector, config: SimConfig, encoded):
    """The received CAV features (`received_and_confidences`) and each cell's gain G_m^1
    [1, M, H, W] (Eq. 5) on the sparse confidence the CAVs transmit: the cells a CAV would send
    are those of positive gain."""
    cavs, rsu_conf, cav_conf = received_and_confidences(detector, config, encoded)
    cav_conf = sparse_confidence(cav_conf, config.perception.sparse_confidence_threshold)
    return cavs, gain_map(cav_conf, request_map(rsu_conf))


@torch.no_grad()
def scene_measures(
    detector: BevDetector,
    config: SimConfig,
    encoded,
    gt_boxes: np.ndarray,
    cav_distance_m: np.ndarray,
    rng: np.random.Generator,
    cell_counts: Sequence[int] = CELL_COUNTS,
) -> SceneMeasures:
    """The delivery curve and the per-CAV values of one scene (an `EncodedBatch` of one)."""
    mask = encoded.cav_mask
    num_cavs = mask.shape[1]
    cavs, gain = sendable_gain(detector, config, encoded)  # gain [1, M, H, W]
    value = gain.sum(dim=(-2, -1))[0].numpy()
    sendable = gain[0] > 0
    none = torch.zeros_like(gain, dtype=torch.bool)

    masks, labels = [none[0]], []  # the RSU alone first: the base of the true values
    counts = list(cell_counts) + [None]
    order_alpha = np.argsort(cav_distance_m + np.where(mask[0].numpy(), 0.0, np.inf))
    two = torch.zeros(num_cavs, dtype=torch.bool)
    two[torch.from_numpy(order_alpha[:2].copy())] = True
    two &= mask[0]
    for kind in CURVE_KINDS:
        for n in counts:
            budget = torch.full((1, num_cavs), float("inf") if n is None else float(n))
            if kind == "random_cells":
                noise = torch.from_numpy(rng.random(gain.shape)).to(gain.dtype)
                sent = top_budget_masks(torch.where(sendable, noise + 1e-6, 0.0), budget, none)
            else:
                if kind == "two_cavs":
                    budget = torch.where(two[None], budget, 0.0)
                sent = top_budget_masks(gain, budget, none)
            masks.append(sent[0])
            labels.append((kind, "all" if n is None else str(n), int(sent.sum())))
    for m in range(num_cavs):  # each CAV alone, every cell it has (whatever the threshold)
        alone = torch.zeros_like(gain[0], dtype=torch.bool)
        alone[m] = True
        masks.append(alone)
    loss, dets = fused_outcomes(detector, config, encoded, cavs, torch.stack(masks), gt_boxes)
    base_loss = float(loss[0])
    curve = [
        {"kind": kind, "cells": n, "cells_sent": sent_count, "det_loss": float(loss[1 + i]),
         "detections": dets[1 + i]}
        for i, (kind, n, sent_count) in enumerate(labels)
    ]  # fmt: skip
    cav_rows = []
    for m in range(num_cavs):
        if not bool(mask[0, m]):
            continue
        cav_rows.append(
            {
                "cav": m,
                "value": float(value[m]),
                "true_value": base_loss - float(loss[1 + len(labels) + m]),
                "sendable_cells": int(sendable[m].sum()),
                "distance_m": float(cav_distance_m[m]),
            }
        )
    return SceneMeasures(curve, cav_rows)


def curve_table(curves: Sequence[tuple[int, int, list[dict]]], ground_truth: dict) -> pd.DataFrame:
    """AP@0.5/0.7 and mean L_det per (seed, kind, cells) over the scenes of each seed.

    ``curves``: (seed, episode, curve rows) per scene; ``ground_truth[(seed, episode)]``.
    """
    grouped: dict[tuple[int, str, str], list] = {}
    for seed, episode, rows in curves:
        for row in rows:
            grouped.setdefault((seed, row["kind"], row["cells"]), []).append((episode, row))
    out = []
    for (seed, kind, cells), items in grouped.items():
        dets = [row["detections"] for _, row in items]
        gts = [ground_truth[(seed, episode)] for episode, _ in items]
        ap = ap_at(dets, gts)
        out.append(
            {
                "seed": seed,
                "kind": kind,
                "cells": cells,
                "ap50": ap["ap50"],
                "ap70": ap["ap70"],
                "det_loss": float(np.mean([row["det_loss"] for _, row in items])),
                "cells_sent": float(np.mean([row["cells_sent"] for _, row in items])),
            }
        )
    return pd.DataFrame(out)


def value_rank_table(cavs: pd.DataFrame) -> pd.DataFrame:
    """Per seed: mean within-scene Spearman rho of v_m against the true value, and the hit
    rate of argmax v_m, over scenes with at least MIN_CAVS_FOR_RANK CAVs."""
    rows = []
    for seed, group in cavs.groupby("seed"):
        rhos, hits = [], []
        for _, scene in group.groupby("episode"):
            if len(scene) < MIN_CAVS_FOR_RANK or scene["true_value"].nunique() < 2:
                continue
            if scene["value"].nunique() < 2:
                rhos.append(0.0)
            else:
                rhos.append(float(spearmanr(scene["value"], scene["true_value"]).statistic))
            hits.append(scene["value"].idxmax() == scene["true_value"].idxmax())
        rows.append(
            {
                "seed": seed,
                "scenes": len(rhos),
                "value_rank_rho": float(np.mean(rhos)) if rhos else float("nan"),
                "best_cav_hit_rate": float(np.mean(hits)) if hits else float("nan"),
                "chance_hit_rate": float(
                    np.mean([1 / n for n in group.groupby("episode").size() if n >= 3])
                )
                if rhos
                else float("nan"),
            }
        )
    return pd.DataFrame(rows)


REGIME_METHODS = ("oracle", "max_rate", "max_features", "weighted_max_rate", "random",
                  "rsu_alone", "all_features")  # fmt: skip


THRESHOLDS = (0.0, 0.01, 0.05, 0.1, 0.2, 0.3, 0.5)
"""Sparse-confidence thresholds of the value-signal sweep (`threshold_rows`)."""


@torch.no_grad()
def threshold_rows(
    detector: BevDetector,
    config: SimConfig,
    encoded,
    gt_boxes: np.ndarray,
    cav_rows: Sequence[dict],
    thresholds: Sequence[float] = THRESHOLDS,
) -> tuple[list[dict], dict[float, np.ndarray]]:
    """Per threshold: each CAV's v_m and sendable cells under that threshold beside its true
    value (threshold-free: from ``cav_rows`` of `scene_measures`), and the detections with
    every sendable cell fused. The confidences are computed once, the fusions in one batch."""
    cavs, rsu_conf, dense = received_and_confidences(detector, config, encoded)
    request = request_map(rsu_conf)
    rows, sent = [], []
    for threshold in thresholds:
        gain = gain_map(sparse_confidence(dense, float(threshold)), request)[0]
        value = gain.sum(dim=(-2, -1)).numpy()
        sent.append(gain > 0)
        for row in cav_rows:
            m = row["cav"]
            rows.append(
                {
                    "threshold": threshold,
                    **row,
                    "value": float(value[m]),
                    "sendable_cells": int((gain[m] > 0).sum()),
                }
            )
    _, dets = fused_outcomes(detector, config, encoded, cavs, torch.stack(sent), gt_boxes)
    return rows, dict(zip(thresholds, dets, strict=True))


def threshold_table(rows: pd.DataFrame, detections: dict, ground_truth: dict) -> pd.DataFrame:
    """Per threshold: v_m's rank correlation and hit rate (`value_rank_table`, mean over
    seeds), the median sendable cells of a CAV and the AP of fusing every sendable cell."""
    out = []
    for threshold, group in rows.groupby("threshold"):
        ranks = value_rank_table(group.reset_index(drop=True))
        keys = sorted(detections[threshold])
        ap = ap_at([detections[threshold][k] for k in keys], [ground_truth[k] for k in keys])
        out.append(
            {
                "threshold": threshold,
                "value_rank_rho": ranks["value_rank_rho"].mean(),
                "best_cav_hit_rate": ranks["best_cav_hit_rate"].mean(),
                "chance_hit_rate": ranks["chance_hit_rate"].mean(),
                "sendable_cells_median": float(group["sendable_cells"].median()),
                "ap50_all_sendable": ap["ap50"],
                "ap70_all_sendable": ap["ap70"],
            }
        )
    return pd.DataFrame(out)


class RegimeResult(NamedTuple):
    curve: pd.DataFrame
    """AP / L_det per (seed, kind, cells): `curve_table`."""
    cavs: pd.DataFrame
    """One row per (seed, episode, CAV): v_m, true value, sendable cells, distance."""
    value_rank: pd.DataFrame
    """`value_rank_table`."""
    methods: pd.DataFrame
    """One row per (seed, method): `summarize` of the run on the same periods."""
    threshold_cavs: pd.DataFrame
    """`threshold_rows` of every scene, with seed and episode."""
    threshold_detections: dict
    """threshold -> {(seed, episode): detections with every sendable cell fused}."""
    ground_truth: dict
    """(seed, episode) -> ground-truth boxes."""


def measure_regime(
    config: SimConfig,
    net_path: str | Path,
    detector: BevDetector,
    seeds: Sequence[int],
    episodes: int,
    methods: Sequence[str] = REGIME_METHODS,
    gap_s: float | None = None,
    sweep: bool = False,
) -> RegimeResult:
    """`scene_measures` on every live scene of ``run`` and the methods on the same periods;
    with ``sweep``, also `threshold_rows` of every scene."""

    from racooper_sumo.rl.evaluate import EPISODE_GAP_S, run_episodes, summarize

    curves, cav_rows, method_rows, ground_truth = [], [], [], {}
    sweep_rows: list[dict] = []
    sweep_detections: dict[float, dict] = {}
    for seed in seeds:
        seed_config = dataclasses.replace(config, seed=int(seed))
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5E6]))

        def on_scene(episode: int, scene, seed: int = int(seed), cfg=seed_config, rng=rng) -> None:
            rsu_x, rsu_y = scene.rsu_xy_m
            distance = np.hypot(scene.x_m - rsu_x, scene.y_m - rsu_y)
            measures = scene_measures(detector, cfg, scene.encoded, scene.gt_boxes, distance, rng)
            curves.append((seed, episode, measures.curve))
            ground_truth[(seed, episode)] = scene.gt_boxes
            for row in measures.cavs:
                cav_rows.append({"seed": seed, "episode": episode, **row})
            if sweep:
                rows, dets = threshold_rows(
                    detector, cfg, scene.encoded, scene.gt_boxes, measures.cavs
                )
                sweep_rows.extend({"seed": seed, "episode": episode, **r} for r in rows)
                for threshold, found in dets.items():
                    sweep_detections.setdefault(threshold, {})[(seed, episode)] = found

        result = run_episodes(
            seed_config,
            net_path,
            list(methods),
            episodes,
            detector,
            gap_s=EPISODE_GAP_S if gap_s is None else gap_s,
            on_scene=on_scene,
        )
        summary = summarize(result)
        summary.insert(0, "seed", int(seed))
        method_rows.append(summary)
    cavs = pd.DataFrame(cav_rows).reset_index(drop=True)
    return RegimeResult(
        curve=curve_table(curves, ground_truth),
        cavs=cavs,
        value_rank=value_rank_table(cavs),
        methods=pd.concat(method_rows, ignore_index=True),
        threshold_cavs=pd.DataFrame(sweep_rows),
        threshold_detections=sweep_detections,
        ground_truth=ground_truth,
    )


PAIRS = (
    ("oracle", "max_rate"),
    ("max_rate", "random"),
    ("max_rate", "max_features"),
    ("all_features", "max_rate"),
    ("all_features", "rsu_alone"),
    ("weighted_max_rate", "max_rate"),
)
"""(a, b): a minus b, paired by seed, in the regime's table (the headroom, the baselines' gaps
as the paper's Fig. 5 margins, how far Max Rate is from everything delivered, the bounds)."""

BANDWIDTH_MHZ = (2.5, 3.5)
BANDWIDTH_METHODS = ("max_rate", "random", "max_features")


def _regime_seed(
    config: SimConfig, net: str, detector_path: str | None, seed: int, episodes: int,
    methods: Sequence[str], sweep: bool,
) -> RegimeResult:  # fmt: skip
    """One seed in its own process (libsumo: one simulation per process)."""
    torch.set_num_threads(1)
    from racooper_sumo.perception.detector import load_detector

    detector = load_detector(detector_path, config.perception, config.features)
    return measure_regime(config, net, detector, [seed], episodes, methods, sweep=sweep)


def paired_differences(methods: pd.DataFrame, pairs=PAIRS) -> pd.DataFrame:
    """a minus b per pair over the seeds both ran: mean and 95% t-interval half-width."""

    rows = []
    by = methods.set_index(["method", "seed"])
    for a, b in pairs:
        if a not in by.index.get_level_values(0) or b not in by.index.get_level_values(0):
            continue
        row = {"a": a, "b": b}
        for metric in ("ap50", "ap70", "det_loss"):
            diff = (by.loc[a][metric] - by.loc[b][metric]).dropna()
            row[metric], row[f"{metric}_ci95"] = mean_ci95(diff, len(diff))
        row["seeds"] = int(len(diff))
        rows.append(row)
    return pd.DataFrame(rows)


def run_regime(
    config: SimConfig,
    net: str | Path,
    detector_path: str | Path | None,
    seeds: Sequence[int],
    episodes: int,
    workers: int = 2,
) -> dict[str, pd.DataFrame]:
    """Every table of ``experiment regime``: the curve, the value ranks, the CAVs, the methods
    per seed at the configured bandwidth, three baselines at 2.5 / 3.5 MHz beside it, and the
    paired differences. One process per (bandwidth, seed), ``workers`` at a time."""

    jobs = [(config, list(REGIME_METHODS), config.channel.bandwidth_hz / 1e6)]
    for mhz in BANDWIDTH_MHZ:
        channel = dataclasses.replace(config.channel, bandwidth_hz=float(round(mhz * 1e6)))
        jobs.append((dataclasses.replace(config, channel=channel), list(BANDWIDTH_METHODS), mhz))
    context = multiprocessing.get_context("spawn")
    results: dict[tuple[int, int], RegimeResult] = {}
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {
            pool.submit(
                _regime_seed, overrides, str(net),
                None if detector_path is None else str(detector_path), int(seed), episodes,
                methods, j == 0,
            ): (j, int(seed))
            for j, (overrides, methods, _) in enumerate(jobs)
            for seed in seeds
        }  # fmt: skip
        for future, key in futures.items():
            results[key] = future.result()
    main = [results[(0, int(seed))] for seed in seeds]
    methods = pd.concat([r.methods for r in main], ignore_index=True)
    bandwidth = []
    for j, (_, _, mhz) in enumerate(jobs):
        frames = [results[(j, int(seed))].methods for seed in seeds]
        table = pd.concat(frames, ignore_index=True)
        table.insert(0, "bandwidth_mhz", mhz)
        bandwidth.append(table[table["method"].isin(BANDWIDTH_METHODS)])
    bandwidth = pd.concat(bandwidth, ignore_index=True)
    return {
        "curve": pd.concat([r.curve for r in main], ignore_index=True),
        "value_rank": pd.concat([r.value_rank for r in main], ignore_index=True),
        "cavs": pd.concat([r.cavs for r in main], ignore_index=True),
        "methods": methods,
        "paired": paired_differences(methods),
        "bandwidth": bandwidth,
        "bandwidth_paired": bandwidth_gain(bandwidth),
        "thresholds": threshold_table(
            pd.concat([r.threshold_cavs for r in main], ignore_index=True),
            {
                t: {k: v for r in main for k, v in r.threshold_detections.get(t, {}).items()}
                for t in THRESHOLDS
            },
            {k: v for r in main for k, v in r.ground_truth.items()},
        ),
    }


def bandwidth_gain(bandwidth: pd.DataFrame) -> pd.DataFrame:
    """Per method: AP at the highest bandwidth minus at the lowest, paired by seed."""

    low, high = bandwidth["bandwidth_mhz"].min(), bandwidth["bandwidth_mhz"].max()
    rows = []
    for method, group in bandwidth.groupby("method", sort=False):
        by = group.set_index(["bandwidth_mhz", "seed"])
        row = {"method": method, "from_mhz": low, "to_mhz": high}
        for metric in ("ap50", "ap70"):
            diff = (by.loc[high][metric] - by.loc[low][metric]).dropna()
            row[metric], row[f"{metric}_ci95"] = mean_ci95(diff, len(diff))
        rows.append(row)
    return pd.DataFrame(rows)


def summary_lines(tables: dict[str, pd.DataFrame]) -> list[str]:
    """The regime's figures in a few lines (printed by the command, quoted in the docs)."""
    lines = []
    curve = tables["curve"].groupby(["kind", "cells"], sort=False)[["ap50", "ap70"]].mean()
    for kind in CURVE_KINDS:
        points = curve.loc[kind]
        lines.append(
            f"{kind:>12}: AP@0.5 by cells per CAV: "
            + ", ".join(f"{n} {100 * v:.1f}" for n, v in points["ap50"].items())
        )
    rank = tables["value_rank"]
    lines.append(
        f"value: Spearman rho(v_m, true value) {rank['value_rank_rho'].mean():.2f} "
        f"(per seed {', '.join(f'{v:.2f}' for v in rank['value_rank_rho'])}); best-CAV hit "
        f"rate {rank['best_cav_hit_rate'].mean():.2f} (chance {rank['chance_hit_rate'].mean():.2f})"
    )
    cavs = tables["cavs"]
    lines.append(
        "CAV distance to the RSU [m]: p10/p50/p90 "
        + "/".join(f"{np.percentile(cavs['distance_m'], q):.0f}" for q in (10, 50, 90))
        + f"; sendable cells per CAV: median {cavs['sendable_cells'].median():.0f}"
    )
    methods = tables["methods"]
    per = methods.groupby("method", sort=False)
    cell_columns = [c for c in methods.columns if c.startswith("delivered_cells_cav")]
    for method, group in per:
        cells = group[cell_columns].mean() if cell_columns else []
        lines.append(
            f"{method:>18}: AP@0.5 {100 * group['ap50'].mean():.2f}, AP@0.7 "
            f"{100 * group['ap70'].mean():.2f}"
            + (
                f", cells a period {group['delivered_cells'].mean():.0f} (per slot "
                + " / ".join(f"{v:.0f}" for v in cells)
                + ")"
                if "delivered_cells" in group and group["delivered_cells"].notna().any()
                else ""
            )
        )
    for _, row in tables["paired"].iterrows():
        lines.append(
            f"{row['a']} - {row['b']}: AP@0.5 {100 * row['ap50']:+.2f} +- "
            f"{100 * row['ap50_ci95']:.2f}, AP@0.7 {100 * row['ap70']:+.2f} +- "
            f"{100 * row['ap70_ci95']:.2f} ({row['seeds']} seeds)"
        )
    for _, row in tables["thresholds"].iterrows():
        lines.append(
            f"threshold {row['threshold']:g}: rho {row['value_rank_rho']:.2f}, hit rate "
            f"{row['best_cav_hit_rate']:.2f}, sendable cells {row['sendable_cells_median']:.0f}, "
            f"AP@0.5 with every sendable cell {100 * row['ap50_all_sendable']:.1f}"
        )
    for _, row in tables["bandwidth_paired"].iterrows():
        lines.append(
            f"{row['method']} {row['to_mhz']:g} MHz - {row['from_mhz']:g} MHz: AP@0.5 "
            f"{100 * row['ap50']:+.2f} +- {100 * row['ap50_ci95']:.2f}, AP@0.7 "
            f"{100 * row['ap70']:+.2f} +- {100 * row['ap70_ci95']:.2f}"
        )
    return lines


def plot_regime(tables: dict[str, pd.DataFrame], png: Path) -> Path:
    """AP@0.5 against cells per CAV (three ways, bounds as lines), cells delivered per CAV slot
    per method, and the paired differences."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8))
    curve = tables["curve"].copy()
    methods = tables["methods"]
    ax = axes[0]
    for kind in CURVE_KINDS:
        part = curve[(curve["kind"] == kind) & (curve["cells"] != "all")]
        mean = part.groupby("cells", sort=False)["ap50"].mean()
        x = np.array([int(c) for c in mean.index]) + 0.5
        ax.plot(x, 100 * mean.values, marker="o", label=kind)
    for bound, style in (("rsu_alone", ":"), ("all_features", "--"), ("max_rate", "-.")):
        value = methods[methods["method"] == bound]["ap50"].mean()
        if np.isfinite(value):
            ax.axhline(100 * value, linestyle=style, color="grey", label=bound)
    ax.set_xscale("log")
    ax.set_xlabel("cells per CAV sent (+0.5, log)")
    ax.set_ylabel("AP@0.5 [%]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    ax = axes[1]
    columns = [c for c in methods.columns if c.startswith("delivered_cells_cav")]
    allocating = [m for m in methods["method"].unique() if methods[methods["method"] == m][
        "delivered_cells"].notna().any()]  # fmt: skip
    width = 0.8 / max(1, len(columns))
    for k, column in enumerate(columns):
        means = [methods[methods["method"] == m][column].mean() for m in allocating]
        ax.bar(np.arange(len(allocating)) + k * width, means, width, label=f"slot {k}")
    ax.set_xticks(np.arange(len(allocating)) + 0.4 - width / 2, allocating, rotation=30,
                  fontsize=7)  # fmt: skip
    ax.set_ylabel("cells delivered a period")
    ax.legend(fontsize=7)
    ax = axes[2]
    paired = tables["paired"]
    labels = [f"{a} - {b}" for a, b in zip(paired["a"], paired["b"], strict=True)]
    y = np.arange(len(paired))
    ax.errorbar(100 * paired["ap50"], y, xerr=100 * paired["ap50_ci95"], fmt="o", capsize=3,
                label="AP@0.5")  # fmt: skip
    ax.errorbar(100 * paired["ap70"], y + 0.2, xerr=100 * paired["ap70_ci95"], fmt="s",
                capsize=3, label="AP@0.7")  # fmt: skip
    ax.axvline(0.0, color="black", linewidth=0.8)
    ax.set_yticks(y + 0.1, labels, fontsize=7)
    ax.set_xlabel("paired difference [AP points], 95% t-interval over seeds")
    ax.legend(fontsize=7)
    fig.suptitle("Delivery regime at the configured bandwidth and period", fontsize=9)
    fig.tight_layout()
    return save_figure(fig, png)
