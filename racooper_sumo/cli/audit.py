"""The audit of the command line's options: every subcommand's options against the modes
that read and refuse them (`cli.options.Reads`), walked from the parser, for docs/cli.md's
table and the test that no option goes unread."""

from __future__ import annotations

import argparse
from collections.abc import Iterable

from racooper_sumo.cli import COMMAND_FAMILIES, build_parser, experiment
from racooper_sumo.cli.options import Reads


def declared_reads() -> list[Reads]:
    """Every `Reads` the command families declare: their ``*_READS`` tuples and each
    experiment's (`cli.experiment.experiment_reads`)."""
    found: list[Reads] = []
    for family in COMMAND_FAMILIES:
        for name in sorted(vars(family)):
            value = getattr(family, name)
            if name.endswith("_READS") and isinstance(value, tuple):
                found += [item for item in value if isinstance(item, Reads)]
    leaf = dict(subcommands(build_parser()))[("experiment",)]
    names = next(a for a in leaf._actions if a.dest == "name").choices
    return found + [experiment.experiment_reads(name) for name in names]


def subcommands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(command words, parser) of every subcommand of ``parser`` that runs something."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for action in subs:
        for name, sub in action.choices.items():
            yield from subcommands(sub, (*path, name))


def options_of(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    """{dest: action} of a subcommand's options (not ``-h``, not positional arguments)."""
    return {
        a.dest: a
        for a in parser._actions
        if a.option_strings and not isinstance(a, argparse._HelpAction)
    }


def subcommand_of(mode: Reads, paths: Iterable[tuple[str, ...]]) -> tuple[str, ...]:
    """The subcommand ``mode`` belongs to: the longest of ``paths`` its command starts with."""
    words = tuple(mode.command.split())
    return max((p for p in paths if words[: len(p)] == p), key=len, default=())


def audit_markdown(parser: argparse.ArgumentParser) -> str:
    """The table of every subcommand's options against the modes that read and refuse them
    (docs/cli.md, "Every option does something or is refused"): a mode by what follows the
    subcommand (``--data``, an experiment's name), or the subcommand itself."""
    modes = declared_reads()
    leaves = dict(subcommands(parser))
    lines = ["| command | option | read by | refused by |", "|---|---|---|---|"]
    for path, sub in leaves.items():
        name = " ".join(path)
        own = [m for m in modes if subcommand_of(m, leaves) == path]
        labels = {m.command: f"`{m.command[len(name) :].strip() or name}`" for m in own}
        for dest, action in options_of(sub).items():
            read = [labels[m.command] for m in own if dest in m.options]
            refused = [labels[m.command] for m in own if dest not in m.options]
            if len(own) == 1:
                read, refused = ["yes"] * bool(read), ["yes"] * bool(refused)
            cells = [", ".join(names) or "-" for names in (read, refused)]
            flag = max(action.option_strings, key=len)
            lines.append(f"| `{name}` | `{flag}` | {cells[0]} | {cells[1]} |")
    return "\n".join(lines) + "\n"
