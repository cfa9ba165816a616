"""doorsim's host for a controller written in Python (``--pipeline python:MODULE:CLASS``).

Run by doorsim as ``python3 -c SHIM MODULE CLASS`` (``--check`` first: import and build
the controller, answer ``ready``, exit). It imports MODULE from the working directory or
``PYTHONPATH``, builds ``CLASS()`` and then, for each line doorsim writes to its stdin —
one control tick's observations as JSON — calls ``act(obs)`` and writes one JSON line
back: ``[v_mps, omega_radps]`` or ``[v_mps, omega_radps, "stage"]``. The observation dict
is the Gymnasium environment's (``doorsim/DoorTraversal-v0``): ``scan`` float32[beams]
(metres, +inf: no return, 0: closer than the LiDAR's range_min; empty before the first
scan), ``odom`` and ``believed_pose`` float64[3] ([x, y, theta]: odom_from_base and the
believed map_from_base), ``goal`` float64[2] and ``door`` float64[4] (hinge x, y, lock x,
y), map frame, plus ``stamp_s``; numpy arrays when numpy is installed, lists otherwise.
The controller's own prints go to stderr: stdout carries the protocol.
"""
import importlib
import json
import sys
import traceback


def arrays():
    """Converters to the Gymnasium environment's dtypes (plain lists without numpy)."""
    try:
        import numpy as np
    except ImportError:
        return (lambda s: [0.0 if r < 0.0 else r for r in s]), list
    scan = lambda s: np.maximum(np.asarray(s, dtype=np.float32), np.float32(0.0))  # noqa: E731
    return scan, (lambda v: np.asarray(v, dtype=np.float64))


def build(module, name):
    sys.path.insert(0, "")
    return getattr(importlib.import_module(module), name)()


def serve(controller, protocol):
    scan, vector = arrays()
    for line in sys.stdin:
        tick = json.loads(line)
        obs = {key: vector(tick[key]) for key in ("odom", "believed_pose", "goal", "door")}
        obs["scan"] = scan(tick["scan"])
        obs["stamp_s"] = tick["stamp_s"]
        answer = list(controller.act(obs))
        reply = [float(answer[0]), float(answer[1])] + [str(s) for s in answer[2:3]]
        protocol.write(json.dumps(reply) + "\n")
        protocol.flush()


def main():
    check = sys.argv[1] == "--check"
    module, name = sys.argv[2:4] if check else sys.argv[1:3]
    protocol, sys.stdout = sys.stdout, sys.stderr
    try:
        controller = build(module, name)
        if check:
            protocol.write("ready\n")
            return 0
        serve(controller, protocol)
    except Exception:  # noqa: BLE001  (doorsim reports it, naming the controller)
        traceback.print_exc()
        return 1
    return 0


sys.exit(main())
