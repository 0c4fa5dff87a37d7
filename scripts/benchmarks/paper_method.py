"""Paper method: candidate rollouts (0.7 s at DT) per second, batch vs one-at-a-time loop.

The batch is ``paper_method.rollout`` on a seeded set of via points (numpy over the batch).
The baseline is a plain Python loop over the same candidates, one at a time: the same RK4
of eq. 3-1 and eqs. 3-2/3-3 in scalar ``math`` arithmetic, with the candidate's spline built
by scipy. Both compute the same scores (checked here to 1e-9 before timing counts).
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.interpolate import CubicSpline

from brachiation_mj.planning import paper_method as pm
from brachiation_mj.robot import dynamics
from brachiation_mj.robot.params import (
    DT,
    FINAL_POSTURE,
    INITIAL_POSTURE,
    PAPER_ROBOT,
    SWING_TIME,
    swing_steps,
)


def scalar_rollout(via, T: float = SWING_TIME, dt: float = DT, p=PAPER_ROBOT):
    """One candidate, plain Python: returns (E1, E2) with the default weights."""
    n = swing_steps(T, dt)
    knots = pm.via_times(T, len(via))
    spline = CubicSpline(knots, [INITIAL_POSTURE[2], *via, FINAL_POSTURE[2]], bc_type="natural")
    th = np.linspace(0.0, T, 2 * n + 1)
    s3 = [spline(th, d).tolist() for d in range(3)]
    s2 = [x.tolist() for x in pm.theta2T(th, T)]
    c = dynamics.lumped_constants(p)
    h2, h3, k2, k3, a0, gm = c.h2, c.h3, c.k2, c.k3, c.a0, c.GM
    sin, cos = math.sin, math.cos

    def rows(j):
        t2, w2, a2 = s2[0][j], s2[1][j], s2[2][j]
        t3, w3, a3 = s3[0][j], s3[1][j], s3[2][j]
        return t2, w2, a2, t3, w3, a3

    def acc(j, x, w):
        t2, w2, a2, t3, w3, a3 = rows(j)
        c23, s23, c3, sn3 = cos(t2 + t3), sin(t2 + t3), cos(t3), sin(t3)
        a11 = a0 + 2 * h2 * c23 + 2 * h3 * c3
        a12 = k2 + h2 * c23
        a13 = a12 + k3 + h3 * c3
        w1 = (
            -h2 * (2 * w + w2 + w3) * (w2 + w3) * s23
            - h3 * (2 * w * w3 + w3 * w3) * sn3
            + gm * sin(x)
            + p.g * p.m2 * p.a2 * sin(x + t2 + t3)
            + p.g * p.m3 * p.a3 * sin(x + t3)
            + p.mu1 * w
        )
        return (-w1 - a12 * a2 - a13 * a3) / a11

    def torques(j, x, w, a1):
        t2, w2, a2, t3, w3, a3 = rows(j)
        c23, s23, c3, sn3 = cos(t2 + t3), sin(t2 + t3), cos(t3), sin(t3)
        g2 = p.g * p.m2 * p.a2 * sin(x + t2 + t3)
        g3 = p.g * p.m3 * p.a3 * sin(x + t3)
        u2 = (k2 + h2 * c23) * a1 + k2 * (a2 + a3) + h2 * w * w * s23 + g2 + p.mu2 * w2
        u3 = (
            (k2 + h2 * c23 + k3 + h3 * c3) * a1
            + k2 * a2
            + (k2 + k3) * a3
            + h2 * w * w * s23
            + h3 * w * w * sn3
            + g2
            + g3
            + p.mu3 * w3
        )
        return u2, u3

    x, w, u4 = INITIAL_POSTURE[0], 0.0, 0.0
    for k in range(n + 1):
        j = 2 * k
        k1 = acc(j, x, w)
        u2, u3 = torques(j, x, w, k1)
        u4 += abs(u2) + abs(u3)
        if k == n:
            break
        xa, wa = x + 0.5 * dt * w, w + 0.5 * dt * k1
        k2_ = acc(j + 1, xa, wa)
        xb, wb = x + 0.5 * dt * wa, w + 0.5 * dt * k2_
        k3_ = acc(j + 1, xb, wb)
        xc, wc = x + dt * wb, w + dt * k3_
        k4_ = acc(j + 2, xc, wc)
        x, w = x + dt / 6 * (w + 2 * wa + 2 * wb + wc), w + dt / 6 * (k1 + 2 * k2_ + 2 * k3_ + k4_)
    q = pm.default_weights(T)
    return q.Q1 * u4 + q.Q2 * abs(s3[1][2 * n]), abs(q.Q3 * (FINAL_POSTURE[0] - x))


def _timed(fn, repeats: int) -> tuple[float, float]:
    """Best wall time and best CPU time (s) of ``repeats`` calls."""
    wall = cpu = math.inf
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    return wall, cpu


def run(quick: bool) -> list[dict]:
    rng = np.random.default_rng(0)
    n_batch = 4096 if quick else 16384
    n_loop = 8 if quick else 30
    via = rng.uniform(*pm.DEFAULT_VIA_BOUNDS, size=(n_batch, 3))
    ref = pm.rollout(via[:n_loop])
    for i in range(n_loop):  # the two implementations agree before anything is timed
        e1, e2 = scalar_rollout(via[i])
        if not (abs(e1 - ref.E1[i]) < 1e-9 and abs(e2 - ref.E2[i]) < 1e-9):
            raise AssertionError(f"batch and loop disagree on candidate {i}: {e1, e2} vs {ref.E1[i], ref.E2[i]}")
    pm.rollout(via[:2])  # warm the grid cache
    t_batch = _timed(lambda: pm.rollout(via), 1 if quick else 3)
    t_loop = _timed(lambda: [scalar_rollout(v) for v in via[:n_loop]], 1 if quick else 2)
    t_one = _timed(lambda: [pm.rollout(v) for v in via[:n_loop]], 1 if quick else 2)
    batch_rate = n_batch / t_batch[0]
    loop_rate = n_loop / t_loop[0]
    one_rate = n_loop / t_one[0]
    batch_cpu = n_batch / t_batch[1]
    loop_cpu = n_loop / t_loop[1]
    return [
        {
            "name": "paper_method batch rollouts (T=0.7 s, DT=0.002, K=3)",
            "value": batch_rate,
            "unit": "rollouts/s",
            "baseline_name": "plain Python loop, one candidate at a time",
            "baseline_value": loop_rate,
            "ratio": batch_rate / loop_rate,
            "goal": ">= 10000 rollouts/s and >= 30x the loop",
            "met": bool(batch_rate >= 10000 and batch_rate / loop_rate >= 30),
        },
        {
            "name": "paper_method batch vs numpy rollout of one candidate at a time",
            "value": batch_rate,
            "unit": "rollouts/s",
            "baseline_name": "paper_method.rollout called per candidate (batch of 1)",
            "baseline_value": one_rate,
            "ratio": batch_rate / one_rate,
            "goal": ">= 30x",
            "met": bool(batch_rate / one_rate >= 30),
        },
        # The same per CPU-second of this process: what the code does when the machine is
        # busy with other work (wall-clock rates then drop).
        {
            "name": "paper_method batch rollouts per CPU-second",
            "value": batch_cpu,
            "unit": "rollouts/CPU-s",
            "baseline_name": "plain Python loop, per CPU-second",
            "baseline_value": loop_cpu,
            "ratio": batch_cpu / loop_cpu,
            "goal": ">= 10000 rollouts/CPU-s and >= 30x the loop",
            "met": bool(batch_cpu >= 10000 and batch_cpu / loop_cpu >= 30),
        },
    ]


if __name__ == "__main__":
    import json
    import sys

    print(json.dumps(run("--quick" in sys.argv), indent=1))
