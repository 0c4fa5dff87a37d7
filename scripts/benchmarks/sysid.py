"""Benchmark of the identification: drawn robots recovered from logs, and the time of one fit.

Robots are drawn with every parameter the logs determine (COMs, inertias, hook friction, each
motor's R and Kt) and the masses off the paper's by up to +-``--spread`` at once, logged through
the realistic sensing (2000-count encoders, a 5 ms delay, ``--current-noise`` A on the currents)
playing one excitation; the masses are given as a prior within +-``--mass-error`` (1 %, as
weighed), and the identification is told so (its ``prior_sd``, the uniform draw's standard
deviation). Reported: each determined parameter's relative error (the share within 2 %, per
parameter too), the share of 95 % intervals covering the truth (per parameter, and the robots
whose intervals all cover it), the delay's error against one control step, the relative error
of the six base combinations the logs determine without the masses
(:func:`~brachiation_mj.sysid.identifiability.base_parameters`), and the RMS joint-angle error
over the first second of a second log (another excitation) predicted by the nominal and by the
identified robot. ``--seed`` picks the drawn robots (and the noise); ``--time-log S`` also times
one identification from an S-second log, with the identifiability analysis on the log's first
seconds (the default) and on the whole log, in the same run (wall and CPU seconds).

    python scripts/benchmarks/sysid.py --robots 10 --duration 6 --time-log 20
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from brachiation_mj.robot.params import DT
from brachiation_mj.sim.scenario import Scenario
from brachiation_mj.sysid.excitation import ExcitationConfig, design
from brachiation_mj.sysid.identifiability import base_parameters
from brachiation_mj.sysid.identification import IdentifyConfig, Problem, identify
from brachiation_mj.sysid.plant import GROUPS, PAPER_PLANT
from brachiation_mj.sysid.recording import RecordConfig, record

DRAWN = GROUPS["coms"] + GROUPS["inertias"] + GROUPS["friction"] + GROUPS["motor"]
NAMES = GROUPS["masses"] + DRAWN + ("delay",)


def draw(rng, spread):
    values = {n: PAPER_PLANT.value(n) * (1 + rng.uniform(-spread, spread)) for n in GROUPS["masses"] + DRAWN}
    return PAPER_PLANT.with_values(values)


def summarize(rows, args) -> dict:
    """The figures over ``rows`` (one per robot)."""
    all_err = np.array([abs(v) for r in rows for v in r["rel_error"].values()])
    all_cov = np.array([v for r in rows for v in r["covered"].values()])
    params = list(rows[0]["rel_error"])
    base_err = np.array([abs(v) for r in rows for v in r["base_rel_error"].values()])
    summary = {
        "robots": len(rows),
        "seed": args.seed,
        "mass_error": args.mass_error,
        "log_s": args.duration,
        "spread": args.spread,
        "share_within_2pct": float(np.mean(all_err <= 0.02)),
        "worst_rel_error": float(all_err.max()),
        "worst_rel_error_by_param": {n: float(max(abs(r["rel_error"][n]) for r in rows)) for n in params},
        "within_2pct_by_param": {n: float(np.mean([abs(r["rel_error"][n]) <= 0.02 for r in rows])) for n in params},
        "robots_all_within_2pct": int(sum(all(abs(v) <= 0.02 for v in r["rel_error"].values()) for r in rows)),
        "base_worst_rel_error": float(base_err.max()),
        "base_share_within_2pct": float(np.mean(base_err <= 0.02)),
        "interval_coverage": float(np.mean(all_cov)),
        "coverage_by_param": {n: float(np.mean([r["covered"][n] for r in rows])) for n in rows[0]["covered"]},
        "robots_all_covered": int(sum(all(r["covered"].values()) for r in rows)),
        "delay_within_one_step": int(sum(abs(r["delay_error_s"]) <= DT for r in rows)),
        "rms_first_second_nominal": [r["rms_first_second"]["nominal"] for r in rows],
        "rms_first_second_identified": [r["rms_first_second"]["identified"] for r in rows],
        "fit_seconds": [r["seconds"] for r in rows],
    }
    return summary


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=10)
    ap.add_argument("--duration", type=float, default=6.0, help="seconds of each identification log")
    ap.add_argument("--spread", type=float, default=0.25)
    ap.add_argument("--current-noise", type=float, default=0.01)
    ap.add_argument("--time-log", type=float, default=0.0, help="also time one fit from a log this long (s)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="seed of the drawn robots and their sensing noise")
    ap.add_argument("--out", type=Path, default=None, help="JSON file of the figures, written after each robot")
    ap.add_argument("--mass-error", type=float, default=0.01, help="the mass prior's relative error bound")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    config = IdentifyConfig(threads=args.threads, prior_sd=args.mass_error / np.sqrt(3.0))
    sensing = Scenario(encoder=2000, delay=0.005)
    excite = design(PAPER_PLANT, ExcitationConfig(duration=max(args.duration, args.time_log), candidates=2)).schedule
    check = design(PAPER_PLANT, ExcitationConfig(duration=2.0, candidates=1, seed=11)).schedule
    n_fit = int(round(args.duration / DT)) + 1
    from brachiation_mj.sysid.schedule import Schedule

    fit_schedule = Schedule(excite.time[:n_fit], excite.voltage[:n_fit])
    rows = []
    for k in range(args.robots):
        truth = draw(rng, args.spread)
        truth_delayed = truth.with_values({"delay": sensing.delay})
        prior = PAPER_PLANT.with_values(
            {m: truth.value(m) * (1 + rng.uniform(-args.mass_error, args.mass_error)) for m in GROUPS["masses"]}
        )
        noise_seed = 100000 * args.seed + k
        log = record(
            truth, fit_schedule, RecordConfig(scenario=sensing, seed=noise_seed, current_noise=args.current_noise)
        )
        t0 = time.perf_counter()
        result = identify([log], prior, NAMES, config)
        seconds = time.perf_counter() - t0
        second = record(
            truth, check, RecordConfig(scenario=sensing, seed=noise_seed + 1000, current_noise=args.current_noise)
        )
        head = second.head(1.0)
        problem = Problem([head], prior, ["a1"], config)
        rms = {}
        for label, plant in (("nominal", PAPER_PLANT.with_values({"delay": 0.0})), ("identified", result.plant)):
            pred = problem.predictions(plant)[0]
            seq = problem.sequences[0]
            ang = [j for j, c in enumerate(seq.channels) if c.startswith("theta")]
            rms[label] = float(np.sqrt(np.mean((seq.measured[:, ang] - pred[:, ang]) ** 2)))
        errors = {
            e.name: (e.value - truth_delayed.value(e.name)) / truth_delayed.value(e.name)
            for e in result.estimates
            if e.determined and e.name != "delay"
        }
        covered = {
            e.name: abs(e.value - truth_delayed.value(e.name)) <= e.interval for e in result.estimates if e.determined
        }
        base_truth, base_fit = base_parameters(truth.robot), base_parameters(result.plant.robot)
        rows.append(
            {
                "robot": k,
                "base_rel_error": {b: (base_fit[b] - v) / v for b, v in base_truth.items()},
                "seconds": seconds,
                "determined": list(result.analysis.determined),
                "rel_error": errors,
                "covered": covered,
                "delay_error_s": result.plant.delay - sensing.delay,
                "rms_first_second": rms,
            }
        )
        print(
            f"robot {k}: {seconds:.1f} s, worst rel error {max(abs(v) for v in errors.values()):.4f}, "
            f"covered {sum(covered.values())}/{len(covered)}, delay error {rows[-1]['delay_error_s'] * 1e3:.3f} ms, "
            f"rms nominal {rms['nominal']:.4g} identified {rms['identified']:.4g} rad",
            file=sys.stderr,
        )
        if args.out is not None:
            args.out.write_text(json.dumps(summarize(rows, args), indent=2) + "\n")
    summary = summarize(rows, args)
    if args.time_log:
        truth = draw(rng, args.spread)
        prior = PAPER_PLANT.with_values({m: truth.value(m) for m in GROUPS["masses"]})
        log = record(truth, excite, RecordConfig(scenario=sensing, seed=99, current_noise=args.current_noise))
        timed = {}
        for label, cfg in (
            ("analysis_whole_log", dataclasses.replace(config, analysis_seconds=0.0)),
            ("default", config),
        ):
            t0, c0 = time.perf_counter(), time.process_time()
            fit = identify([log], prior, NAMES, cfg)
            timed[label] = {
                "seconds": time.perf_counter() - t0,
                "cpu_seconds": time.process_time() - c0,
                "iterations": fit.iterations,
                "worst_rel_error": max(
                    abs(e.value - truth.value(e.name)) / truth.value(e.name)
                    for e in fit.estimates
                    if e.determined and e.name != "delay"
                ),
            }
        summary["one_fit_seconds"] = {
            "log_s": log.duration,
            "threads": args.threads,
            "seconds": timed["default"]["seconds"],
            "analysis_seconds": config.analysis_seconds,
            "runs": timed,
            "cpu_ratio_analysis_whole_log_to_default": timed["analysis_whole_log"]["cpu_seconds"]
            / timed["default"]["cpu_seconds"],
        }
    print(json.dumps(summary, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
