#!/usr/bin/env python3
"""A door-traversal controller written in Python, scored on doorsim's trials.

Pure pursuit on the believed pose: to a point ``approach_m`` before the door's centre
(from the door database), then through the centre to the goal; it stops when the scan
shows something within ``stop_m`` straight ahead. Usage:

    python door_pursuit.py SCENARIO.toml [TRIALS]

steps it through the Gymnasium environment and prints a success table like
``doorsim run``'s. The CLI scores the same class as a pipeline of its own (it needs only
numpy, not the doorsim package):

    PYTHONPATH=scenarios/python/examples doorsim run SCENARIO.toml --pipeline python:door_pursuit:DoorPursuit
"""
import sys

import numpy as np


class DoorPursuit:
    """Waypoints before, in and beyond the door; steer at the current one."""

    def __init__(self, approach_m=1.0, speed_mps=0.35, gain=2.0, stop_m=0.25):
        self.approach_m, self.speed_mps, self.gain, self.stop_m = approach_m, speed_mps, gain, stop_m
        self.waypoint = 0

    def reset(self):
        self.waypoint = 0

    def act(self, obs):
        x, y, theta = obs["believed_pose"]
        hx, hy, lx, ly = obs["door"]
        goal = obs["goal"]
        centre = np.array([(hx + lx) / 2, (hy + ly) / 2])
        along = np.array([lx - hx, ly - hy]) / np.hypot(lx - hx, ly - hy)
        normal = np.array([-along[1], along[0]])
        if np.dot(goal - centre, normal) < 0:
            normal = -normal  # the normal points through the door, to the goal
        waypoints = [centre - self.approach_m * normal, centre + 0.3 * normal, goal]
        here = np.array([x, y])
        if self.waypoint < 2 and np.linalg.norm(waypoints[self.waypoint] - here) < 0.15:
            self.waypoint += 1
        tx, ty = waypoints[self.waypoint]
        error = np.arctan2(ty - y, tx - x) - theta
        error = (error + np.pi) % (2 * np.pi) - np.pi
        speed = self.speed_mps * max(0.0, np.cos(error)) ** 2
        scan = obs["scan"]
        ahead = scan[len(scan) // 2 - 5 : len(scan) // 2 + 6]
        if np.min(ahead) < self.stop_m:
            speed = 0.0
        return np.array([speed, self.gain * error])


def score(scenario, trials):
    """``[(outcome, reason, result)]`` of trials 0..trials, stepped through the environment."""
    import gymnasium as gym

    import doorsim  # noqa: F401  (registers doorsim/DoorTraversal-v0)

    env = gym.make("doorsim/DoorTraversal-v0", scenario=scenario)
    controller = DoorPursuit()
    outcomes = []
    for trial in range(trials):
        obs, _ = env.reset(seed=trial)
        controller.reset()
        while True:
            obs, _reward, terminated, truncated, info = env.step(controller.act(obs))
            if terminated or truncated:
                outcomes.append((info["outcome"], info["reason"], info["result"]))
                break
    return outcomes


if __name__ == "__main__":
    scenario = sys.argv[1]
    trials = int(sys.argv[2]) if len(sys.argv) > 2 else 20
    outcomes = score(scenario, trials)
    successes = sum(o == "success" for o, _, _ in outcomes)
    reasons = {}
    for o, r, _ in outcomes:
        if o != "success":
            reasons[r] = reasons.get(r, 0) + 1
    print(f"{'scenario':<40} {'controller':<12} trials success  failures")
    failures = ", ".join(f"{r} {n}" for r, n in sorted(reasons.items())) or "-"
    print(f"{scenario:<40} {'DoorPursuit':<12} {trials:>6} {100 * successes / trials:6.1f}%  {failures}")
