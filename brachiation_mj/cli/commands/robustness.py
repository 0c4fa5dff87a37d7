"""``brachiation-mj robustness``: Monte Carlo success of the controllers under a scenario."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from brachiation_mj.cli.commands import protocol_args
from brachiation_mj.cli.plant_options import add_plant_options, resolve_params, resolve_plant, simulated_plant
from brachiation_mj.cli.scenario_args import add_factor_flags, apply_factor_flags


def add_parser(subparsers) -> None:
    """Add the ``robustness`` subcommand (a Monte Carlo of the controllers under a scenario) and its
    options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    from brachiation_mj.studies.robustness_conditions import SWEEP_FACTORS

    p = subparsers.add_parser(
        "robustness",
        help="Monte Carlo: grasps of pd/tvlqr under model error, encoders and delay",
        description="Run N seeded swing_grasp episodes (episode k has seed S + k) under a "
        "scenario, in parallel on dask.distributed (a LocalCluster of one worker "
        "per core, or --scheduler), and report the success rate, failures by "
        "status with each failure's seed and draw, and grasp time and impact speed "
        "statistics.",
    )
    p.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        help="saved swing (.npz); default: solve the least-effort swing (about 10 s)",
    )
    p.add_argument("--episodes", type=int, default=1000, help="episodes per controller and level (default 1000)")
    p.add_argument("--scenario", default="realistic", help="realistic or nominal (default realistic)")
    p.add_argument("--controller", default="both", help="pd, tvlqr or both (default both)")
    add_factor_flags(p, "factor levels (override the scenario's)")
    p.add_argument(
        "--sweep",
        nargs=2,
        metavar=("FACTOR", "RANGE"),
        help=f"success against one factor's level: FACTOR in {', '.join(SWEEP_FACTORS)}, "
        "RANGE start:stop:step (inclusive) or a,b,c",
    )
    p.add_argument(
        "--replay-episode",
        type=int,
        metavar="K",
        help="run episode K (0..N-1) alone, here, and print its outcome and draw",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default one per core; 0 = serial, in this process); "
        "with --scheduler, the workers it must have",
    )
    p.add_argument("--scheduler", default=None, help="address of an existing dask scheduler (tcp://host:8786)")
    p.add_argument("--seed", type=int, default=0, help="seed of episode 0 (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress bar")
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        help="PNG: the sweep (success against level), else grasp time / impact speed histograms",
    )
    protocol_args.add_arguments(p)
    add_plant_options(p)
    p.set_defaults(run=run)


def _scenario(args):
    from brachiation_mj.sim import scenario as sc

    return apply_factor_flags(sc.get(args.scenario), args)


def _print_result(r) -> None:
    print(
        f"{r.controller}: {r.successes}/{r.n} grasped ({r.success_rate:.1%}) under {r.scenario}, "
        f"seeds {r.seed}..{r.seed + r.n - 1}"
    )
    for name, values, unit in (("grasp time", r.grasp_times_s, "s"), ("impact speed", r.impact_speeds_mps, "m/s")):
        if values:
            d = r.to_dict()["grasp_time_s" if unit == "s" else "impact_speed_mps"]
            print(f"  {name}: mean {d['mean']:.4f}  std {d['std']:.4f}  min {d['min']:.4f}  max {d['max']:.4f} {unit}")
    for status, count in r.failures().items():
        ks = [e.index for e in r.episodes if e.status == status]
        shown = ", ".join(map(str, ks[:12])) + (" ..." if len(ks) > 12 else "")
        print(f"  failed ({status}): {count}  episodes {shown}  (--replay-episode K)")


