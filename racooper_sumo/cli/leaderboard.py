"""``leaderboard --task NAME``: the task's test protocol for some methods, ranked against the
task's shipped reference rows (`racooper_sumo.leaderboard`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from racooper_sumo.cli.arguments import (
    UsageError,
    add_task_argument,
    named_policies,
    positive_int,
    task_of,
    whole_number,
)
from racooper_sumo.cli.options import reads, refuse_unread
from racooper_sumo.cli.output import OutputFolder

LEADERBOARD_READS = (
    reads(
        "leaderboard",
        "task methods policy config seeds episodes first_seed workers out write_reference "
        "reference_only docs",
    ),
    reads(
        "leaderboard --reference-only",
        "task config seeds episodes first_seed out reference_only",
        "it runs nothing: the table of the shipped reference rows",
    ),
    reads(
        "leaderboard --docs FILE",
        "docs",
        "it rewrites every task's table at its own protocol from the shipped rows",
    ),
)
"""The options `leaderboard` reads: running methods, ``--reference-only`` and ``--docs``
(`cli.options`)."""


def _cmd_leaderboard(args: argparse.Namespace) -> int:
    from racooper_sumo import leaderboard as lb
    from racooper_sumo.tasks import DEFAULT_TASK, load_task

    mode = LEADERBOARD_READS[2 if args.docs is not None else 1 if args.reference_only else 0]
    refuse_unread(args, mode, LEADERBOARD_READS)
    if args.docs is not None:
        return _write_docs(args)
    task = task_of(args) or load_task(DEFAULT_TASK)
    protocol = task.protocol
    first = protocol.first_seed if args.first_seed is None else args.first_seed
    seeds = list(range(first, first + (protocol.seeds if args.seeds is None else args.seeds)))
    episodes = protocol.episodes if args.episodes is None else args.episodes
    overrides = task.base_overrides(args.config)
    if args.write_reference and args.config is not None:
        raise UsageError(
            f"--write-reference --config {args.config}: the reference rows are the task's own "
            "configuration; drop --config (or make a task file for it)"
        )
    out = args.out if args.out is not None else Path("results/leaderboard") / task.name
    command = _command(task.name, args, seeds, episodes)
    if args.reference_only:
        digest = lb.config_digest(task.config(args.config), task.net)
        board = lb.reference_board(task.name, seeds, episodes, digest, learned=task.policy_paths)
        if board.rows.empty:
            raise ValueError(
                f"--task {task.name} --reference-only: no shipped reference rows at seeds "
                f"{lb.seeds_text(seeds)} x {episodes} periods under this configuration; run "
                "the methods instead (drop --reference-only)"
            )
        with OutputFolder(out):
            return _report(board, task.name, seeds, episodes, command, out)
    from racooper_sumo.rl.plugins import MethodSpec

    shipped = {name: str(path) for name, path in task.policy_paths.items()}
    own = named_policies(args.policy or [], taken=tuple(shipped))
    policies = {**shipped, **own}
    if args.methods is None and own:
        specs = []  # --policy alone: only the given policies run, the rest from the reference
    else:
        specs = _methods(args.methods, task.reference_methods, task.config(args.config), policies)
    specs += [MethodSpec(name, name) for name in own if name not in {s.name for s in specs}]
    run = {s.name for s in specs}
    policies = {name: file for name, file in policies.items() if name in run}  # only those run
    with OutputFolder(out):
        board = lb.run_leaderboard(
            task.name, overrides, task.net, specs, seeds, episodes, out,
            workers=args.workers, policies=policies, on_point=lambda line: print(line, flush=True),
            learned=[*shipped, *own],
        )  # fmt: skip
        if args.write_reference:
            path = lb.reference_path(task.name)
            lb.write_reference(board.run_rows, board.digest, path, code=board.code)
            print(f"wrote {len(board.run_rows)} reference rows of {task.name} to {path}")
        return _report(board, task.name, seeds, episodes, command, out)


def _methods(text: str | None, reference_methods: tuple[str, ...], config, policies):
    """The ``--methods`` items as `rl.plugins.MethodSpec` (default: the task's reference
    methods); every plug-in imported and tried once on ``config`` before anything runs; the
    names of ``policies`` (HPPO files by method name) count as built-ins."""
    from racooper_sumo.rl.plugins import parse_methods

    text = ",".join(reference_methods) if text is None else text
    return parse_methods(text, config, reserved=policies)


def _report(board, task_name: str, seeds: list[int], episodes: int, command: str,
            out: Path) -> int:  # fmt: skip
    from racooper_sumo import leaderboard as lb

    page = lb.markdown_page(board, task_name, seeds, episodes, command)
    written = lb.write_leaderboard(board, out, page)
    print(lb.markdown_table(board.table), end="")
    for note in board.notes:
        print(f"note: {note}")
    print(f"wrote {', '.join(map(str, written))}")
    return 0


def _command(task_name: str, args: argparse.Namespace, seeds: list[int], episodes: int) -> str:
    """The command line that makes this leaderboard, every protocol value spelled out."""
    import shlex

    parts = ["racooper-sumo", "leaderboard", "--task", task_name]
    if args.methods is not None:
        parts += ["--methods", args.methods]
    for item in args.policy or []:
        parts += ["--policy", item]
    if args.config is not None:
        parts += ["--config", str(args.config)]
    parts += ["--first-seed", str(seeds[0]), "--seeds", str(len(seeds))]
    parts += ["--episodes", str(episodes)]
    if args.reference_only:
        parts.append("--reference-only")
    return " ".join(shlex.quote(p) for p in parts)


def _write_docs(args: argparse.Namespace) -> int:
    """``--docs FILE``: every task's reference table rewritten in FILE from the shipped rows."""
    from racooper_sumo import leaderboard as lb
    from racooper_sumo.io import write_text_atomic

    if not args.docs.is_file():
        raise UsageError(f"--docs {args.docs}: not found; pass the page (docs/leaderboard.md)")
    sections = lb.docs_sections()
    text = lb.replace_docs_sections(args.docs.read_text(), sections)
    write_text_atomic(text, args.docs)
    print(f"wrote the tables of {', '.join(sections)} in {args.docs}")
    return 0


