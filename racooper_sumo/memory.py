"""The memory a configuration needs, estimated from its sizes before anything is allocated, and
the refusal of one that cannot fit this machine.

A period (`rl.period.CollaborativePeriods`) holds, for each of its E environments (the
allocating methods of a run, at each RSU of a city; the envs of training), every CAV's whole
feature map F_m channel-last: M x N x C' float32 values, N the cells of the fusion map
(``features.grid_cells_x x grid_cells_y``) and C' the values a cell carries
(``features.values_per_cell``, channels x positions). That term dominates: at M = 100,000
links it alone asks 838 GB an env. Counted, each in bytes (float32: 4 bytes a value):

- ``period features``: E x M x N x C' x 4, F_m (`CollaborativePeriods.cav_features`);
- ``fused map``: E x N x C' x 4, F_fused (and as much again for F_0 under attention fusion);
- ``selection maps``: E x M x N x 13, the CAVs' confidence, initial gain and gain maps
  (float32) and the sent mask (bool);
- ``heads``: E x N x (2 head_channels x 4 + 16 x 4 + 64), the incremental heads' two trunk
  inputs and 16 output channels (`perception.model.IncrementalHeads`) and the targets;
- ``period start``: E x (1 + M) x N x C' x 4, the frame's features repeated for each env as a
  period starts, and E x M x N x head_channels x 4 x 4, the heads run on the M CAV maps for
  their confidences;
- ``frames``: per frame in flight (one a period, one per RSU in a city), the
  1 + M agents' voxel grids (``perception.voxels_xy^2 x voxels_z``), the encoder's widest pair
  of consecutive activations (`ENCODER_WIDTHS`) and their features (N x C' each);
- ``oracle look-ahead``: `ORACLE_CHUNK` candidate selections of M x N maps (9 bytes a cell:
  gain, mask, masked confidence), where the oracle runs;
- ``joint-action search``: the rows of Max Rate's and the oracle's exhaustive search, at most
  `SEARCH_MAX_ROWS` ((K P)^M where that is fewer), M x (T_s + 2) float64 values a row;
- ``processes``: `PROCESS_BYTES` for each process (Python, torch, the detector, SUMO).

Not counted: a recording's frame cache in training (about 2.3 MB a frame at M = 4, filled as
frames are first played) and SUMO's vehicles. The estimate is config-level arithmetic only: it
imports nothing above `config`; the constants it restates from `rl` and `perception` are held
equal to theirs by a test.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from racooper_sumo.config import ConfigError, SimConfig

FLOAT_BYTES = 4
"""float32, the period's and the detector's dtype."""

ENCODER_WIDTHS = (32, 32, 64)
"""Channels of the encoder's three 3x3 layers before its 1x1 widening to ``features.channels``
(`perception.model.BevDetector.encoder`)."""

HEAD_OUTPUTS = 16
"""Output channels of the heads: 2 anchors x (1 class + 5 box + 2 direction)."""

ORACLE_CHUNK = 64
"""Candidate selections the oracle's look-ahead evaluates at once (`rl.period.ORACLE_CHUNK`)."""

SEARCH_MAX_ROWS = 4096
"""Most joint actions an exhaustive search holds: `rl.allocators.ORACLE_MAX_JOINT_ACTIONS`
(Max Rate's `EXHAUSTIVE_MAX_ACTIONS` is lower); larger searches go by moves, not rows."""

PROCESS_BYTES = 500_000_000
"""Resident memory of a process beside the terms above: Python, torch, the detector, SUMO.
Measured, peak resident memory of `run --episodes 1` (GNU time's maximum resident set, warm-up
45 s, the bundled net): 0.68 GB with one method at M = 4, 0.96 GB with three; 1.07 GB with one
at M = 16, 1.93 GB with three; the estimate with this figure gives 0.71, 0.92, 1.22 and
1.93 GB."""

BOUND_METHODS = ("rsu_alone", "all_features")
"""Methods that run no period (`rl.evaluate.BOUNDS`)."""


class MemoryEstimate(NamedTuple):
    """Bytes a configuration needs, by part (see the module docstring)."""

    parts: tuple[tuple[str, int], ...]

    @property
    def total_bytes(self) -> int:
        return sum(size for _, size in self.parts)

    @property
    def largest(self) -> tuple[str, int]:
        return max(self.parts, key=lambda part: part[1])


