"""Reference leaderboards: a task's test protocol run for some methods, ranked among every method.

A leaderboard is a task's test protocol (seeds ``first_seed .. first_seed + seeds - 1``,
``episodes`` live periods each; `racooper_sumo.tasks.Protocol`) run by `experiments.run_sweep`
for the methods asked for, one summary row per (seed, method). Every method's random stream is
keyed by its name (`rl.evaluate.method_rng`) and the scenes and channel draws by the seed alone,
so a method's rows do not depend on which other methods share the run: rows made earlier, alone
or with other methods, pair seed by seed with the rows of this run. The package ships such rows
for every task's reference methods (``racooper_sumo/data/leaderboards/<task>.csv``, one row per
(method, seed), with the configuration digest, code digest and date they were made with); a run
under the same configuration, seeds and periods takes the methods it did not run from there.

The table (`leaderboard_table`) has one row per method: AP@0.5 and AP@0.7 (fractions of 1) as
means over the seeds with 95% t-interval half-widths (`reporting.mean_ci95`), the means of the
sum rate [Mbit/s], the delivered cells, the wanted fraction and L_det, and the paired difference
(method minus reference, seed by seed, t-interval over the seeds both ran) of AP@0.5 and AP@0.7
against the best heuristic and against Max Rate; ranked by mean AP@0.5.
"""

from __future__ import annotations

import hashlib
import importlib.resources
from collections.abc import Callable, Iterable, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pandas as pd

from racooper_sumo.config import SimConfig
from racooper_sumo.io import write_csv_atomic, write_json_atomic, write_text_atomic

if TYPE_CHECKING:
    from racooper_sumo.rl.plugins import MethodSpec

HEURISTICS = ("random", "max_rate", "weighted_max_rate", "max_features", "max_value")
"""Allocating baselines without training; the best of them (highest mean AP@0.5 on the
leaderboard) is what every method is paired against."""

LEARNED = ("racooper", "flat_ppo")
"""The shipped trained policies."""

YARDSTICKS = ("oracle", "oracle_lookahead")
"""Allocators that read ground truth no RSU has: ranked, never the best heuristic."""

BOUNDS = ("rsu_alone", "all_features")
"""Nothing delivered, every cell delivered (`rl.evaluate.BOUNDS`): ranked, not allocators."""

KINDS = ("heuristic", "learned", "plugin", "yardstick", "bound")

MAX_RATE = "max_rate"

SWEEP_NAME = "leaderboard_seeds"
"""`run_sweep`'s experiment name: the run's own rows go to ``<out>/leaderboard_seeds.csv``."""

METRICS = ("ap50", "ap70", "sum_rate_mbps", "delivered_cells", "wanted_delivered_fraction",
           "det_loss")  # fmt: skip
"""Columns of the table, in order; AP with an interval, the others as means over seeds."""

PAIRED = ("ap50", "ap70")
"""Metrics of the paired differences."""

NOT_METRICS = ("x", "seed", "method", "episodes", "periods", "config_digest", "code_digest",
               "made", "source")  # fmt: skip
"""Columns of a per-seed row that describe it rather than measure it."""


def kind_of(method: str, learned: Iterable[str] = ()) -> str:
    """``heuristic``, ``learned`` (`LEARNED` and the names in ``learned``: ``--policy`` files,
    a task's own policies), ``yardstick``, ``bound`` or (any other name) ``plugin``."""
    for kind, names in (("heuristic", HEURISTICS), ("learned", (*LEARNED, *learned)),
                        ("yardstick", YARDSTICKS), ("bound", BOUNDS)):  # fmt: skip
        if method in names:
            return kind
    return "plugin"


def kinds_with(learned: Iterable[str]) -> Callable[[str], str]:
    """`kind_of` with the HPPO policies ``learned`` (by method name) counted as learned."""
    names = tuple(learned)
    return lambda method: kind_of(method, names)


# -- what a row was made under -------------------------------------------------------------


def config_digest(config: SimConfig, net: Path) -> str:
    """sha256 (16 hex digits) of everything a run's numbers depend on besides the code and the
    seed: the configuration with ``seed`` left out (the protocol sets it) and the net's bytes."""
    digest = hashlib.sha256()
    digest.update(repr(_without_seed(config)).encode())
    digest.update(b"\0")
    digest.update(Path(net).read_bytes())
    return digest.hexdigest()[:16]


