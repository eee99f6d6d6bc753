"""What every sweep reports with: the mean over seeds with its 95% t-interval, and a figure
written atomically. Below the sweeps (experiments, regime, regime_map, crowding, leaderboard),
so each can use them without importing another."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


def mean_ci95(values: pd.Series, n: int) -> tuple[float, float]:
    """Mean of ``values`` (non-numbers dropped) and the 95% t-interval half-width
    t_{0.975, n-1} s / sqrt(n) over ``n`` seeds; (nan, 0) without values, half-width 0 for one."""
    from scipy import stats

    values = pd.to_numeric(values, errors="coerce").dropna()
    if len(values) == 0:
        return np.nan, 0.0
    if len(values) == 1 or n < 2:
        return float(values.mean()), 0.0
    factor = stats.t.ppf(0.975, n - 1) / np.sqrt(n)
    return float(values.mean()), float(factor * values.std(ddof=1))


def save_figure(fig, png: Path) -> Path:
    """Write ``fig`` to ``png`` through a temporary file in the same folder, then close it."""
    import matplotlib.pyplot as plt

    tmp = png.with_name(f".{png.stem}.tmp.png")
    try:
        fig.savefig(tmp, dpi=110)
        tmp.replace(png)
    finally:
        plt.close(fig)
        tmp.unlink(missing_ok=True)
    return png