def _encoder_peak_values(config: SimConfig) -> int:
    """Values of the encoder's widest pair of consecutive activations for one agent (its input
    included), at the strides `perception.model.BevDetector` takes."""
    perception, features = config.perception, config.features
    side = max(1, round(features.positions_per_cell**0.5))
    fine = max(1, features.grid_cells_x * side)
    voxels = perception.voxels_xy
    reduction = max(1, voxels // fine)
    first = voxels // 2 if reduction >= 2 else voxels
    widths_sides = [
        (perception.voxels_z, voxels),
        (ENCODER_WIDTHS[0], first),
        (ENCODER_WIDTHS[1], first),
        (ENCODER_WIDTHS[2], fine),
        (features.channels, fine),
    ]
    sizes = [width * side_cells**2 for width, side_cells in widths_sides]
    return max(a + b for a, b in zip(sizes, sizes[1:], strict=False))


def frame_bytes(config: SimConfig, encode: bool = True) -> int:
    """One frame in flight: the 1 + M agents' voxel grids and, with ``encode``, the encoder's
    activations and the features it leaves (N x C' an agent)."""
    agents = 1 + config.channel.num_links
    perception, features = config.perception, config.features
    voxels = perception.voxels_xy**2 * perception.voxels_z
    if not encode:
        return agents * voxels * FLOAT_BYTES
    whole = features.num_cells * features.values_per_cell
    return agents * (max(voxels, _encoder_peak_values(config)) + whole) * FLOAT_BYTES


def estimate(
    config: SimConfig,
    envs: int,
    frames: int = 1,
    processes: int = 1,
    oracle: bool = False,
    encode: bool = True,
    dense_start: bool = True,
) -> MemoryEstimate:
    """The memory of ``envs`` period environments and ``frames`` frames in flight, over
    ``processes`` processes (``envs`` and ``frames`` are totals over them); ``oracle``: the
    oracle's look-ahead runs in each; ``encode``: frames go through the detector;
    ``dense_start``: periods start from whole features (`CollaborativePeriods.start`), not from
    a recording's sparse encodings (``start_sparse``, training under max fusion)."""
    channel, features, timing = config.channel, config.features, config.timing
    links, cells, values = channel.num_links, features.num_cells, features.values_per_cell
    maps = 2 if config.perception.fusion == "attention" else 1
    head = config.perception.head_channels
    parts = [
        ("period features", envs * links * cells * values * FLOAT_BYTES),
        ("fused map", envs * maps * cells * values * FLOAT_BYTES),
        ("selection maps", envs * links * cells * 13),
        ("heads", envs * cells * ((2 * head + HEAD_OUTPUTS) * FLOAT_BYTES + 64)),
        (
            "period start",
            dense_start * envs * cells * ((1 + links) * values + 4 * links * head) * FLOAT_BYTES,
        ),
        ("frames", frames * frame_bytes(config, encode)),
    ]
    if envs:
        rows = min((channel.num_rbs * len(channel.power_levels_dbm)) ** links, SEARCH_MAX_ROWS)
        row_bytes = links * (timing.substeps_per_step + 2) * 8
        parts.append(("joint-action search", processes * rows * row_bytes))
    if oracle:
        parts.append(("oracle look-ahead", processes * ORACLE_CHUNK * links * cells * 9))
    parts.append(("processes", processes * PROCESS_BYTES))
    return MemoryEstimate(tuple(parts))


def period_envs(methods: Sequence[str]) -> int:
    """Envs a run's methods take in its period: those that allocate (not the bounds)."""
    return sum(1 for name in methods if name.split("=", 1)[0] not in BOUND_METHODS)


def runs_oracle(methods: Sequence[str]) -> bool:
    """Whether a method list includes the oracle (or its look-ahead variant)."""
    return any(name.split("=", 1)[-1].startswith("oracle") for name in methods)


def machine_memory_bytes() -> tuple[int, str] | None:
    """The memory this process may use and what bounds it: the machine's physical memory
    (``SC_PHYS_PAGES x SC_PAGE_SIZE``), or a lower cgroup limit (a container's); None where
    neither can be read."""
    found: list[tuple[int, str]] = []
    try:
        found.append((os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"), "this machine"))
    except (ValueError, OSError, AttributeError):
        pass
    for path in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(path).read_text().strip()
        except OSError:
            continue
        if text.isdigit() and (not found or int(text) < found[0][0]):
            found.append((int(text), "this container's limit"))
        break
    return min(found) if found else None


def gigabytes(size: float) -> str:
    """``838 GB``, ``1.2 GB``: decimal gigabytes, as memory is sold."""
    value = size / 1e9
    return f"{value:,.0f} GB" if value >= 100 else f"{value:.3g} GB"


def check_fits(
    config: SimConfig, what: str, estimate_: MemoryEstimate, limit: tuple[int, str] | None = None
) -> MemoryEstimate:
    """Refuse (`ConfigError`, one line) ``estimate_`` where it exceeds the memory this
    process may use (`machine_memory_bytes`, or ``limit``); else return it. ``what`` names
    the run in the message, e.g. ``run: 5 envs``."""
    limit = machine_memory_bytes() if limit is None else limit
    if limit is None or estimate_.total_bytes <= limit[0]:
        return estimate_
    name, size = estimate_.largest
    channel, features = config.channel, config.features
    raise ConfigError(
        f"{what} needs about {gigabytes(estimate_.total_bytes)} of memory ({name} "
        f"{gigabytes(size)}: M={channel.num_links} links, {features.grid_cells_x} x "
        f"{features.grid_cells_y} cells of {features.values_per_cell} values), more than "
        f"{limit[1]}'s {gigabytes(limit[0])}; use fewer links (channel.num_links), a smaller "
        "grid (features.grid_cells_x/y, perception.grid_half_extent_m) or fewer envs or methods"
    )
