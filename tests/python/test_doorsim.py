"""The doorsim Python package: the Gymnasium environment, its equality with the CLI's
trials, and the batch binding's equality with `doorsim run`. Run by tests/python/run.sh
(needs DOORSIM_BIN, the CLI binary, and the packages it installs)."""
import glob
import json
import os
import subprocess
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

import doorsim

ROOT = Path(__file__).resolve().parents[2]
WIDE = str(ROOT / "scenarios/suites/smoke/wide_door_open.toml")
DOORSIM = os.environ.get("DOORSIM_BIN", str(ROOT / "target/debug/doorsim"))


def cli(*args):
    return subprocess.run([DOORSIM, *args], check=True, capture_output=True, text=True)


def test_the_environment_passes_gymnasiums_checker():
    env = gym.make("doorsim/DoorTraversal-v0", scenario=WIDE)
    check_env(env.unwrapped, skip_render_check=True)


def test_a_camera_episode_observes_the_grey_image():
    scenario = str(ROOT / "scenarios/suites/seed001/seed001_short_range.toml")
    env = gym.make("doorsim/DoorTraversal-v0", scenario=scenario, sensors="vdt")
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=2)
    for _ in range(5):
        obs, *_ = env.step([0.0, 0.0])
    height, width = obs["image"].shape
    assert (width, height) == env.unwrapped.episode.image_size
    assert obs["image"].std() > 5.0  # a rendered room, not the zeros of no frame


def test_a_depth_episode_observes_metric_depth_and_the_head():
    scenario = str(ROOT / "scenarios/suites/camera/depth_partly_open.toml")
    env = gym.make("doorsim/DoorTraversal-v0", scenario=scenario, sensors="depth")
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step([0.0, 0.0])
    assert "image" not in obs  # the depth pipeline reads no grey images
    valid = obs["depth"][obs["depth"] > 0.0]
    assert valid.size > 0.5 * obs["depth"].size
    # A room a few metres across, in metres along the optical axis.
    assert 0.3 < np.median(valid) < 15.0 and valid.max() < 30.0
    assert obs["head"].shape == (2,)


def test_the_head_follows_pan_targets_at_its_speed_limit_and_stays_in_its_limits():
    scenario = str(ROOT / "scenarios/suites/seed001/seed001_short_range.toml")
    env = gym.make("doorsim/DoorTraversal-v0", scenario=scenario, sensors="vdt", control_head=True)
    check_env(env.unwrapped, skip_render_check=True)
    low, high = env.action_space.low, env.action_space.high
    assert env.action_space.shape == (4,)
    obs, info = env.reset(seed=1)
    pans, stamps = [obs["head"][0]], [info["stamp_s"]]
    for _ in range(60):
        obs, _, _, _, info = env.step([0.0, 0.0, 10.0, 0.0])  # past the pan limit: clipped
        pans.append(obs["head"][0])
        stamps.append(info["stamp_s"])
    assert all(b >= a - 1e-12 for a, b in zip(pans, pans[1:]))  # turns one way, never back
    assert pans[-1] == pytest.approx(high[2], abs=1e-6) and low[2] < 0.0 < high[2]
    # Never faster than the head's speed limit (1.5 rad/s for this head); the measured
    # angle is the one of the latest camera frame.
    moving = [i for i in range(len(pans)) if pans[i] < high[2] - 1e-6]
    rate = (pans[moving[-1]] - pans[0]) / (stamps[moving[-1]] - stamps[0])
    assert 0.5 < rate <= 1.5 + 1e-9


def test_the_arm_follows_joint_targets_where_the_robot_has_one():
    scenario = str(ROOT / "scenarios/suites/smoke/open_latched_door.toml")
    with pytest.raises(ValueError, match="no arm"):
        gym.make("doorsim/DoorTraversal-v0", scenario=WIDE, control_arm=True)
    env = gym.make("doorsim/DoorTraversal-v0", scenario=scenario, control_arm=True)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.shape == (5,)
    obs, _ = env.reset(seed=0)
    target = obs["arm"].copy()
    target[0] += 0.3  # the waist 0.3 rad to the left
    for _ in range(60):
        obs, *_ = env.step([0.0, 0.0, *target])
    assert obs["arm"][0] == pytest.approx(target[0], abs=0.02)
    assert obs["arm_force_n"][0] >= 0.0


