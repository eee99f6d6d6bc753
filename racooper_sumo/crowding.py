"""The crowding sweep's grid and the rule that chooses task ``crowded`` from its results.

The sweep (`racooper-sumo experiment crowding`) runs every method at M link slots x total
bandwidth x period, with K = 2 RBs and the connected share that fills the slots,
``min(1, 0.15 M / 4)``. At each point the *yardstick* is the better of ``oracle`` and
``oracle_lookahead`` (where the look-ahead ran) by mean AP@0.5, the *best heuristic* the best of
`HEURISTICS` by mean AP@0.5, and the *lead* the yardstick minus the best heuristic, paired by
seed, with its 95% t-interval over the seeds. The rule (docs/results.md, "Task `crowded`: the
rule that chooses it from `experiment crowding`", committed before the sweep ran): among the
points whose lead's interval lies above 0, the one of largest mean lead; a tie (means within
`TIE_AP50`) goes to 3 MHz, then 200 ms, then the smaller M; if no interval lies above 0, the
point of largest mean lead, with the same ties. No learned policy's AP enters it.

AP values are fractions in [0, 1] as in the sweep's CSV; "points" in the docs are percent.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

NUM_LINKS = (4, 8, 12, 16)
"""M: link slots per RSU."""
BANDWIDTHS_MHZ = (1.0, 3.0, 5.0)
"""Total bandwidth B [MHz], split into `NUM_RBS` equal RBs."""
PERIODS_MS = (200, 100)
"""Perception period [ms]; the paper's first, so that its points are the first to finish."""
QUICK_NUM_LINKS = (4, 8)
QUICK_BANDWIDTHS_MHZ = (1.0, 3.0)
QUICK_PERIODS_MS = (200,)
NUM_RBS = 2
"""K, the paper's."""

PAPER_BANDWIDTH_MHZ = 3.0
PAPER_PERIOD_MS = 200
TIE_AP50 = 0.001
"""Two mean leads within this (0.1 point of AP@0.5) tie."""
TARGET_LEAD_AP50 = 0.02
"""The issue's target: the yardstick at least 2 points of AP@0.5 above the best heuristic."""

HEURISTICS = ("random", "max_rate", "weighted_max_rate", "max_features", "max_value")
"""The baselines the best heuristic is taken from (no learned policy, no ground truth)."""
YARDSTICKS = ("oracle", "oracle_lookahead")
"""The ground-truth allocators the yardstick is taken from."""
BOUNDS = ("rsu_alone", "all_features")
METHODS = (*HEURISTICS, *YARDSTICKS, *BOUNDS)
"""Every method the sweep runs (``oracle_lookahead`` only where `lookahead_affordable`)."""

LOOKAHEAD_MAX_LINKS = 4
"""``oracle_lookahead`` runs at the points with at most this many link slots; above, the
yardstick is ``oracle``. Set from its measured cost before the sweep ran (docs/crowding.md,
"Cost"): about twice the oracle's at M = 8 and 16, and the sweep without it already needs
about twice its budget."""


LATE_METHODS = ("oracle_lookahead",)
"""Run after every other method has run at every point: the costliest, and where it is
missing the yardstick is ``oracle``."""


def penetration(num_links: int) -> float:
    """The connected share that fills M slots: 0.15 at M = 4 (the default), scaled with M."""
    return min(1.0, 0.15 * num_links / 4)


class CrowdingPoint(NamedTuple):
    """One point of the sweep."""

    num_links: int
    bandwidth_mhz: float
    period_ms: int

    @property
    def name(self) -> str:
        """The sweep's x value, e.g. ``M16_3MHz_200ms``."""
        return f"M{self.num_links}_{self.bandwidth_mhz:g}MHz_{self.period_ms}ms"

    def overrides(self) -> dict:
        """Configuration overrides of the point (as a ``--config`` TOML would give them)."""
        return {
            "channel": {
                "num_links": self.num_links,
                "num_rbs": NUM_RBS,
                "bandwidth_hz": round(self.bandwidth_mhz * 1e6),
            },
            "traffic": {"cav_penetration": penetration(self.num_links)},
            "timing": {"period_ms": self.period_ms},
        }


