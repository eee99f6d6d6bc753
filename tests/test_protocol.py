"""The protocols' seed sets never meet, and the commands use them."""

import itertools

import pytest

from racooper_sumo import experiments, regime_map
from racooper_sumo.cli import main
from racooper_sumo.protocol import CROWDING_SEEDS, MAP_SEEDS, TEST_SEEDS, VALIDATION_SEEDS


def test_seed_sets_are_disjoint():
    sets = {
        "test": TEST_SEEDS,
        "map": MAP_SEEDS,
        "crowding": CROWDING_SEEDS,
        "validation": VALIDATION_SEEDS,
    }
    for (a, sa), (b, sb) in itertools.combinations(sets.items(), 2):
        assert not set(sa) & set(sb), f"{a} and {b} share seeds"
    assert len(TEST_SEEDS) == 10 and len(MAP_SEEDS) >= 5 and len(VALIDATION_SEEDS) >= 5
    assert len(CROWDING_SEEDS) == 5


class _Seen(Exception):
    pass


def _seeds_of(monkeypatch, module, function, argv, position):
    seen = {}

    def capture(*args, **kwargs):
        seen["seeds"] = list(args[position])
        raise _Seen

    monkeypatch.setattr(module, function, capture)
    with pytest.raises(_Seen):
        main(argv)
    return seen["seeds"]


def test_commands_draw_the_protocols_seeds(monkeypatch, tmp_path):
    sweep = ["experiment", "ap", "--out", str(tmp_path / "a"), "--methods", "random"]
    assert _seeds_of(monkeypatch, experiments, "run_sweep", [*sweep, "--seeds", "10"], 2) == list(
        TEST_SEEDS
    )
    validation = [*sweep, "--first-seed", "900", "--seeds", "5"]
    assert _seeds_of(monkeypatch, experiments, "run_sweep", validation, 2) == list(VALIDATION_SEEDS)
    crowding = ["experiment", "crowding", "--out", str(tmp_path / "c")]
    assert _seeds_of(monkeypatch, experiments, "run_sweep", crowding, 2) == list(CROWDING_SEEDS)
    mapping = ["experiment", "regime-map", "--out", str(tmp_path / "m")]
    assert _seeds_of(monkeypatch, regime_map, "run_map", mapping, 2) == list(MAP_SEEDS)
