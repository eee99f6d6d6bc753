"""Recorded frames as evaluation periods (`run --data`): the links' channel from the frames' own
agent poses (recomputed here from the JSON tables), the split train uses, the frames' traffic,
and the command line end to end on the bundled V2X-Sim fixture and on a tiny recording."""

import dataclasses
import inspect
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from grid32 import QUICK_TOML
from scipy.special import j0

from racooper_sumo.config import SimConfig
from racooper_sumo.perception.datasets import (
    RECORDING_FILE,
    DatasetError,
    V2XSimDataset,
    recording_sumo_seeds,
)
from racooper_sumo.perception.detector import split_by_scene
from racooper_sumo.phy.channel import V2IChannel
from racooper_sumo.recorded import (
    SLOT_CHANGE_SLACK_M,
    V2X_SIM_MAX_SPEED_MPS,
    cav_links,
    data_traffic,
    max_speed_of,
    split_frames,
)

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "v2xsim_mini"
SPEED_TOL_MPS = 1e-9
DISTANCE_TOL_M = 1e-9
GAIN_TOL_DB = 1e-9
METHODS = "random,max_rate,rsu_alone,all_features"
SPEED_OF_LIGHT_MPS = 299_792_458.0


def _tables(root):
    meta = next(
        p for p in (Path(root) / n for n in ("v2.0", "v2.0-mini", "v1.0-mini")) if p.is_dir()
    )
    return {p.stem: json.loads(p.read_text()) for p in meta.glob("*.json")}


def _rotate(quaternion, vector):
    """v' = q v q*, written out (independent of the package's rotation matrices)."""
    w, *xyz = np.asarray(quaternion, dtype=float) / np.linalg.norm(quaternion)
    q = np.array(xyz)
    v = np.asarray(vector, dtype=float)
    return v + 2 * w * np.cross(q, v) + 2 * np.cross(q, np.cross(q, v))


def _table_frames(root):
    """Per frame, in scene order: (scene, sample token, time [s], {agent: LiDAR world x, y}),
    straight from the JSON tables: ego_pose translation + ego rotation x calibrated translation."""
    t = _tables(root)
    ego = {r["token"]: r for r in t["ego_pose"]}
    calib = {r["token"]: r for r in t["calibrated_sensor"]}
    channel = {r["token"]: r["channel"] for r in t["sensor"]}
    samples = {r["token"]: r for r in t["sample"]}
    poses = {}
    for record in t["sample_data"]:
        sensor = channel[calib[record["calibrated_sensor_token"]]["sensor_token"]]
        if not record["is_key_frame"] or not sensor.startswith("LIDAR_TOP_id_"):
            continue
        pose, mount = ego[record["ego_pose_token"]], calib[record["calibrated_sensor_token"]]
        world = np.asarray(pose["translation"]) + _rotate(pose["rotation"], mount["translation"])
        agent = int(sensor.removeprefix("LIDAR_TOP_id_"))
        poses.setdefault(record["sample_token"], {})[agent] = world[:2]
    frames = []
    for scene in t["scene"]:
        token = scene["first_sample_token"]
        while token:
            frames.append((scene["name"], token, samples[token]["timestamp"] / 1e6, poses[token]))
            token = samples[token]["next"]
    return frames


def _expected_speeds(frames, index, agents, cap_mps):
    """The documented rule: displacement to the previous frame of the scene over the interval,
    else to the next, a jump beyond 2 cap dt + slack being a slot change; 0 otherwise."""
    scene, _, time_s, poses = frames[index]
    neighbours = [i for i in (index - 1, index + 1) if 0 <= i < len(frames)]
    speeds = []
    for agent in range(1, agents + 1):
        speed = 0.0
        for other in neighbours:
            o_scene, _, o_time, o_poses = frames[other]
            if o_scene != scene or agent not in poses or agent not in o_poses:
                continue
            dt = abs(o_time - time_s)
            moved = float(np.hypot(*(o_poses[agent] - poses[agent])))
            if moved <= 2 * cap_mps * dt + SLOT_CHANGE_SLACK_M:
                speed = moved / dt
                break
        speeds.append(speed)
    return np.array(speeds)


