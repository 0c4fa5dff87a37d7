"""``brachiation-mj crosscheck``: prove the MJCF robot equals eq. 2-9 (exit 1 on a missed tolerance)."""

from __future__ import annotations

import argparse
import json
import sys


def add_parser(subparsers) -> None:
    """Add the ``crosscheck`` subcommand (MuJoCo's dynamics against the paper's eq. 2-9) and its
    options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "crosscheck",
        help="compare MuJoCo with the paper's equations of motion",
        description="The proof that the pinned MJCF robot and the paper's eq. 2-9 are the same dynamics "
        "(--ladder: the free model on the ladder against the pinned one; --flight: the free robot "
        "in flight against the free-flight equations of robot.flight).",
    )
    p.add_argument("--states", type=int, default=1000, help="random states to compare (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    which = p.add_mutually_exclusive_group()
    which.add_argument(
        "--ladder",
        action="store_true",
        help="check the free model on the ladder instead: either hand holding, and a tracked "
        "swing's landing point against the pinned model",
    )
    which.add_argument(
        "--flight",
        action="store_true",
        help="check the free robot in flight (no hand holding) against the free-flight equations: "
        "mass matrix, bias forces, accelerations, and a released hand's hook friction",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Compare MuJoCo with eq. 2-9 on ``args.states`` random states (``--ladder``: the free
    ladder model against the pinned one; ``--flight``: the free robot in flight against
    ``robot.flight``) and print the table of errors (``--json``: the report).
    Returns 0 when every tolerance holds, 1 when one is missed, 2 for ``--states`` < 1."""
    if args.states < 1:
        print(f"brachiation-mj crosscheck: error: --states must be >= 1, got {args.states}", file=sys.stderr)
        return 2
    if args.ladder:
        return _run_ladder(args)
    if args.flight:
        return _run_flight(args)
    from brachiation_mj.studies import crosscheck_equations

    report = crosscheck_equations.run(states=args.states, seed=args.seed)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(crosscheck_equations.format_table(report))
    return 0 if report.passed else 1


def _run_ladder(args: argparse.Namespace) -> int:
    from brachiation_mj.studies import crosscheck_ladder

    if args.json:
        report = crosscheck_ladder.run_ladder(states=args.states, seed=args.seed)
        print(json.dumps(report.to_dict(), indent=2))
    else:
        from tqdm import tqdm

        from brachiation_mj.checks import tqdm_progress

        with tqdm(total=4, desc="crosscheck --ladder", file=sys.stderr) as bar:
            report = crosscheck_ladder.run_ladder(states=args.states, seed=args.seed, progress=tqdm_progress(bar))
        print(crosscheck_ladder.format_ladder_table(report))
    return 0 if report.passed else 1


def _run_flight(args: argparse.Namespace) -> int:
    from brachiation_mj.studies import crosscheck_flight

    report = crosscheck_flight.run_flight(states=args.states, seed=args.seed)
    if args.json:
        print(json.dumps(report.to_dict(), indent=2))
    else:
        print(crosscheck_flight.format_flight_table(report))
    return 0 if report.passed else 1
