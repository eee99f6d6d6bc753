"""The +-32 m grid (32 x 32 cells of 2 m, V2X-Sim's map) that the mechanics tests run on.

The default is +-64 m (the regime map's choice); tests of fusion, selection, recordings and
the period hold hand values worked out on the smaller grid, and run 4x faster on it. Tests of
the defaults themselves use ``SimConfig()``.
"""

from racooper_sumo.config import SimConfig, with_overrides

GRID_32M = {
    "perception": {"grid_half_extent_m": 32.0},
    "features": {"grid_cells_x": 32, "grid_cells_y": 32},
}


def config_32m(base: SimConfig | None = None, overrides: dict | None = None) -> SimConfig:
    """``base`` (default: the defaults) on the +-32 m grid, then ``overrides``."""
    config = with_overrides(base if base is not None else SimConfig(), GRID_32M)
    return with_overrides(config, overrides or {})


QUICK_TOML = (
    "seed = 5\n[traffic]\nwarmup_s = 120.0\n[perception]\nsparse_confidence_threshold = 0.0\n"
    "grid_half_extent_m = 32.0\n[features]\ngrid_cells_x = 32\ngrid_cells_y = 32\n"
)
"""The `quick_config` fixture (conftest.py) as a --config file: what commands reading the
recordings that fixture makes need."""