def points(quick: bool = False) -> list[CrowdingPoint]:
    """The sweep's points, by period, then M, then bandwidth (the points of one (M, period)
    are neighbours: they share a SUMO run per seed)."""
    links = QUICK_NUM_LINKS if quick else NUM_LINKS
    bandwidths = QUICK_BANDWIDTHS_MHZ if quick else BANDWIDTHS_MHZ
    periods = QUICK_PERIODS_MS if quick else PERIODS_MS
    return [CrowdingPoint(m, b, p) for p in periods for m in links for b in bandwidths]


def parse_point(x: str) -> CrowdingPoint:
    """The point of a sweep x value (`CrowdingPoint.name`)."""
    try:
        links, bandwidth, period = str(x).split("_")
        return CrowdingPoint(
            int(links.removeprefix("M")),
            float(bandwidth.removesuffix("MHz")),
            int(period.removesuffix("ms")),
        )
    except ValueError:
        raise ValueError(
            f"crowding point {x!r}: expected M<links>_<bandwidth>MHz_<period>ms, "
            "e.g. M16_3MHz_200ms"
        ) from None


def lookahead_affordable(point: CrowdingPoint) -> bool:
    """Whether the sweep runs ``oracle_lookahead`` at ``point`` (`LOOKAHEAD_MAX_LINKS`)."""
    return point.num_links <= LOOKAHEAD_MAX_LINKS


def _t_interval(values: np.ndarray) -> tuple[float, float]:
    from racooper_sumo.reporting import mean_ci95

    return mean_ci95(pd.Series(values), len(values))


def _by_seed(frame: pd.DataFrame, method: str) -> pd.Series:
    rows = frame[frame["method"] == method]
    return rows.set_index("seed")["ap50"].astype(float).sort_index()


def leads(frame: pd.DataFrame) -> pd.DataFrame:
    """Per point of a sweep table (columns x, seed, method, ap50): the yardstick, the best
    heuristic, their mean AP@0.5 and the paired lead with its 95% t-interval half-width over
    the seeds both ran. A point without a yardstick or a heuristic is left out. Methods are
    compared on the seeds every compared method ran (a partly run method is not one of them
    until it has run them all)."""
    rows = []
    for x, group in frame.groupby("x", sort=False):
        point = parse_point(x)
        seeds = sorted(set(group["seed"]))
        complete = [
            m
            for m in group["method"].unique()
            if set(group[group["method"] == m]["seed"]) >= set(seeds)
        ]
        yardsticks = [m for m in YARDSTICKS if m in complete]
        heuristics = [m for m in HEURISTICS if m in complete]
        if not yardsticks or not heuristics:
            continue
        mean = {m: _by_seed(group, m).loc[seeds].mean() for m in (*yardsticks, *heuristics)}
        # max() keeps the first of equal means: YARDSTICKS' and HEURISTICS' order breaks ties.
        yardstick = max(yardsticks, key=lambda m: mean[m])
        best = max(heuristics, key=lambda m: mean[m])
        diff = _by_seed(group, yardstick).loc[seeds] - _by_seed(group, best).loc[seeds]
        lead, half = _t_interval(diff.to_numpy())
        rows.append(
            {
                "x": x,
                "num_links": point.num_links,
                "bandwidth_mhz": point.bandwidth_mhz,
                "period_ms": point.period_ms,
                "seeds": len(seeds),
                "yardstick": yardstick,
                "yardstick_ap50": mean[yardstick],
                "best_heuristic": best,
                "best_heuristic_ap50": mean[best],
                "lead_ap50": lead,
                "lead_ap50_ci95": half,
                "above_zero": bool(lead - half > 0),
            }
        )
    return pd.DataFrame(rows)


class Choice(NamedTuple):
    """What the rule chose: the point, its lead and how it was reached."""

    point: CrowdingPoint
    lead_ap50: float
    lead_ap50_ci95: float
    yardstick: str
    best_heuristic: str
    above_zero: bool
    """Whether the chosen lead's interval lies above 0 (False: the rule's fallback)."""
    target_met: bool
    """Whether the mean lead reaches `TARGET_LEAD_AP50`."""


