"""Every option a command accepts does something there or is refused in one line; every size
that cannot fit this machine is refused before it is allocated; values beyond the models'
ranges are warned about, or refused where nothing sensible can come out.

In process (``cli.main``): the refusals come before any simulation, so each case is quick.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pytest

from racooper_sumo import memory
from racooper_sumo.cli import build_parser, main
from racooper_sumo.cli.audit import (
    audit_markdown,
    declared_reads,
    options_of,
    subcommand_of,
    subcommands,
)
from racooper_sumo.cli.options import Reads
from racooper_sumo.config import SimConfig, with_overrides
from racooper_sumo.ranges import range_notes
from racooper_sumo.rl.train import DEFAULT_POLICY

GRID_NET = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "grid" / "grid.net.xml"


# -- the audit: each command's modes against its parser -------------------------------------
def _leaves() -> dict[tuple[str, ...], argparse.ArgumentParser]:
    return dict(subcommands(build_parser()))


def _options(parser: argparse.ArgumentParser) -> dict[str, argparse.Action]:
    return options_of(parser)


def _modes() -> list[Reads]:
    return declared_reads()


def _leaf_parser(words: tuple[str, ...]) -> argparse.ArgumentParser:
    return _leaves()[words]


def _leaf_of(mode: Reads) -> tuple[str, ...]:
    return subcommand_of(mode, _leaves())


def test_every_option_is_read_by_some_mode_of_its_command_and_every_declared_one_exists():
    modes = _modes()
    for path, parser in _leaves().items():
        options = _options(parser)
        own = [m for m in modes if _leaf_of(m) == path]
        if not options:
            continue
        assert own, f"{' '.join(path)}: no mode declares the options it reads (cli.options)"
        read = set().union(*(m.options for m in own))
        dead = sorted(set(options) - read)
        assert not dead, f"{' '.join(path)}: options no mode reads: {dead}"
        for mode in own:
            unknown = (mode.options | mode.refused) - set(options)
            assert not unknown, f"{mode.command}: declares options it lacks: {sorted(unknown)}"


def _mode_argv(command: str, tmp: Path) -> list[str]:
    """A command line that selects the mode ``command``, over folders in ``tmp``."""
    special = {
        "run": ["run", "--out", f"{tmp}/o"],
        "run --data": ["run", "--data", str(tmp), "--out", f"{tmp}/o"],
        "record": ["record", "--frames", "1", "--out", f"{tmp}/o"],
        "train --data": ["train", "--data", str(tmp), "--log-dir", f"{tmp}/o"],
        "train --data --algo flat_ppo": [
            "train", "--data", str(tmp), "--algo", "flat_ppo", "--log-dir", f"{tmp}/o",
        ],
        "train --rsu-junction all": ["train", "--rsu-junction", "all", "--log-dir", f"{tmp}/o"],
        "bench --channel-only": ["bench", "--channel-only"],
        "bench --city": ["bench", "--city"],
        "scenario build": ["scenario", "build", "--out", f"{tmp}/o.net.xml"],
        "scenario handovers": ["scenario", "handovers", "--out", f"{tmp}/o.csv"],
        "perception train": ["perception", "train", "--data", str(tmp), "--out", f"{tmp}/o.pt"],
        "perception eval": ["perception", "eval", "--data", str(tmp)],
        "policy inspect": ["policy", "inspect", "--policy", str(DEFAULT_POLICY)],
        "policy inspect --data": [
            "policy", "inspect", "--policy", str(DEFAULT_POLICY), "--data", str(tmp),
        ],
    }  # fmt: skip
    if command in special:
        return special[command]
    if command.startswith("experiment "):
        return [*command.split(), "--out", f"{tmp}/o"]
    return command.split()


SAMPLES = {"cities": "2", "backend": "local", "hppo": "gamma=0.9", "policy": "a=b.pt"}
"""Values that trigger a command's own refusal of an option (``--cities 1`` is its default)."""


def _sample(dest: str, action: argparse.Action) -> list[str]:
    flag = action.option_strings[-1]
    if action.nargs == 0:
        return [flag]
    if dest in SAMPLES and (not action.choices or SAMPLES[dest] in action.choices):
        return [flag, SAMPLES[dest]]
    if action.choices:
        return [flag, str(next(c for c in action.choices if c != action.default))]
    return [flag, "1"]


