"""``brachiation-mj view``: watch a policy or a planned swing live in dm_control's viewer."""

from __future__ import annotations

import os
import sys

#: Set in the environment of the process this command restarts itself as.
CHILD_FLAG = "BRACHIATION_MJ_VIEW_CHILD"

KEYS = (
    "keys: Space pause/resume, Right arrow one step while paused, Backspace restart, "
    "= / - faster / slower than real time, [ / ] cycle cameras (side, track), Esc free camera, "
    "F1 help, F2 status; mouse: left drag rotate, right drag move, wheel zoom, "
    "double click select, Ctrl + drag push"
)


def add_parser(subparsers) -> None:
    """Add the ``view`` subcommand (the live viewer) and its options to ``subparsers``
    (the action of :meth:`argparse.ArgumentParser.add_subparsers`); the parsed namespace's
    ``run`` is :func:`run`."""
    p = subparsers.add_parser(
        "view",
        help="watch a policy or a planned swing live (dm_control viewer; needs a display)",
        description="Open dm_control's viewer on the task brachiation/<task> with a policy "
        "running: `reference` tracks a planned swing (--trajectory FILE, default the "
        "least-effort swing solved first, about 5 s), `zero` leaves both motors at 0 V, "
        "FILE.npz is a saved trajectory tracked by the reference policy, FILE.py a Python "
        "file defining make_policy(env) that returns policy(time_step) -> action in [-1, 1]^2 "
        "(called again with the new environment on every restart), RUN_DIR a run directory "
        "written by `brachiation-mj train` (extra rl): its policy on its own task and task "
        "options. The viewer always uses "
        "MuJoCo's glfw backend, whatever MUJOCO_GL says. " + KEYS + ".",
    )
    p.add_argument(
        "--task",
        choices=("swing_grasp", "swing_grasp_exact", "swing_grasp_rl", "ladder", "ladder_irregular"),
        default=None,
        help="suite task (default swing_grasp: a seeded perturbed start; with a RUN_DIR the "
        "run's task); on the ladder tasks the reference policy is the gait's tracking "
        "and the camera follows the robot",
    )
    p.add_argument(
        "--policy",
        default="reference",
        metavar="reference|zero|FILE|RUN_DIR",
        help="reference (default), zero, a trajectory FILE.npz, FILE.py, or a training run's directory",
    )
    p.add_argument(
        "--trajectory",
        default=None,
        metavar="FILE",
        help="trajectory .npz for the reference policy (default: solve the least-effort swing)",
    )
    p.add_argument(
        "--seed", type=int, default=0, help="seed of the task's perturbations; each restart draws the next (default 0)"
    )
    p.add_argument("--size", default="1024x768", metavar="WxH", help="window size (default 1024x768)")
    p.set_defaults(run=run)


#: The task where neither --task nor a run directory names one.
DEFAULT_TASK = "swing_grasp"


def _argv(args) -> list[str]:
    return (
        ["view", "--policy", args.policy, "--seed", str(args.seed), "--size", args.size]
        + ([] if args.task is None else ["--task", args.task])
        + ([] if args.trajectory is None else ["--trajectory", args.trajectory])
    )


def _trained(args):
    """(task, task_kwargs, factory) of the run directory --policy names."""
    from brachiation_mj.cli.commands.train import require_rl
    from brachiation_mj.errors import ParameterError

    require_rl()
    from brachiation_mj.rl.runs import load_run, viewer_policy

    if args.trajectory is not None:
        raise ParameterError(f"--trajectory is for the reference policy, not a run directory ({args.policy!r})")
    run = load_run(args.policy)
    if args.task is not None and args.task != run.task:
        raise ParameterError(f"the run {args.policy!r} was trained on {run.task!r}, not --task {args.task!r}")
    return run.task, run.task_kwargs, viewer_policy(run)


def run(args) -> int:
    """Open dm_control's viewer on ``brachiation/<task>`` with ``args.policy`` (a trained run's
    directory, ``reference`` or another policy name) on a window of ``--size``. Selects MuJoCo's
    ``glfw`` backend first, restarting the interpreter when mujoco was already imported for
    offscreen rendering. Returns 0 when the window is closed."""
    from brachiation_mj.cli.commands.render import parse_size

    width, height = parse_size(args.size)
    # glfw must be chosen before mujoco and dm_control are imported (each picks its OpenGL
    # backend then); brachiation_mj.render imports mujoco.
    restarted = os.environ.get(CHILD_FLAG) == "1"
    os.environ["MUJOCO_GL"] = "glfw"
    if os.environ.get("PYOPENGL_PLATFORM", "") in ("egl", "osmesa"):
        del os.environ["PYOPENGL_PLATFORM"]
    from brachiation_mj.render import viewer

    if viewer.display_problem() is None and viewer.backend_conflict() is not None and not restarted:
        # Another part of this process imported mujoco for offscreen rendering: start anew.
        env = dict(os.environ, **{CHILD_FLAG: "1"})
        sys.stdout.flush()
        sys.stderr.flush()
        os.execve(sys.executable, [sys.executable, "-m", "brachiation_mj.cli", *_argv(args)], env)

    viewer.prepare_backend()  # one-line error where no window can open
    task, task_kwargs, factory = args.task or DEFAULT_TASK, None, None
    if os.path.isdir(args.policy):
        print(f"loading the trained policy of {args.policy} ...", file=sys.stderr)
        task, task_kwargs, factory = _trained(args)
    elif args.policy == "reference" and args.trajectory is None:
        ladder = task.startswith("ladder")
        print(
            "planning both hands' swings (the gait's plans) ..."
            if ladder
            else "solving the least-effort swing (T free) ...",
            file=sys.stderr,
        )
    print(f"brachiation-mj view: {KEYS}", file=sys.stderr)
    viewer.launch(
        task,
        args.policy,
        args.trajectory,
        seed=args.seed,
        size=(width, height),
        factory=factory,
        task_kwargs=task_kwargs,
    )
    return 0
