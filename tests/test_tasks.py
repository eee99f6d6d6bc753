"""Named tasks: the shipped files, strict loading, ``--task`` on the commands (the task's
configuration under ``--config`` under the options, its net unless ``--net``), ``task list`` /
``task show`` and every task's gymnasium id."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from racooper_sumo.cli import build_parser, main
from racooper_sumo.cli.arguments import sim_config, task_of
from racooper_sumo.config import ConfigError, SimConfig, with_overrides
from racooper_sumo.tasks import Protocol, env_id_of, load_task, task_names

ROOT = Path(__file__).resolve().parents[1]
INTERSECTION = ROOT / "sumo_scenarios" / "intersection" / "intersection.net.xml"
GRID = ROOT / "sumo_scenarios" / "grid" / "grid.net.xml"

PAPER_OVERRIDES = {
    "channel": {"rate_model": "shannon", "fading_mode": "iid"},
    "features": {"grid_cells_x": 32, "grid_cells_y": 32, "carry_partial_cells": False},
    "perception": {"grid_half_extent_m": 32.0},
}
"""The paper task's overrides as the issue fixes them (a training run uses these values)."""

BUILT_INS = ("random", "max_rate", "max_features", "weighted_max_rate", "oracle")
BOUNDS = ("rsu_alone", "all_features")


def test_the_shipped_tasks_load_with_their_values():
    assert {"default", "paper", "city"} <= set(task_names())
    assert task_names()[0] == "default"

    default = load_task("default")
    assert default.overrides == {} and default.rsu_junction is None
    assert default.config() == SimConfig()
    assert default.net.resolve() == INTERSECTION.resolve()
    assert default.protocol == Protocol(0, 10, 60)

    paper = load_task("paper")
    assert paper.overrides == PAPER_OVERRIDES
    config = paper.config()
    assert config.channel.rate_model == "shannon" and config.channel.fading_mode == "iid"
    assert config.perception.grid_half_extent_m == 32.0
    assert (config.features.grid_cells_x, config.features.carry_partial_cells) == (32, False)
    # Every value the task leaves open is the default.
    assert dataclasses.replace(
        config, channel=SimConfig().channel, features=SimConfig().features,
        perception=SimConfig().perception,
    ) == SimConfig()  # fmt: skip
    assert "Max Features" in paper.notes and "cap" in paper.notes

    city = load_task("city")
    assert city.net.resolve() == GRID.resolve()
    assert city.rsu_junction == "all" and city.config().traffic.rsu_junction == "all"
    assert city.config().channel.reuse_factor == 1
    assert city.protocol.episodes == 10 and city.protocol.seed_list == list(range(10))

    for name in task_names():
        methods = load_task(name).reference_methods
        assert set(BUILT_INS) | set(BOUNDS) <= set(methods), name


def test_the_shipped_learned_policies_fit_every_task_that_lists_them():
    from racooper_sumo.experiments import named_policies
    from racooper_sumo.rl.policies import load_learned

    for name in task_names():
        task = load_task(name)
        learned = [m for m in ("racooper", "flat_ppo") if m in task.reference_methods]
        found = load_learned(task.policy_path, None, task.config().channel, learned)
        assert set(learned) <= set(found.factories), (name, found.left_out)
        own = named_policies({n: str(p) for n, p in task.policy_paths.items()}, task.config())
        assert set(own) == set(task.policy_paths), name


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[task]\ndesciption = 'x'\n", "task.desciption: unknown key; known: description"),
        (
            "[task]\ndescription = 'x'\nnet = 'intersection'\nreference_methods = ['random']\n"
            "[protocol]\nseed = 3\n",
            "protocol.seed: unknown key; known: first_seed, seeds, episodes",
        ),
        (
            "[task]\ndescription = 'x'\nnet = 'intersection'\nreference_methods = ['random']\n"
            "[config.channel]\nbandwidht_hz = 3e6\n",
            "config.channel.bandwidht_hz: unknown key; known:",
        ),
        (
            "[task]\ndescription = 'x'\nnet = 'intersection'\nreference_methods = ['random']\n"
            "[protocol]\nseeds = 0\n",
            "protocol.seeds=0 must be a whole number >= 1",
        ),
        (
            "[task]\ndescription = 'x'\nnet = 'nowhere.net.xml'\nreference_methods = ['random']\n",
            "task.net='nowhere.net.xml': not found",
        ),
        ("[task]\ndescription = 'x'\nreference_methods = ['random']\n", "task.net: missing"),
        ("[tasks]\n", "tasks: unknown key; known: task, protocol, config"),
        (
            "[task]\ndescription = 'x'\nnet = 'intersection'\nreference_methods = ['random']\n"
            "policies = { racooper = 'racooper_hppo.pt' }\n",
            "task.policies={'racooper': 'racooper_hppo.pt'} must be a table of method names",
        ),
        (
            "[task]\ndescription = 'x'\nnet = 'intersection'\nreference_methods = ['random']\n"
            "policies = { other = 'none.pt' }\n",
            "task.policies.other='none.pt': no such file in racooper_sumo/data",
        ),
    ],
)
def test_a_task_file_is_checked_strictly(tmp_path, text, message):
    path = tmp_path / "mine.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as refused:
        load_task(str(path))
    assert message in str(refused.value)
    assert str(path) in str(refused.value) and "\n" not in str(refused.value)