def _without_seed(config: SimConfig) -> SimConfig:
    import dataclasses

    return dataclasses.replace(config, seed=0)


def code_digest() -> str:
    """sha256 (16 hex digits) of the package's simulation sources (every module outside
    ``cli/`` and this one) and shipped weights, in name order: which code made a row. Kept
    beside each reference row; rows are matched by configuration, not by this (a change
    that keeps every number does not retire them)."""
    import racooper_sumo

    package = Path(racooper_sumo.__file__).parent
    files = [
        p for p in sorted(package.rglob("*.py"))
        if "cli" not in p.relative_to(package).parts[:1] and p.name != "leaderboard.py"
    ]  # fmt: skip
    files += sorted(p for p in (package / "data").glob("*") if p.suffix in (".pt", ".zip"))
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


# -- shipped reference rows ----------------------------------------------------------------


def reference_path(task: str) -> Path:
    """The shipped reference rows of ``task`` (the file may not exist yet)."""
    folder = importlib.resources.files("racooper_sumo") / "data" / "leaderboards"
    return Path(str(folder)) / f"{task}.csv"


def read_rows(path: Path) -> pd.DataFrame:
    """Per-seed rows from ``path``, floats read back to the bit (CSV floats are written in
    their shortest round-trip form; before pandas 3 the default parser may be off by an ulp,
    pandas 3 reads them exactly and deprecates the option)."""
    if int(pd.__version__.split(".")[0]) < 3:
        return pd.read_csv(path, float_precision="round_trip")
    return pd.read_csv(path)


def load_reference(task: str, path: Path | None = None) -> pd.DataFrame:
    """Every shipped reference row of ``task`` (empty without a file), with `periods_of`."""
    path = reference_path(task) if path is None else Path(path)
    if not path.is_file():
        return pd.DataFrame(columns=["seed", "method", "episodes", "periods", "config_digest"])
    rows = read_rows(path)
    return rows.assign(periods=periods_of(rows))


def periods_of(rows: pd.DataFrame) -> pd.Series:
    """The live periods a seed each row was made with (the protocol's ``episodes``): the
    ``periods`` column; a row without one is a single RSU's, whose ``episodes`` (the episodes
    its summary pooled) are its periods. A city row pools every RSU's episodes, so its
    ``episodes`` is the RSUs times the periods and it keeps ``periods`` beside."""
    episodes = rows["episodes"].astype(int)
    if "periods" not in rows:
        return episodes
    return rows["periods"].fillna(episodes).astype(int)


def matching_reference(
    reference: pd.DataFrame, seeds: Sequence[int], episodes: int, digest: str
) -> pd.DataFrame:
    """The reference rows made under this protocol and configuration: of the methods whose rows
    at ``episodes`` periods a seed (`periods_of`) and configuration ``digest`` cover exactly
    ``seeds``."""
    if reference.empty:
        return reference
    same = reference[(periods_of(reference) == episodes) & (reference["config_digest"] == digest)]
    wanted = sorted(int(s) for s in seeds)
    keep = [
        method for method, group in same.groupby("method", sort=False)
        if sorted(int(s) for s in group["seed"]) == wanted
    ]  # fmt: skip
    return same[same["method"].isin(keep)].reset_index(drop=True)


def write_reference(
    rows: pd.DataFrame, digest: str, path: Path, made: str | None = None, code: str | None = None
) -> pd.DataFrame:
    """Merge a run's per-seed ``rows`` (with ``periods``, the live periods a seed) into the
    reference file ``path`` by method: each method in ``rows`` replaces that method's rows at
    the same number of periods (`periods_of`), every other row stays
    as it was. Each new row keeps ``digest`` (`config_digest`), ``code`` (`code_digest`,
    default the code's now) and ``made`` (UTC date, default today). Returns the file's rows,
    written atomically."""
    made = made or datetime.now(UTC).strftime("%Y-%m-%d")
    new = rows.drop(columns=[c for c in ("x", "source") if c in rows]).copy()
    new["config_digest"] = digest
    new["code_digest"] = code or code_digest()
    new["made"] = made
    new["periods"] = periods_of(new)
    old = load_reference("", path) if Path(path).is_file() else new.iloc[0:0]
    replaced = set(zip(new["method"], new["periods"], strict=True))
    keep = [
        (method, int(periods)) not in replaced
        for method, periods in zip(old["method"], old["periods"], strict=True)
    ]
    merged = pd.concat([old[keep], new], ignore_index=True)
    front = ["method", "seed", "periods", "episodes"]
    back = ["config_digest", "code_digest", "made"]
    middle = [c for c in merged.columns if c not in front + back]
    merged = merged[front + middle + back].sort_values(["periods", "method", "seed"], kind="stable")
    write_csv_atomic(merged, path)
    return merged.reset_index(drop=True)


