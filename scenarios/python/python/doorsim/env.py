"""The Gymnasium environment ``doorsim/DoorTraversal-v0``: one doorsim trial per episode,
the base twist as the action.

Episodes are the CLI's trials: ``reset(seed=k)`` starts trial ``k`` of the scenario — the
world, start pose, sensor noise and faults ``doorsim run`` gives trial ``k`` (sensing as
the ``sensors`` pipeline does) — driven by your actions instead of a doorsim stack.
Without a seed, episodes take the trials in order from 0.

Observation (a dict):
  scan           float32[beams], metres: the latest LiDAR scan (+inf: no return; a return
                 closer than the LiDAR's range_min, -inf in doorsim, is 0)
  odom           float64[3], odom_from_base [x, y, theta] (wheel odometry, drifts)
  believed_pose  float64[3], map_from_base as the robot believes it (localisation + odometry)
  goal           float64[2], the goal beyond the door, map frame
  door           float64[4], the door database's [hinge x, hinge y, lock x, lock y], map frame
  image          uint8[height, width], the latest grey camera image (zeros before the first),
                 only when the scenario has a camera and the ``sensors`` pipeline reads it
                 (e.g. ``sensors="vdt"``)

Action: float64[2], [forward speed m/s, yaw rate rad/s], clipped to the action space.

Reward: shaped progress plus a terminal reward —
  each step:  progress_weight × (true distance to the goal before − after), metres
  at the end: +success_reward on success, −failure_reward on any failure
``terminated`` is a success, a collision or a stage failure; ``truncated`` the trial's
time limit. ``info`` holds the true pose and, at the end, ``outcome``, ``reason`` and the
trial's result as ``results.jsonl`` has it.
"""
import json

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._doorsim import Episode


class DoorTraversalEnv(gym.Env):
    """One doorsim scenario as a Gymnasium environment (see the module docs)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scenario,
        sensors="laser",
        max_speed_mps=0.5,
        max_yaw_rate_radps=1.5,
        progress_weight=1.0,
        success_reward=10.0,
        failure_reward=10.0,
    ):
        self._episode = Episode(str(scenario), sensors)
        self._weights = (progress_weight, success_reward, failure_reward)
        beams = self._episode.beams
        unbounded = lambda n: spaces.Box(-np.inf, np.inf, (n,), np.float64)  # noqa: E731
        fields = {
            "scan": spaces.Box(0.0, np.inf, (beams,), np.float32),
            "odom": unbounded(3),
            "believed_pose": unbounded(3),
            "goal": unbounded(2),
            "door": unbounded(4),
        }
        self._image_shape = None
        if self._episode.image_size is not None:
            width, height = self._episode.image_size
            self._image_shape = (height, width)
            fields["image"] = spaces.Box(0, 255, self._image_shape, np.uint8)
        self.observation_space = spaces.Dict(fields)
        self._image = None
        limit = np.array([max_speed_mps, max_yaw_rate_radps], dtype=np.float64)
        self.action_space = spaces.Box(-limit, limit, dtype=np.float64)
        self._next_trial = 0
        self._distance = None

    @property
    def episode(self):
        """The native episode (unclipped ``step(v, omega)``, ``result_json()``)."""
        return self._episode

    def _observe(self, seen):
        _stamp, scan, odom, believed, truth, goal, door, grey = seen
        scan = np.asarray(scan, dtype=np.float32)
        scan = np.where(scan < 0.0, np.float32(0.0), scan)
        obs = {
            "scan": scan,
            "odom": np.asarray(odom, dtype=np.float64),
            "believed_pose": np.asarray(believed, dtype=np.float64),
            "goal": np.asarray(goal, dtype=np.float64),
            "door": np.asarray(door, dtype=np.float64),
        }
        if self._image_shape is not None:
            if grey is not None:
                self._image = np.frombuffer(bytes(grey), dtype=np.uint8).reshape(self._image_shape)
            obs["image"] = self._image.copy()
        distance = float(np.hypot(truth[0] - goal[0], truth[1] - goal[1]))
        return obs, {"true_pose": np.asarray(truth, dtype=np.float64), "stamp_s": _stamp}, distance

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        trial = self._next_trial if seed is None else int(seed)
        self._next_trial = trial + 1
        if self._image_shape is not None:
            self._image = np.zeros(self._image_shape, dtype=np.uint8)
        obs, info, self._distance = self._observe(self._episode.reset(trial))
        info["trial"] = trial
        return obs, info

    def step(self, action):
        v, omega = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        seen, over, outcome, reason = self._episode.step(float(v), float(omega))
        obs, info, distance = self._observe(seen)
        progress_weight, success_reward, failure_reward = self._weights
        reward = progress_weight * (self._distance - distance)
        self._distance = distance
        terminated = truncated = False
        if over:
            info.update(outcome=outcome, reason=reason, result=json.loads(self._episode.result_json()))
            reward += success_reward if outcome == "success" else -failure_reward
            truncated = reason == "timeout"
            terminated = not truncated
        return obs, float(reward), terminated, truncated, info