def _unread_cases() -> list[tuple[str, str]]:
    cases = []
    for mode in _modes():
        options = _options(_leaf_parser(_leaf_of(mode)))
        cases += [(mode.command, dest) for dest in sorted(set(options) - mode.options)]
    return cases


@pytest.mark.parametrize("command, dest", _unread_cases(), ids=lambda v: str(v))
def test_an_option_a_mode_does_not_read_is_refused_in_one_line(command, dest, tmp_path, capsys):
    mode = next(m for m in _modes() if m.command == command)
    action = _options(_leaf_parser(_leaf_of(mode)))[dest]
    argv = _mode_argv(command, tmp_path) + _sample(dest, action)
    code = main(argv)
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if line.startswith("racooper-sumo: error: ")]
    assert code == 2, f"{' '.join(argv)}: exit {code}; {err}"
    assert len(errors) == 1 and "Traceback" not in err, err
    flag = action.option_strings[-1]
    assert flag in errors[0] or flag.lstrip("-") in errors[0], errors[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (
            ["experiment", "regime-map", "--x", "abc"],
            "--x abc: experiment regime-map does not use --x",
        ),
        (["experiment", "report", "--workers", "2"], "--workers 2: experiment report does not"),
        (["experiment", "all", "--x", "3.0"], "experiment all does not use --x"),
        (["run", "--data", "{tmp}", "--gap-s", "2"], "--gap-s 2: run --data does not use"),
        (["record", "--frames", "1", "--bandwidth-mhz", "3"], "unrecognized arguments: --band"),
        (["bench", "--city", "--seconds", "1"], "bench --city does not use --seconds"),
        (["scenario", "handovers", "--speed", "30", "--speeds", "10"], "drop --speed"),
        (["scenario", "handovers", "--seed", "3", "--seeds", "1,2"], "drop --seed"),
        (["perception", "train", "--data", "{tmp}", "--resume", "--init", "x.pt"], "drop --init"),
        (["train", "--rsu-junction", "all", "--envs", "3"], "train --rsu-junction all does not"),
    ],
)
def test_the_ignored_options_a_user_met_are_refused(argv, fragment, tmp_path, capsys):
    argv = [a.format(tmp=tmp_path) for a in argv] + ["--out", str(tmp_path / "o")] * (
        argv[0] in ("experiment", "run", "record")
    )
    assert main(argv) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("racooper-sumo: error: "), lines
    assert fragment in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_the_audit_table_in_the_docs_holds_every_declared_row():
    page = set((Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text().splitlines())
    missing = [row for row in audit_markdown(build_parser()).splitlines() if row not in page]
    assert not missing, (
        f"docs/cli.md: the option table lacks {missing[:3]}; paste "
        "racooper_sumo.cli.audit.audit_markdown(racooper_sumo.cli.build_parser()) there"
    )


def test_an_option_typed_at_its_default_is_seen_as_given():
    from racooper_sumo.cli.options import given

    args = build_parser().parse_args(["experiment", "regime-map", "--workers", "2", "--qui"])
    assert given(args) == {"workers": "--workers 2", "quick": "--quick"}
    assert given(build_parser().parse_args(["experiment", "ap"])) == {}


# -- memory: refused before it is allocated ------------------------------------------------
@pytest.fixture
def no_sumo(monkeypatch):
    """Fail the test if SUMO starts: the refusal must come first."""
    from racooper_sumo import mobility

    def start(self):
        raise AssertionError("SUMO started before the memory refusal")

    monkeypatch.setattr(mobility.SumoMobility, "start", start)


TOO_LARGE = {
    "links": "[channel]\nnum_links = 100000\n",
    "grid": "[features]\ngrid_cells_x = 4096\ngrid_cells_y = 4096\n"
    "[perception]\ngrid_half_extent_m = 4096.0\n",
}


@pytest.mark.parametrize("size", sorted(TOO_LARGE))
@pytest.mark.parametrize(
    "command",
    [
        ["run", "--methods", "random"],
        ["run", "--methods", "oracle", "--rsu-junction", "all", "--net", str(GRID_NET)],
        ["experiment", "bandwidth", "--x", "3.0"],
        ["experiment", "regime"],
        ["record", "--frames", "1"],
        ["bench"],
        ["bench", "--city", "--net", str(GRID_NET)],
        ["train", "--data", "{tmp}", "--log-dir", "{tmp}/log"],
        ["train", "--rsu-junction", "all", "--net", str(GRID_NET), "--log-dir", "{tmp}/log"],
    ],
    ids=lambda v: " ".join(v[:2]) if isinstance(v, list) else v,
)
def test_a_size_that_cannot_fit_is_refused_in_one_line_before_sumo_starts(
    command, size, tmp_path, capsys, no_sumo
):
    config = tmp_path / "big.toml"
    config.write_text(TOO_LARGE[size])
    argv = [a.format(tmp=tmp_path) for a in command] + ["--config", str(config)]
    if command[0] in ("run", "experiment", "record"):
        argv += ["--out", str(tmp_path / "o")]
    assert main(argv) == 2
    errors = [
        line
        for line in capsys.readouterr().err.splitlines()
        if not line.startswith("racooper-sumo: warning: ")
    ]
    assert len(errors) == 1, errors
    limit = memory.machine_memory_bytes()
    assert "needs about" in errors[0] and f"{memory.gigabytes(limit[0])}" in errors[0], errors[0]
    assert not (tmp_path / "o").exists()


def test_the_crowding_sweep_refuses_a_grid_that_cannot_fit(tmp_path, capsys, no_sumo):
    config = tmp_path / "big.toml"
    config.write_text(TOO_LARGE["grid"])
    argv = ["experiment", "crowding", "--quick", "--config", str(config), "--out", f"{tmp_path}/o"]
    assert main(argv) == 2
    errors = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
    assert len(errors) == 1 and "experiment crowding" in errors[0] and "needs about" in errors[0]


def test_the_estimate_counts_the_period_features_as_allocated():
    """The largest term is the tensor `CollaborativePeriods` holds: E x M x cells x C' float32."""
    import torch

    from racooper_sumo.perception.model import BevDetector
    from racooper_sumo.rl.period import CollaborativePeriods

    config = with_overrides(SimConfig(), {"channel": {"num_links": 3}})
    detector = BevDetector(config.perception, config.features).eval()
    periods = CollaborativePeriods(config, detector, 2, [0.2, 0.01, 1e-13], 1e-14)
    parts = dict(memory.estimate(config, envs=2).parts)
    tensor = periods.cav_features
    assert parts["period features"] == tensor.numel() * tensor.element_size()
    assert tensor.dtype == torch.float32
    fused = periods.fused_cells
    assert parts["fused map"] == fused.numel() * fused.element_size()
    by_hand = 2 * 3 * (64 * 64) * (128 * 4) * 4
    assert parts["period features"] == by_hand


def test_sizes_that_fit_are_not_refused():
    """The shipped settings and M = 16 fit a machine of 8 GB: run, a sweep, training."""
    small = (8_000_000_000, "a test machine")
    for links in (4, 16):
        config = with_overrides(SimConfig(), {"channel": {"num_links": links}})
        memory.check_fits(config, "run", memory.estimate(config, envs=5), small)
        sweep = memory.estimate(config, envs=12, frames=2, processes=2, oracle=True)
        memory.check_fits(config, "experiment", sweep, small)
        train = memory.estimate(config, envs=16, frames=2, processes=3, dense_start=False)
        memory.check_fits(config, "train", train, small)
    with pytest.raises(ValueError, match=r"needs about .* more than a tiny machine's 1 GB"):
        memory.check_fits(
            SimConfig(), "run", memory.estimate(SimConfig(), 50), (1e9, "a tiny machine")
        )


def test_machine_memory_is_the_physical_memory_or_a_lower_limit():
    import os

    physical = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    size, what = memory.machine_memory_bytes()
    assert 0 < size <= physical
    assert what in ("this machine", "this container's limit")


def test_the_constants_restated_below_rl_equal_their_sources():
    from racooper_sumo.perception.model import BevDetector
    from racooper_sumo.rl import allocators, evaluate, period

    assert memory.ORACLE_CHUNK == period.ORACLE_CHUNK
    assert memory.SEARCH_MAX_ROWS >= allocators.ORACLE_MAX_JOINT_ACTIONS
    assert memory.SEARCH_MAX_ROWS >= allocators.EXHAUSTIVE_MAX_ACTIONS
    assert memory.BOUND_METHODS == tuple(evaluate.BOUNDS)
    config = SimConfig()
    detector = BevDetector(config.perception, config.features)
    widths = tuple(block[0].out_channels for block in detector.encoder[:3])
    assert memory.ENCODER_WIDTHS == widths
    heads = (detector.cls_head, detector.reg_head, detector.dir_head)
    assert memory.HEAD_OUTPUTS == sum(h.out_channels for h in heads)


# -- ranges: warned beyond what the models were written for --------------------------------
def _fields(config: SimConfig) -> set[str]:
    return {note.fields[0] for note in range_notes(config)}


def _with(**sections) -> SimConfig:
    return with_overrides(SimConfig(), sections)


def test_the_defaults_the_paper_and_every_sweep_point_are_within_the_ranges():
    from racooper_sumo.experiments import experiments

    assert range_notes(SimConfig()) == []
    for experiment in experiments().values():
        for point in experiment.points:
            assert range_notes(with_overrides(SimConfig(), point.overrides)) == [], point


def test_bandwidth_beyond_a_v2x_channel_or_rbs_below_a_resource_block_are_warned_about():
    assert _fields(_with(channel={"bandwidth_hz": 40e6})) == set()
    assert _fields(_with(channel={"bandwidth_hz": 41e6})) == {"channel.bandwidth_hz"}
    # two RBs of one NR resource block (12 x 15 kHz) each, and just below
    assert _fields(_with(channel={"bandwidth_hz": 2 * 12 * 15e3})) == set()
    assert _fields(_with(channel={"bandwidth_hz": 2 * 12 * 15e3 - 1e3})) == {"channel.bandwidth_hz"}


def test_speed_beyond_urban_traffic_or_the_coherence_time_is_warned_about():
    # Clarke's coherence time 0.423 / f_d equals the 1 ms sub-step at v = 0.423 c / (f_c 1 ms)
    limit_kmh = 0.423 * 299_792_458.0 / (5.9e9 * 1e-3) * 3.6
    assert math.isclose(limit_kmh, 77.4, abs_tol=0.1)
    short = {"timing": {"period_ms": 100}}  # 100 ms: under a cell of motion up to 72 km/h
    assert _fields(_with(traffic={"max_speed_kmh": 60.0}, **short)) == set()
    assert _fields(_with(traffic={"max_speed_kmh": 61.0}, **short)) == {"traffic.max_speed_kmh"}
    near = [n.text for n in range_notes(_with(traffic={"max_speed_kmh": limit_kmh - 0.5}))]
    far = [n.text for n in range_notes(_with(traffic={"max_speed_kmh": limit_kmh + 0.5}))]
    assert not any("coherence" in t for t in near) and any("coherence" in t for t in far)


def test_demand_beyond_a_lanes_saturation_flow_and_links_beyond_a_cell_are_warned_about():
    assert _fields(_with(traffic={"density_veh_per_h": 1900.0})) == set()
    assert _fields(_with(traffic={"density_veh_per_h": 1901.0})) == {"traffic.density_veh_per_h"}
    assert _fields(_with(traffic={"cav_range_m": 1000.0})) == set()
    assert _fields(_with(traffic={"cav_range_m": 1001.0})) == {"traffic.cav_range_m"}
    wide = _with(perception={"grid_half_extent_m": 128.0})  # 512 voxels, 64 cells of 4 m
    assert _fields(wide) == {"perception.grid_half_extent_m"}


def test_a_period_longer_than_a_cell_of_motion_is_warned_about():
    # 25 km/h = 6.94 m/s: 280 ms moves 1.94 m, 300 ms 2.08 m (cells of 2 m)
    assert _fields(_with(timing={"period_ms": 280})) == set()
    assert _fields(_with(timing={"period_ms": 300})) == {"timing.period_ms"}


def test_a_warning_names_the_option_as_typed_and_the_range(tmp_path, capsys):
    code = main(["run", "--bandwidth-mhz", "100", "--rsu-junction", "nope", "--out", str(tmp_path)])
    lines = capsys.readouterr().err.splitlines()
    assert code == 2
    warning = lines[0]
    assert warning.startswith("racooper-sumo: warning: --bandwidth-mhz 100: a 100 MHz band;")
    assert "up to 40 MHz" in warning and "error" not in warning
    assert lines[1].startswith("racooper-sumo: error: --rsu-junction nope")


def test_a_band_as_wide_as_its_carrier_is_refused(tmp_path, capsys):
    assert main(["run", "--bandwidth-mhz", "1e9", "--out", str(tmp_path / "o")]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and "must be below the carrier" in lines[0], lines
    with pytest.raises(ValueError, match="below the carrier"):
        _with(channel={"bandwidth_hz": 5.9e9})
