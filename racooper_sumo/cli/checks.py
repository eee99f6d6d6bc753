"""What a command checks on its configuration before anything heavy runs: that its memory fits
this machine (`racooper_sumo.memory`, refused in one line) and which values lie beyond the
ranges the models were written for (`racooper_sumo.ranges`, one warning line each)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable

from racooper_sumo import memory
from racooper_sumo.cli.options import given
from racooper_sumo.config import SimConfig
from racooper_sumo.ranges import range_notes

FIELD_OPTIONS = {
    "channel.bandwidth_hz": "bandwidth_mhz",
    "traffic.max_speed_kmh": "speed",
    "traffic.density_veh_per_h": "density",
    "timing.period_ms": "period_ms",
}
"""The option that sets each field a range note may name (``--bandwidth-mhz`` ...)."""


def _field_value(config: SimConfig, field: str) -> object:
    section, name = field.split(".")
    return getattr(getattr(config, section), name)


def range_warnings(config: SimConfig, args: argparse.Namespace | None = None) -> list[str]:
    """One line per value of ``config`` beyond its model's range, each led by the option that
    set it where the command line did (``--bandwidth-mhz 100``), else by the field."""
    typed = given(args) if args is not None else {}
    texts: dict[str, list[str]] = {}  # the notes of one lead share its line
    for note in range_notes(config):
        options = [typed[FIELD_OPTIONS[f]] for f in note.fields if FIELD_OPTIONS.get(f) in typed]
        field = note.fields[0]
        lead = options[0] if options else f"{field}={_field_value(config, field)!r}"
        texts.setdefault(lead, []).append(note.text)
    return [f"racooper-sumo: warning: {lead}: {'; '.join(t)}" for lead, t in texts.items()]


def warn_ranges(configs: Iterable[SimConfig], args: argparse.Namespace | None = None) -> None:
    """Print `range_warnings` of every configuration of ``configs`` on stderr, each line once."""
    seen: set[str] = set()
    for config in configs:
        for line in range_warnings(config, args):
            if line not in seen:
                seen.add(line)
                print(line, file=sys.stderr)


def check_memory(config: SimConfig, what: str, **sizes) -> memory.MemoryEstimate:
    """Refuse ``config`` in one line where what ``what`` allocates (`memory.estimate` of
    ``sizes``) exceeds this machine's memory."""
    return memory.check_fits(config, what, memory.estimate(config, **sizes))
