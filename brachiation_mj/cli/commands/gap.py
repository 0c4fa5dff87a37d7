"""``brachiation-mj gap``: the longest bar spacing a contact swing crosses, and the geometric limit."""

from __future__ import annotations

import argparse
import json

from brachiation_mj.studies.longest_gap import GAP_STEP_M, GAP_TOLERANCE_M


def add_parser(subparsers) -> None:
    """Add the ``gap`` subcommand (the longest gap without flight) and its options to
    ``subparsers`` (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed
    namespace's ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "gap",
        help="the longest regular bar spacing with a motor-feasible contact swing",
        description=__doc__.splitlines()[0] + " Found by continuation along the spacing from the ladder's X0.",
    )
    p.add_argument("--hand", default="2", help="the swinging hand, 1 or 2 (default 2)")
    p.add_argument(
        "--height",
        type=float,
        default=0.0,
        help="the front bar's height above the holding bar in m, the rear bar level (default 0)",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=GAP_TOLERANCE_M,
        help=f"spacing tolerance of the search in m (default {GAP_TOLERANCE_M:g})",
    )
    p.add_argument(
        "--step", type=float, default=GAP_STEP_M, help=f"first continuation step in m (default {GAP_STEP_M:g})"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the lines")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Find the longest gap (:func:`brachiation_mj.studies.longest_gap.longest_gap`) and print it
    with its swing's T, effort and envelope margin and the geometric limit. Returns 0; a bad
    hand, height (NaN, or no posture reaches it) or tolerance raises ParameterError (exit 2)."""
    from brachiation_mj.studies import longest_gap as lg

    config = lg.GapSearchConfig(hand=args.hand, height_m=args.height, tolerance_m=args.tolerance, step_m=args.step)
    gap = lg.longest_gap(config)
    if args.json:
        print(json.dumps(gap.to_dict(), indent=2))
    else:
        print(lg.format_longest_gap(gap))
    return 0
