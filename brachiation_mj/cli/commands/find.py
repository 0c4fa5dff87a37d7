"""``brachiation-mj find``: find the swing (the paper's method or collocation) and save it.

A collocation swing is planned through the plan cache
(:func:`brachiation_mj.planning.plan_cache.plan`) and, with ``--figures``, the paper's
Figs. 3-7 of it drawn through the figure cache
(:func:`brachiation_mj.render.figures.save_figures_cached`): asked again with the same
inputs, it is read from disk. ``--params PARAMS.toml`` plans for that robot (an identified one, say:
``brachiation-mj identify``); without it, for the paper's.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from brachiation_mj.cli.plant_options import add_plant_options, planner_overrides, resolve_params
from brachiation_mj.cli.progress_bar import progress_bar
from brachiation_mj.errors import ParameterError


def add_parser(subparsers) -> None:
    """Add the ``find`` subcommand (a swing from bar to bar, saved) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "find", help="find a swing from bar to bar and save it", description=__doc__.splitlines()[0]
    )
    p.add_argument(
        "--method",
        choices=("paper", "collocation"),
        default="collocation",
        help="the paper's via-point search or motor-respecting collocation (default)",
    )
    p.add_argument("--T", default="0.7", help="swing time in seconds, or 'auto' (collocation only; default 0.7)")
    p.add_argument(
        "--out",
        default="outputs/find",
        help="output folder, replaced as a whole when the swing is found (default outputs/find)",
    )
    p.add_argument(
        "--figures",
        action="store_true",
        help="also draw the paper's Figs. 3-7 of the swing into the folder (PNG; read from the "
        "figure cache when drawn before)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object; no progress")
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    p.add_argument(
        "--margin", type=float, default=0.0, help="fraction of the motor envelope kept free for feedback, in [0, 1)"
    )
    p.add_argument("--knots", type=int, default=71, help="collocation knot points (default 71)")
    p.add_argument(
        "--solver-cache",
        choices=("auto", "load", "build", "off"),
        default="auto",
        help="collocation: the compiled solver kept under $XDG_CACHE_HOME/brachiation_mj: "
        "'auto' (default) loads it, or on a miss solves without it while it is compiled in "
        "the background where a C compiler is found; 'load' only loads; 'build' compiles "
        "on a miss before solving; 'off'. The swing is the same with each",
    )
    p.add_argument(
        "--hand",
        default="2",
        help="the hand that swings: 2 (the paper's swing, link 1 holds; default) or 1 "
        "(link 2 holds: the mirrored robot; collocation only)",
    )
    p.add_argument(
        "--spacing", default=None, help="bar spacing in m: X, or REAR,FRONT (default: the ladder's X0 = 0.24934 m)"
    )
    p.add_argument(
        "--height", default="0", help="height of the rear and front bars above the holding bar in m: DZ, or REAR,FRONT"
    )
    p.add_argument(
        "--tilt",
        default="0",
        help="the body turned from the vertical in degrees, positive toward the front bar: "
        "START,END, or one number for both ends as --spacing and --height (default 0: "
        "hanging; e.g. --tilt -23,0 starts it turned back 0.4 rad, as "
        "the gait does before a long front gap)",
    )
    p.add_argument(
        "--no-plan-cache",
        action="store_true",
        help="collocation: plan again, neither reading nor writing the plan and figure caches "
        "(by default a swing planned before with the same inputs is read from disk)",
    )
    p.add_argument(
        "--dock-time",
        type=float,
        default=None,
        help="docking phase (hand slower than 0.1 m/s) in s of a 0.7 s swing, scaled with T; "
        "0 turns it off (default 0.06)",
    )
    add_plant_options(p, plant=False)
    p.set_defaults(run=run)


def _pair(name: str, text: str | None, form: str = "REAR,FRONT in m"):
    """A CLI value 'X' or 'REAR,FRONT' as a float or a pair (ParameterError naming it)."""
    if text is None:
        return None
    parts = [p.strip() for p in str(text).split(",")]
    try:
        values = [float(p) for p in parts]
    except ValueError as exc:
        raise ParameterError(f"--{name} must be a number or {form}, got {text!r}") from exc
    if len(values) == 1:
        return values[0]
    if len(values) != 2:
        raise ParameterError(f"--{name} must be a number or {form}, got {text!r}")
    return tuple(values)


