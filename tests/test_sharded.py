"""The training envs split over worker processes (`rl.sharded`): each environment plays what
it plays in one process, a shard's numbers are those of the same shard in this process, and a
worker's error reaches the caller as one line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from racooper_sumo.rl.env import BatchedRACooperEnv
from racooper_sumo.rl.sharded import ShardedRACooperEnv, merge_infos, shard_sizes

pytestmark = pytest.mark.usefixtures("single_torch_thread")
"""A worker runs one torch thread; the shards stepped here must too, to the same numbers."""


def _run(env, actions):
    """Every step's (obs, rewards, terminated, truncated, infos) of ``actions`` [T, N, 2M]."""
    return [env.reset(seed=4)[0]] + [env.step(a) for a in actions]


def _actions(env, steps: int) -> np.ndarray:
    nvec = env.single_action_space.nvec
    return np.random.default_rng(2).integers(0, nvec, size=(steps, env.num_envs, len(nvec)))


def test_shard_sizes_split_as_evenly_as_possible():
    assert shard_sizes(10, 2) == [5, 5]
    assert shard_sizes(10, 3) == [4, 3, 3]
    assert shard_sizes(3, 3) == [1, 1, 1]
    assert sum(shard_sizes(17, 4)) == 17


def test_two_workers_give_the_numbers_of_their_shards_in_one_process(
    quick_config, tiny_recording, untrained_detector_path
):
    """Environments 0-1 and 2 of 3 in two workers: every array of every step (autoresets
    included, 3-frame scenes) equals that of the same shards stepped here."""
    kwargs = dict(detector_path=untrained_detector_path, indices=range(6))
    sharded = ShardedRACooperEnv(3, quick_config, tiny_recording, 2, **kwargs)
    shards = [
        BatchedRACooperEnv(2, quick_config, tiny_recording, shard_of=(0, 3), **kwargs),
        BatchedRACooperEnv(1, quick_config, tiny_recording, shard_of=(2, 3), **kwargs),
    ]
    try:
        steps = 2 * quick_config.timing.steps_per_period + 3
        actions = _actions(sharded, steps)
        got = _run(sharded, actions)
        rows = ([0, 1], [2])
        parts = [_run(shard, actions[:, r]) for shard, r in zip(shards, rows, strict=True)]
        np.testing.assert_array_equal(got[0], np.concatenate([p[0] for p in parts]))
        ended = 0
        for step, answer in enumerate(got[1:], start=1):
            for field in range(4):
                joined = np.concatenate([p[step][field] for p in parts])
                np.testing.assert_array_equal(answer[field], joined)
            expected = merge_infos([p[step][4] for p in parts], [p[step][0] for p in parts])
            assert answer[4].keys() == expected.keys()
            np.testing.assert_array_equal(answer[4]["det_loss"], expected["det_loss"])
            if "final_obs" in answer[4]:
                ended += 1
                np.testing.assert_array_equal(answer[4]["final_obs"], expected["final_obs"])
        assert ended >= 2  # two periods ended inside the run
    finally:
        sharded.close()
        for shard in shards:
            shard.close()


def test_one_worker_is_the_batched_env(quick_config, tiny_recording, untrained_detector_path):
    kwargs = dict(detector_path=untrained_detector_path, indices=range(4))
    sharded = ShardedRACooperEnv(2, quick_config, tiny_recording, 1, **kwargs)
    batched = BatchedRACooperEnv(2, quick_config, tiny_recording, **kwargs)
    try:
        actions = _actions(batched, quick_config.timing.steps_per_period + 1)
        for a, b in zip(_run(sharded, actions)[1:], _run(batched, actions)[1:], strict=True):
            for field in range(4):
                np.testing.assert_array_equal(a[field], b[field])
            np.testing.assert_array_equal(
                a[4]["reward_terms"]["rate"], b[4]["reward_terms"]["rate"]
            )
    finally:
        sharded.close()
        batched.close()


