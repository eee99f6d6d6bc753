"""Which options each command reads, and the one-line refusal of an option it would ignore.

Every option a command accepts changes what it does there, or is refused: each command, and
each mode of one that reads different options (``run`` live or on ``--data``, each
``experiment NAME``), declares the options it reads as a `Reads`, and `refuse_unread` refuses
any other option given on the command line, naming the option, the command and where the
option is read instead. The parser records which options the command line gave
(`track_given`), so an option typed at its default value is refused too where it is not read.
docs/cli.md holds the table of every option against the commands that read or refuse it
(`cli.audit`); a test walks the parser and fails on an option that no command reads.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
from typing import NamedTuple

GIVEN = "_given_options"
"""Attribute of the parsed arguments: {dest: the option as typed, e.g. ``--x abc``}."""


class UnreadOption(ValueError):
    """An option given to a command that does not read it; the message is the one line."""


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
    for dest, text in given(args).items():
        if dest in mode.options or dest in mode.refused:
            continue
        flag = text.split(" ", 1)[0]
        elsewhere = [other.command for other in family if dest in other.options]
        why = f" ({mode.note})" if mode.note else ""
        fix = f"drop {flag}"
        if elsewhere:
            fix += f" (it is read by {_listed(elsewhere)})"
        raise UnreadOption(f"{text}: {mode.command} does not use {flag}{why}; {fix}")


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