def test_an_episode_replayed_with_the_same_seed_and_actions_is_identical():
    def episode():
        env = gym.make("doorsim/DoorTraversal-v0", scenario=WIDE)
        obs, _ = env.reset(seed=4)
        trace = [obs["scan"].copy()]
        for i in range(60):
            obs, reward, terminated, truncated, _ = env.step([0.3, 0.2 * np.sin(i / 7)])
            trace.append(np.concatenate([obs["scan"], obs["odom"], [reward]]))
            if terminated or truncated:
                break
        return trace

    a, b = episode(), episode()
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert np.array_equal(x, y)


def test_episode_k_driven_by_the_clis_commands_is_the_clis_trial_k(tmp_path):
    cli("run", WIDE, "--pipeline", "laser", "--trial", "3", "--out", str(tmp_path / "run"),
        "--bag", str(tmp_path / "bags"))
    live = json.loads((tmp_path / "run/results.jsonl").read_text().splitlines()[0])
    bag = glob.glob(str(tmp_path / "bags/*.mcap"))[0]
    commands, scans = [], []
    with open(bag, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, _, msg in reader.iter_decoded_messages(topics=["/cmd_vel", "/scan"]):
            if channel.topic == "/cmd_vel":
                commands.append((msg.linear.x, msg.angular.z))
            else:
                scans.append(np.asarray(msg.ranges, dtype=np.float32))
    episode = doorsim.Episode(WIDE, "laser")
    seen = [episode.reset(3)]
    over = False
    for v, omega in commands:
        step, over, outcome, reason = episode.step(v, omega)
        seen.append(step)
        if over:
            break
    assert over and outcome == live["outcome"] and reason == live["reason"]
    result = json.loads(episode.result_json())
    assert result["time_s"] == live["time_s"] and result["path_length_m"] == live["path_length_m"]
    env_scans = []
    for s in seen:
        scan = np.asarray(s["scan"], dtype=np.float32)
        if not env_scans or not np.array_equal(env_scans[-1], scan):
            env_scans.append(scan)
    env_scans = [s for s in env_scans if np.isfinite(s).any()]
    assert len(env_scans) == len(scans)
    for x, y in zip(env_scans, scans):
        assert np.array_equal(x, y)


def test_the_bindings_batch_equals_the_clis(tmp_path):
    summary = doorsim.run_batch([WIDE], tmp_path / "py", trials=3, pipelines=["oracle", "laser"], jobs=1)
    cli("run", WIDE, "--trials", "3", "--pipeline", "oracle,laser", "--jobs", "2", "--out", str(tmp_path / "cli"))

    def results(d):
        rows = [json.loads(l) for l in (tmp_path / d / "results.jsonl").read_text().splitlines()]
        for r in rows:
            r.pop("wall_time_s")
        return rows

    assert results("py") == results("cli")
    assert summary == json.loads((tmp_path / "cli/summary.json").read_text())


def test_bad_input_names_the_place():
    with pytest.raises(ValueError, match="no/such.toml"):
        doorsim.validate(["no/such.toml"])
    with pytest.raises(ValueError, match="sensors"):
        doorsim.Episode(WIDE, "no-such-pipeline")


def test_the_example_controller_scores_on_the_clis_trials():
    import importlib.util

    spec = importlib.util.spec_from_file_location("door_pursuit", ROOT / "scenarios/python/examples/door_pursuit.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    outcomes = example.score(WIDE, 3)
    assert len(outcomes) == 3
    assert all(o in ("success", "failure") for o, _, _ in outcomes)


def test_the_cli_scoring_a_python_controller_gives_the_environments_trials(tmp_path):
    import sys

    examples = ROOT / "scenarios/python/examples"
    env = dict(os.environ, PYTHONPATH=str(examples), DOORSIM_PYTHON=sys.executable)
    subprocess.run([DOORSIM, "run", WIDE, "--pipeline", "python:door_pursuit:DoorPursuit", "--trials", "4",
                    "--jobs", "2", "--out", str(tmp_path)], check=True, capture_output=True, text=True, env=env)
    cli_rows = [json.loads(l) for l in (tmp_path / "results.jsonl").read_text().splitlines()]
    spec = importlib_spec(examples / "door_pursuit.py")
    stepped = [result for _, _, result in spec.score(WIDE, 4)]
    for row in cli_rows + stepped:
        row.pop("wall_time_s")
        row.pop("pipeline")
    assert cli_rows == stepped


def importlib_spec(path):
    import importlib.util

    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
