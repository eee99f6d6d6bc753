"""Which options each command reads, and the one-line refusal of an option it would ignore.

Every option a command accepts changes what it does there, or is refused: each command, and
each mode of one that reads different options (``run`` live or on ``--data``, each
``experiment NAME``), declares the options it reads as a `Reads`, and `refuse_unread` refuses
any other option given on the command line, naming the option, the command and where the
option is read instead. The parser records which options the command line gave
(`track_given`), so an option typed at its default value is refused too where it is not read.
docs/cli.md holds the table of every option against the commands that read or refuse it; a
test walks the parser and fails on an option that no command reads.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
from typing import NamedTuple

GIVEN = "_given_options"
"""Attribute of the parsed arguments: {dest: the option as typed, e.g. ``--x abc``}."""


class Reads(NamedTuple):
    """The options one command (or one mode of it) reads."""

    command: str
    """The command as the user types it, e.g. ``experiment regime-map`` or ``run --data``."""
    options: frozenset[str]
    """Destinations (attributes of the parsed arguments) of the options it reads, those that
    choose between the command's modes included (a live ``run`` reads ``--data``, to find it
    absent)."""
    note: str = ""
    """Why the other options do nothing here, shown with a refusal."""
    refused: frozenset[str] = frozenset()
    """Options the command refuses itself, with a message of its own (`refuse_unread` leaves
    them to it)."""


def reads(command: str, options: str, note: str = "", refused: str = "") -> Reads:
    """A `Reads` from space-separated destinations."""
    return Reads(command, frozenset(options.split()), note, frozenset(refused.split()))


def _given_action(base: type[argparse.Action]) -> type[argparse.Action]:
    """``base`` that also records, in the namespace, that its option was given."""

    class Given(base):  # type: ignore[misc, valid-type]
        def __call__(self, parser, namespace, values, option_string=None):
            super().__call__(parser, namespace, values, option_string)
            if option_string is None:  # a positional argument: always there
                return
            given = dict(getattr(namespace, GIVEN, None) or {})
            shown = values if not isinstance(values, list) else " ".join(map(str, values))
            text = option_string if self.nargs == 0 else f"{option_string} {_value_text(shown)}"
            given.setdefault(self.dest, text)
            setattr(namespace, GIVEN, given)

    Given.__name__ = f"Given{base.__name__}"
    return Given


def _value_text(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


_TRACKED = {
    None: argparse._StoreAction,
    "store": argparse._StoreAction,
    "store_true": argparse._StoreTrueAction,
    "store_false": argparse._StoreFalseAction,
    "store_const": argparse._StoreConstAction,
    "append": argparse._AppendAction,
}
_GIVEN_ACTIONS = {name: _given_action(base) for name, base in _TRACKED.items()}


def track_given(parser: argparse.ArgumentParser) -> None:
    """Make ``parser``'s options record when the command line gives them (`given`)."""
    for name, action in _GIVEN_ACTIONS.items():
        parser.register("action", name, action)


def given(args: argparse.Namespace) -> dict[str, str]:
    """{dest: the option as typed} of every option the command line gave."""
    return dict(getattr(args, GIVEN, None) or {})


def refuse_unread(args: argparse.Namespace, mode: Reads, family: Sequence[Reads] = ()) -> None:
    """Refuse, in one line, the first option given that ``mode`` neither reads nor refuses
    itself; ``family``: the command's other modes, named in the fix where they read it."""
    from racooper_sumo.cli.arguments import UsageError

    for dest, text in given(args).items():
        if dest in mode.options or dest in mode.refused:
            continue
        flag = text.split(" ", 1)[0]
        elsewhere = [other.command for other in family if dest in other.options]
        why = f" ({mode.note})" if mode.note else ""
        fix = f"drop {flag}"
        if elsewhere:
            fix += f" (it is read by {_listed(elsewhere)})"
        raise UsageError(f"{text}: {mode.command} does not use {flag}{why}; {fix}")


def _listed(commands: Iterable[str], most: int = 4) -> str:
    """``experiment ap, bandwidth, period and 4 more``: the shared first word said once."""
    commands = list(commands)
    first = commands[0].split(" ", 1)[0]
    rest = [c[len(first) + 1 :] for c in commands]
    if len(commands) > 1 and all(c.startswith(first + " ") and not r.startswith("-")
                                 for c, r in zip(commands, rest, strict=True)):  # fmt: skip
        commands = [commands[0], *rest[1:]]
    if len(commands) <= most:
        return ", ".join(commands)
    return f"{', '.join(commands[:most])} and {len(commands) - most} more"


def declared_reads() -> list[Reads]:
    """Every `Reads` the command families declare: their ``*_READS`` tuples and each
    experiment's (`cli.experiment.experiment_reads`)."""
    from racooper_sumo.cli import COMMAND_FAMILIES, experiment

    found: list[Reads] = []
    for family in COMMAND_FAMILIES:
        for name in sorted(vars(family)):
            value = getattr(family, name)
            if name.endswith("_READS") and isinstance(value, tuple):
                found += [item for item in value if isinstance(item, Reads)]
    from racooper_sumo.cli import build_parser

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
