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
        scan = np.asarray(s[1], dtype=np.float32)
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
    assert all(o in ("success", "failure") for o, _ in outcomes)