# -- merging a run with the reference ------------------------------------------------------


class Merged(NamedTuple):
    rows: pd.DataFrame
    """Per-seed rows of every method, with ``source`` (``run`` or ``reference``)."""
    notes: list[str]
    """What the merge did that a reader should know (a differing method, an unused reference)."""


def same_rows(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Whether two methods' per-seed rows hold the same numbers to the bit, seed by seed, in
    every metric both have (NaN equal to NaN)."""
    if sorted(a["seed"]) != sorted(b["seed"]):
        return False
    a, b = a.set_index("seed").sort_index(), b.set_index("seed").sort_index()
    columns = [c for c in a.columns if c in b.columns and c not in NOT_METRICS]
    for column in columns:
        x = pd.to_numeric(a[column], errors="coerce").to_numpy(float)
        y = pd.to_numeric(b[column], errors="coerce").to_numpy(float)
        if not np.array_equal(x, y, equal_nan=True):
            return False
    return True


def merge_with_reference(run: pd.DataFrame, reference: pd.DataFrame) -> Merged:
    """The run's rows with the (matching) reference rows of every method it did not run. A
    method in both is compared; the run's rows stand, and a note says whether they equal the
    reference's to the bit."""
    notes = []
    run = run.assign(source="run")
    ran = list(dict.fromkeys(run["method"]))
    for method in ran:
        theirs = reference[reference["method"] == method]
        if theirs.empty:
            continue
        if same_rows(run[run["method"] == method], theirs):
            notes.append(f"{method}: the run's rows equal the reference rows to the bit")
        else:
            made = ", ".join(sorted(set(map(str, theirs.get("made", [])))))
            notes.append(
                f"{method}: the run's rows differ from the reference rows (made {made}); "
                "the run's are used"
            )
    others = reference[~reference["method"].isin(ran)].assign(source="reference")
    # By method and seed, as the shipped files: not in the order the run's seeds finished.
    rows = pd.concat([run, others], ignore_index=True)
    rows = rows.sort_values(["method", "seed"], kind="stable", ignore_index=True)
    return Merged(rows.drop(columns=[c for c in ("x",) if c in rows]), notes)


# -- the statistics ------------------------------------------------------------------------


class Paired(NamedTuple):
    mean: float
    """Mean over the common seeds of (method - against)."""
    ci95: float
    """95% t-interval half-width over those seeds."""
    seeds: int


def paired_difference(rows: pd.DataFrame, method: str, against: str, metric: str) -> Paired:
    """``method`` minus ``against`` in ``metric``, seed by seed over the seeds both ran, with
    the t-interval over those seeds; (nan, 0, 0) where they share none."""
    from racooper_sumo.reporting import mean_ci95

    mine = rows[rows["method"] == method].set_index("seed")[metric].astype(float)
    theirs = rows[rows["method"] == against].set_index("seed")[metric].astype(float)
    common = mine.index.intersection(theirs.index).sort_values()
    if len(common) == 0:
        return Paired(np.nan, 0.0, 0)
    diff = mine.loc[common] - theirs.loc[common]
    mean, ci = mean_ci95(diff, len(common))
    return Paired(mean, ci, len(common))


def best_heuristic(means: Mapping[str, float]) -> str | None:
    """The heuristic (`HEURISTICS`) of highest mean AP@0.5 among ``means`` (method -> mean
    AP@0.5); a tie goes to the one listed first in `HEURISTICS`; None without any."""
    candidates = [m for m in HEURISTICS if m in means and not pd.isna(means[m])]
    if not candidates:
        return None
    return max(candidates, key=lambda m: (means[m], -HEURISTICS.index(m)))


def leaderboard_table(rows: pd.DataFrame, kinds: Callable[[str], str] = kind_of) -> pd.DataFrame:
    """One row per method of the per-seed ``rows``, best mean AP@0.5 first: ``rank`` (1 best,
    ties share the better rank), ``method``, ``kind``, ``source``, ``seeds``, `METRICS` (AP with
    ``_ci95``), and ``<metric>_vs_best_heuristic`` / ``<metric>_vs_max_rate`` with ``_ci95``
    (method minus that method, paired by seed; `paired_difference`) for AP@0.5 and AP@0.7, and
    ``best_heuristic`` (its name)."""
    from racooper_sumo.reporting import mean_ci95

    methods = list(dict.fromkeys(rows["method"]))
    table = []
    for method in methods:
        group = rows[rows["method"] == method]
        row: dict[str, Any] = {"method": method, "kind": kinds(method)}
        row["source"] = group["source"].iloc[0] if "source" in group else "run"
        row["seeds"] = len(group)
        for metric in METRICS:
            values = group[metric] if metric in group else pd.Series(dtype=float)
            mean, ci = mean_ci95(values, len(group))
            row[metric] = mean
            if metric in PAIRED:
                row[f"{metric}_ci95"] = ci
        table.append(row)
    frame = pd.DataFrame(table)
    best = best_heuristic(dict(zip(frame["method"], frame["ap50"], strict=True)))
    for against, label in ((best, "best_heuristic"), (MAX_RATE, "max_rate")):
        for metric in PAIRED:
            pairs = [
                paired_difference(rows, m, against, metric)
                if against is not None and against in methods
                else Paired(np.nan, 0.0, 0)
                for m in frame["method"]
            ]
            frame[f"{metric}_vs_{label}"] = [p.mean for p in pairs]
            frame[f"{metric}_vs_{label}_ci95"] = [p.ci95 for p in pairs]
    frame["best_heuristic"] = best or ""
    frame.insert(0, "rank", frame["ap50"].rank(method="min", ascending=False).astype("Int64"))
    return frame.sort_values(["rank", "method"], kind="stable").reset_index(drop=True)


# -- markdown ------------------------------------------------------------------------------


def _percent(value: float, ci: float | None = None, signed: bool = False) -> str:
    if pd.isna(value):
        return "-"
    text = f"{100.0 * value:+.2f}" if signed else f"{100.0 * value:.2f}"
    return text if ci is None else f"{text} ± {100.0 * ci:.2f}"


def _plain(value: float, digits: int) -> str:
    return "-" if pd.isna(value) else f"{value:.{digits}f}"


def markdown_table(table: pd.DataFrame) -> str:
    """`leaderboard_table` as a markdown table: AP and its differences in percentage points."""
    best = table["best_heuristic"].iloc[0] if len(table) else ""
    header = [
        "rank", "method", "kind", "source", "seeds", "AP@0.5 [%]", "AP@0.7 [%]",
        f"AP@0.5 - best ({best or '-'})", f"AP@0.7 - best ({best or '-'})",
        "AP@0.5 - max_rate", "AP@0.7 - max_rate", "sum rate [Mbit/s]", "cells", "wanted",
        "L_det",
    ]  # fmt: skip
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in table.to_dict("records"):
        cells = [
            "-" if pd.isna(row["rank"]) else str(int(row["rank"])),
            f"`{row['method']}`", row["kind"], row["source"], str(int(row["seeds"])),
            _percent(row["ap50"], row["ap50_ci95"]), _percent(row["ap70"], row["ap70_ci95"]),
        ]  # fmt: skip
        for label in ("best_heuristic", "max_rate"):
            for metric in PAIRED:
                cells.append(
                    _percent(row[f"{metric}_vs_{label}"], row[f"{metric}_vs_{label}_ci95"], True)
                )
        cells += [
            _plain(row["sum_rate_mbps"], 2),
            _plain(row["delivered_cells"], 1),
            _plain(row["wanted_delivered_fraction"], 3),
            _plain(row["det_loss"], 4),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


LEGEND = (
    "AP in percent, mean over the seeds ± the 95% t-interval half-width; `A - B`: the paired "
    "difference of the method minus B in percentage points, seed by seed, with its 95% "
    "t-interval over the seeds; sum rate, delivered cells a period, the wanted cells' delivered "
    "fraction and L_det as means over the seeds. Kinds: heuristic (the best of them is paired "
    "against), learned, plugin, yardstick (reads ground truth), bound (no allocation). "
    "source: `run` (this run) or `reference` (the shipped rows)."
)


def seeds_text(seeds: Sequence[int]) -> str:
    seeds = sorted(int(s) for s in seeds)
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 1:
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))


