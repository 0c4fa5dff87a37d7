"""Watch a task live (the swing tasks, the ladder tasks): dm_control's viewer with a policy running.

:func:`launch` opens ``dm_control.viewer`` on ``brachiation/<task>`` and runs a policy in it:

- ``reference``: the reference policy (feed-forward + PD, :mod:`brachiation_mj.suite.reference`)
  tracking a planned swing (a saved trajectory, or the least-effort swing solved first);
- ``zero``: 0 V at both motors (they still brake by their back-EMF), i.e. the robot swinging
  freely from its hook;
- a saved trajectory ``FILE.npz``: the reference policy tracking it;
- on the ladder tasks ``reference`` is the gait's tracking (:class:`LadderReferencePolicy`), and
  the viewer starts with the free camera tracking the robot from the side;
- a Python file ``FILE.py`` defining ``make_policy(env)``, which returns a callable
  ``policy(time_step) -> action`` (action in [-1, 1]^2: each motor's voltage over the supply
  voltage); it is called again with the new environment on every restart;
- any such ``env -> policy`` factory given as :func:`launch`'s ``factory`` (``brachiation-mj
  view --policy RUN_DIR`` gives a trained run's, :func:`brachiation_mj.rl.runs.viewer_policy`,
  on the run's task and task options, ``swing_grasp_rl`` included).

dm_control's keys: Space pauses and resumes, Right arrow steps once while paused, Backspace
restarts the episode (a new seeded perturbation in ``swing_grasp``), ``=`` / ``-`` run the
simulation faster / slower than real time, ``[`` / ``]`` cycle the model's cameras (``side``,
``track``), Esc returns to the free camera, F1 shows the help, F2 the status (time, speed,
episode status), F6 / F7 the rendering and label modes. Mouse: left drag rotates, right drag
moves the camera, the wheel zooms, a double click selects a body, Ctrl + drag pushes it.

The viewer draws on screen, so it needs a display (X11 ``DISPLAY`` or Wayland) and MuJoCo's
``glfw`` backend, selected through ``MUJOCO_GL=glfw`` *before* ``mujoco`` and ``dm_control``
are imported (both choose their OpenGL backend at import, and dm_control's viewer refuses any
other). Importing this module imports ``mujoco`` (through :mod:`brachiation_mj.render`), so
from Python set ``MUJOCO_GL=glfw`` first (:func:`select_backend` on ``os.environ``);
:func:`prepare_backend` says in one line why a window cannot open. ``brachiation-mj view``
selects glfw itself, and restarts itself in a new process when something had already imported
``mujoco`` for an offscreen backend.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from brachiation_mj.checks import Progress
from brachiation_mj.errors import ParameterError, RenderBackendError

BACKEND = "glfw"
SWING_TASKS: tuple[str, ...] = ("swing_grasp", "swing_grasp_exact")
#: swing_grasp's training variant (10 ms control step), where trained policies run.
RL_TASKS: tuple[str, ...] = ("swing_grasp_rl",)
#: The ladder tasks: the reference policy is the gait's tracking (:class:`LadderReferencePolicy`).
LADDER_TASKS: tuple[str, ...] = ("ladder", "ladder_irregular")
TASKS: tuple[str, ...] = SWING_TASKS + RL_TASKS + LADDER_TASKS
#: The ladder tasks start with the free camera tracking the robot (body ``arm1``: the whole
#: robot's centre of mass), seen from the side at this distance (m).
LADDER_CAMERA_DISTANCE = 1.6
POLICIES: tuple[str, ...] = ("reference", "zero")

PolicyFactory = Callable[[Any], Callable[[Any], np.ndarray]]


def _no_display(reason: str) -> RenderBackendError:
    return RenderBackendError(
        f"the viewer needs a display: {reason} (run it on a desktop, over `ssh -X`, or under "
        "Xvfb: `xvfb-run -s '-screen 0 1280x1024x24' brachiation-mj view`)"
    )


def display_problem(environ: dict[str, str] | None = None) -> str | None:
    """Why no window can be opened here (no DISPLAY / WAYLAND_DISPLAY), or None."""
    env = os.environ if environ is None else environ
    if not (env.get("DISPLAY") or env.get("WAYLAND_DISPLAY")):
        return "neither DISPLAY nor WAYLAND_DISPLAY is set"
    return None


def backend_conflict() -> str | None:
    """Why this process can no longer use glfw (``mujoco``, ``dm_control`` or PyOpenGL already
    loaded for an offscreen backend; only a new process can then open the viewer), or None."""
    for name in ("egl", "osmesa"):
        if f"mujoco.{name}" in sys.modules:
            return f"mujoco was imported with its {name} backend"
    render = sys.modules.get("dm_control._render")
    # read the module's own dict: its backend choice may still be deferred (brachiation_mj.gl_backend),
    # and asking for BACKEND would make it now, with whatever MUJOCO_GL holds
    chosen = None if render is None else render.__dict__.get("BACKEND")
    if render is not None and "BACKEND" in render.__dict__ and chosen != BACKEND:
        return f"dm_control was imported with the {chosen!r} backend"
    platform = os.environ.get("PYOPENGL_PLATFORM", "")
    if "OpenGL" in sys.modules and platform in ("egl", "osmesa"):
        return f"PyOpenGL was loaded for {platform}"
    return None


def select_backend(environ: dict[str, str] | None = None) -> None:
    """Set ``MUJOCO_GL=glfw`` and drop an offscreen ``PYOPENGL_PLATFORM`` in ``environ``
    (default ``os.environ``): do it before ``mujoco`` and ``dm_control`` are imported."""
    env = os.environ if environ is None else environ
    env["MUJOCO_GL"] = BACKEND
    if env.get("PYOPENGL_PLATFORM", "") in ("egl", "osmesa"):
        del env["PYOPENGL_PLATFORM"]


def prepare_backend() -> None:
    """Check that the viewer can open a window here: a display, glfw selected before
    ``mujoco``/``dm_control`` were imported, and GLFW initialising on the display.

    Raises RenderBackendError with one line naming the reason.
    """
    problem = display_problem()
    if problem is not None:
        raise _no_display(problem)
    conflict = backend_conflict()
    if conflict is not None:
        raise RenderBackendError(
            f"the viewer needs MUJOCO_GL={BACKEND} before mujoco and dm_control are imported, "
            f"but {conflict}; start a new process with MUJOCO_GL={BACKEND} "
            "(`brachiation-mj view` does this itself)"
        )
    select_backend()
    try:
        import glfw
    except Exception as exc:  # the wheel bundles libglfw; a broken install lands here
        raise RenderBackendError(f"the viewer needs GLFW, which cannot be loaded: {exc}") from exc
    previous = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"
    try:
        ok = glfw.init()
    finally:
        glfw.ERROR_REPORTING = previous
    if not ok:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        raise _no_display(f"GLFW cannot initialise on display {where!r}")


def _trajectory(path: str | Path | None, progress: Progress | None):
    from brachiation_mj.planning.trajectory import Trajectory

    if path is not None:
        return Trajectory.load(path)
    from brachiation_mj.planning import collocation

    result = collocation.solve(T="auto", progress=progress)
    return result.trajectory


def _python_factory(path: Path) -> PolicyFactory:
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"brachiation_policy_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise ParameterError(f"cannot load the policy file {str(path)!r}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    factory = getattr(module, "make_policy", None)
    if not callable(factory):
        raise ParameterError(
            f"the policy file {str(path)!r} must define make_policy(env) returning policy(time_step) -> action"
        )
    return factory


class LadderReferencePolicy:
    """The ladder tasks' reference policy: the gait's tracking (:class:`~brachiation_mj.sim.swing_tracker.SwingTracker`,
    the default controller, the current drive) of each swing's plan and its hold in the dwells,
    as :func:`~brachiation_mj.sim.gait.run_gait` runs them, as supply fractions. The plan of each
    swing comes from ``swing_plans.plan_ladder_swing`` for the traversal's gap (cached per process); a
    gap the planner cannot plan raises its :class:`~brachiation_mj.sim.swing_plans.NoFeasibleSwing`,
    which the viewer shows as the episode's error. Before a swing planned with the body tilted
    (:data:`~brachiation_mj.sim.swing_plans.TILTS`) the gait makes the dwell ``hold.TURN_TIME`` longer
    to turn the body; the task's dwell is fixed (``dwell_s``, 0.1 s), so here the turn
    (:class:`~brachiation_mj.control.hold.BodyTurn`) is made in the dwell as it is, at up to
    9x the gait's acceleration (a 0.4 rad turn in 0.1 s asks 2.3 N m of the two motors)."""

    def __init__(self, env):
        from brachiation_mj.robot.params import PAPER_MOTOR
        from brachiation_mj.sim import swing_plans, swing_tracker

        self.env = env
        self._plans, self._trackers = swing_plans, swing_tracker
        self._tracker = None
        self._swing: int | None = None
        self._turn = None  # (the dwell's swing index, BodyTurn or None, its start time)
        self._supply = float(PAPER_MOTOR.rated_voltage)

    def _tracker_for(self, trav):
        rec = trav.swing.record
        if rec.index != self._swing:
            plan = self._plans.plan_ladder_swing(rec.hand, trav.bars_xz, rec.to_bar)
            self._tracker = self._trackers.tracker_for(plan)
            self._swing = rec.index
        return self._tracker, rec.start_time_s

    def _turn_for(self, trav, t: float, phi: float):
        """The dwell's BodyTurn into the next swing's start if that swing is tilted (else None),
        made once per dwell from the body's angle ``phi`` (rad) at its first step."""
        index = trav.swing.record.index
        if self._turn is None or self._turn[0] != index:
            turn, nxt = None, trav.next_swing()
            if nxt is not None:
                plan = self._plans.plan_ladder_swing(nxt[0], trav.bars_xz, nxt[2])
                if plan.tilt_start_rad != 0.0:
                    turn = self._trackers.tracker_for(plan).turn_from(phi, duration=max(trav.dwell_end_s - t, 1e-3))
            self._turn = (index, turn, t)
        return self._turn[1], self._turn[2]

    def __call__(self, time_step) -> np.ndarray:
        from brachiation_mj.mjcf import free
        from brachiation_mj.sim import traversal

        trav = self.env.task.traversal
        d = self.env.physics.data.ptr
        if time_step.first():
            self._swing = self._turn = None
        tracker, t0 = self._tracker_for(trav)
        hinges = list(free.HINGE_DOFS)
        q, qd = d.qpos[hinges], d.qvel[hinges]
        # paper order (theta1, theta2, theta3) from MuJoCo's (theta1, theta3, theta2)
        qp, qdp = (q[0], q[2], q[1]), (qd[0], qd[2], qd[1])
        if trav.phase == traversal.DWELL:  # both hands hold: the gait's body hold, as run_gait's
            vq, vqd = tracker.view_state(qp, qdp)
            turn, turn_t0 = self._turn_for(trav, d.time, float(vq[0] + vq[2]))
            volts = (
                tracker.hold_voltage(vq, vqd) if turn is None else tracker.turn_voltage(turn, d.time - turn_t0, vq, vqd)
            )
        else:
            volts = tracker.fast_voltage(d.time - t0, qp, qdp)
        return np.clip(np.asarray(volts) / self._supply, -1.0, 1.0)