def run(args: argparse.Namespace) -> int:
    """Run the Monte Carlo (:func:`brachiation_mj.studies.robustness.evaluate_many`), a
    ``--sweep`` of one factor, one ``--replay-episode`` or the ``--protocol``, and print the
    success rates, failures and grasp statistics (``--json``: one JSON object); ``--plot`` writes
    the figure. Every option and file is checked before any episode runs. Returns 0."""
    params, plant = resolve_params(args), resolve_plant(args)  # a bad file refused before any work
    if args.protocol is not None:
        if args.params_file is not None or args.plant_file is not None:
            from brachiation_mj.errors import ParameterError

            raise ParameterError("--params and --plant are not for --protocol (the protocol's robot is the paper's)")
        return protocol_args.run(args)
    from tqdm import tqdm

    from brachiation_mj.atomic import check_output
    from brachiation_mj.checks import check_episode_seeds, tqdm_progress
    from brachiation_mj.cli.commands.simulate import swing_trajectory
    from brachiation_mj.errors import ParameterError
    from brachiation_mj.sim.scenario import levels_dict
    from brachiation_mj.studies import robustness as rb
    from brachiation_mj.studies.robustness_conditions import SWEEP_FACTORS, with_level

    args.seed, args.episodes = check_episode_seeds(args.seed, args.episodes)
    if args.plot is not None:
        check_output(args.plot, name="--plot")  # before the episodes, not after them
    if args.workers is not None and args.workers < (0 if args.scheduler is None else 1):
        raise ParameterError(f"--workers must be >= {0 if args.scheduler is None else 1}, got {args.workers}")
    controllers = rb.check_controllers(args.controller)
    scen = _scenario(args)
    sweep = None
    if args.sweep is not None:
        from brachiation_mj.studies.atlas_store import parse_range

        factor, text = args.sweep
        if factor not in SWEEP_FACTORS:
            raise ParameterError(f"unknown sweep factor {factor!r}; valid: {', '.join(SWEEP_FACTORS)}")
        levels = parse_range(factor, text)
        for v in levels:
            with_level(scen, factor, v)  # validates every level before any work
        sweep = (factor, levels)
    if args.replay_episode is not None and not 0 <= args.replay_episode < args.episodes:
        raise ParameterError(
            f"--replay-episode {args.replay_episode} does not exist: the run has episodes 0..{args.episodes - 1}"
        )
    trajectory = swing_trajectory(args.trajectory, args.json, params, checked=args.params_file is not None)
    options = rb.RobustnessOptions(workers=args.workers, scheduler=args.scheduler, plant=simulated_plant(plant))

    if args.replay_episode is not None:
        out = [
            rb.replay(trajectory, c, scen, args.seed, args.replay_episode, args.episodes, options).to_dict()
            for c in controllers
        ]
        if args.json:
            print(json.dumps({"scenario": args.scenario, "levels": levels_dict(scen), "episodes": out}, indent=2))
        else:
            for e in out:
                print(f"{e['controller']}: episode {e['index']} (seed {e['seed']}): {e['status']} -- {e['message']}")
                print(f"  draw: {json.dumps(e['draw'])}")
        return 0

    bar = tqdm(desc="episodes", unit="ep", file=sys.stderr, disable=args.json)
    progress = tqdm_progress(bar)
    with bar:
        if sweep is not None:
            table, results, info = rb.sweep(
                trajectory,
                scen,
                sweep[0],
                sweep[1],
                controllers,
                args.episodes,
                args.seed,
                options=options,
                progress=progress,
            )
        else:
            jobs = [(c, args.scenario, scen) for c in controllers]
            table = None
            results, info = rb.evaluate_many(trajectory, jobs, args.episodes, args.seed, options, progress=progress)
    if args.plot is not None:
        from brachiation_mj.render.robustness_figures import plot_results, plot_sweep

        if table is not None:
            plot_sweep(table, args.plot)
        else:
            plot_results(results, args.plot)
    doc = {
        "scenario": args.scenario,
        "levels": levels_dict(scen),
        "episodes": args.episodes,
        "seed": args.seed,
        "engine": info,
    }
    if table is not None:
        doc["sweep"] = table
        doc["results"] = [r.to_dict() for r in results]
    else:
        doc["controllers"] = {r.controller: r.to_dict() for r in results}
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    where = "serial" if info.get("serial") else f"{info['workers']} worker(s) at {info['scheduler']}"
    print(f"{args.episodes} episode(s) per run, {where}, chunks of {info['chunk_size']}, {info['wall_time_s']:.1f} s")
    if table is not None:
        print(f"sweep of {table['factor']} ({table['meaning']}):")
        print("  level     " + "  ".join(f"{c:>8}" for c in table["success_rate"]))
        for i, v in enumerate(table["levels"]):
            print(f"  {v:<9g} " + "  ".join(f"{table['success_rate'][c][i]:8.1%}" for c in table["success_rate"]))
        seeds = f"seeds {table['seed']}..{table['seed'] + table['episodes'] - 1}"
        print(f"  failures by reason ({table['episodes']} episodes a level, {seeds} at every level):")
        for c, per_level in table["failures"].items():
            for v, failures in zip(table["levels"], per_level):
                text = ", ".join(f"{status} {n}" for status, n in failures.items()) or "none"
                print(f"    {c} at {v:g}: {text}")
    else:
        for r in results:
            _print_result(r)
    if args.plot is not None:
        print(f"plot: {args.plot}")
    return 0