def choose(table: pd.DataFrame) -> Choice:
    """Apply the rule to a `leads` table. Ties (means within `TIE_AP50` of the largest) go to
    the paper's bandwidth, then its period, then the smaller M; the rule leaves nothing else
    to break (two non-paper bandwidths at the same M and period), which goes to the larger
    mean lead, then the sweep's order."""
    if table.empty:
        raise ValueError("no point of the sweep has both a yardstick and a heuristic run")
    above = table[table["above_zero"]]
    pool = above if len(above) else table
    top = pool["lead_ap50"].max()
    tied = pool[pool["lead_ap50"] >= top - TIE_AP50].copy()
    tied["_order"] = range(len(tied))
    tied = tied.sort_values(
        ["bandwidth_mhz", "period_ms", "num_links", "lead_ap50", "_order"],
        key=lambda c: _tie_key(c),
        ascending=[True, True, True, False, True],
        kind="stable",
    )
    row = tied.iloc[0]
    return Choice(
        CrowdingPoint(int(row["num_links"]), float(row["bandwidth_mhz"]), int(row["period_ms"])),
        float(row["lead_ap50"]),
        float(row["lead_ap50_ci95"]),
        str(row["yardstick"]),
        str(row["best_heuristic"]),
        bool(row["above_zero"]),
        bool(row["lead_ap50"] >= TARGET_LEAD_AP50),
    )


def _tie_key(column: pd.Series) -> pd.Series:
    """Sort keys of the rule's ties: the paper's bandwidth and period first (0), others after."""
    if column.name == "bandwidth_mhz":
        return (~np.isclose(column.astype(float), PAPER_BANDWIDTH_MHZ)).astype(int)
    if column.name == "period_ms":
        return (column.astype(int) != PAPER_PERIOD_MS).astype(int)
    return column


def paired_against_best(frame: pd.DataFrame) -> pd.DataFrame:
    """Every method minus the point's best heuristic (by mean AP@0.5), paired by seed: x,
    method, reference, seeds, then mean and 95% half-width of AP@0.5 and AP@0.7."""
    from racooper_sumo.reporting import mean_ci95

    rows = []
    for x, group in frame.groupby("x", sort=False):
        heuristics = [m for m in HEURISTICS if m in set(group["method"])]
        if not heuristics:
            continue
        means = {m: group[group["method"] == m]["ap50"].astype(float).mean() for m in heuristics}
        best = max(heuristics, key=lambda m: means[m])
        ref = group[group["method"] == best].set_index("seed")
        for method, other in group[group["method"] != best].groupby("method", sort=False):
            other = other.set_index("seed")
            common = other.index.intersection(ref.index)
            row = {"x": x, "method": method, "reference": best, "seeds": len(common)}
            for metric in ("ap50", "ap70"):
                diff = other.loc[common, metric].astype(float) - ref.loc[common, metric].astype(
                    float
                )
                row[metric], row[f"{metric}_ci95"] = mean_ci95(diff, len(common))
            rows.append(row)
    columns = ["x", "method", "reference", "seeds", "ap50", "ap50_ci95", "ap70", "ap70_ci95"]
    return pd.DataFrame(rows, columns=columns)