def _ladder_factory(policy: str, trajectory, task: str) -> PolicyFactory:
    if trajectory is not None or (policy not in POLICIES and policy.lower().endswith(".npz")):
        raise ParameterError(
            f"a trajectory is for the swing tasks; on {task!r} the reference policy "
            "plans every swing itself (the gait's plans)"
        )
    if policy == "reference":
        from brachiation_mj.sim import swing_plans

        swing_plans.plan_swing(2)  # the regular gap's two swings, once per process (cached)
        swing_plans.plan_swing(1)
        return LadderReferencePolicy
    return policy_factory(policy)


def policy_factory(
    policy: str = "reference",
    trajectory: str | Path | None = None,
    progress: Progress | None = None,
    *,
    task: str = "swing_grasp",
) -> PolicyFactory:
    """``env -> policy`` for a policy name (``reference``, ``zero``) or file (``.npz``
    trajectory tracked by the reference policy, ``.py`` defining ``make_policy(env)``). On the
    ladder tasks ``reference`` is :class:`LadderReferencePolicy` (both hands' regular swings
    planned here) and a trajectory is refused."""
    if not isinstance(policy, str):
        raise ParameterError(f"policy must be a name or a file, got {policy!r}")
    if task in LADDER_TASKS:
        return _ladder_factory(policy, trajectory, task)
    if policy == "zero":
        if trajectory is not None:
            raise ParameterError("--trajectory is for the reference policy, not --policy zero")

        def zero(env):
            shape = env.action_spec().shape
            return lambda time_step: np.zeros(shape)

        return zero
    if policy not in POLICIES:
        path = Path(policy)
        if path.suffix.lower() not in (".npz", ".py"):
            raise ParameterError(
                f"unknown policy {policy!r}: use {', '.join(POLICIES)}, a trajectory .npz "
                "or a Python file .py defining make_policy(env)"
            )
        if not path.is_file():
            raise ParameterError(f"policy file not found: {str(path)!r}")
        if trajectory is not None:
            raise ParameterError(f"give a trajectory either as --policy {policy} or as --trajectory, not both")
        if path.suffix.lower() == ".py":
            return _python_factory(path)
        trajectory = path
    from brachiation_mj.suite.reference import ReferencePolicy

    traj = _trajectory(trajectory, progress)
    return lambda env: ReferencePolicy(env.physics, traj)


