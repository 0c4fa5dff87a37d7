"""``brachiation-mj spacings``: which regular bar spacings the robot can travel, per hand, gear and payload."""

from __future__ import annotations

import argparse
import json

from brachiation_mj.cli.atlas_args import add_robot_grid_options, robot_grid_options
from brachiation_mj.cli.progress_bar import progress_bar


def add_parser(subparsers) -> None:
    """Add the ``spacings`` subcommand (the travellable regular bar spacings) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "spacings",
        help="the regular spacings with a motor-feasible swing (any T), per gear",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--hand", default="1,2", help="hands: 1, 2 or 1,2 (default 1,2)")
    p.add_argument("--spacing", default="0.20:0.30:0.01", help="bar spacings in m (default 0.20:0.30:0.01)")
    add_robot_grid_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object; no progress")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Find, per hand, gear and payload, the regular bar spacings with a motor-feasible swing of
    any T (:func:`brachiation_mj.studies.atlas.spacing_study`) and print their ranges in m, the
    ladder's (both hands) included (``--json``: the ranges and points). Returns 0."""
    from brachiation_mj.studies import atlas
    from brachiation_mj.studies.atlas_store import parse_range

    kw = dict(
        hand=parse_range("hand", args.hand), spacing=parse_range("spacing", args.spacing), **robot_grid_options(args)
    )
    atlas.make_grid(T=(1.0,), **kw)  # a clear error for any bad range before any work
    with progress_bar(args.json, unit="gap", desc="spacings") as progress:
        points = atlas.spacing_study(progress=progress, **kw)
    ranges = atlas.spacing_ranges(points)
    if args.json:
        print(json.dumps({"ranges": ranges, "points": [p.to_dict() for p in points]}, indent=2, default=float))
        return 0
    for r in ranges:
        per_hand = ", ".join(f"hand {h}: {v['spacing_range_m']} ({v['count']})" for h, v in r["hands"].items())
        ladder = (
            f"ladder {r['ladder_spacing_range_m']} m ({r['ladder_count']} of {r['spacings_tried']} spacings)"
            if r["ladder_count"] is not None
            else "ladder: not known (it needs both hands, --hand 1,2)"
        )
        print(f"gear {r['gear']:g}, payload {r['payload_kg']:g} kg: {ladder}; {per_hand}")
    return 0