def _check_links_against_tables(root, cap_mps, num_links):
    dataset = V2XSimDataset(root)
    frames = _table_frames(root)
    assert len(frames) == len(dataset)
    for index, (scene, token, _, poses) in enumerate(frames):
        links = cav_links(dataset, index, num_links, cap_mps)
        assert dataset.frame_info(index).token == token
        rsu = poses[0]
        assert np.allclose(links.rsu_xy_m, rsu, atol=DISTANCE_TOL_M)
        agents = min(num_links, dataset.num_cavs)
        for slot in range(num_links):
            present = slot < agents and (slot + 1) in poses
            assert links.mask[slot] == present
            assert links.ids[slot] == (f"{scene}/agent{slot + 1}" if present else "")
            if present:
                expected = np.hypot(*(poses[slot + 1] - rsu))
                got = np.hypot(links.x_m[slot] - rsu[0], links.y_m[slot] - rsu[1])
                assert got == pytest.approx(expected, abs=DISTANCE_TOL_M)
        speeds = np.zeros(num_links)
        speeds[:agents] = _expected_speeds(frames, index, agents, cap_mps)
        assert np.allclose(links.speed_mps, speeds, atol=SPEED_TOL_MPS)
    return dataset, frames


def test_fixture_links_are_the_agents_poses_and_displacements():
    dataset, frames = _check_links_against_tables(FIXTURE, V2X_SIM_MAX_SPEED_MPS, 4)
    # By hand (make_v2xsim_mini.py): RSU LiDAR over (100, 50); CAV 1's LiDAR 1 m ahead of its
    # ego at (110 + s, 50), moving 1 m per 0.2 s; CAV 2 at (90, 40), in samples 0 and 2 only.
    speeds = [cav_links(dataset, i, 4, V2X_SIM_MAX_SPEED_MPS).speed_mps for i in range(3)]
    assert np.allclose(np.array(speeds)[:, :2], [[5.0, 0.0], [5.0, 0.0], [5.0, 0.0]])
    links = cav_links(dataset, 2, 4, V2X_SIM_MAX_SPEED_MPS)
    assert links.mask.tolist() == [True, True, False, False]
    assert np.hypot(links.x_m[0] - 100, links.y_m[0] - 50) == pytest.approx(13.0)
    assert np.hypot(links.x_m[1] - 100, links.y_m[1] - 50) == pytest.approx(np.sqrt(200.0))


def test_channel_distances_are_the_frames_agent_rsu_distances():
    """Without shadowing, alpha_m (Eq. 10) inverts to the 2-D distance of the path loss: it must
    be the agent-RSU distance of the tables; rho must be J0 of the displacement speed."""
    config = SimConfig()
    channel_config = dataclasses.replace(config.channel, shadowing_std_db=0.0)
    channel = V2IChannel(channel_config, config.timing.substep_s, np.random.default_rng(0))
    dataset = V2XSimDataset(FIXTURE)
    frames = _table_frames(FIXTURE)
    for index, (_, _, _, poses) in enumerate(frames):
        links = cav_links(dataset, index, channel_config.num_links, V2X_SIM_MAX_SPEED_MPS)
        links.begin_period(channel)
        gain_db = channel.large_scale_gain_db
        for slot in range(channel_config.num_links):
            if not links.mask[slot]:
                continue
            pathloss_db = (
                -gain_db[slot]
                + channel_config.vehicle_antenna_gain_dbi
                + channel_config.rsu_antenna_gain_dbi
                - channel_config.rsu_noise_figure_db
            )
            distance_3d_m = 1e3 * 10 ** ((pathloss_db - 128.1) / 37.6)
            heights_m = channel_config.rsu_height_m - channel_config.vehicle_height_m
            distance_2d_m = np.sqrt(distance_3d_m**2 - heights_m**2)
            assert distance_2d_m == pytest.approx(np.hypot(*(poses[slot + 1] - poses[0])), abs=1e-6)
            doppler_hz = links.speed_mps[slot] * channel_config.carrier_hz / SPEED_OF_LIGHT_MPS
            expected_rho = j0(2 * np.pi * doppler_hz * config.timing.substep_s)
            assert channel.rho[slot] == pytest.approx(expected_rho, abs=1e-12)


