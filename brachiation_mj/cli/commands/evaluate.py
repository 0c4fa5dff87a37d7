"""``brachiation-mj evaluate``: a trained run's policy (or the planned swing) on evaluation episodes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_parser(subparsers) -> None:
    """Add the ``evaluate`` subcommand (a trained policy or the planned swing on evaluation episodes)
    and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    from brachiation_mj.rl.config import EVAL_SEED_BASE, RANDOMIZE

    p = subparsers.add_parser(
        "evaluate",
        help="run a trained policy (--policy RUN_DIR, extra rl) on evaluation episodes",
        description="Load the policy of a run directory written by `brachiation-mj train` and run "
        "it (deterministic actions) on --episodes episodes of its task, episode k from "
        f"RandomState(seed + k) (default seed {EVAL_SEED_BASE}, the training's own evaluation), "
        "with the task's own grasp test; print the success rate, the failures by status, and "
        "the grasp test. --reference tvlqr|pd instead evaluates the planned swing tracked by "
        "that controller from the observations.",
    )
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--policy", type=Path, metavar="RUN_DIR", help="a training run's directory")
    what.add_argument(
        "--reference", choices=("tvlqr", "pd"), help="the planned swing tracked by this controller (no policy)"
    )
    p.add_argument("--episodes", type=int, default=100, help="episodes (default 100)")
    p.add_argument(
        "--seed",
        type=int,
        default=EVAL_SEED_BASE,
        help=f"episode k starts from RandomState(seed + k) (default {EVAL_SEED_BASE})",
    )
    p.add_argument(
        "--task",
        choices=("swing_grasp", "swing_grasp_exact", "swing_grasp_rl"),
        default="swing_grasp_rl",
        help="--reference's task (default swing_grasp_rl)",
    )
    p.add_argument("--randomize", choices=RANDOMIZE, default=None, help="--reference's scenario")
    p.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        help="--reference's planned swing (.npz); default: solve the least-effort swing",
    )
    p.add_argument("--out", type=Path, default=None, help="also write the full result (JSON) here")
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress")
    p.set_defaults(run=run)


def _brief(result: dict) -> dict:
    return {k: v for k, v in result.items() if k not in ("episodes_detail", "statuses")}


def _lines(result: dict) -> list[str]:
    failures = result.get("failures", result.get("outcomes", {}))
    by = ", ".join(f"{name} {n}" for name, n in sorted(failures.items())) or "none"
    if "mean_bars_reached" in result:
        head = (
            f"ladder ({result['bars']} bars): mean bars reached {result['mean_bars_reached']:.2f} "
            f"of {result['swings_to_do']} over {result['episodes']} episodes, seeds {result['seeds']}"
        )
        return [head, f"  outcomes: {by}"]
    grasped = round(result["success_rate"] * result["episodes"])
    lines = [
        f"{result['task']}{' ' + json.dumps(result['task_kwargs']) if result['task_kwargs'] else ''}: "
        f"{grasped}/{result['episodes']} grasped (success rate {result['success_rate']:.1%}), "
        f"seeds {result['seeds']}",
        f"  failures: {by}",
    ]
    if "grasp_test" in result:
        g = result["grasp_test"]
        lines.append(
            f"  the task's grasp test: within {g['capture_radius_m'] * 1e3:g} mm of the bar's "
            f"axis, slower than {g['max_grasp_speed_mps']:g} m/s"
        )
    return lines


def print_evaluation(result: dict, as_json: bool, where: Path | None = None) -> None:
    """Print an evaluation (a swing run's, a ladder run's pair, or the reference's): one JSON
    object without the per-episode detail, or a few lines."""
    pairs = result if "residual_policy" in result else None
    if as_json:
        summary = {k: _brief(v) for k, v in pairs.items()} if pairs else _brief(result)
        print(json.dumps(summary, indent=2))
        return
    if pairs:
        for name, part in pairs.items():
            print(f"{name.replace('_', ' ')}:")
            for line in _lines(part):
                print(f"  {line}")
    else:
        for line in _lines(result):
            print(line)
    if where is not None:
        print(f"run directory: {where}")


def run(args: argparse.Namespace) -> int:
    """Evaluate the policy of the run directory ``args.policy``, or with ``--reference`` the
    planned swing tracked by that controller, on ``args.episodes`` episodes from ``args.seed``;
    write the result to ``--out`` if given and print it (:func:`print_evaluation`). Needs the
    ``rl`` extra. Returns 0."""
    from brachiation_mj.cli.commands.train import require_rl

    require_rl()
    from brachiation_mj.checks import check_episode_seeds

    seed, episodes = check_episode_seeds(args.seed, args.episodes)
    if args.policy is not None:
        from brachiation_mj.rl.runs import evaluate_run, load_run

        result = evaluate_run(load_run(args.policy), episodes, seed)
    else:
        import sys

        from brachiation_mj.rl.evaluation import evaluate_reference
        from brachiation_mj.rl.training import planned_swing

        note = None if args.json else (lambda done, total, what: print(what, file=sys.stderr))
        trajectory = planned_swing(args.trajectory, note)
        kwargs = {} if args.randomize is None else {"randomize": args.randomize}
        result = evaluate_reference(trajectory, args.task, episodes, args.reference, seed=seed, **kwargs)
    if args.out is not None:
        from brachiation_mj.rl.runs import write_json

        write_json(args.out, result)
    print_evaluation(result, args.json)
    return 0
