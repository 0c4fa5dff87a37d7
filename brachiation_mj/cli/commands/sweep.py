"""``brachiation-mj sweep``: the feasibility atlas over swing times, spacings, heights, gears and payloads, on dask."""

from __future__ import annotations

import argparse
import json
import sys

from brachiation_mj.cli.atlas_args import add_robot_grid_options, robot_grid_options
from brachiation_mj.cli.progress_bar import progress_bar


def add_parser(subparsers) -> None:
    """Add the ``sweep`` subcommand (the feasibility atlas over a grid, on dask) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "sweep", help="which swings the motors can make, over a grid, on dask", description=__doc__.splitlines()[0]
    )
    p.add_argument("--hand", default="1,2", help="hands: 1, 2 or 1,2 (default 1,2)")
    p.add_argument(
        "--T",
        default="0.50:0.90:0.005",
        help="swing times in s: start:stop:step (inclusive) or a,b,c (default 0.50:0.90:0.005)",
    )
    p.add_argument("--spacing", default="0.20:0.30:0.005", help="bar spacings in m (default 0.20:0.30:0.005)")
    p.add_argument(
        "--height", default="0", help="height step between bars in m (the front bar above, the rear below; default 0)"
    )
    add_robot_grid_options(p)
    p.add_argument("--out", required=True, help="the Zarr store (created, or resumed if it holds this grid)")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a store that holds an atlas of another grid (never anything else)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of an existing dask scheduler, e.g. tcp://host:8786")
    where.add_argument("--workers", type=int, help="worker processes of the local cluster (default: one per core)")
    p.add_argument(
        "--verify",
        type=float,
        metavar="FRACTION",
        help="check the stored atlas --out instead: re-solve this share (0-1) of its points alone with "
        "8 starts each and report every verdict that changes (exit code 1 if any; the grid options are unused)",
    )
    p.add_argument("--seed", type=int, default=0, help="with --verify: the seed that draws the points (default 0)")
    p.add_argument(
        "--update",
        action="store_true",
        help="with --verify: store each changed point as re-solved (default: write nothing)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object; no progress")
    p.set_defaults(run=run)


def run_verify(args: argparse.Namespace) -> int:
    """``sweep --verify``: re-solve a share of the stored atlas ``args.out``
    (:func:`brachiation_mj.studies.atlas_verify.verify_atlas`) and print every verdict that
    changed (``--json``: the verification's result). Returns 1 if any changed, else 0."""
    from brachiation_mj.studies.atlas_verify import check_fraction, verify_atlas

    fraction = check_fraction(args.verify)
    with progress_bar(args.json, unit="pt", desc="verify") as progress:
        result = verify_atlas(args.out, fraction, args.seed, update=args.update, progress=progress)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(
            f"verify: {result.points_checked} of {result.points_solved} points re-solved with {result.guesses} "
            f"starts each (seed {result.seed}): {len(result.changes)} verdict(s) changed"
            + ("; written into the store" if result.written else "")
        )
        for c in result.changes:
            where = ", ".join(f"{k} {v:g}" for k, v in c.point.items())
            was, now = ("feasible" if c.stored_feasible else "infeasible"), ("feasible" if c.feasible else "infeasible")
            print(f"  {where}: stored {was}, re-solved {now} (margin {c.envelope_margin_min_nm:+.4f} N m, {c.status})")
    return 1 if result.changes else 0


def run(args: argparse.Namespace) -> int:
    """Compute the grid's missing points into the store ``args.out`` on a dask cluster
    (:func:`brachiation_mj.studies.atlas.run_sweep`; ``--scheduler`` or a local one of
    ``--workers``), and print how many points were computed and how fast (``--json``: the sweep's
    result). Returns 0. With ``--verify``, :func:`run_verify` instead."""
    if args.verify is not None:
        return run_verify(args)
    from brachiation_mj.studies import atlas
    from brachiation_mj.studies.atlas_store import parse_range

    grid = atlas.make_grid(
        hand=parse_range("hand", args.hand),
        T=parse_range("T", args.T),
        spacing=parse_range("spacing", args.spacing),
        height=parse_range("height", args.height),
        **robot_grid_options(args),
    )

    def on_start(info) -> None:
        if not args.json:
            where = "local cluster" if info.local else "cluster"
            dash = f", dashboard {info.dashboard_url}" if info.dashboard_url else ""
            print(
                f"sweep: {grid.size} points on a {where} of {info.workers} worker(s) at {info.scheduler}{dash}",
                file=sys.stderr,
            )

    with progress_bar(args.json, total=grid.size, unit="pt", desc="sweep", smoothing=0.05) as progress:
        result = atlas.run_sweep(
            grid,
            args.out,
            scheduler=args.scheduler,
            workers=args.workers,
            overwrite=args.overwrite,
            progress=progress,
            on_start=on_start,
        )
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(
            f"{result.points_computed} points computed ({result.points_already_done} already stored) in "
            f"{result.wall_time_s:.1f} s, {result.points_per_s:.1f} points/s: {args.out}"
        )
    return 0
