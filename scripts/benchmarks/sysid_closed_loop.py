"""Benchmark of planning for the identified robot: grasps on drawn robots, nominal plan against identified.

Robots are drawn as ``scripts/benchmarks/sysid.py`` draws them: every parameter the logs
determine (COMs, inertias, hook friction, each motor's R and Kt) and the masses off the paper's
by up to +-``--spread`` at once. Each robot is logged through the realistic sensing (2000-count
encoders, a 5 ms delay, 10 mA current noise) playing one excitation and identified from that log
with the masses given as a prior within 1 % (as weighed). Then two swings are run on it, each the
least-effort swing (T free) tracked by the TVLQR through the same sensing (2000-count encoders,
5 ms delay, the realistic start noise) in ``swing_grasp`` with the drawn robot simulated
(``task_kwargs={"params": robot}``):

- **nominal**: planned and controlled for the paper's robot (Table 2);
- **identified**: planned (``brachiation-mj find --params``) and controlled for the identified robot.

Reported: the grasp rate of each over all robots and episodes, per robot, and each identified
plan's T and whether the planner found it motor-feasible. The goal: the identified plan grasps
in at least 99 % of the episodes.

    python scripts/benchmarks/sysid_closed_loop.py --robots 10 --episodes 5 --out outputs/sysid_closed_loop.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from brachiation_mj.planning import plan_cache
from brachiation_mj.planning.swing_options import SwingOptions
from brachiation_mj.sim.scenario import REALISTIC, Scenario
from brachiation_mj.studies import robustness
from brachiation_mj.sysid.excitation import ExcitationConfig, design
from brachiation_mj.sysid.identification import IdentifyConfig, identify
from brachiation_mj.sysid.plant import GROUPS, PAPER_PLANT
from brachiation_mj.sysid.recording import RecordConfig, record

DRAWN = GROUPS["coms"] + GROUPS["inertias"] + GROUPS["friction"] + GROUPS["motor"]
NAMES = GROUPS["masses"] + DRAWN + ("delay",)
#: The sensing of the logs and of the closed loop: the realistic scenario's encoders, delay and start.
SENSING = Scenario(start=REALISTIC.start, encoder=REALISTIC.encoder, delay=REALISTIC.delay)


def draw(rng, spread):
    values = {n: PAPER_PLANT.value(n) * (1 + rng.uniform(-spread, spread)) for n in GROUPS["masses"] + DRAWN}
    return PAPER_PLANT.with_values(values)


def least_effort(plant, solver_cache: str):
    """The least-effort swing (T free) for ``plant``'s robot, through the plan cache."""
    options = SwingOptions(robot=plant.robot, motor=plant.motor, solver_cache=solver_cache)
    return plan_cache.plan("auto", options)


def grasp_rate(trajectory, truth, episodes: int, seed: int) -> tuple[float, dict]:
    results, _ = robustness.evaluate_many(
        trajectory, [("tvlqr", "sensing", SENSING)], episodes, seed, workers=0, plant=truth
    )
    return results[0].success_rate, results[0].failures()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=100)
    ap.add_argument("--episodes", type=int, default=5, help="episodes per robot and plan (seeded start noise)")
    ap.add_argument("--duration", type=float, default=6.0, help="seconds of each identification log")
    ap.add_argument("--spread", type=float, default=0.25)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument(
        "--solver-cache", default="off", help="the planner's compiled solver cache (default off: one robot, one solve)"
    )
    ap.add_argument("--out", type=Path, default=None, help="JSON file written after each robot")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    config = IdentifyConfig(threads=args.threads, prior_sd=0.01 / np.sqrt(3.0))
    excite = design(PAPER_PLANT, ExcitationConfig(duration=args.duration, candidates=2)).schedule
    nominal = least_effort(PAPER_PLANT, args.solver_cache).trajectory
    rows = []
    for k in range(args.robots):
        t0 = time.perf_counter()
        truth = draw(rng, args.spread)
        prior = PAPER_PLANT.with_values({m: truth.value(m) * (1 + rng.uniform(-0.01, 0.01)) for m in GROUPS["masses"]})
        log = record(truth, excite, RecordConfig(scenario=SENSING, seed=k, current_noise=0.01))
        identified = identify([log], prior, NAMES, config).plant
        fit_s = time.perf_counter() - t0
        plan = least_effort(identified, args.solver_cache)
        plan_s = time.perf_counter() - t0 - fit_s
        rate_nominal, fail_nominal = grasp_rate(nominal, truth, args.episodes, 1000 * k)
        rate_identified, fail_identified = grasp_rate(plan.trajectory, truth, args.episodes, 1000 * k)
        rows.append(
            {
                "robot": k,
                "nominal": rate_nominal,
                "identified": rate_identified,
                "failures_nominal": fail_nominal,
                "failures_identified": fail_identified,
                "identified_T_s": plan.T,
                "identified_feasible": plan.feasible,
                "fit_s": fit_s,
                "plan_s": plan_s,
            }
        )
        print(
            f"robot {k}: nominal {rate_nominal:.0%}, identified {rate_identified:.0%} "
            f"(T {plan.T:.3f} s, feasible {plan.feasible}); fit {fit_s:.0f} s, plan {plan_s:.0f} s",
            file=sys.stderr,
        )
        summary = {
            "robots": len(rows),
            "episodes_per_robot": args.episodes,
            "spread": args.spread,
            "log_s": args.duration,
            "grasp_rate_nominal": float(np.mean([r["nominal"] for r in rows])),
            "grasp_rate_identified": float(np.mean([r["identified"] for r in rows])),
            "goal_identified_at_least": 0.99,
            "rows": rows,
        }
        if args.out is not None:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(summary, indent=2) + "\n")
    print(json.dumps({k: v for k, v in summary.items() if k != "rows"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