# -- one leaderboard -----------------------------------------------------------------------


class Leaderboard(NamedTuple):
    table: pd.DataFrame
    rows: pd.DataFrame
    """Per-seed rows of every method in the table (``source`` says where each came from)."""
    notes: list[str]
    run_rows: pd.DataFrame
    """The run's own per-seed rows (what ``--write-reference`` ships)."""
    digest: str
    """`config_digest` of the run."""
    code: str
    """`code_digest` when the run started."""


def _check_same_setting(path: Path, wanted: dict) -> None:
    """A leaderboard folder resumes only the same task, configuration and periods: ``path``
    keeps what they were."""
    import json

    if path.is_file():
        kept = json.loads(path.read_text())
        if kept != wanted:
            raise ValueError(
                f"{path.parent}: this folder holds a leaderboard of {kept}; use another --out "
                "or remove its files"
            )
    else:
        write_json_atomic(wanted, path)


def run_leaderboard(
    task_name: str,
    overrides: Mapping[str, Any],
    net: Path,
    methods: Sequence[MethodSpec],
    seeds: Sequence[int],
    episodes: int,
    out: Path,
    workers: int = 1,
    policies: Mapping[str, str] | None = None,
    reference: pd.DataFrame | None = None,
    on_point: Callable[[str], None] = print,
    learned: Iterable[str] = (),
) -> Leaderboard:
    """Run ``methods`` (`rl.plugins.parse_methods`: built-ins and plug-ins, by name) under
    the configuration ``overrides`` on ``net`` for
    ``seeds`` x ``episodes`` periods (resuming ``<out>/leaderboard_seeds.csv``), merge the
    rows with the matching ``reference`` rows (default: the task's shipped ones) and rank every
    method. ``learned`` names the policies ranked as learned beside ``policies`` (those run): a
    task's own policies keep that kind in a run that takes their rows from the reference.
    Writes nothing else."""
    from racooper_sumo import experiments as ex
    from racooper_sumo.config import with_overrides

    config = with_overrides(SimConfig(), dict(overrides))
    digest, code = config_digest(config, net), code_digest()
    out.mkdir(parents=True, exist_ok=True)
    _check_same_setting(
        out / f"{SWEEP_NAME}_setting.json",
        {"task": task_name, "episodes": int(episodes), "config_digest": digest},
    )
    experiment = ex.Experiment(SWEEP_NAME, "task", [ex.Point(task_name, dict(overrides))], (),
                               f"leaderboard of task {task_name}")  # fmt: skip
    names = [m.name for m in methods]
    path = ex.run_sweep(
        experiment, out, list(seeds), episodes, [m.spec for m in methods], Path(net),
        workers=workers, on_point=on_point, policies=dict(policies or {}),
    )  # fmt: skip
    run = read_rows(path).assign(periods=int(episodes))
    run = run[run["seed"].isin(list(seeds))]
    run = run[run["method"].isin(names)].reset_index(drop=True)
    if reference is None:
        reference = load_reference(task_name)
    matching = matching_reference(reference, seeds, episodes, digest)
    merged = merge_with_reference(run, matching)
    notes = list(merged.notes)
    if not reference.empty and matching.empty:
        notes.append(
            "no shipped reference rows under this protocol and configuration (config digest "
            f"{digest}, seeds {seeds_text(seeds)}, {episodes} periods); only the run's methods "
            "are ranked"
        )
    table = leaderboard_table(merged.rows, kinds_with([*(policies or {}), *learned]))
    return Leaderboard(table, merged.rows, notes, run, digest, code)


