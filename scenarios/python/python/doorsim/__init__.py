"""doorsim from Python: scenarios, batches and the Gymnasium environment
``doorsim/DoorTraversal-v0``.

>>> import doorsim, gymnasium
>>> doorsim.validate(["scenarios/suites/smoke/wide_door_open.toml"])
>>> summary = doorsim.run_batch(["smoke"], "out", trials=5)       # as `doorsim run`
>>> env = gymnasium.make("doorsim/DoorTraversal-v0", scenario="scenarios/suites/smoke/wide_door_open.toml")

Units and frames are doorsim's: metres, radians, seconds, REP-103 axes; poses are
``[x, y, theta]``.
"""
import json as _json

import gymnasium as _gym

from ._doorsim import Episode, validate
from ._doorsim import run_batch as _run_batch

__all__ = ["Episode", "validate", "run_batch", "DoorTraversalEnv"]


def run_batch(inputs, out, trials=None, pipelines=None, jobs=None, seed=None):
    """Runs a batch exactly as ``doorsim run INPUTS --out OUT`` (results.jsonl,
    summary.json, plan.json in ``out``) and returns the summary as a dict."""
    text = _run_batch(list(inputs), str(out), trials, pipelines, jobs, seed)
    return _json.loads(text)


from .env import DoorTraversalEnv  # noqa: E402  (after the native module)

_gym.register(id="doorsim/DoorTraversal-v0", entry_point="doorsim.env:DoorTraversalEnv")
