"""``brachiation-mj demo``: the main job on the paper's robot (``make demo`` runs it)."""

from __future__ import annotations

import argparse
import json
import sys
import time

from brachiation_mj.cli.controller_option import add_controller_option
from brachiation_mj.studies import demo


def add_parser(subparsers) -> None:
    """Add the ``demo`` subcommand (the main job on the paper's robot) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "demo",
        help="cross-check, find and verify the swing, run the task, render, report",
        description=demo.__doc__.splitlines()[0],
    )
    p.add_argument("--out", default="outputs", help="output directory, replaced as a whole (default outputs/)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    add_controller_option(p, help="controller of the tracked swings and the episode (default %(default)s)")
    p.add_argument("--json", action="store_true", help="print report.json instead of report.md; no progress")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the demo job (:func:`brachiation_mj.studies.demo.run_demo`) into ``args.out``, each
    stage announced on stderr, and print its Markdown report (``--json``: the report). Returns 0
    when the cross-check passed and the episode grasped, else 1."""
    start = time.perf_counter()
    total = len(demo.STAGES)

    def progress(done: int, total_: int | None, stage: str) -> None:  # checks.Progress
        if not args.json:
            k = done + 1
            print(f"[{k}/{total}] {stage}  ({time.perf_counter() - start:5.1f} s)", file=sys.stderr, flush=True)

    from brachiation_mj.atomic import check_output

    check_output(args.out, kind="folder", name="--out")
    result = demo.run_demo(args.out, seed=args.seed, progress=progress, controller=args.controller)
    if args.json:
        print(json.dumps(result.report, indent=2))
    else:
        print(result.markdown)
        print(f"outputs in {result.out_dir}/: {', '.join(result.files)}")
    ok = result.report["crosscheck"]["passed"] and result.report["episode"]["grasped"]
    return 0 if ok else 1