def reference_board(task_name: str, seeds: Sequence[int], episodes: int, digest: str,
                    reference: pd.DataFrame | None = None,
                    learned: Iterable[str] = ()) -> Leaderboard:  # fmt: skip
    """The leaderboard of the shipped reference rows alone (nothing runs); ``learned``: the
    task's own policies' names beyond `LEARNED`."""
    if reference is None:
        reference = load_reference(task_name)
    matching = matching_reference(reference, seeds, episodes, digest)
    rows = matching.assign(source="reference")
    table = leaderboard_table(rows, kinds_with(learned)) if not rows.empty else pd.DataFrame()
    return Leaderboard(table, rows, [], rows.iloc[0:0], digest, "")


def markdown_page(
    board: Leaderboard, task_name: str, seeds: Sequence[int], episodes: int, command: str,
    date: str | None = None, heading: str = "#",
) -> str:  # fmt: skip
    """The leaderboard as a markdown section: task, protocol, command, date, notes, table."""
    date = date or datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"{heading} Leaderboard of task `{task_name}`",
        "",
        f"- protocol: seeds {seeds_text(seeds)} ({len(seeds)}), {episodes} live periods a seed",
        f"- configuration digest: `{board.digest}`",
        f"- command: `{command}`",
        f"- date: {date}",
    ]
    shipped = board.rows[board.rows["source"] == "reference"] if len(board.rows) else board.rows
    if len(shipped):
        made = ", ".join(sorted(set(shipped["made"].astype(str))))
        codes = ", ".join(f"`{c}`" for c in sorted(set(shipped["code_digest"].astype(str))))
        lines.append(f"- reference rows: made {made} with code digest(s) {codes}")
    best = board.table["best_heuristic"].iloc[0] if len(board.table) else ""
    if best:
        lines.append(f"- best heuristic: `{best}` (highest mean AP@0.5 of {', '.join(HEURISTICS)})")
    lines += [f"- {note}" for note in board.notes]
    lines += ["", markdown_table(board.table) if len(board.table) else "(no rows)\n", LEGEND, ""]
    return "\n".join(lines)