def test_a_task_file_of_ones_own_loads_from_a_path(tmp_path):
    path = tmp_path / "crowd.toml"
    path.write_text(
        "[task]\ndescription = 'mine'\nnet = 'my.net.xml'\nreference_methods = ['random']\n"
        "[config.traffic]\ndensity_veh_per_h = 900.0\n"
    )
    (tmp_path / "my.net.xml").write_text(INTERSECTION.read_text())
    task = load_task(str(path))
    assert task.net == (tmp_path / "my.net.xml").resolve()
    assert task.config().traffic.density_veh_per_h == 900.0
    assert task.env_id == "racooper_sumo/RACooper-Crowd-v0"
    assert task.policy_paths == {}


def test_a_tasks_own_policies_are_shipped_files_by_method_name(tmp_path):
    path = tmp_path / "two.toml"
    path.write_text(
        "[task]\ndescription = 'x'\nnet = 'intersection'\nreference_methods = ['random']\n"
        "policy = 'racooper_paper.pt'\npolicies = { shipped = 'racooper_hppo.pt' }\n"
    )
    paths = load_task(str(path)).policy_paths
    assert list(paths) == ["racooper", "shipped"]
    assert paths["shipped"].name == "racooper_hppo.pt" and paths["shipped"].is_file()


def test_an_unknown_task_is_refused_in_one_line(capsys):
    assert main(["run", "--task", "nope", "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith("racooper-sumo: error: --task nope: unknown task; known: default")
    assert "paper" in err and "city" in err


def _parsed(*argv: str):
    return build_parser().parse_args(list(argv))


def test_without_task_the_configuration_and_net_are_the_defaults():
    args = _parsed("run")
    assert task_of(args) is None
    assert sim_config(args) == SimConfig()
    assert args.net.resolve() == INTERSECTION.resolve()


def test_config_file_over_the_task_and_options_over_both(tmp_path):
    config_file = tmp_path / "mine.toml"
    config_file.write_text('[channel]\nrate_model = "nr_cqi"\nfading_mode = "doppler"\n')
    config = sim_config(_parsed("run", "--task", "paper", "--config", str(config_file)))
    assert config.channel.rate_model == "nr_cqi"  # the file wins over the task
    assert config.perception.grid_half_extent_m == 32.0  # the task's, the file silent
    args = _parsed("run", "--task", "paper", "--config", str(config_file), "--fading", "iid")
    assert sim_config(args).channel.fading_mode == "iid"  # the option wins over the file


def test_the_task_sets_the_net_and_junction_unless_given(tmp_path):
    args = _parsed("run", "--task", "city")
    config = sim_config(args)
    assert args.net.resolve() == GRID.resolve() and config.traffic.rsu_junction == "all"
    args = _parsed("run", "--task", "city", "--net", str(INTERSECTION), "--rsu-junction", "C")
    config = sim_config(args)
    assert args.net == INTERSECTION and config.traffic.rsu_junction == "C"


def test_every_command_sharing_the_sim_options_and_experiment_take_task():
    from racooper_sumo.cli import experiment

    required = {"record": ("--frames", "1", "--out", "unused")}
    for command in ("run", "record", "train", "bench"):
        args = _parsed(command, "--task", "paper", *required.get(command, ()))
        assert sim_config(args).channel.rate_model == "shannon", command
    args = _parsed("experiment", "ap", "--task", "city")
    experiment._apply_task(args)
    assert args.net.resolve() == GRID.resolve() and args.rsu_junction == "all"
    assert experiment._task(args).base_overrides(None) == {
        "channel": {"reuse_factor": 1},
        "traffic": {"rsu_junction": "all"},
    }
    args = _parsed("experiment", "ap", "--task", "paper", "--net", str(INTERSECTION))
    experiment._apply_task(args)
    assert args.net == INTERSECTION and args.rsu_junction is None
    assert experiment._task(args).base_overrides(None) == PAPER_OVERRIDES


def test_experiment_ap_runs_at_the_tasks_bandwidth_not_3_mhz(tmp_path, monkeypatch):
    """`experiment ap --task crowded` measures the task's world: its 1 MHz reaches the point
    (the point's overrides win over the task's), and --config still overrides the task. The
    command runs up to its sweep, which records the point it is given instead of running."""
    from racooper_sumo import experiments as ex

    given = []

    def sweep(experiment, *args, **kwargs):
        given.append(experiment)
        raise ValueError("the sweep is not run here")

    monkeypatch.setattr(ex, "run_sweep", sweep)

    def ap_point(*argv):
        given.clear()
        out = tmp_path / f"out{len(list(tmp_path.iterdir()))}"
        assert main(["experiment", "ap", "--methods", "random", "--out", str(out), *argv]) == 2
        ((point,),) = [experiment.points for experiment in given]
        return point.x, point.overrides["channel"]["bandwidth_hz"]

    assert ap_point() == (3.0, 3_000_000)
    assert ap_point("--task", "paper") == (3.0, 3_000_000)
    crowded = load_task("crowded").config().channel.bandwidth_hz
    assert crowded != 3_000_000
    assert ap_point("--task", "crowded") == (crowded / 1e6, crowded)
    config = tmp_path / "b.toml"
    config.write_text("[channel]\nbandwidth_hz = 2_500_000\n")
    assert ap_point("--task", "crowded", "--config", str(config)) == (2.5, 2_500_000)


def test_experiment_regime_map_refuses_a_task(capsys):
    assert main(["experiment", "regime-map", "--task", "paper", "--out", "unused"]) == 2
    err = capsys.readouterr().err
    assert "--task" in err and "regime-map" in err and err.count("\n") == 1


@pytest.mark.slow
def test_run_task_paper_end_to_end_prints_the_shannon_header(tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["run", "--task", "paper", "--episodes", "1", "--methods", "random,rsu_alone"]
    assert main([*argv, "--out", str(out)]) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert "on intersection.net.xml" in header
    assert "fading iid, rate model shannon (Eq. 12, uncapped)" in header, header
    assert (out / "summary.csv").is_file()


def test_task_list_and_show(capsys):
    assert main(["task", "list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == list(task_names())
    city = next(line for line in lines if line.startswith("city"))
    assert "grid.net.xml, RSUs all" in city and "seeds 0-9 x 10 periods" in city

    assert main(["task", "show", "paper"]) == 0
    shown = capsys.readouterr().out
    import tomllib

    toml = shown.split("config overrides (TOML, the --config schema):\n")[1].split("notes:")[0]
    assert tomllib.loads(toml) == {"config": PAPER_OVERRIDES}  # the overrides, as TOML
    assert "gymnasium id: racooper_sumo/RACooper-Paper-v0" in shown
    assert load_task("paper").notes in shown

    assert main(["task", "show", "nope"]) == 2


def test_every_shipped_task_has_a_registered_id():
    import racooper_sumo  # noqa: F401 (registers the ids)

    for name in task_names():
        assert env_id_of(name) in gym.registry, name
    assert env_id_of("default") == "racooper_sumo/RACooper-Default-v0"
    assert env_id_of("paper") == "racooper_sumo/RACooper-Paper-v0"
    assert env_id_of("city") == "racooper_sumo/RACooper-City-v0"
    assert "racooper_sumo/RACooper-v0" in gym.registry


@pytest.mark.parametrize("name", ["default", "paper"])
def test_a_single_rsu_task_id_passes_check_env(name, tiny_recording):
    """On a tiny recording (a live reset costs a SUMO warm-up; `test_install` makes and resets
    every id live) with a dense confidence map; `default` on the recording's +-32 m grid."""
    from grid32 import GRID_32M

    from racooper_sumo.tasks import merge_overrides

    quick = {"perception": {"sparse_confidence_threshold": 0.0}}
    if name == "default":
        quick = merge_overrides(GRID_32M, quick)
    env = gym.make(env_id_of(name), source=tiny_recording, overrides=quick).unwrapped
    try:
        assert env._batched.config == with_overrides(load_task(name).config(), quick)
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_the_city_id_is_every_rsu_under_one_allocator():
    env = gym.make(env_id_of("city")).unwrapped
    try:
        assert env.rsu_ids == ("C", "E", "N", "NE", "NW", "S", "SE", "SW", "W")
        single = 3 * 4 + 4 * 2 + 1
        assert env.observation_space.shape == (9 * single,)
        assert env.action_space.nvec.tolist() == ([2] * 4 + [3] * 4) * 9
        assert env.city.config == load_task("city").config()
    finally:
        env.close()


@pytest.mark.slow
def test_the_city_id_passes_check_env_and_sums_the_rsus_rewards():
    quick = {"traffic": {"warmup_s": 60.0}, "timing": {"period_ms": 50}}
    env = gym.make(env_id_of("city"), overrides=quick, rsu_junction="N,NE").unwrapped
    try:
        check_env(env, skip_render_check=True)
        obs, info = env.reset(seed=3)
        assert obs.shape == (2 * 21,) and info["handovers"].shape == (2,)
        done, steps = False, 0
        while not done:
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert reward == pytest.approx(info["rsu_rewards"].sum())
            done, steps = terminated or truncated, steps + 1
        assert steps <= env.city.config.timing.steps_per_period
        assert terminated != truncated
        assert not truncated or steps == env.city.config.timing.steps_per_period
        assert np.isfinite(obs).all()
    finally:
        env.close()