def test_merge_infos_fills_what_a_shard_did_not_report():
    obs = [np.zeros((2, 3)), np.ones((1, 3))]
    parts = [
        {"det_loss": np.array([1.0, 2.0]), "reward_terms": {"rate": np.array([3.0, 4.0])}},
        {
            "det_loss": np.array([5.0]),
            "reward_terms": {"rate": np.array([6.0])},
            "final_obs": np.full((1, 3), 7.0),
            "episode_return": np.array([8.0]),
            "episode_length": np.array([9]),
        },
    ]
    merged = merge_infos(parts, obs)
    np.testing.assert_array_equal(merged["det_loss"], [1.0, 2.0, 5.0])
    np.testing.assert_array_equal(merged["reward_terms"]["rate"], [3.0, 4.0, 6.0])
    np.testing.assert_array_equal(merged["final_obs"], [[0, 0, 0], [0, 0, 0], [7, 7, 7]])
    np.testing.assert_array_equal(merged["episode_return"], [np.nan, np.nan, 8.0])
    np.testing.assert_array_equal(merged["episode_length"], [0, 0, 9])
    with pytest.raises(ValueError, match="'odd' reported by some shards only"):
        merge_infos([{"odd": np.zeros(2)}, {}], obs)


def test_a_worker_error_reaches_the_caller(quick_config, tiny_recording, untrained_detector_path):
    with pytest.raises(ValueError, match=r"environment worker: .*frame 99 out of range"):
        ShardedRACooperEnv(
            2, quick_config, tiny_recording, 2,
            detector_path=untrained_detector_path, indices=[0, 99],
        )  # fmt: skip


def test_refuses_what_cannot_be_sharded(quick_config, tiny_recording, untrained_detector_path):
    with pytest.raises(ValueError, match=r"workers=3: pass a whole number from 1 to the 2"):
        ShardedRACooperEnv(2, quick_config, tiny_recording, 3)
    with pytest.raises(ValueError, match="live environments share one SUMO run"):
        ShardedRACooperEnv(2, quick_config, "live", 2)
    with pytest.raises(ValueError, match=r"environments 2..3 do not lie among 3"):
        BatchedRACooperEnv(
            2, quick_config, tiny_recording, detector_path=untrained_detector_path,
            shard_of=(2, 3),
        )  # fmt: skip


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--env-workers", "3", "--envs", "2"], "--env-workers 3 with --envs 2"),
        (["--algo", "flat_ppo", "--envs", "2", "--env-workers", "2"], "flat PPO trains its envs"),
    ],
)
def test_cli_refuses_env_workers_it_cannot_use(tmp_path, tiny_recording, extra, message):
    result = subprocess.run(
        [sys.executable, "-m", "racooper_sumo.cli", "train", "--data", str(tiny_recording),
         "--episodes", "4", "--log-dir", str(tmp_path / "logs"), *extra],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert result.returncode != 0
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "logs").exists()


def test_a_worker_runs_this_package_from_any_working_directory(
    quick_config, tiny_recording, untrained_detector_path, tmp_path, monkeypatch
):
    """From a directory holding another ``racooper_sumo`` (a second checkout), the workers
    still import the package the caller runs: the same numbers as the env in this process."""
    decoy = tmp_path / "racooper_sumo"
    decoy.mkdir()
    (decoy / "__init__.py").write_text("raise ImportError('the decoy checkout')\n")
    monkeypatch.chdir(tmp_path)
    kwargs = dict(detector_path=untrained_detector_path, indices=range(4))
    sharded = ShardedRACooperEnv(2, quick_config, tiny_recording, 1, **kwargs)
    here = BatchedRACooperEnv(2, quick_config, tiny_recording, **kwargs)
    try:
        actions = _actions(here, 3)
        for got, want in zip(_run(sharded, actions)[1:], _run(here, actions)[1:], strict=True):
            np.testing.assert_array_equal(got[1], want[1])
    finally:
        sharded.close()
        here.close()
