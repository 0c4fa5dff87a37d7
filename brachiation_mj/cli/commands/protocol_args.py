"""``brachiation-mj robustness --protocol realaigym``: the protocol's flags and its run.

The robustness command adds these flags (:func:`add_arguments`) and hands a run with
``--protocol`` to :func:`run`; its own ``--controller``, ``--seed``, ``--workers``,
``--scheduler``, ``--json``, ``--plot`` and ``--trajectory`` keep their meaning
(``--controller``: comma-separated names of
:data:`brachiation_mj.studies.realaigym.protocol.CONTROLLERS`, ``all``; the command's default
``both`` means all here).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

#: Protocols by name.
PROTOCOLS: tuple[str, ...] = ("realaigym",)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The protocol's flags on the robustness command's parser."""
    g = p.add_argument_group("scored protocol")
    g.add_argument(
        "--protocol",
        default=None,
        help="run a scored protocol instead of the Monte Carlo: realaigym (the RealAIGym "
        "double-pendulum benchmark's six robustness criteria, scaled to this robot)",
    )
    g.add_argument(
        "--criterion",
        action="append",
        default=None,
        metavar="NAME",
        help="one criterion only (repeatable): model, velocity, torque, response, delay, pulses",
    )
    g.add_argument("--levels", type=int, default=None, help="levels per criterion (default 21, the benchmark's)")
    g.add_argument(
        "--max-attempts",
        type=int,
        default=1,
        help="swings allowed per episode (the task's max_attempts; default 1: the first attempt only)",
    )
    g.add_argument(
        "--time-limit",
        type=float,
        default=None,
        help="episode time limit in s (default 1.5, or 5 with --max-attempts above 1)",
    )
    g.add_argument(
        "--policy",
        type=Path,
        default=None,
        metavar="RUN_DIR",
        help="a trained swing policy's run directory (written by `brachiation-mj train`) to score "
        "beside the controllers, labelled 'policy'",
    )


def controllers(text: str) -> tuple[str, ...]:
    """``--controller`` in protocol mode: comma-separated names, ``all`` or ``both`` = all."""
    from brachiation_mj.studies.realaigym.protocol import CONTROLLERS, check_controllers

    if text in ("all", "both"):
        return CONTROLLERS
    return check_controllers(tuple(n.strip() for n in text.split(",") if n.strip()))


def config(args: argparse.Namespace):
    """The run's :class:`~brachiation_mj.studies.realaigym.protocol.Config` from the flags
    (ParameterError naming a bad value)."""
    from brachiation_mj.checks import check_choice
    from brachiation_mj.studies.realaigym.criteria import LEVELS
    from brachiation_mj.studies.realaigym.protocol import Config

    check_choice("protocol", args.protocol, PROTOCOLS)
    policy = getattr(args, "policy", None)
    return Config(
        controllers=controllers(args.controller),
        criteria=args.criterion,
        seed=args.seed,
        levels=LEVELS if args.levels is None else args.levels,
        time_limit=getattr(args, "time_limit", None),
        max_attempts=getattr(args, "max_attempts", 1),
        workers=args.workers,
        scheduler=args.scheduler,
        policy=None if policy is None else str(policy),
    )


def print_result(result) -> None:
    """The scores table and each criterion's failed episodes, as text."""
    crits = result.config.criteria
    e = result.engine
    where = "serial" if e.get("serial") else f"{e['workers']} worker(s)"
    cfg = result.config
    retries = f", up to {cfg.max_attempts} attempts in {cfg.time_limit:g} s" if cfg.max_attempts > 1 else ""
    print(
        f"RealAIGym protocol, seed {cfg.seed}, {cfg.levels} levels, "
        f"{e['episodes']} episodes{retries}, {where}, {e['wall_time_s']:.1f} s (scores: first attempt)"
    )
    print(f"  {'controller':<22}" + "".join(f"{c:>10}" for c in crits) + f"{'overall':>10}")
    for c in result.config.controllers:
        s = result.scores(c)
        print(f"  {c:<22}" + "".join(f"{s[k]:10.3f}" for k in crits) + f"{result.overall(c):10.3f}")
    if cfg.max_attempts > 1:
        for c in cfg.controllers:
            print(f"  {c + ' retry':<22}" + "".join(f"{result.with_retry(c, k):10.3f}" for k in crits))
    for c in result.config.controllers:
        for k in crits:
            failed = result.failures(c, k)
            if failed:
                shown = ", ".join(
                    f"{r.parameter + '=' if r.parameter else ''}{r.level:g}"
                    f"{'#' + str(r.repetition) if r.repetition else ''}: {r.status}"
                    for r in failed[:6]
                )
                print(f"  {c} {k}: {len(failed)} failed ({shown}{' ...' if len(failed) > 6 else ''})")


def run(args: argparse.Namespace) -> int:
    """Run the protocol the flags describe; print the table (or ``--json``), write ``--plot``."""
    from tqdm import tqdm

    from brachiation_mj.atomic import check_output
    from brachiation_mj.checks import tqdm_progress
    from brachiation_mj.cli.commands.simulate import swing_trajectory
    from brachiation_mj.studies.realaigym import protocol

    cfg = config(args)
    if args.plot is not None:
        check_output(args.plot, name="--plot")
    trajectory = swing_trajectory(args.trajectory, args.json)
    bar = tqdm(desc="episodes", unit="ep", file=sys.stderr, disable=args.json)
    with bar:
        result = protocol.run(trajectory, cfg, tqdm_progress(bar))
    if args.plot is not None:
        from brachiation_mj.render.protocol_plot import plot_scores

        plot_scores(
            {c: result.scores(c) for c in cfg.controllers}, args.plot, title=f"RealAIGym protocol (seed {cfg.seed})"
        )
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    print_result(result)
    if args.plot is not None:
        print(f"plot: {args.plot}")
    return 0


__all__ = ["PROTOCOLS", "add_arguments", "config", "controllers", "print_result", "run"]
