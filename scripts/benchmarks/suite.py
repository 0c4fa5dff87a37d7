"""env.step throughput: brachiation swing_grasp vs dm_control's acrobot swingup.

Both run in the same process with the same control timestep, DT = 2 ms, one physics step per
action: acrobot's model timestep (10 ms in its XML) is set to DT before its Environment is
built. Actions are seeded uniform random in [-1, 1]; episodes reset when they end (swing_grasp
episodes often end early under random actions, so resets are part of its cost, as in
training). Goal: swing_grasp >= 0.9x acrobot's steps per second.
"""

from __future__ import annotations

import time

import numpy as np
from dm_control.rl import control
from dm_control.suite import acrobot

from brachiation_mj import suite
from brachiation_mj.robot.params import DT

GOAL_RATIO = 0.9


def _acrobot_env() -> control.Environment:
    physics = acrobot.Physics.from_xml_string(*acrobot.get_model_and_assets())
    physics.model.opt.timestep = DT
    task = acrobot.Balance(sparse=False, random=0)
    return control.Environment(physics, task, time_limit=10.0, control_timestep=DT)


def _steps_per_second(env, n_steps: int, repeats: int) -> float:
    rng = np.random.RandomState(0)
    spec = env.action_spec()
    actions = rng.uniform(spec.minimum, spec.maximum, size=(n_steps, spec.shape[0]))
    best = 0.0
    for _ in range(repeats):
        env.reset()
        start = time.perf_counter()
        for a in actions:
            if env.step(a).last():
                env.reset()
        best = max(best, n_steps / (time.perf_counter() - start))
    return best


def run(quick: bool) -> list[dict]:
    n_steps, repeats = (2000, 3) if quick else (20000, 5)
    ours = suite.load("brachiation", "swing_grasp", task_kwargs={"random": 0})
    base = _acrobot_env()
    # interleave to share any drift in machine load
    _steps_per_second(ours, 200, 1)
    _steps_per_second(base, 200, 1)
    value = _steps_per_second(ours, n_steps, repeats)
    baseline = _steps_per_second(base, n_steps, repeats)
    ratio = value / baseline
    return [
        {
            "name": "suite.swing_grasp env.step throughput (control timestep 2 ms)",
            "value": value,
            "unit": "steps/s",
            "baseline_name": "dm_control acrobot swingup env.step (timestep and control timestep 2 ms)",
            "baseline_value": baseline,
            "ratio": ratio,
            "goal": f">= {GOAL_RATIO}x baseline",
            "met": bool(ratio >= GOAL_RATIO),
        }
    ]


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run("--quick" in sys.argv), indent=2))
