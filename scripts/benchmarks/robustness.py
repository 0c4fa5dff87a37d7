"""The robustness Monte Carlo: 1,000 realistic episodes (TVLQR, seeds 1000-1999) on a LocalCluster
of one worker per core, against the same episodes run serially in this process, in the same run;
and the lean episode loop (studies.lean) against dm_control's loop (the reference) per episode,
on the first 50 of them (the same outcomes asserted).

Goal: 1,000 episodes in at most 30 s wall on 2 cores (cluster start-up included). The load
average at the start and the end is reported: other jobs share the machine.
"""

from __future__ import annotations

import os
import time

GOAL_S = 30.0
SEED = 1000
REFERENCE_EPISODES = 50


def run(quick: bool = False) -> list[dict]:
    import mujoco

    from brachiation_mj.planning import collocation
    from brachiation_mj.robot.params import DT
    from brachiation_mj.sim import scenario as sc
    from brachiation_mj.studies import engine, robustness

    episodes = 100 if quick else 1000
    traj = collocation.solve(T="auto").trajectory
    jobs = [("tvlqr", "realistic", sc.REALISTIC)]
    load0 = os.getloadavg()[0]
    workers = engine.default_workers()
    t0 = time.perf_counter()
    parallel, info = robustness.evaluate_many(traj, jobs, episodes, seed=SEED, workers=workers)
    parallel_s = time.perf_counter() - t0  # cluster start-up included
    t0 = time.perf_counter()
    serial, _ = robustness.evaluate_many(traj, jobs, episodes, seed=SEED, workers=0)
    serial_s = time.perf_counter() - t0
    load1 = os.getloadavg()[0]
    assert serial[0].episodes == parallel[0].episodes, "parallel results differ from serial ones"

    n = min(REFERENCE_EPISODES, episodes) // (5 if quick else 1)
    unit = (traj, "tvlqr", sc.REALISTIC, [(k, SEED + k) for k in range(n)], {})
    robustness.run_chunk((traj, "tvlqr", sc.REALISTIC, [(0, SEED)], {}))  # env and gains built
    t0 = time.perf_counter()
    fast = robustness.run_chunk(unit)
    fast_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = robustness.run_chunk(unit, fast=False)
    ref_s = time.perf_counter() - t0
    assert fast == ref == list(serial[0].episodes[:n]), "the lean loop differs from dm_control's"
    # the floor: MuJoCo alone, as many steps (mj_step + mj_step1, the legacy RK4 step)
    steps = sum(round(e.time_s / DT) for e in fast)
    env = robustness.process_env(robustness.task_scenario(sc.REALISTIC))
    m, d = env.physics.model.ptr, env.physics.data.ptr
    env.reset()
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
        mujoco.mj_step1(m, d)
    physics_s = time.perf_counter() - t0
    env.task.restore_model(env.physics)
    load2 = os.getloadavg()[0]
    goal_s = GOAL_S * episodes / 1000
    return [
        {
            "name": f"{episodes} realistic episodes (tvlqr), LocalCluster of {workers} workers, "
            f"chunks of {info['chunk_size']}, {parallel[0].successes} grasped "
            f"(load average {load0:.1f} -> {load1:.1f})",
            "value": parallel_s,
            "unit": "s",
            "baseline_name": "the same episodes serially in this process",
            "baseline_value": serial_s,
            "ratio": serial_s / parallel_s,
            "goal": f"<= {goal_s:g} s",
            "met": parallel_s <= goal_s,
            "successes": parallel[0].successes,
        },
        {
            "name": f"lean episode loop, first {n} of them serially; MuJoCo's steps alone "
            f"{1e3 * physics_s / n:.2f} ms/episode, {1e6 * physics_s / steps:.1f} us/step "
            f"(load average {load1:.1f} -> {load2:.1f})",
            "value": 1e3 * fast_s / n,
            "unit": "ms/episode",
            "baseline_name": "dm_control's loop (the reference), the same episodes",
            "baseline_value": 1e3 * ref_s / n,
            "ratio": ref_s / fast_s,
            "goal": "same episodes",
            "met": True,
        },
    ]
