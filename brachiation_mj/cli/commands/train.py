"""``brachiation-mj train``: PPO (Stable-Baselines3, extra ``rl``) on a swing task or the ladder."""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from brachiation_mj.errors import BrachiationError

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

#: A configuration dataclass (:func:`config_from_args`).
ConfigT = TypeVar("ConfigT", bound="DataclassInstance")

#: What the rl extra brings; a command needing it says so in one line where it is missing.
RL_MODULES: tuple[str, ...] = ("stable_baselines3", "torch", "gymnasium")


class MissingExtraError(BrachiationError):
    """The rl extra (Stable-Baselines3) is not installed."""


def require_rl() -> None:
    """MissingExtraError naming the install command where the rl extra is missing."""
    missing = [m for m in RL_MODULES if importlib.util.find_spec(m) is None]
    if missing:
        raise MissingExtraError(
            f"this needs the rl extra ({', '.join(missing)} not installed): pip install 'brachiation_mj[rl]'"
        )


def stderr_progress(quiet: bool):
    """A Progress printing each report as one line on stderr (None if ``quiet``)."""
    if quiet:
        return None

    def progress(done: int, total: int | None, what: str) -> None:
        if done == 0 and total is None:  # a stage before the training's first step
            print(f"[train] {what}", file=sys.stderr, flush=True)
            return
        of = f"/{total}" if total is not None else ""
        print(f"[train] steps {done}{of}  {what}", file=sys.stderr, flush=True)

    return progress


def config_from_args(cls: type[ConfigT], args: argparse.Namespace, **given: Any) -> ConfigT:
    """The dataclass ``cls`` with each of its fields that ``args`` has (an option's dest is the
    field it sets: ``--num-envs`` sets ``num_envs``) and the fields ``given``; the others keep
    their defaults."""
    values = {f.name: getattr(args, f.name) for f in dataclasses.fields(cls) if hasattr(args, f.name)}
    return cls(**(values | given))


def _swing_parser(sub) -> None:
    from brachiation_mj.rl.config import CURRICULA, RANDOMIZE, REWARDS, Hyperparameters

    hp = Hyperparameters()
    p = sub.add_parser(
        "swing",
        help="PPO on a batched swing task (default swing_grasp_rl)",
        description="Train Stable-Baselines3's PPO on the batched environment of a swing task; "
        "write the run directory --out (config.json, policy.zip, vecnormalize.pkl, curve.csv, "
        "curve.png, evaluation.json; trajectory.npz with --residual), which `brachiation-mj "
        "evaluate --policy` and `brachiation-mj view --policy` load. Training env i starts from "
        "RandomState(1000 * seed + i); evaluation episode k from RandomState(10**6 + k).",
    )
    p.add_argument("--task", default="swing_grasp_rl", choices=("swing_grasp", "swing_grasp_exact", "swing_grasp_rl"))
    p.add_argument("--seed", type=int, default=0, help="0..998 (training seeds 1000*seed+i)")
    p.add_argument("--steps", type=int, default=50_000_000, help="environment steps budget")
    p.add_argument("--minutes", type=float, default=30.0, help="wall-clock training budget")
    p.add_argument("--out", type=Path, default=Path("runs/ppo"), help="run directory (default runs/ppo)")
    p.add_argument("--num-envs", type=int, default=hp.num_envs)
    p.add_argument("--n-steps", type=int, default=hp.n_steps)
    p.add_argument("--batch-size", type=int, default=hp.batch_size)
    p.add_argument("--log-std-init", type=float, default=hp.log_std_init)
    p.add_argument("--gamma", type=float, default=hp.gamma)
    p.add_argument("--ent-coef", type=float, default=hp.ent_coef)
    p.add_argument("--use-sde", action="store_true", help="gSDE exploration (Raffin et al. 2021)")
    p.add_argument("--sde-sample-freq", type=int, default=hp.sde_sample_freq)
    p.add_argument(
        "--reward",
        choices=REWARDS,
        default=hp.reward,
        help="potential: the sparse grasp reward plus potential-based shaping",
    )
    p.add_argument("--potential-scale", type=float, default=hp.potential_scale)
    p.add_argument(
        "--curriculum",
        choices=CURRICULA,
        default=hp.curriculum,
        help="tolerance: start with a loose grasp test (ToleranceCurriculum)",
    )
    p.add_argument(
        "--randomize",
        choices=RANDOMIZE,
        default=None,
        help="a scenario per episode (dm_control envs stepped in Python)",
    )
    p.add_argument("--nthread", type=int, default=None, help="threads of the batched environment (default: the CPUs)")
    p.add_argument("--eval-episodes", type=int, default=100)
    p.add_argument("--log-every", type=int, default=50_000, help="steps per curve row")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--residual", action="store_true", help="act as a residual to the planned swing's feed-forward")
    p.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        help="planned swing (.npz) for --residual; default: collocation.solve(T='auto')",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress")
    p.set_defaults(run=run_swing)


