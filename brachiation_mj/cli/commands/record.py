"""``brachiation-mj record``: simulate the robot hanging from one bar playing a schedule; write its log."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from brachiation_mj.cli.plant_options import add_plant_options


def add_parser(subparsers) -> None:
    """Add the ``record`` subcommand (a simulated identification log) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "record",
        help="log a simulated run of a voltage schedule",
        description="The robot (--plant) hangs still from one bar and plays SCHEDULE "
        "through the scenario's sensing (encoders, delay) and model factors; "
        "the log (time, angles, commanded voltages, currents) is written to --out.",
    )
    p.add_argument("schedule", type=Path, help="schedule file (.csv or .npz, from brachiation-mj excite)")
    p.add_argument("--out", type=Path, required=True, help="log file to write (.csv or .npz)")
    add_plant_options(p, params=False)
    p.add_argument("--scenario", default="nominal", help="nominal (default) or realistic")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenario's draws and the noise (default 0)")
    p.add_argument("--no-hook", action="store_true", help="do not log theta1 (no encoder at the hook)")
    p.add_argument("--no-currents", action="store_true", help="do not log the motor currents")
    p.add_argument("--current-noise", type=float, default=0.0, help="current noise, A RMS (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Simulate the robot (``--plant``) hanging from one bar while it plays the schedule
    ``args.schedule`` under ``--scenario``, and write the log to ``args.out``; print its samples,
    duration (s) and columns. Returns 0."""
    from brachiation_mj.atomic import check_output
    from brachiation_mj.cli.plant_options import resolve_plant
    from brachiation_mj.sim import scenario
    from brachiation_mj.sysid.log import write_log
    from brachiation_mj.sysid.recording import RecordConfig, record
    from brachiation_mj.sysid.schedule import read_schedule

    plant = resolve_plant(args)
    config = RecordConfig(
        scenario=scenario.get(args.scenario),
        seed=args.seed,
        hook=not args.no_hook,
        currents=not args.no_currents,
        current_noise=args.current_noise,
    )
    schedule = read_schedule(args.schedule)
    check_output(args.out, name="--out")
    log = record(plant, schedule, config)
    write_log(log, args.out)
    summary = {
        "out": str(args.out),
        "samples": log.n,
        "duration_s": log.duration,
        "columns": list(log.columns()),
        "scenario": args.scenario,
        "seed": args.seed,
    }
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(
            f"wrote {args.out}: {log.n} samples over {log.duration:g} s, columns {', '.join(log.columns())} "
            f"(scenario {args.scenario}, seed {args.seed})"
        )
    return 0