class Session:
    """The viewer's environment loader and policy: every (re)start builds a new environment
    (``task`` with ``task_kwargs``) and a new policy for it; the seeded random state runs on
    across restarts, so restart k of seed s is the same episode every time."""

    def __init__(self, task: str, factory: PolicyFactory, seed: int = 0, task_kwargs: dict[str, Any] | None = None):
        from brachiation_mj.checks import check_choice, check_seed

        self.task = check_choice("task", task, TASKS)
        self._factory = factory
        self._random = np.random.RandomState(check_seed("seed", seed))
        self.task_kwargs = dict(task_kwargs or {})
        if "random" in self.task_kwargs:
            raise ParameterError("task_kwargs must not hold random: the session seeds the task (seed)")
        self._policy: Callable[[Any], np.ndarray] | None = None
        self.env = None

    def load(self):
        """Build a new environment of ``task`` (its random state continuing the session's) and a
        new policy for it; returns the environment (the viewer's ``environment_loader``)."""
        from brachiation_mj.suite import load

        self.env = load("brachiation", self.task, task_kwargs={"random": self._random, **self.task_kwargs})
        self._policy = self._factory(self.env)
        return self.env

    def __call__(self, time_step) -> np.ndarray:
        assert self._policy is not None  # the viewer calls load() first
        return self._policy(time_step)