def _ladder_parser(sub) -> None:
    from brachiation_mj.rl.config import REWARDS, LadderConfig

    d = LadderConfig(out=Path("runs/ladder"))
    p = sub.add_parser(
        "ladder",
        help="residual PPO on the ladder's first swings",
        description="Train PPO as a residual to the gait's feed-forward on the ladder task with "
        "--bars bars for --minutes of wall time; write the run directory --out. Training env i "
        "draws its episodes from RandomState(seed + i), evaluation episode k from "
        "RandomState(10**6 + k).",
    )
    p.add_argument("--bars", type=int, default=d.bars)
    p.add_argument("--seed", type=int, default=d.seed)
    p.add_argument("--minutes", type=float, default=d.minutes)
    p.add_argument("--num-envs", type=int, default=d.num_envs)
    p.add_argument("--n-steps", type=int, default=d.n_steps)
    p.add_argument("--gamma", type=float, default=d.gamma)
    p.add_argument("--log-std-init", type=float, default=d.log_std_init)
    p.add_argument("--eval-episodes", type=int, default=d.eval_episodes)
    p.add_argument("--reward", choices=REWARDS, default=d.reward)
    p.add_argument("--out", type=Path, default=d.out, help="run directory (default runs/ladder)")
    p.add_argument("--json", action="store_true", help="print one JSON object, no progress")
    p.set_defaults(run=run_ladder)


def _plot_parser(sub) -> None:
    p = sub.add_parser(
        "plot",
        help="several swing runs' learning curves in one PNG",
        description="Plot the grasp rate and mean return of the runs' curve.csv "
        "against steps, each labelled by its config.json and evaluation.json.",
    )
    p.add_argument("runs", type=Path, nargs="+", metavar="RUN_DIR")
    p.add_argument("--out", type=Path, default=Path("docs/rl_learning_curve.png"))
    p.set_defaults(run=run_plot)


def add_parser(subparsers) -> None:
    """Add the ``train`` subcommand and its three subcommands ``swing``, ``ladder`` and ``plot``
    (each sets its own ``run``: :func:`run_swing`, :func:`run_ladder`, :func:`run_plot`) to
    ``subparsers``."""
    p = subparsers.add_parser(
        "train",
        help="train a PPO policy (extra rl): swing, ladder, or plot runs",
        description="Train Stable-Baselines3's PPO (extra rl) on a batched swing task (`train "
        "swing`) or the ladder (`train ladder`), or plot runs' learning curves (`train plot`).",
    )
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    _swing_parser(sub)
    _ladder_parser(sub)
    _plot_parser(sub)


def run_swing(args: argparse.Namespace) -> int:
    """``train swing``: train PPO on a batched swing task (:func:`brachiation_mj.rl.training.train`)
    into ``args.out`` and print its evaluation. Needs the ``rl`` extra. Returns 0."""
    require_rl()
    from brachiation_mj.cli.commands.evaluate import print_evaluation
    from brachiation_mj.rl.config import Hyperparameters, TrainConfig
    from brachiation_mj.rl.training import train

    config = config_from_args(TrainConfig, args, hyperparameters=config_from_args(Hyperparameters, args))
    result = train(config, stderr_progress(args.json))
    print_evaluation(result, args.json, args.out)
    return 0


def run_ladder(args: argparse.Namespace) -> int:
    """``train ladder``: train PPO on the ladder
    (:func:`brachiation_mj.rl.ladder_training.train_ladder`) into ``args.out`` and print its
    evaluation. Needs the ``rl`` extra. Returns 0."""
    require_rl()
    from brachiation_mj.cli.commands.evaluate import print_evaluation
    from brachiation_mj.rl.config import LadderConfig
    from brachiation_mj.rl.ladder_training import train_ladder

    result = train_ladder(config_from_args(LadderConfig, args), stderr_progress(args.json))
    print_evaluation(result, args.json, args.out)
    return 0


def run_plot(args: argparse.Namespace) -> int:
    """``train plot``: plot the learning curves of the run directories ``args.runs`` into
    ``args.out`` (each must hold its curve, configuration and evaluation files) and print the
    path. Returns 0."""
    from brachiation_mj.errors import ParameterError
    from brachiation_mj.rl.curves import plot_runs
    from brachiation_mj.rl.runs import CONFIG_FILE, EVALUATION_FILE

    for run in args.runs:
        for name in ("curve.csv", CONFIG_FILE, EVALUATION_FILE):
            if not (run / name).is_file():
                raise ParameterError(f"run directory {str(run)!r} lacks {name}: {str(run / name)!r} not found")
    plot_runs(args.runs, args.out)
    print(args.out)
    return 0