def write_leaderboard(board: Leaderboard, out: Path, page: str) -> list[Path]:
    """``<out>/leaderboard.csv`` (the table), ``leaderboard_rows.csv`` (its per-seed rows) and
    ``leaderboard.md`` (``page``), each written atomically."""
    return [
        write_csv_atomic(board.table, out / "leaderboard.csv"),
        write_csv_atomic(board.rows, out / "leaderboard_rows.csv"),
        write_text_atomic(page, out / "leaderboard.md"),
    ]


# -- the docs page's tables ----------------------------------------------------------------


def docs_marker(task_name: str) -> tuple[str, str]:
    return f"<!-- leaderboard {task_name} -->", f"<!-- /leaderboard {task_name} -->"


def docs_section(task_name: str, seeds: Sequence[int], episodes: int, digest: str,
                 reference: pd.DataFrame | None = None,
                 learned: Iterable[str] = ()) -> str:  # fmt: skip
    """The markdown a docs page holds between `docs_marker`: the reference table of the task at
    its test protocol, with the dates and code digests its rows were made with."""
    board = reference_board(task_name, seeds, episodes, digest, reference, learned)
    if board.rows.empty:
        return (
            f"No reference rows shipped yet at seeds {seeds_text(seeds)} x {episodes} periods "
            f"(configuration digest `{digest}`).\n"
        )
    made = sorted(set(board.rows["made"].astype(str)))
    codes = sorted(set(board.rows["code_digest"].astype(str)))
    lines = [
        f"Seeds {seeds_text(seeds)}, {episodes} live periods a seed; configuration digest "
        f"`{digest}`; rows made {', '.join(made)} with code digest(s) "
        f"{', '.join(f'`{c}`' for c in codes)}.",
        "",
        markdown_table(board.table),
    ]
    return "\n".join(lines)


def docs_sections() -> dict[str, str]:
    """Every shipped task's reference table (`docs_section`) at its own protocol, by task."""
    from racooper_sumo.tasks import load_task, task_names

    sections = {}
    for name in task_names():
        task = load_task(name)
        digest = config_digest(task.config(), task.net)
        sections[name] = docs_section(
            name, task.protocol.seed_list, task.protocol.episodes, digest,
            learned=task.policy_paths,
        )  # fmt: skip
    return sections


def replace_docs_sections(text: str, sections: Mapping[str, str]) -> str:
    """``text`` with each task's block between its `docs_marker` lines replaced by its section;
    a task without both markers is refused (the page names where each table goes)."""
    for task_name, section in sections.items():
        start, end = docs_marker(task_name)
        head, found, rest = text.partition(start + "\n")
        old, found_end, tail = rest.partition(end)
        if not found or not found_end:
            raise ValueError(
                f"docs page: no '{start}' ... '{end}' block for task {task_name}; add the two "
                "lines where its table goes"
            )
        text = f"{head}{start}\n{section}{end}{tail}"
    return text
