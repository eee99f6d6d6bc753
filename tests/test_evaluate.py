"""The evaluation loop and its summary: common random numbers per method, and every summary
column recomputed by hand from the episode rows."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from racooper_sumo.perception.detector import load_detector
from racooper_sumo.perception.metrics import average_precision
from racooper_sumo.rl.evaluate import RunResult, run_episodes, summarize


@pytest.fixture(scope="module")
def detector(untrained_detector_path, quick_config):
    return load_detector(untrained_detector_path, quick_config.perception, quick_config.features)


def test_a_methods_numbers_do_not_depend_on_its_neighbours(quick_config, bundled_net, detector):
    alone = run_episodes(quick_config, bundled_net, ["random"], 2, detector).episodes
    shared = run_episodes(
        quick_config, bundled_net, ["max_rate", "random", "max_features"], 2, detector
    ).episodes
    pd.testing.assert_frame_equal(
        alone[alone["method"] == "random"].reset_index(drop=True),
        shared[shared["method"] == "random"].reset_index(drop=True),
    )


def _fake_result() -> RunResult:
    """Two methods over three episodes with known numbers (no simulation)."""
    rows = []
    for method, offset in (("random", 0.0), ("max_rate", 10.0)):
        for episode in range(3):
            rows.append(
                {
                    "method": method,
                    "episode": episode,
                    "det_loss": 0.1 * episode + offset,
                    "cls_loss": 0.05 * episode,
                    "sum_rate_mbps": [3.0, 5.0, 10.0][episode] + offset,
                    "episode_return": float(episode) + offset,
                    "det_loss_drop": 0.01 * episode,
                    "delivered_cells": [2.0, 4.0, 9.0][episode],
                    "delivered_cells_cav0": [1.0, 4.0, 4.0][episode],
                    "delivered_cells_cav1": [1.0, 0.0, 5.0][episode],
                    "wanted_cells": [10, 0, 30][episode],
                    "wanted_delivered": [5, 0, 3][episode],
                }
            )
    for episode in range(3):
        rows.append({"method": "rsu_alone", "episode": episode, "det_loss": 2.0, "cls_loss": 1.0})
    box = np.array([[0.0, 0.0, 4.0, 2.0, 0.0]])
    gt = [box, box, box]
    hit = np.array([[0.0, 0.0, 4.0, 2.0, 0.0, 0.9]])
    miss = np.array([[20.0, 20.0, 4.0, 2.0, 0.0, 0.8]])
    detections = {
        "random": [hit, miss, hit],
        "max_rate": [hit, hit, hit],
        "rsu_alone": [miss, miss, miss],
    }
    return RunResult(pd.DataFrame(rows), detections, gt)


def test_summarize_recomputes_every_column_by_hand():
    result = _fake_result()
    table = summarize(result).set_index("method")
    random = table.loc["random"]
    assert random["episodes"] == 3
    # Means over episodes, not sums, not the last episode.
    assert random["sum_rate_mbps"] == pytest.approx((3 + 5 + 10) / 3)
    assert random["det_loss"] == pytest.approx((0.0 + 0.1 + 0.2) / 3)
    assert random["cls_loss"] == pytest.approx(0.05)
    assert random["episode_return"] == pytest.approx(1.0)
    assert random["det_loss_drop"] == pytest.approx(0.01)
    assert random["delivered_cells"] == pytest.approx(5.0)
    assert random["delivered_cells_cav0"] == pytest.approx(3.0)
    assert random["delivered_cells_cav1"] == pytest.approx(2.0)
    # 95% interval of the mean: 1.96 s / sqrt(n) with the sample (n - 1) deviation.
    rates = np.array([3.0, 5.0, 10.0])
    assert random["sum_rate_mbps_ci95"] == pytest.approx(
        1.96 * np.sqrt(((rates - rates.mean()) ** 2).sum() / 2) / np.sqrt(3)
    )
    # Pooled over episodes: (5 + 0 + 3) / (10 + 0 + 30), not the mean of per-episode shares.
    assert random["wanted_delivered_fraction"] == pytest.approx(8 / 40)
    # AP over every episode's frames together: 2 of 3 boxes found, the miss ranked between.
    box = np.array([[0.0, 0.0, 4.0, 2.0, 0.0]])
    dets = _fake_result().detections["random"]
    assert random["ap50"] == pytest.approx(average_precision(dets, [box] * 3, 0.5))
    assert random["ap50"] == pytest.approx(2 / 3)  # precision 1 up to recall 2/3, then none
    assert table.loc["max_rate", "ap50"] == pytest.approx(1.0)
    # The bound has no channel columns; the rows keep the run's method order.
    assert np.isnan(table.loc["rsu_alone", "sum_rate_mbps"])
    assert table.loc["rsu_alone", "ap50"] == pytest.approx(0.0)
    assert list(table.index) == ["random", "max_rate", "rsu_alone"]


def test_summary_ap50_and_ap70_are_at_their_own_thresholds():
    """A detection overlapping its box with IoU 0.6 counts at 0.5 and not at 0.7."""
    box = np.array([[0.0, 0.0, 4.0, 2.0, 0.0]])
    # Shifted 1 m along the 4 m length: overlap 3 x 2 = 6, union 10, IoU 0.6.
    shifted = np.array([[1.0, 0.0, 4.0, 2.0, 0.0, 0.9]])
    rows = [{"method": "random", "episode": 0, "det_loss": 0.0, "cls_loss": 0.0}]
    table = summarize(RunResult(pd.DataFrame(rows), {"random": [shifted]}, [box]))
    assert table.loc[0, "ap50"] == pytest.approx(1.0)
    assert table.loc[0, "ap70"] == pytest.approx(0.0)


def test_episode_sum_rate_is_the_mean_over_the_steps_run(untrained_detector_path, quick_config):
    """An episode's ``sum_rate_mbps`` is sum_m R_m averaged over the steps it ran (recomputed
    from the per-step, per-CAV trace), not summed over them."""
    from pathlib import Path

    from racooper_sumo.recorded import RecordedScenes
    from racooper_sumo.rl.evaluate import run_frames

    fixture = Path(__file__).resolve().parent / "fixtures" / "v2xsim_mini"
    config = quick_config  # a dense confidence map: the CAVs have cells to send for a while
    detector = load_detector(untrained_detector_path, config.perception, config.features)
    trace: list[dict] = []
    scenes = RecordedScenes(config, fixture, detector)
    run = run_frames(scenes.config, scenes, [0, 2], ["max_rate"], detector, trace=trace)
    steps = pd.DataFrame(trace)
    steps["episode"] = (steps["step"].diff().fillna(0) < 0).cumsum()
    per_step = steps.groupby(["episode", "step"])["rate_mbps"].sum()
    want = per_step.groupby(level="episode").mean().to_numpy()
    episodes = run.episodes[run.episodes["method"] == "max_rate"]
    assert (episodes["steps_run"] > 1).all()
    np.testing.assert_allclose(episodes["sum_rate_mbps"].to_numpy(), want, rtol=1e-9)


def test_a_methods_stream_differs_from_episode_to_episode():
    from racooper_sumo.rl.evaluate import method_rng

    seq = np.random.SeedSequence(7)
    first = method_rng(seq, 0, "random").random(8)
    np.testing.assert_array_equal(method_rng(seq, 0, "random").random(8), first)
    assert not np.array_equal(method_rng(seq, 1, "random").random(8), first)
    assert not np.array_equal(method_rng(seq, 0, "max_rate").random(8), first)
