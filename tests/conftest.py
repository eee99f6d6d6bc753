"""Shared pytest fixtures."""

from pathlib import Path

import pytest

SCENARIO_DIR = Path(__file__).resolve().parents[1] / "sumo_scenarios" / "intersection"


@pytest.fixture
def single_torch_thread():
    """One torch intra-op thread for the test (restored after): the fastest for these tiny
    networks, immune to a busy machine, and the count `train` and the env workers run."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture
def bundled_net() -> Path:
    """The bundled four-way intersection net (junction C at the origin)."""
    return SCENARIO_DIR / "intersection.net.xml"


@pytest.fixture(scope="session")
def quick_config():
    """Default configuration on the +-32 m grid (`grid32`), with a 120 s warm-up (connected
    vehicles in range in most runs) and a dense confidence map."""
    import dataclasses

    from grid32 import config_32m

    from racooper_sumo.config import SimConfig

    config = config_32m(SimConfig(seed=5))
    # A dense confidence map: the untrained detector of the plumbing tests is confident nowhere
    # (p = 0.01 everywhere), so a sparse map would leave the CAVs nothing to send.
    return dataclasses.replace(
        config,
        traffic=dataclasses.replace(config.traffic, warmup_s=120.0),
        perception=dataclasses.replace(config.perception, sparse_confidence_threshold=0.0),
    )


@pytest.fixture(scope="session")
def tiny_recording(tmp_path_factory, quick_config) -> Path:
    """A recording of 4 scenes x 3 frames on the bundled net (made once per test session)."""
    from racooper_sumo.perception.datasets import record

    out = tmp_path_factory.mktemp("recording") / "rec"
    return record(quick_config, SCENARIO_DIR / "intersection.net.xml", 12, out, 3)


@pytest.fixture(scope="session")
def untrained_detector_path(tmp_path_factory, quick_config) -> Path:
    """Randomly initialised detector weights (seeded): fast, and enough for plumbing tests."""
    import torch

    from racooper_sumo.perception.detector import save_detector
    from racooper_sumo.perception.model import BevDetector

    torch.manual_seed(0)
    model = BevDetector(quick_config.perception, quick_config.features)
    path = tmp_path_factory.mktemp("weights") / "detector.pt"
    save_detector(model, path, {"note": "untrained"})
    return path


@pytest.fixture(scope="session")
def one_scene_recording(tmp_path_factory, quick_config) -> Path:
    """A recording of one scene of 20 frames (`record --frames 20`), too few scenes to split."""
    from racooper_sumo.perception.datasets import record

    out = tmp_path_factory.mktemp("one_scene") / "rec"
    return record(quick_config, SCENARIO_DIR / "intersection.net.xml", 20, out)


@pytest.fixture(scope="session")
def two_scene_recording(tmp_path_factory, quick_config) -> Path:
    """A recording of 2 scenes x 4 frames: still one scene short of a train/val/test split."""
    from racooper_sumo.perception.datasets import record

    out = tmp_path_factory.mktemp("two_scenes") / "rec"
    return record(quick_config, SCENARIO_DIR / "intersection.net.xml", 8, out, 4)