def plot(frame: pd.DataFrame, png: Path, methods: Sequence[str] = METHODS) -> Path:
    """One figure of what the rule weighs: a panel per (period, bandwidth), every method's
    AP@0.5 minus the point's best heuristic [points] against M, paired by seed with its 95%
    t-interval (`paired_against_best`). The yardsticks thick, the heuristics thin (the best at
    0, marked by a square in its colour), ``all_features`` dashed (the headroom left), a dotted
    line at the target's +2 points; ``rsu_alone`` is left out (tens of points below: its rows
    are in the CSV). Written atomically."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from racooper_sumo.reporting import save_figure

    paired = paired_against_best(frame)
    paired = paired[paired["method"] != "rsu_alone"]
    paired = paired.assign(**_point_columns(paired["x"]))
    grid = frame.assign(**_point_columns(frame["x"]))
    periods = sorted(grid["period_ms"].unique(), reverse=True)
    bandwidths = sorted(grid["bandwidth_mhz"].unique())
    fig, axes = plt.subplots(
        len(periods),
        len(bandwidths),
        figsize=(max(3.6 * len(bandwidths), 9.0), 2.8 * len(periods) + 1.2),
        sharex=True,
        sharey=True,
        squeeze=False,
    )
    shown = [m for m in methods if m in set(frame["method"]) and m != "rsu_alone"]
    shown += [m for m in frame["method"].unique() if m not in shown and m != "rsu_alone"]
    colours = {m: f"C{i % 10}" for i, m in enumerate(shown)}
    for r, period in enumerate(periods):
        for c, bandwidth in enumerate(bandwidths):
            ax = axes[r][c]
            cell = paired[(paired["period_ms"] == period) & (paired["bandwidth_mhz"] == bandwidth)]
            for method in shown:
                rows = cell[cell["method"] == method].sort_values("num_links")
                style = {"color": colours[method], "marker": "o", "markersize": 3, "capsize": 2}
                if method in BOUNDS:
                    style.update(color="0.45", linestyle="--", marker="^")
                elif method in YARDSTICKS:
                    style.update(linewidth=2.2)
                else:
                    style.update(linewidth=0.9)
                # A heuristic that is the best at a point has no row there: it is the 0 line.
                ax.errorbar(
                    rows["num_links"],
                    100 * rows["ap50"],
                    yerr=100 * rows["ap50_ci95"],
                    label=method,
                    **style,
                )
            for links, best in cell.groupby("num_links")["reference"].first().items():
                ax.plot(links, 0.0, "s", color=colours.get(best, "black"), markersize=6, zorder=3)
            ax.axhline(0.0, color="black", linewidth=0.8)
            ax.axhline(100 * TARGET_LEAD_AP50, color="black", linewidth=0.8, linestyle=":")
            ax.set_title(f"{bandwidth:g} MHz, {period} ms", fontsize=9)
            ax.grid(alpha=0.3)
            if r == len(periods) - 1:
                ax.set_xlabel("link slots M (penetration 0.15 M/4)")
            if c == 0:
                ax.set_ylabel("minus best heuristic,\nAP@0.5 [points]")
            ax.set_xticks(sorted(grid["num_links"].unique()))
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color="0.45" if m in BOUNDS else colours[m], marker="o", markersize=3,
               linestyle="--" if m in BOUNDS else "-", linewidth=2.2 if m in YARDSTICKS else 0.9)
        for m in shown
    ]  # fmt: skip
    handles.append(Line2D([], [], color="0.3", marker="s", linestyle="", markersize=6))
    labels = [*shown, "the best heuristic (its colour) at 0"]
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=7)
    fig.suptitle(
        f"experiment crowding, K = {NUM_RBS}: each method minus the point's best heuristic, "
        f"paired over {grid['seed'].nunique()} seeds (95% t-intervals); dotted: +2 points",
        fontsize=9,
    )
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return save_figure(fig, png)


def _point_columns(xs: pd.Series) -> dict[str, list]:
    parsed = [parse_point(x) for x in xs]
    return {
        "num_links": [p.num_links for p in parsed],
        "bandwidth_mhz": [p.bandwidth_mhz for p in parsed],
        "period_ms": [p.period_ms for p in parsed],
    }


def summary_lines(table: pd.DataFrame) -> list[str]:
    """The leads of a `leads` table, one line a point, then the rule's choice."""
    if table.empty:
        return [
            "no point has both a yardstick (oracle, oracle_lookahead) and a heuristic run on "
            "every seed: the rule needs both"
        ]
    lines = ["yardstick minus best heuristic, AP@0.5 [points], paired 95% t-interval:"]
    for row in table.itertuples():
        mark = "  interval above 0" if row.above_zero else ""
        lines.append(
            f"  {row.x:<16} {row.yardstick} {100 * row.yardstick_ap50:.2f} - "
            f"{row.best_heuristic} {100 * row.best_heuristic_ap50:.2f} = "
            f"{100 * row.lead_ap50:+.2f} +- {100 * row.lead_ap50_ci95:.2f} ({row.seeds} seeds)"
            f"{mark}"
        )
    choice = choose(table)
    how = "its interval above 0" if choice.above_zero else "no interval above 0: the largest lead"
    target = "met" if choice.target_met else "not met: refuted with this sweep"
    lines.append(
        f"the rule chooses {choice.point.name} ({how}): {choice.yardstick} minus "
        f"{choice.best_heuristic} {100 * choice.lead_ap50:+.2f} +- "
        f"{100 * choice.lead_ap50_ci95:.2f} AP@0.5; the target of 2 points is {target}"
    )
    return lines