def test_recording_links_are_its_tables_poses(tiny_recording):
    provenance = json.loads((tiny_recording / RECORDING_FILE).read_text())
    cap_mps = provenance["config"]["traffic"]["max_speed_kmh"] / 3.6
    assert max_speed_of(provenance) == pytest.approx(cap_mps)
    _, frames = _check_links_against_tables(tiny_recording, cap_mps, SimConfig().channel.num_links)
    moving = [_expected_speeds(frames, i, 4, cap_mps) for i in range(len(frames))]
    assert np.max(moving) > 0.5  # the fixture of the test session has moving CAVs


def test_recording_keeps_the_sumo_seed_of_each_scene(tiny_recording, quick_config):
    provenance = json.loads((tiny_recording / RECORDING_FILE).read_text())
    # record() runs SUMO once per scene, scene k from child k of child 0 of SeedSequence(seed).
    children = (
        np.random.SeedSequence(quick_config.seed).spawn(2)[0].spawn(len(provenance["scenes"]))
    )
    expected = [int(child.generate_state(1)[0] % (2**31 - 1)) for child in children]
    assert [scene["sumo_seed"] for scene in provenance["scenes"]] == expected
    assert recording_sumo_seeds(provenance) == expected


def test_test_frames_are_disjoint_from_training_frames(tiny_recording):
    dataset = V2XSimDataset(tiny_recording)
    frames = _table_frames(tiny_recording)
    split = split_by_scene(dataset)  # what `train` and `perception train` use by default
    test = split_frames(dataset, "test")
    assert test == split.test
    assert split_frames(dataset, "train") == split.train
    assert split_frames(dataset, "val") == split.val
    assert split_frames(dataset, "all") == list(range(len(frames)))
    tokens = {name: {frames[i][1] for i in getattr(split, name)} for name in ("train", "val")}
    test_tokens = {frames[i][1] for i in test}
    assert test_tokens and not test_tokens & (tokens["train"] | tokens["val"])
    scenes = {name: {frames[i][0] for i in getattr(split, name)} for name in ("train", "val")}
    assert not {frames[i][0] for i in test} & (scenes["train"] | scenes["val"])


def test_split_refusals(tiny_recording):
    with pytest.raises(DatasetError, match=r"1 scene of 3 frames.*at least 3.*--split all"):
        split_frames(V2XSimDataset(FIXTURE), "test")
    with pytest.raises(ValueError, match="split 'tset': unknown; known: test, val, train, all"):
        split_frames(V2XSimDataset(tiny_recording), "tset")


def test_data_traffic_counts_and_speeds_from_the_annotations(tiny_recording):
    for root in (FIXTURE, tiny_recording):
        t = _tables(root)
        vehicle_categories = {c["token"] for c in t["category"] if c["name"].startswith("vehicle.")}
        vehicle_instances = {
            i["token"] for i in t["instance"] if i["category_token"] in vehicle_categories
        }
        frames = _table_frames(root)
        boxes = {token: {} for _, token, _, _ in frames}
        for ann in t["sample_annotation"]:
            if ann["instance_token"] in vehicle_instances:
                boxes[ann["sample_token"]][ann["instance_token"]] = np.array(ann["translation"][:2])
        speeds = []
        for (scene, token, time_s, _), (next_scene, next_token, next_time, _) in zip(
            frames, frames[1:], strict=False
        ):
            if scene != next_scene:
                continue
            for instance, xy in boxes[next_token].items():
                if instance in boxes[token]:
                    speeds.append(np.hypot(*(xy - boxes[token][instance])) / (next_time - time_s))
        traffic = data_traffic(V2XSimDataset(root), range(len(frames)))
        assert traffic.frames == len(frames)
        assert traffic.vehicles_per_frame == pytest.approx(
            np.mean([len(b) for b in boxes.values()])
        )
        assert traffic.mean_speed_kmh == pytest.approx(3.6 * np.mean(speeds))
    assert data_traffic(V2XSimDataset(FIXTURE), range(3)).mean_speed_kmh == pytest.approx(18.0)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "racooper_sumo.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


