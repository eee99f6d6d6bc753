"""Training commands end to end at tiny size: HPPO with validation and resume, flat SB3 PPO,
and `run` with both learned methods."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import torch

from racooper_sumo.perception.datasets import V2XSimDataset
from racooper_sumo.perception.detector import split_by_scene
from racooper_sumo.rl.flat_ppo import train_flat_ppo
from racooper_sumo.rl.hppo import HPPOAgent, HPPOConfig
from racooper_sumo.rl.policies import load_flat_policy, spec_record
from racooper_sumo.rl.train import train_racooper

SMALL = HPPOConfig(hidden_sizes=(32, 32), seed=0)


def test_hppo_training_validates_checkpoints_and_resumes(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    split = split_by_scene(V2XSimDataset(tiny_recording), val_frames=2, test_frames=3)
    kwargs = dict(
        num_envs=2,
        val_every=10,
        hppo=SMALL,
        detector_path=untrained_detector_path,
        log=lambda _: None,
    )
    out, logs = tmp_path / "policy.pt", tmp_path / "logs"
    agent = train_racooper(
        quick_config, tiny_recording, split.train, split.val, 20, out, logs, **kwargs
    )
    validation = pd.read_csv(logs / "validation.csv")
    assert len(validation) == 2 and (validation["episodes"] >= [10, 20]).all()
    assert {"racooper_return", "random_return"} <= set(validation.columns)
    assert (logs / "updates.csv").is_file() and (logs / "tensorboard").is_dir()
    probe = np.random.default_rng(0).normal(size=(5, agent.obs_dim)).astype(np.float32)
    np.testing.assert_array_equal(
        HPPOAgent.load(out).act(probe, greedy=True), agent.act(probe, greedy=True)
    )
    resumed = train_racooper(
        quick_config, tiny_recording, split.train, split.val, 30, out, logs, resume=True, **kwargs
    )
    assert resumed.episodes_done >= 30
    assert len(pd.read_csv(logs / "validation.csv")) == 3


@pytest.mark.parametrize("env_workers", [1, 2])
def test_resumed_training_reproduces_an_uninterrupted_run_exactly(
    quick_config, tiny_recording, untrained_detector_path, tmp_path, env_workers
):
    split = split_by_scene(V2XSimDataset(tiny_recording), val_frames=2, test_frames=3)
    kwargs = dict(
        env_workers=env_workers,
        num_envs=2,
        val_every=4,
        hppo=HPPOConfig(hidden_sizes=(16,), update_every_episodes=2, seed=1),
        detector_path=untrained_detector_path,
        log=lambda _: None,
    )
    data, train, val = tiny_recording, split.train, split.val
    whole = train_racooper(
        quick_config, data, train, val, 8, tmp_path / "a.pt", tmp_path / "a", **kwargs
    )
    train_racooper(quick_config, data, train, val, 4, tmp_path / "b.pt", tmp_path / "b", **kwargs)
    resumed = train_racooper(
        quick_config, data, train, val, 8, tmp_path / "b.pt", tmp_path / "b", resume=True, **kwargs
    )
    assert whole.episodes_done == resumed.episodes_done == 8
    for name, tensor in whole.state_dict().items():
        assert torch.equal(tensor, resumed.state_dict()[name]), name
    pd.testing.assert_series_equal(
        pd.read_csv(tmp_path / "a" / "validation.csv")["racooper_return"],
        pd.read_csv(tmp_path / "b" / "validation.csv")["racooper_return"],
    )
    # The policy file says what it was trained for.
    assert HPPOAgent.load(tmp_path / "b.pt").env_spec == spec_record(quick_config.channel)


def test_training_stops_at_the_episode_target_not_at_a_whole_update_batch(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    split = split_by_scene(V2XSimDataset(tiny_recording), val_frames=2, test_frames=3)
    agent = train_racooper(
        quick_config,
        tiny_recording,
        split.train,
        split.val,
        1,
        tmp_path / "p.pt",
        tmp_path / "logs",
        num_envs=1,
        hppo=HPPOConfig(hidden_sizes=(16,), update_every_episodes=50),
        detector_path=untrained_detector_path,
        log=lambda _: None,
    )
    assert agent.episodes_done == 1


def test_flat_ppo_trains_a_few_updates_and_run_uses_both_policies(
    quick_config, tiny_recording, untrained_detector_path, tmp_path
):
    split = split_by_scene(V2XSimDataset(tiny_recording), val_frames=2, test_frames=3)
    flat = tmp_path / "flat.zip"
    model = train_flat_ppo(
        quick_config,
        tiny_recording,
        split.train,
        20,
        flat,
        num_envs=2,
        detector_path=untrained_detector_path,
        hidden_sizes=(16, 16),
    )
    steps = quick_config.timing.steps_per_period
    assert model.num_timesteps == 20 * steps and flat.is_file()
    assert load_flat_policy(flat)[1].recorded  # the zip says what it was trained for
    policy = tmp_path / "policy.pt"
    HPPOAgent.from_spaces(model.observation_space, model.action_space, SMALL).save(policy)
    config = tmp_path / "quick.toml"
    config.write_text("seed = 5\n[traffic]\nwarmup_s = 45.0\n")
    out = tmp_path / "out"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "racooper_sumo.cli",
            "run",
            "--config",
            str(config),
            "--episodes",
            "2",
            "--weights",
            str(untrained_detector_path),
            "--policy",
            str(policy),
            "--flat-policy",
            str(flat),
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    summary = pd.read_csv(out / "summary.csv")
    assert {"racooper", "flat_ppo", "max_rate", "rsu_alone"} <= set(summary["method"])


@pytest.mark.parametrize("network", ["mlp", "set"])
def test_training_benchmark_accounts_for_the_whole_run(quick_config, tiny_recording, network):
    """`bench`'s training figures: the shares of the run add up to one, every part is timed."""
    from racooper_sumo.bench import training_figures

    figures = training_figures(
        quick_config, tiny_recording, envs=2, episodes=4, frames=4, network=network
    )
    assert figures.steps_per_s > 0
    assert 0 < figures.env_share < 1 and figures.learner_share == 1 - figures.env_share
    assert figures.period_share > 0 and figures.start_share > 0
    assert figures.period_share + figures.start_share <= figures.env_share


