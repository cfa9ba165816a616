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
                 only when the scenario has a camera and the ``sensors`` pipeline reads grey
                 images (e.g. ``sensors="vdt"``)
  depth          float32[height, width], metres along the optical axis (0: no return), the
                 latest depth image (zeros before the first), when ``sensors`` reads depth
                 (e.g. ``sensors="depth"``)
  head           float64[2], the pan-tilt head's measured [pan, tilt], radians (pan left,
                 tilt down positive), when ``sensors`` reads the camera
  arm            float64[3], the arm's measured joints [waist, shoulder, elbow], radians,
                 and ``arm_force_n`` float64[1], its contact force, newtons, when the
                 robot has an arm

Action: float64[n], clipped to the action space: [forward speed m/s, yaw rate rad/s], then
with ``control_head=True`` the head's [pan, tilt] targets (radians, within its joint
limits; it moves at its own speed), then with ``control_arm=True`` the arm's [waist,
shoulder, elbow] joint targets (radians, within its limits; each joint at its own speed
limit). Without them the head and the arm stay as they are.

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
        control_head=False,
        control_arm=False,
    ):
        self._episode = episode = Episode(str(scenario), sensors)
        self._weights = (progress_weight, success_reward, failure_reward)
        self.observation_space = spaces.Dict(self._observation_fields(episode))
        self._images = {}
        low, high = [-max_speed_mps, -max_yaw_rate_radps], [max_speed_mps, max_yaw_rate_radps]
        self._head, self._arm = bool(control_head), bool(control_arm)
        for wanted, limits, missing in (
            (control_head, episode.head_limits_rad, f"control_head: the episode has no pan-tilt head (sensors={sensors!r} reads no camera)"),
            (control_arm, episode.arm_limits_rad, f"control_arm: the robot of {scenario} has no arm"),
        ):
            if wanted and limits is None:
                raise ValueError(missing)
            if wanted:
                low += [lo for lo, _ in limits]
                high += [hi for _, hi in limits]
        self.action_space = spaces.Box(np.array(low), np.array(high), dtype=np.float64)
        self._next_trial = 0
        self._distance = None

    @staticmethod
    def _observation_fields(episode):
        unbounded = lambda n: spaces.Box(-np.inf, np.inf, (n,), np.float64)  # noqa: E731
        fields = {
            "scan": spaces.Box(0.0, np.inf, (episode.beams,), np.float32),
            "odom": unbounded(3),
            "believed_pose": unbounded(3),
            "goal": unbounded(2),
            "door": unbounded(4),
        }
        if episode.image_size is not None:
            width, height = episode.image_size
            if episode.grey:
                fields["image"] = spaces.Box(0, 255, (height, width), np.uint8)
            if episode.depth:
                fields["depth"] = spaces.Box(0.0, np.inf, (height, width), np.float32)
            fields["head"] = unbounded(2)
        if episode.arm_limits_rad is not None:
            fields["arm"] = unbounded(len(episode.arm_limits_rad))
            fields["arm_force_n"] = spaces.Box(0.0, np.inf, (1,), np.float64)
        return fields

    @property
    def episode(self):
        """The native episode (unclipped ``step(v, omega)``, ``result_json()``)."""
        return self._episode

    def _observe(self, seen):
        scan = np.asarray(seen["scan"], dtype=np.float32)
        obs = {
            "scan": np.where(scan < 0.0, np.float32(0.0), scan),
            "odom": np.asarray(seen["odom"], dtype=np.float64),
            "believed_pose": np.asarray(seen["believed_pose"], dtype=np.float64),
            "goal": np.asarray(seen["goal"], dtype=np.float64),
            "door": np.asarray(seen["door"], dtype=np.float64),
        }
        # Images hold their last frame between frames.
        for key, new, dtype in (("image", seen["grey"], np.uint8), ("depth", seen["depth"], "<f4")):
            if key in self.observation_space.spaces:
                space = self.observation_space[key]
                if new is not None:
                    # No copy on a little-endian machine: `obs` gets the one copy below.
                    self._images[key] = np.frombuffer(new, dtype=dtype).reshape(space.shape).astype(space.dtype, copy=False)
                obs[key] = self._images[key].copy()
        if "head" in self.observation_space.spaces:
            obs["head"] = np.asarray(seen["head"], dtype=np.float64)
        if "arm" in self.observation_space.spaces:
            obs["arm"] = np.asarray(seen["arm"], dtype=np.float64)
            obs["arm_force_n"] = np.array([seen["arm_force_n"]], dtype=np.float64)
        truth, goal = seen["true_pose"], seen["goal"]
        distance = float(np.hypot(truth[0] - goal[0], truth[1] - goal[1]))
        info = {"true_pose": np.asarray(truth, dtype=np.float64), "stamp_s": seen["stamp_s"]}
        return obs, info, distance

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        trial = self._next_trial if seed is None else int(seed)
        self._next_trial = trial + 1
        self._images = {
            key: np.zeros(self.observation_space[key].shape, self.observation_space[key].dtype)
            for key in ("image", "depth")
            if key in self.observation_space.spaces
        }
        obs, info, self._distance = self._observe(self._episode.reset(trial))
        info["trial"] = trial
        return obs, info

    def step(self, action):
        action = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        v, omega, rest = float(action[0]), float(action[1]), [float(a) for a in action[2:]]
        head = tuple(rest[:2]) if self._head else None
        arm = rest[2 if self._head else 0:] if self._arm else None
        seen, over, outcome, reason = self._episode.step(v, omega, head, arm)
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