SUMMARY_COLUMNS = {"method", "ap50", "ap70", "sum_rate_mbps", "delivered_cells", "det_loss"}


def test_run_data_end_to_end_on_the_fixture(tmp_path, untrained_detector_path):
    out = tmp_path / "out"
    result = _cli(
        "run", "--data", str(FIXTURE), "--split", "all", "--methods", METHODS,
        "--weights", str(untrained_detector_path), "--seed", "3", "--out", str(out),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "3 frames (split all, 1 scenes)" in result.stdout
    assert "a V2X-Sim copy" in result.stdout
    summary = pd.read_csv(out / "summary.csv")
    episodes = pd.read_csv(out / "episodes.csv")
    assert SUMMARY_COLUMNS <= set(summary.columns)
    assert set(summary["method"]) == set(METHODS.split(","))
    assert (summary["episodes"] == 3).all()
    for method, group in episodes.groupby("method"):
        assert group["token"].tolist() == ["sample_0", "sample_1", "sample_2"], method
        assert group["frame"].tolist() == [0, 1, 2]
        assert (group["scene"] == "scene_mini").all()
        assert group["num_cavs"].tolist() == [2, 1, 2]
    data = json.loads((out / "data.json").read_text())
    assert data["kind"] == "v2x-sim" and data["split"] == "all" and data["split_sizes"] is None
    assert data["traffic"]["vehicles_per_frame"] == pytest.approx(4 / 3)
    assert data["traffic"]["mean_speed_kmh"] == pytest.approx(18.0)
    assert data["traffic"]["recorded_density_veh_per_h"] is None


def test_run_data_end_to_end_on_a_tiny_recording(tmp_path, tiny_recording, untrained_detector_path):
    out = tmp_path / "out"
    quick = tmp_path / "quick.toml"
    quick.write_text(QUICK_TOML)
    result = _cli(
        "run", "--data", str(tiny_recording), "--methods", METHODS,
        "--weights", str(untrained_detector_path), "--out", str(out), "--config", str(quick),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    dataset = V2XSimDataset(tiny_recording, 32.0)
    split = split_by_scene(dataset)
    frames = _table_frames(tiny_recording)
    episodes = pd.read_csv(out / "episodes.csv")
    for _, group in episodes.groupby("method"):
        assert group["token"].tolist() == [frames[i][1] for i in split.test]
    provenance = json.loads((tiny_recording / RECORDING_FILE).read_text())
    data = json.loads((out / "data.json").read_text())
    sizes = {"train": len(split.train), "val": len(split.val), "test": len(split.test)}
    assert data["kind"] == "recording" and data["split_sizes"] == sizes
    traffic = provenance["config"]["traffic"]
    assert data["traffic"]["recorded_density_veh_per_h"] == traffic["density_veh_per_h"]
    assert data["traffic"]["recorded_max_speed_kmh"] == traffic["max_speed_kmh"]
    test_scenes = list(dict.fromkeys(frames[i][0] for i in split.test))
    seeds = {scene["name"]: scene["sumo_seed"] for scene in provenance["scenes"]}
    assert data["traffic"]["sumo_seeds"] == [seeds[name] for name in test_scenes]
    assert f"recorded with {traffic['density_veh_per_h']:g} veh/h/approach" in result.stdout
    summary = pd.read_csv(out / "summary.csv")
    assert (summary["episodes"] == len(split.test)).all()


def _broken_root(tmp_path, what):
    root = tmp_path / "mini"
    shutil.copytree(FIXTURE, root)
    if what == "missing_table":
        (root / "v2.0-mini" / "sample_annotation.json").unlink()
    return root


@pytest.mark.parametrize(
    ("case", "extra", "message"),
    [
        ("missing_table", ["--split", "all"], "sample_annotation.json: missing"),
        ("few_scenes", ["--split", "test"], "1 scene of 3 frames; a train/val/test split"),
        ("unknown_split", ["--split", "tset"], "argument --split: invalid choice: 'tset'"),
        ("not_a_folder", [], "not a folder"),
        ("live_option", ["--split", "all", "--density", "900"], "--density sets live SUMO"),
        ("no_data", ["--split", "all"], "--split chooses frames of --data ROOT"),
    ],
)
def test_bad_data_roots_give_one_line_and_exit_2(tmp_path, case, extra, message):
    root = tmp_path / "absent" if case == "not_a_folder" else _broken_root(tmp_path, case)
    out = tmp_path / "out"
    data = [] if case == "no_data" else ["--data", str(root)]
    result = _cli("run", *data, *extra, "--methods", METHODS, "--out", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("racooper-sumo: error: "), result.stderr
    assert message in lines[0]
    assert not out.exists()


def test_experiment_on_data_runs_the_sweep_point_on_the_frames():
    from racooper_sumo import experiments as ex

    data = ex.DataFrames(str(FIXTURE), split="all")
    experiment = ex.on_data(ex.experiments(quick=True)["bandwidth"], data)
    assert experiment.name == "bandwidth_all"
    rows = ex.run_point(experiment.points[0].overrides, 0, 1, METHODS.split(","), "", False, data)
    assert {r["method"] for r in rows} == set(METHODS.split(","))
    assert all(r["episodes"] == 3 for r in rows)
    with pytest.raises(ValueError, match="density changes the live traffic"):
        ex.on_data(ex.experiments(quick=True)["density"], data)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["density", "--data", str(FIXTURE)], "experiment density cannot run on recorded frames"),
        (["ap", "--data", str(FIXTURE)], "1 scene of 3 frames; a train/val/test split"),
    ],
)
def test_experiment_data_refusals_give_one_line_and_exit_2(tmp_path, args, message):
    out = tmp_path / "out"
    result = _cli("experiment", *args, "--out", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("racooper-sumo: error: "), result.stderr
    assert message in lines[0]
    assert not out.exists()


def test_cli_split_choices_and_defaults_are_the_librarys():
    from racooper_sumo import cli
    from racooper_sumo.recorded import SPLITS

    assert cli.DATA_SPLITS == SPLITS
    assert cli.DATA_DEFAULTS["split"] == "test"
    defaults = inspect.signature(split_by_scene).parameters
    assert cli.DATA_DEFAULTS["val_frames"] == defaults["val_frames"].default
    assert cli.DATA_DEFAULTS["test_frames"] == defaults["test_frames"].default


def test_run_frames_same_seed_same_table(untrained_detector_path):
    from racooper_sumo.perception.detector import load_detector
    from racooper_sumo.recorded import RecordedScenes
    from racooper_sumo.rl.evaluate import run_frames

    config = SimConfig(seed=2)
    detector = load_detector(untrained_detector_path, config.perception, config.features)
    methods = METHODS.split(",")

    def table(seed):
        scenes = RecordedScenes(dataclasses.replace(config, seed=seed), FIXTURE, detector)
        run = run_frames(scenes.config, scenes, [0, 1, 2], methods, detector)
        return run.episodes

    first, again, other = table(2), table(2), table(3)
    pd.testing.assert_frame_equal(first, again)
    rate = "sum_rate_mbps"
    assert not np.allclose(first[rate].dropna().to_numpy(), other[rate].dropna().to_numpy())


def test_training_env_plays_the_same_links_on_a_dataset_with_fewer_cavs(untrained_detector_path):
    """The env's recorded frames (training) use the links `run --data` evaluates on, and a
    dataset with fewer CAVs than M slots (the fixture: 2 of 4) pads them."""
    from racooper_sumo.rl.env import RACooperEnv

    config = SimConfig()
    env = RACooperEnv(config, source=FIXTURE, detector_path=untrained_detector_path, seed=0)
    env.reset()
    dataset = V2XSimDataset(FIXTURE)
    for index in range(3):
        frame = env._batched.sources[0].frames.get(index)
        links = cav_links(dataset, index, config.channel.num_links, V2X_SIM_MAX_SPEED_MPS)
        assert frame.ids == links.ids and np.array_equal(frame.mask, links.mask)
        assert np.array_equal(frame.speed_mps, links.speed_mps)
        assert frame.encoded.cav_confidence.shape[1] == config.channel.num_links
    _, reward, _, _, _ = env.step(env.action_space.sample())
    assert np.isfinite(reward)
    env.close()
