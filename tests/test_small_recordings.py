"""Every command on recordings too small for a train/val/test split (one scene of 20 frames,
two scenes): it runs on every frame where it can (``--split all``), else it stops in one line
that names the recording and how to record one it can use; the frame sources wrap over few
frames instead of running past the last one."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from grid32 import QUICK_TOML

from racooper_sumo.cli import BUNDLED_NET, main
from racooper_sumo.config import SimConfig
from racooper_sumo.perception.datasets import V2XSimDataset
from racooper_sumo.rl.env import BatchedRACooperEnv, frame_shares
from racooper_sumo.rl.hppo import HPPOAgent, HPPOConfig

M, K = SimConfig().channel.num_links, SimConfig().channel.num_rbs
P = len(SimConfig().channel.power_levels_dbm)
D = 3 * M + M * K + 1


@pytest.fixture
def quick_toml(tmp_path):
    path = tmp_path / "quick.toml"
    path.write_text(QUICK_TOML)
    return path


@pytest.fixture(params=["one_scene_recording", "two_scene_recording"])
def small_recording(request):
    return request.getfixturevalue(request.param)


def test_record_writes_one_scene_of_twenty_frames(tmp_path, quick_toml):
    out = tmp_path / "rec"
    result = subprocess.run(
        [sys.executable, "-m", "racooper_sumo.cli", "record", "--frames", "20", "--out",
         str(out), "--seed", "3", "--config", str(quick_toml)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    dataset = V2XSimDataset(out)
    assert len(dataset) == 20 and [s.num_frames for s in dataset.scenes] == [20]


def _refusal(argv, capsys) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("racooper-sumo: error: ")
    return lines[0]


@pytest.mark.parametrize(
    "command",
    [
        ["run", "--methods", "random"],
        ["train", "--episodes", "2", "--envs", "1"],
        ["perception", "train", "--epochs", "1"],
        ["perception", "eval"],
        ["policy", "inspect"],
        ["experiment", "ap"],
    ],
    ids=lambda command: "_".join(command[:2]),
)
def test_a_split_of_too_few_scenes_is_refused_in_one_line(
    command, small_recording, tmp_path, capsys, untrained_detector_path
):
    argv = [*command, "--data", str(small_recording)]
    if command[0] in ("run", "experiment", "train"):
        argv += ["--out", str(tmp_path / ("out.pt" if command[0] == "train" else "out"))]
    if command[0] == "train":
        argv += ["--log-dir", str(tmp_path / "log")]
    if command[0] == "perception" and command[1] == "train":
        argv += ["--out", str(tmp_path / "detector.pt")]
    if command[0] == "perception" and command[1] == "eval":
        argv += ["--weights", str(untrained_detector_path)]
    if command[0] == "policy":
        policy = tmp_path / "policy.pt"
        HPPOAgent(D, M, K, P, HPPOConfig(seed=0)).save(policy)
        argv += ["--policy", str(policy)]
    scenes = len(V2XSimDataset(small_recording).scenes)
    line = _refusal(argv, capsys)
    assert f"dataset {small_recording}: {scenes} scene" in line
    assert "needs at least 3" in line and "--scene-frames" in line
    assert not (tmp_path / "out").exists() and not (tmp_path / "out.pt").exists()


def test_run_data_plays_every_frame_of_one_scene(
    one_scene_recording, tmp_path, quick_toml, untrained_detector_path, capsys
):
    out = tmp_path / "out"
    code = main(
        ["run", "--data", str(one_scene_recording), "--split", "all", "--episodes", "3",
         "--methods", "random,rsu_alone", "--weights", str(untrained_detector_path),
         "--config", str(quick_toml), "--out", str(out)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    episodes = pd.read_csv(out / "episodes.csv")
    assert sorted(set(episodes["method"])) == ["random", "rsu_alone"]
    for _, group in episodes.groupby("method"):
        assert group["frame"].tolist() == [0, 1, 2]


def test_policy_inspect_on_every_frame_of_two_scenes(
    two_scene_recording, tmp_path, quick_toml, untrained_detector_path, capsys
):
    policy = tmp_path / "policy.pt"
    HPPOAgent(D, M, K, P, HPPOConfig(seed=0)).save(policy)
    code = main(
        ["policy", "inspect", "--policy", str(policy), "--data", str(two_scene_recording),
         "--split", "all", "--states", "5", "--config", str(quick_toml),
         "--weights", str(untrained_detector_path)]
    )  # fmt: skip
    printed = capsys.readouterr()
    assert code == 0, printed.err
    assert "5 states it visited greedily on split all (8 frames)" in printed.out


@pytest.fixture(scope="module")
def one_scene_default_grid(tmp_path_factory, quick_config):
    """One scene of 4 frames on the default grid: ``experiment`` sweeps run the defaults."""
    from racooper_sumo.config import with_overrides
    from racooper_sumo.perception.datasets import record

    grid = {key: vars(getattr(SimConfig(), key)) for key in ("perception", "features")}
    config = with_overrides(
        quick_config,
        {"perception": {"grid_half_extent_m": grid["perception"]["grid_half_extent_m"]},
         "features": {"grid_cells_x": grid["features"]["grid_cells_x"],
                      "grid_cells_y": grid["features"]["grid_cells_y"]}},
    )  # fmt: skip
    out = tmp_path_factory.mktemp("one_scene_default") / "rec"
    return record(config, BUNDLED_NET, 4, out)


def test_experiment_on_every_frame_of_one_scene(one_scene_default_grid, tmp_path, capsys):
    out = tmp_path / "out"
    code = main(
        ["experiment", "ap", "--data", str(one_scene_default_grid), "--split", "all", "--quick",
         "--episodes", "2", "--methods", "random,rsu_alone", "--workers", "1",
         "--out", str(out)]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    rows = pd.read_csv(out / "ap_all.csv")
    assert set(rows["method"]) == {"random", "rsu_alone"}
    assert (rows["episodes"] == 2).all()


def test_bench_training_figure_on_fewer_frames_than_it_asks_for(quick_config, two_scene_recording):
    """`bench --data` on a recording of fewer frames than the training figure's 64 trains on
    all of them (it used to ask for frame 8 of 8)."""
    from racooper_sumo.bench import training_figures

    figures = training_figures(quick_config, two_scene_recording, envs=2, episodes=2)
    assert figures.steps_per_s > 0 and 0 < figures.env_share < 1


def test_frame_source_refuses_frames_past_the_last(one_scene_recording, untrained_detector_path):
    with pytest.raises(ValueError, match=r"frame 20 out of range, the dataset has 20 frames"):
        BatchedRACooperEnv(
            1,
            SimConfig(),
            source=one_scene_recording,
            detector_path=untrained_detector_path,
            indices=range(21),
        )


def test_cursors_wrap_over_few_frames(quick_config, two_scene_recording, untrained_detector_path):
    """Two environments on five frames each play their own share in order, round and round:
    environment 0 frames 0-1, environment 1 frames 2-4 (`frame_shares`); the frame of draw n
    is indices[start + n % size], its boxes the dataset's. A reset that says how many periods
    were played goes on from there."""
    indices = [3, 4, 5, 6, 7]
    env = BatchedRACooperEnv(
        2,
        quick_config,
        source=two_scene_recording,
        detector_path=untrained_detector_path,
        indices=indices,
    )
    dataset = V2XSimDataset(two_scene_recording, quick_config.perception.grid_half_extent_m)

    def plays(env_id: int, start: int, size: int, first: int) -> None:
        cursor = env.sources[env_id]
        for n in range(first, first + 7):
            frame = cursor.next()
            want = dataset[indices[start + n % size]].gt_boxes
            np.testing.assert_array_equal(frame.gt_boxes, want)

    for env_id, (start, size) in enumerate([(0, 2), (2, 3)]):
        plays(env_id, start, size, 0)
    env.reset(seed=3, options={"periods_played": 4})
    for env_id, (start, size) in enumerate([(0, 2), (2, 3)]):
        plays(env_id, start, size, 5)  # the reset started period 4 already
    with pytest.raises(ValueError, match="periods_played=-1"):
        env.reset(seed=3, options={"periods_played": -1})
    env.close()


@pytest.mark.parametrize("length,total", [(5, 2), (12, 5), (2700, 10), (3, 5), (4, 4)])
def test_frame_shares_cover_every_frame_once_within_one_of_each_other(length, total):
    shares = frame_shares(length, total)
    assert len(shares) == total
    if length >= total:
        covered = [start + j for start, size in shares for j in range(size)]
        assert covered == list(range(length))  # contiguous, in order, each frame once
        sizes = [size for _, size in shares]
        assert max(sizes) - min(sizes) <= 1
    else:  # one frame each, dealt as evenly
        counts = np.bincount([start for start, _ in shares], minlength=length)
        assert all(size == 1 for _, size in shares) and counts.max() - counts.min() <= 1
    # The first period of environment i is the frame it started on before shares existed.
    assert [start for start, _ in shares] == [(i * length) // total for i in range(total)]
