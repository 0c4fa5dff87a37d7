"""The whole RealAIGym protocol for one controller (785 episodes: six criteria, 21 levels) on
two local Dask workers, wall time against the goal of 2 minutes.

The controller is ``tvlqr-predictor``, the protocol's slowest (it rolls the model forward over
the delay at every step) and its best. The baseline, in the same run, is the same protocol
played serially in this process (``workers=0``); ``--quick`` plays the delay and pulse
criteria only. The load average at the start and the end is reported beside the figures:
other jobs sharing the machine stretch wall time. The protocol's scores are the benchmark
``protocol_scores``.
"""

from __future__ import annotations

import os
import time

GOAL_S = 120.0
CONTROLLER = "tvlqr-predictor"


def _timed(trajectory, config) -> tuple[float, object]:
    from brachiation_mj.studies.realaigym import protocol

    t0 = time.perf_counter()
    result = protocol.run(trajectory, config)
    return time.perf_counter() - t0, result


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.planning import plan_cache
    from brachiation_mj.studies.realaigym import protocol

    trajectory = plan_cache.plan("auto").trajectory  # read from the plan cache (or planned) before timing
    criteria = ("delay", "pulses") if quick else None
    episodes = protocol.episodes_per_controller(criteria)
    load0 = os.getloadavg()[0]
    wall, result = _timed(trajectory, protocol.Config(controllers=(CONTROLLER,), criteria=criteria, workers=2))
    base, _ = _timed(trajectory, protocol.Config(controllers=(CONTROLLER,), criteria=criteria, workers=0))
    load1 = os.getloadavg()[0]
    scope = "delay and pulses" if quick else "all six criteria"
    return [
        {
            "name": f"RealAIGym protocol, {CONTROLLER}, {scope} ({episodes} episodes), 2 workers, wall time "
            f"(overall {result.overall(CONTROLLER):.3f}; load average {load0:.1f} -> {load1:.1f})",
            "value": wall,
            "unit": "s",
            "baseline_name": "the same protocol serially in one process",
            "baseline_value": base,
            "ratio": base / wall,
            "goal": f"<= {GOAL_S:g} s (all six criteria)",
            "met": wall <= GOAL_S if not quick else True,
            "episodes": episodes,
            "scores": result.scores(CONTROLLER),
            "load_average": [load0, load1],
        }
    ]