def add_parser(commands: argparse._SubParsersAction) -> None:
    """Add ``leaderboard`` to the subcommands."""
    parser = commands.add_parser(
        "leaderboard",
        help="rank methods on a task's test protocol against its shipped reference rows",
        description="Run the task's test protocol (its seeds, its live periods a seed) for "
        "--methods and rank them with every reference method of the task; the reference rows "
        "pair seed by seed with the run's (docs/leaderboard.md).",
    )
    add_task_argument(parser)
    parser.add_argument(
        "--methods",
        metavar="A,B",
        help="methods to run: built-in names, module:attr, path/to/file.py:attr or "
        "alias=spec (default: the task's reference methods); the others come from the "
        "reference rows",
    )
    parser.add_argument(
        "--policy",
        action="append",
        metavar="NAME=FILE",
        help="also run the HPPO policy FILE (`racooper-sumo train`'s output) as method NAME, "
        "ranked as learned (repeatable); without --methods, only the given policies run",
    )
    parser.add_argument("--config", type=Path, help="TOML file over the task's configuration")
    parser.add_argument("--seeds", type=positive_int, help="seeds (default: the task's, 10)")
    parser.add_argument(
        "--episodes", type=positive_int, help="live periods a seed (default: the task's)"
    )
    parser.add_argument(
        "--first-seed", type=whole_number, help="first seed (default: the task's, 0)"
    )
    parser.add_argument("--workers", type=positive_int, default=2, help="processes (2)")
    parser.add_argument("--out", type=Path, help="output folder (default results/leaderboard/TASK)")
    parser.add_argument(
        "--write-reference",
        action="store_true",
        help="maintainers: write the run's rows into the task's shipped reference file, "
        "replacing only the run methods' rows at this number of periods",
    )
    parser.add_argument(
        "--reference-only",
        action="store_true",
        help="run nothing: the table of the shipped reference rows alone",
    )
    parser.add_argument(
        "--docs",
        type=Path,
        metavar="FILE",
        help="rewrite every task's reference table in FILE (docs/leaderboard.md) from the "
        "shipped rows; runs nothing",
    )
    parser.set_defaults(func=_cmd_leaderboard)
