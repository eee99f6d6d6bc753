"""The seed sets of the project's protocols: what tests, what chooses, what maps the regime.

A live seed fixes a SUMO run, its channel and every method's draws (`rl.evaluate._streams`), so
a seed used to choose something (a default scene, a policy) must never be one the test protocol
reports on. The sets are disjoint; ``tests/test_protocol.py`` holds it.
"""

from __future__ import annotations

TEST_SEEDS = tuple(range(10))
"""The test protocol: ``experiment NAME --seeds 10`` (its default first seed is 0)."""

MAP_SEEDS = tuple(range(500, 505))
"""``experiment regime-map``: the seeds that chose the default scene and rate model."""

CROWDING_SEEDS = tuple(range(600, 605))
"""``experiment crowding``: the seeds whose sweep chooses task ``crowded`` (docs/results.md,
"Task `crowded`: the rule that chooses it")."""

VALIDATION_SEEDS = tuple(range(900, 905))
"""Choosing a learned policy (docs/results.md, "Choosing the shipped policy"):
``experiment ap --first-seed 900 --seeds 5``."""