TASK_EPISODES = 60
"""Live periods a seed of task ``crowded``'s test protocol, as the other single-RSU tasks'..."""
TASK_EPISODES_LARGE_M = 20
"""... except at M >= 12, where a period of every reference method costs 3-4 times the
default's (the oracle's search above all; docs/crowding.md, "Cost")."""


def task_episodes(point: CrowdingPoint) -> int:
    """Periods a seed of the task's test protocol at ``point``."""
    return TASK_EPISODES if point.num_links <= 8 else TASK_EPISODES_LARGE_M


def task_toml(choice: Choice) -> str:
    """The text of task ``crowded``'s file (racooper_sumo/tasks/crowded.toml) for the rule's
    ``choice``: its point's overrides on the bundled intersection, the test protocol (seeds
    0-9, `task_episodes`), every baseline, the yardsticks (the look-ahead where the sweep ran
    it) and both bounds as reference methods, and how it was chosen."""
    point = choice.point
    yardsticks = [m for m in YARDSTICKS if m != "oracle_lookahead" or lookahead_affordable(point)]
    methods = ", ".join(f'"{m}"' for m in (*HEURISTICS, *yardsticks, *BOUNDS))
    overrides = point.overrides()
    interval = "above 0" if choice.above_zero else "not above 0 (no point's was: the fallback)"
    target = "meets" if choice.target_met else "falls short of"
    episodes = task_episodes(point)
    why = "" if episodes == TASK_EPISODES else " (a period costs 3-4 times the default's)"
    description = (
        f"a crowded RSU: M = {point.num_links} link slots, "
        f"{100 * penetration(point.num_links):.0f}% connected, {point.bandwidth_mhz:g} MHz over "
        f"K = {NUM_RBS} RBs, {point.period_ms} ms periods"
    )
    channel, traffic = overrides["channel"], overrides["traffic"]
    lines = [
        "# Task `crowded`: the point of `experiment crowding` that the rule committed before the",
        '# sweep chose (docs/results.md, "Task `crowded`: the rule that chooses it";',
        "# docs/crowding.md).",
        "[task]",
        f'description = "{description}"',
        'net = "intersection"',
        f"reference_methods = [{methods}]",
        'notes = """',
        "Chosen by the rule from the crowding sweep (seeds 600-604, 10 periods each): here",
        f"{choice.yardstick} leads the best heuristic, {choice.best_heuristic}, by "
        f"{100 * choice.lead_ap50:+.2f} +- {100 * choice.lead_ap50_ci95:.2f} AP@0.5",
        f"(paired 95% t-interval, {interval}), which {target} the target of 2 points.",
        "The connected share fills the slots: traffic.cav_penetration = min(1, 0.15 M / 4).",
        "Every other value is the default. The test protocol runs "
        f'{episodes} periods a seed{why}."""',
        "",
        "[protocol]",
        "first_seed = 0",
        "seeds = 10",
        f"episodes = {episodes}",
        "",
        "[config.channel]",
        f"num_links = {channel['num_links']}",
        f"num_rbs = {channel['num_rbs']}",
        f"bandwidth_hz = {channel['bandwidth_hz']}",
        "",
        "[config.traffic]",
        f"cav_penetration = {traffic['cav_penetration']!r}",
        "",
        "[config.timing]",
        f"period_ms = {overrides['timing']['period_ms']}",
    ]
    return "\n".join(lines) + "\n"


def leads_markdown(table: pd.DataFrame) -> str:
    """A `leads` table as markdown, AP@0.5 in percent (docs/crowding.md's table): a row per
    point, the yardstick, the best heuristic, the lead with its paired 95% t-interval."""
    lines = [
        "| M | bandwidth | period | yardstick | best heuristic | lead, AP@0.5 [points] |",
        "|---|---|---|---|---|---|",
    ]
    for row in table.itertuples():
        lead = f"{100 * row.lead_ap50:+.2f} ± {100 * row.lead_ap50_ci95:.2f}"
        lines.append(
            f"| {row.num_links} | {row.bandwidth_mhz:g} MHz | {row.period_ms} ms | "
            f"{row.yardstick} {100 * row.yardstick_ap50:.2f} | "
            f"{row.best_heuristic} {100 * row.best_heuristic_ap50:.2f} | "
            f"{f'**{lead}**' if row.above_zero else lead} |"
        )
    return "\n".join(lines) + "\n"
