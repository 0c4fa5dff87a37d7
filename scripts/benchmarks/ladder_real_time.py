"""A ladder episode against real time: a 22-bar regular traversal (20 swings, 14-15 s simulated)
by the gait with its plans cached, TVLQR (the default) and PD, simulated time over CPU time
and over wall time of the run (the planner excluded: the plans are read before timing).

Goal: at least 10x real time with the default TVLQR. The baseline, in the same run, is the same
episode with TVLQR's per-step path through the controller's numpy ``torque`` (no
:class:`~brachiation_mj.sim.swing_tracker.LeanTVLQR`) and a tracker, with its Riccati
recursion, made per swing. The load average at the start and the end is reported beside the
figures: other jobs sharing the machine stretch wall time, not CPU time.
"""

from __future__ import annotations

import os
import time

GOAL_X = 10.0


def _episode(gait, controller: str, seed: int, repeats: int) -> tuple[float, float, float]:
    """(sim time s, best CPU s, best wall s) over ``repeats`` runs of the same seeded episode."""
    best_cpu = best_wall = float("inf")
    sim = 0.0
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        res = gait.run_gait(22, seed=seed, controller=controller)
        best_cpu = min(best_cpu, time.process_time() - c0)
        best_wall = min(best_wall, time.perf_counter() - w0)
        assert res.reached_end, res.outcome.message
        sim = res.sim_time_s
    return sim, best_cpu, best_wall


def run(quick: bool = False) -> list[dict]:
    from brachiation_mj.sim import gait, swing_plans, swing_tracker

    repeats = 1 if quick else 3
    swing_plans.plan_swing(1), swing_plans.plan_swing(2)  # read from the plan cache (or planned) before timing
    gait.run_gait(3, seed=0)  # TVLQR's linearization of each plan, once per process
    load0 = os.getloadavg()[0]
    rows = []
    figures = {c: _episode(gait, c, 0, repeats) for c in ("tvlqr", "pd")}
    # the baseline: the controller's own torque per step, a tracker per swing
    cached = swing_tracker.tracker_for
    try:
        swing_tracker.tracker_for = lambda plan, controller, motor: swing_tracker.SwingTracker(
            plan, controller, motor, lean=False
        )
        base = _episode(gait, "tvlqr", 0, repeats)
    finally:
        swing_tracker.tracker_for = cached
    load1 = os.getloadavg()[0]
    for controller, (sim, cpu, wall) in figures.items():
        rows.append(
            {
                "name": f"22-bar episode, {controller}, simulated / CPU time (seed 0, {sim:.2f} s simulated; "
                f"wall {sim / wall:.1f}x; load average {load0:.1f} -> {load1:.1f})",
                "value": sim / cpu,
                "unit": "x real time",
                "baseline_name": "tvlqr through the controller's own torque, a tracker per swing (CPU)",
                "baseline_value": base[0] / base[1],
                "ratio": (sim / cpu) / (base[0] / base[1]),
                "goal": f">= {GOAL_X:g}x" if controller == "tvlqr" else "(pd: reported)",
                "met": sim / cpu >= GOAL_X if controller == "tvlqr" else True,
                "wall_real_time_factor": sim / wall,
                "cpu_s": cpu,
                "wall_s": wall,
                "sim_s": sim,
                "load_average": [load0, load1],
            }
        )
    return rows