def _tilt(text: str):
    """--tilt START,END (or one number for both) in degrees as (start, end) in rad."""
    value = _pair("tilt", text, "START,END in degrees")
    start, end = (value, value) if not isinstance(value, tuple) else value
    from brachiation_mj.planning.gaps import TILT_LIMIT

    for side, deg in (("start", start), ("end", end)):
        if not math.isfinite(deg) or abs(deg) > math.degrees(TILT_LIMIT):
            raise ParameterError(
                f"--tilt ({side}) must be within +-{math.degrees(TILT_LIMIT):.1f} degrees, got {deg!r}"
            )
    return math.radians(start), math.radians(end)


def run(args: argparse.Namespace) -> int:
    """Check every option, then find the swing (``--method collocation`` through the plan cache,
    or the paper's method) and write it into the folder ``args.out`` (the trajectory as .npz and
    .csv, ``summary.json`` and, with ``--figures``, Figs. 3-7); print the summary (``--json``: one JSON object).
    Returns 0."""
    from brachiation_mj.atomic import atomic_directory
    from brachiation_mj.planning.swing_options import (
        DOCK_TIME_S,
        SwingOptions,
        check_dock_time,
        check_knots,
        check_swing_time,
    )
    from brachiation_mj.robot.motor import check_margin
    from brachiation_mj.robot.params import swing_steps

    robot_options = planner_overrides(resolve_params(args))  # a bad file refused before any work
    T_arg = str(args.T).strip().lower()
    if T_arg != "auto":
        if args.method == "paper":
            swing_steps(args.T)  # ParameterError naming the value unless whole DT steps
        T: float | str = check_swing_time(args.T)
    elif args.method == "paper":
        raise ParameterError("--T auto is for --method collocation only")
    else:
        T = "auto"
    margin = check_margin(args.margin)
    from brachiation_mj.planning.gaps import check_hand, swing_gap

    hand = check_hand(args.hand)
    spacing, height = _pair("spacing", args.spacing), _pair("height", args.height)
    dock = DOCK_TIME_S if args.dock_time is None else check_dock_time(args.dock_time)
    tilt = _tilt(args.tilt)
    swing_gap(hand, spacing, height, tilt=tilt)  # ParameterError naming the bad value, before any work
    if args.method == "paper" and (
        hand != 2 or spacing is not None or height != 0.0 or tilt != (0.0, 0.0) or args.dock_time is not None
    ):
        raise ParameterError("--hand, --spacing, --height, --tilt and --dock-time are for --method collocation only")
    from brachiation_mj.atomic import check_output
    from brachiation_mj.checks import check_seed

    check_knots(args.knots)  # these before the progress bar, so an error is a line of its own
    check_seed("--seed", args.seed)
    check_output(args.out, kind="folder", name="--out")  # before the work, not after it
    plan = None
    with progress_bar(args.json, leave=False) as progress:
        if args.method == "collocation":
            from brachiation_mj.planning import plan_cache

            options = SwingOptions(
                margin=margin,
                knots=args.knots,
                seed=args.seed,
                solver_cache=args.solver_cache,
                hand=hand,
                spacing=spacing,
                height=height,
                tilt=tilt,
                dock_time_s=dock,
                **robot_options,
            )
            plan = plan_cache.plan(T, options, cache=not args.no_plan_cache, progress=progress)
        else:
            from brachiation_mj.planning import paper_method

            assert not isinstance(T, str)  # --T auto is refused for the paper method above
            res = paper_method.find(T, seed=args.seed, progress=progress, **robot_options)
    if plan is not None:
        from brachiation_mj.planning.metrics import find_summary

        traj = plan.trajectory
        summary = find_summary(plan.figures, traj)
        summary["wall_time_s"] = plan.plan_time_s  # this call's planning, read from disk or solved
        summary["cached"] = plan.cached
    else:
        traj = res.trajectory
        summary = res.summary()
    out = Path(args.out)
    with atomic_directory(out) as tmp:
        traj.save(tmp / "trajectory.npz")
        traj.save_csv(tmp / "trajectory.csv")
        figures: list[str] = []
        if args.figures:
            from brachiation_mj.render import figures as figure_files

            if plan is not None and plan.path is not None:
                figures = [p.name for p in figure_files.save_figures_cached(traj, tmp, plan.key)]
            else:
                figures = [p.name for p in figure_files.save_figures(traj, tmp)]
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    summary["trajectory_file"] = str(out / "trajectory.npz")
    summary["figures"] = [str(out / f) for f in figures]
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
    else:
        for k, v in summary.items():
            print(f"{k}: {v}")
    return 0