def test_training_benchmark_with_env_workers(quick_config, tiny_recording):
    """With the envs in worker processes the figure times the run; the parts inside the
    workers are not known here."""
    from racooper_sumo.bench import training_figures

    figures = training_figures(
        quick_config, tiny_recording, envs=2, episodes=4, frames=4, network="set", env_workers=2
    )
    assert figures.steps_per_s > 0 and 0 < figures.env_share < 1
    assert np.isnan(figures.period_share) and np.isnan(figures.start_share)


@pytest.mark.parametrize(
    ("change", "fragment"),
    [
        ({"observation": "older_layout"}, "observation older_layout vs"),
        ({"power_levels_dbm": (23.0, 10.0, -100.0)}, "power levels [23, 10, -100] dBm"),
        ({"power_levels_dbm": (23.0, 10.5)}, "power levels [23, 10.5] dBm"),
        ({"num_rbs": 3}, "K=3"),
    ],
)
def test_policy_check_refuses_another_layout_or_other_power_levels(change, fragment):
    from racooper_sumo.config import ChannelConfig
    from racooper_sumo.rl.policies import check_spec, config_spec

    channel = ChannelConfig()
    check_spec(config_spec(channel), channel, "policy.pt")  # its own spec passes
    spec = config_spec(channel)._replace(**change)
    with pytest.raises(ValueError, match="policy.pt: trained for") as caught:
        check_spec(spec, channel, "policy.pt")
    assert fragment in str(caught.value)


def test_train_reward_option_sets_the_reward_trained_on(
    tiny_recording, tmp_path, monkeypatch, capsys
):
    """`train --reward det_drop` trains on that reward, not the default Eq. 21."""
    import racooper_sumo.rl.train as train_module
    from racooper_sumo.cli import main

    seen = {}

    class Trained:
        episodes_done = 2

    def fake_train(config, *args, **kwargs):
        seen["reward"] = config.reward.kind
        return Trained()

    monkeypatch.setattr(train_module, "train_racooper", fake_train)
    code = main(
        ["train", "--data", str(tiny_recording), "--reward", "det_drop", "--episodes", "2",
         "--envs", "1", "--val-frames", "2", "--test-frames", "3",
         "--out", str(tmp_path / "p.pt"), "--log-dir", str(tmp_path / "log")]
    )  # fmt: skip
    assert code == 0, capsys.readouterr().err
    assert seen == {"reward": "det_drop"}


def test_train_envs_default_to_the_preset_or_the_resumed_runs_episodes_an_update(
    tiny_recording, tmp_path, monkeypatch, capsys
):
    """`train` without --envs plays as many envs as its preset has episodes an update (50 for
    the shipped preset, 10 for paper); resuming, as many as the continued run's settings."""
    import racooper_sumo.rl.train as train_module
    from racooper_sumo.cli import main
    from racooper_sumo.rl.agent import HPPOAgent

    seen = []

    class Trained:
        episodes_done = 0

    def fake_train(*args, num_envs, **kwargs):
        seen.append(num_envs)
        return Trained()

    monkeypatch.setattr(train_module, "train_racooper", fake_train)
    log = tmp_path / "log"
    common = ["--data", str(tiny_recording), "--val-frames", "2", "--test-frames", "3",
              "--out", str(tmp_path / "p.pt"), "--log-dir", str(log)]  # fmt: skip
    assert main(["train", *common, "--episodes", "60"]) == 0, capsys.readouterr().err
    assert main(["train", *common, "--episodes", "60", "--preset", "paper"]) == 0
    assert main(["train", *common, "--episodes", "60", "--envs", "4"]) == 0
    HPPOAgent(
        21, 4, 2, 3, HPPOConfig(hidden_sizes=(8,), update_every_episodes=3)
    ).save_training_state(log / "training_state.pt")
    assert main(["train", *common, "--episodes", "60", "--resume"]) == 0
    assert seen == [50, 10, 4, 3]


def test_training_in_blocks_walks_every_training_frame(
    quick_config, tiny_recording, untrained_detector_path, tmp_path, monkeypatch
):
    """A run validated every few episodes resets its envs at each block (so that a resumed run
    reproduces it); the frames go on across those resets, so every training frame is played,
    not each environment's first one again and again."""
    from racooper_sumo.rl.env import RecordedFrames

    played: list[int] = []
    get = RecordedFrames.get

    def spy(self, position):
        played.append(self.indices[position % len(self.indices)])
        return get(self, position)

    monkeypatch.setattr(RecordedFrames, "get", spy)
    split = split_by_scene(V2XSimDataset(tiny_recording), val_frames=2, test_frames=3)
    train = list(split.train)
    episodes = 2 * len(train)  # two envs: each plays len(train) periods over its share
    train_racooper(
        quick_config, tiny_recording, train, split.val, episodes, tmp_path / "p.pt",
        tmp_path / "logs", num_envs=2, val_every=2,
        hppo=HPPOConfig(hidden_sizes=(16,), update_every_episodes=2, seed=0),
        detector_path=untrained_detector_path, log=lambda _: None,
    )  # fmt: skip
    counts = {index: played.count(index) for index in train}
    assert min(counts.values()) >= 1, counts  # every training frame, not 2 of them
    assert set(played) <= set(train) | set(split.val)