def launch(
    task: str = "swing_grasp",
    policy: str = "reference",
    trajectory: str | Path | None = None,
    *,
    seed: int = 0,
    size: tuple[int, int] = (1024, 768),
    progress: Progress | None = None,
    factory: PolicyFactory | None = None,
    task_kwargs: dict[str, Any] | None = None,
) -> None:
    """Open dm_control's viewer on ``brachiation/<task>`` (``task_kwargs``) with ``policy``
    running -- or, if given, the policies of ``factory`` (``policy`` then only names it in
    the title); returns when the window is closed. ``size``: the window's (width, height) in
    pixels. See the module docstring for policies and keys."""
    width, height = size
    prepare_backend()
    from brachiation_mj.checks import check_choice

    check_choice("task", task, TASKS)
    if factory is None:
        factory = policy_factory(policy, trajectory, progress, task=task)
    session = Session(task, factory, seed, task_kwargs)
    from dm_control import _render
    from dm_control.viewer import application

    if _render.BACKEND != BACKEND:
        raise RenderBackendError(
            f"dm_control chose the {_render.BACKEND!r} backend; the viewer needs {BACKEND!r} (set MUJOCO_GL={BACKEND})"
        )
    title = f"brachiation/{task}: {Path(policy).name} policy"
    app_cls = _ladder_application() if task in LADDER_TASKS else application.Application
    app = app_cls(title=title, width=width, height=height)  # what dm_control.viewer.launch does
    app.launch(environment_loader=session.load, policy=session)


def _ladder_application():
    from dm_control.viewer import application

    class LadderApplication(application.Application):
        """dm_control's viewer, starting with the free camera tracking the robot from the side
        (the whole ladder is 5 m long); the user's camera is kept across restarts."""

        def _perform_deferred_reload(self, params):
            super()._perform_deferred_reload(params)
            if params.zoom_to_scene:  # the first load only
                import mujoco

                camera = self._viewer.camera
                model = self._environment.physics.model.ptr
                camera.set_tracking_mode(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "arm1"))
                settings = camera.settings  # the MjvCamera itself
                settings.azimuth, settings.elevation, settings.distance = 90.0, 0.0, LADDER_CAMERA_DISTANCE

    return LadderApplication
