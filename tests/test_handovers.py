"""`city.count_handovers` and ``scenario handovers``: the connected vehicles handed over between
RSUs while SUMO runs alone (no perception)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from racooper_sumo.city import count_handovers
from racooper_sumo.cli import main
from racooper_sumo.config import load_config, with_overrides

ROOT = Path(__file__).resolve().parents[1]
GRID_NET = ROOT / "sumo_scenarios" / "grid" / "grid.net.xml"
INTERSECTION = ROOT / "sumo_scenarios" / "intersection" / "intersection.net.xml"


def _config(margin_db: float = 3.0):
    base = {"traffic": {"warmup_s": 120.0, "handover_margin_db": margin_db, "max_speed_kmh": 40.0}}
    return with_overrides(load_config(None), base)


def test_hysteresis_decides_the_handovers_and_the_seed_the_count():
    counts = {m: count_handovers(_config(m), GRID_NET, "C,N,E", 0.5, seed=1) for m in (0.0, 200.0)}
    # Without hysteresis vehicles driving between the crossings change RSU; a margin no path
    # loss difference on the grid can reach (200 dB) keeps every vehicle where it joined.
    assert counts[0.0].handovers > 0
    assert counts[200.0].handovers == 0
    assert counts[0.0].vehicle_minutes == counts[200.0].vehicle_minutes > 0  # same traffic
    again = count_handovers(_config(0.0), GRID_NET, "C,N,E", 0.5, seed=1)
    assert again == counts[0.0]
    assert counts[0.0].minutes == 0.5
    assert counts[0.0].per_minute == counts[0.0].handovers / 0.5


def test_one_rsu_never_hands_over():
    count = count_handovers(_config(0.0), INTERSECTION, "all", 0.5, seed=0)
    assert count.handovers == 0 and count.vehicle_minutes > 0


def test_scenario_handovers_writes_every_speed_and_seed(tmp_path, capsys):
    config = tmp_path / "short.toml"
    config.write_text("[traffic]\nwarmup_s = 60.0\n")
    out = tmp_path / "handovers.csv"
    argv = ["scenario", "handovers", "--net", str(GRID_NET), "--rsu-junction", "C,N"]
    argv += ["--speeds", "10,40", "--seeds", "0,1", "--minutes", "0.2", "--config", str(config)]
    assert main([*argv, "--out", str(out)]) == 0
    table = pd.read_csv(out)
    assert table[["speed_kmh", "seed"]].values.tolist() == [[10, 0], [10, 1], [40, 0], [40, 1]]
    assert (table.per_minute == table.handovers / 0.2).all()
    assert "among 2 RSUs (C, N)" in capsys.readouterr().out
    assert main([*argv[:-2], "--speeds", "fast", "--out", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "racooper-sumo: error: --speeds fast: expected a comma list of numbers, e.g. 10,25"
    ]
    assert not (tmp_path / "x.csv").exists()
