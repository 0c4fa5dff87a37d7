"""``brachiation-mj identify``: identify the robot's parameters from logs with mujoco.sysid."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_parser(subparsers) -> None:
    """Add the ``identify`` subcommand (the robot's parameters from logs) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "identify",
        help="identify the robot's parameters from logs",
        description="Fit the parameters the logs determine (rank of the identification "
        "Jacobian) with mujoco.sysid; the others keep the --prior file's values.",
    )
    p.add_argument("logs", type=Path, nargs="+", metavar="LOG", help="log files (.csv or .npz)")
    p.add_argument(
        "--params",
        default="masses,coms,inertias,friction,motor,delay",
        help="groups or names to identify, comma-separated (default: all six groups: "
        "masses,coms,inertias,friction,motor,delay)",
    )
    p.add_argument(
        "--prior",
        type=Path,
        default=None,
        metavar="PARAMS.toml",
        help="parameter file of the starting values, kept for what the logs do not determine (default: the paper's)",
    )
    p.add_argument("--out", type=Path, default=None, metavar="PARAMS.toml", help="write the identified parameters")
    p.add_argument("--report", type=Path, default=None, metavar="DIR", help="write figures and a summary (folder)")
    p.add_argument("--max-iters", type=int, default=50, help="solver iterations at most (default 50)")
    p.add_argument(
        "--prior-sd",
        type=float,
        default=0.0,
        metavar="REL",
        help="relative standard deviation of the prior's values the logs leave undetermined, carried "
        "into the 95 %% intervals (masses weighed within 1 %%: 0.0058; default 0: taken as exact)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress bar")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Identify the parameters ``args.params`` from the logs ``args.logs`` (prior: ``--prior`` or
    the paper's robot) with mujoco.sysid; write the identified robot to ``--out`` and a report
    folder to ``--report`` when given, and print each estimate with its interval, the ones left at
    the prior and the rms errors (``--json``: the identification). Returns 0."""
    from tqdm import tqdm

    from brachiation_mj.atomic import check_output
    from brachiation_mj.checks import tqdm_progress
    from brachiation_mj.sysid.identification import IdentifyConfig, Problem, identify, sysid
    from brachiation_mj.sysid.log import read_log
    from brachiation_mj.sysid.params_file import load_params, save_params
    from brachiation_mj.sysid.plant import PAPER_PLANT, UNITS, expand_groups

    names = expand_groups(args.params)
    prior = PAPER_PLANT if args.prior is None else load_params(args.prior)
    logs = [read_log(path) for path in args.logs]
    if args.out is not None:
        check_output(args.out, name="--out")
    if args.report is not None:
        check_output(args.report, kind="folder", name="--report")
    sysid()
    config = IdentifyConfig(max_iters=args.max_iters, prior_sd=args.prior_sd)
    with tqdm(total=3, desc="identify", file=sys.stderr, disable=args.json) as bar:
        result = identify(logs, prior, names, config, progress=tqdm_progress(bar))
    if args.out is not None:
        save_params(result.plant, args.out, comment=f"identified from {', '.join(str(p) for p in args.logs)}")
    if args.report is not None:
        from brachiation_mj.sysid.report import write_report

        write_report(args.report, Problem(logs, prior, names, config), result)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    a = result.analysis
    print(
        f"{len(logs)} log(s); the logs determine {a.rank} of {len(names)} parameters "
        f"(rank of the identification Jacobian); {len(a.undetermined)} from the prior"
        f"{': ' + ', '.join(a.undetermined) if a.undetermined else ''}"
    )
    for e in result.estimates:
        unit = UNITS.get(e.name, "")
        if e.determined:
            print(f"  {e.name:6s} {e.value:.6g} +- {e.interval:.2g} {unit}  (prior {e.prior:.6g})")
        else:
            print(f"  {e.name:6s} {e.value:.6g} {unit}  from the prior (not determined by the logs)")
    print("rms error: " + ", ".join(f"{c} {v:.3g}" for c, v in result.rms.items()))
    if args.out is not None:
        print(f"wrote {args.out}")
    if args.report is not None:
        print(f"wrote {args.report}/")
    return 0
