"""``brachiation-mj simulate``: run the reference policy in the dm_control task and report grasps."""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from brachiation_mj.cli.controller_option import add_controller_option
from brachiation_mj.cli.plant_options import (
    add_plant_options,
    check_trajectory_robot,
    planner_overrides,
    resolve_params,
    resolve_plant,
    simulated_plant,
)

if TYPE_CHECKING:
    from brachiation_mj.sysid.plant import Plant


def add_parser(subparsers) -> None:
    """Add the ``simulate`` subcommand (the reference policy in the dm_control task) and its options to
    ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "simulate",
        help="run the reference policy in the swing-and-grasp task",
        description="Track a planned swing with a controller (tvlqr or pd) in the dm_control task "
        "brachiation/<task> for N seeded episodes; print the success rate, grasp "
        "times and impact speeds.",
    )
    p.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        help="saved trajectory (.npz); default: solve the least-effort swing (T free, about 10 s)",
    )
    p.add_argument("--episodes", type=int, default=100, help="episodes to run (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the task's perturbations (default 0)")
    p.add_argument(
        "--task",
        choices=("swing_grasp", "swing_grasp_exact"),
        default="swing_grasp",
        help="suite task (default swing_grasp)",
    )
    add_controller_option(p)
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress bar")
    add_plant_options(p)
    p.set_defaults(run=run)


def swing_trajectory(path: Path | None, quiet: bool, params: Plant | None = None, checked: bool = False):
    """The swing a command tracks: the trajectory saved at ``path``, or (None) the least-effort
    swing solved now for ``params``'s robot (default the paper's), its progress on stderr
    unless ``quiet``. With ``checked`` (``--params`` given), a saved trajectory planned for
    another robot than ``params`` is refused; without, it is tracked as planned (its
    controller assumes the robot it was planned for)."""
    from brachiation_mj.planning.trajectory import Trajectory

    if path is not None:
        trajectory = Trajectory.load(path)
        if checked and params is not None:
            check_trajectory_robot(trajectory, params)
        return trajectory
    from brachiation_mj.planning import collocation

    note = (lambda msg: None) if quiet else (lambda msg: print(msg, file=sys.stderr))
    note("solving the least-effort swing (T free) ...")
    overrides = planner_overrides(params) if params is not None else {}
    result = collocation.solve(T="auto", progress=lambda done, total, what: note(what), **overrides)
    if not result.feasible:
        note(f"warning: the least-effort solve is not motor-feasible ({result.status})")
    return result.trajectory


def run(args: argparse.Namespace) -> int:
    """Run the reference policy (the planned swing tracked by ``--controller``) on
    ``args.episodes`` seeded episodes of ``brachiation/<task>`` and print the grasps, the grasp
    time and impact speed ranges and the failures (``--json``: the evaluation). Returns 0."""
    from tqdm import tqdm

    from brachiation_mj.checks import check_episode_seeds, tqdm_progress
    from brachiation_mj.suite import reference

    params, plant = resolve_params(args), resolve_plant(args)  # a bad file refused before any work
    args.seed, args.episodes = check_episode_seeds(args.seed, args.episodes)
    trajectory = swing_trajectory(args.trajectory, args.json, params, checked=args.params_file is not None)
    simulated = simulated_plant(plant)
    bar = tqdm(total=args.episodes, desc="episodes", unit="ep", file=sys.stderr, disable=args.json)
    with bar:
        result = reference.evaluate(
            trajectory,
            episodes=args.episodes,
            seed=args.seed,
            task_name=args.task,
            task_kwargs=None if simulated is None else {"params": simulated},
            progress=tqdm_progress(bar),
            controller=args.controller,
        )
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
        return 0
    print(
        f"task brachiation/{args.task}, controller {args.controller}, seed {args.seed}: "
        f"{sum(o.grasped for o in result.outcomes)}/{result.episodes} grasped "
        f"(success rate {result.success_rate:.1%})"
    )
    for name, values, unit in (
        ("grasp time", result.grasp_times_s, "s"),
        ("impact speed", result.impact_speeds_mps, "m/s"),
    ):
        if values:
            print(
                f"{name}: min {min(values):.4f}  median {statistics.median(values):.4f}  max {max(values):.4f} {unit}"
            )
    for status, count in sorted(result.failures().items()):
        examples = [o.message for o in result.outcomes if o.status == status][:3]
        print(f"failed ({status}): {count}  e.g. {'; '.join(examples)}")
    return 0
