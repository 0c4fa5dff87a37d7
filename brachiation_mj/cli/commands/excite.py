"""``brachiation-mj excite``: design an excitation for the robot hanging from one bar and save it."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from brachiation_mj.cli.plant_options import add_plant_options


def add_parser(subparsers) -> None:
    """Add the ``excite`` subcommand (an excitation schedule for identification) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "excite",
        help="design a voltage schedule for identification",
        description="A multisine on both shoulders within the supply, the joint limits and "
        "the drive's current limit, the most informative of --candidates phase "
        "draws (smallest condition number of the identification Jacobian).",
    )
    p.add_argument("--out", type=Path, required=True, help="schedule file to write (.csv or .npz)")
    add_plant_options(p, plant=False)
    p.add_argument("--duration", type=float, default=20.0, help="seconds (default 20)")
    p.add_argument("--candidates", type=int, default=6, help="phase draws compared (default 6)")
    p.add_argument("--seed", type=int, default=0, help="seed of the phases (default 0)")
    p.add_argument("--f-min", type=float, default=0.3, help="lowest frequency in Hz (default 0.3)")
    p.add_argument("--f-max", type=float, default=3.0, help="highest frequency in Hz (default 3)")
    p.add_argument(
        "--voltage-fraction", type=float, default=0.8, help="largest command as a fraction of the supply (default 0.8)"
    )
    p.add_argument("--max-theta3", type=float, default=60.0, help="largest |theta3| in degrees (default 60)")
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress bar")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Design a multisine voltage schedule for the robot hanging from one bar
    (:func:`brachiation_mj.sysid.excitation.design`, the best of ``--candidates``) and write it
    to ``args.out``; print its duration (s), peak voltages (V) and condition number. Returns 0."""
    from tqdm import tqdm

    from brachiation_mj.atomic import check_output
    from brachiation_mj.checks import tqdm_progress
    from brachiation_mj.cli.plant_options import resolve_params
    from brachiation_mj.sysid.excitation import ExcitationConfig, design
    from brachiation_mj.sysid.schedule import write_schedule

    plant = resolve_params(args)
    config = ExcitationConfig(
        duration=args.duration,
        candidates=args.candidates,
        seed=args.seed,
        f_min=args.f_min,
        f_max=args.f_max,
        voltage_fraction=args.voltage_fraction,
        max_theta3=math.radians(args.max_theta3),
    )
    check_output(args.out, name="--out")
    with tqdm(total=config.candidates, desc="excite", unit="cand", file=sys.stderr, disable=args.json) as bar:
        result = design(plant, config, progress=tqdm_progress(bar))
    write_schedule(result.schedule, args.out)
    peak = [float(abs(result.schedule.voltage[:, j]).max()) for j in range(2)]
    if args.json:
        print(
            json.dumps(
                {
                    "out": str(args.out),
                    "duration_s": result.schedule.duration,
                    "condition_number": result.condition,
                    "candidates": list(result.conditions),
                    "peak_voltage_v": peak,
                },
                indent=2,
            )
        )
    else:
        print(
            f"wrote {args.out}: {result.schedule.duration:g} s, peak {peak[0]:.2f} V (U2), {peak[1]:.2f} V (U3); "
            f"condition number {result.condition:.4g} (candidates: "
            f"{', '.join(f'{c:.4g}' for c in result.conditions)})"
        )
    return 0
