"""Shared pytest fixtures."""

from pathlib import Path

import pytest

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "intersection"


@pytest.fixture
def bundled_net() -> Path:
    """The bundled four-way intersection net (junction C at the origin)."""
    return SCENARIO_DIR / "intersection.net.xml"
