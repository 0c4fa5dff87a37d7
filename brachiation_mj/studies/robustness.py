"""Monte Carlo of a controller on ``swing_grasp`` under a scenario (nominal, realistic, ...).

Episode k of a run with seed S has the seed s = S + k and is the first episode of

    suite.load("brachiation", "swing_grasp",
               task_kwargs={"random": s, "randomize": <the scenario's model and start factors>})

(the task draws the model factors and the start from its RandomState, applies them at the
reset and restores them exactly at the next), with the controller -- which knows the nominal
robot only -- wrapped in :class:`~brachiation_mj.sim.sensing.SensedPolicy` (the scenario's
encoders, plan-relative velocity estimates, actuation delay). Any episode can be run again
alone from (S, k): :func:`replay`. A run's options are a :class:`RobustnessOptions`: its
``plant`` (a :class:`~brachiation_mj.sysid.plant.Plant`, default None: the paper's robot) is
the robot simulated, the task's ``params`` (its sensing delay added by the task); the
controller knows the robot its trajectory was planned for.

Episodes run in chunks (:func:`chunk_size`) on :mod:`brachiation_mj.studies.engine`; a worker
builds one environment and one controller per chunk and reseeds the task for each episode
(tested equal to a fresh environment per seed); the TVLQR linearization is computed once per
process (:func:`brachiation_mj.control.choice.linearization`). ``workers=0`` runs the chunks
in this process (the serial baseline).

What a sweep varies and the conditions by name are in
:mod:`brachiation_mj.studies.robustness_conditions`; the study's pictures in
:mod:`brachiation_mj.render.robustness_figures`. CLI: ``brachiation-mj robustness``
(:mod:`brachiation_mj.cli.commands.robustness`).
"""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from brachiation_mj.checks import (
    Progress,
    check_choice,
    check_choices,
    check_int,
    check_positive,
    check_seed,
)
from brachiation_mj.control.choice import CONTROLLERS, DEFAULT_CONTROLLER
from brachiation_mj.control.choice import make as _make
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.overrides import with_overrides
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.robot.params import INITIAL_POSTURE
from brachiation_mj.sim import scenario as sc
from brachiation_mj.sim.scenario import levels_dict
from brachiation_mj.sim.sensing import VELOCITY_FILTER_TAU, SensedPolicy
from brachiation_mj.studies import lean
from brachiation_mj.studies.robustness_conditions import SWEEP_FACTORS, with_level
from brachiation_mj.sysid.plant import Plant

#: Most episodes in one work unit.
MAX_CHUNK: int = 50
#: Work units per worker (for balance and progress).
CHUNKS_PER_WORKER: int = 4


def make_controller(name: str, trajectory: Trajectory, cache: dict | None = None):
    """``pd`` or ``tvlqr`` on the nominal plan (``cache`` is ignored: the linearization is
    kept per process by :mod:`brachiation_mj.control.choice`)."""
    return _make(name, trajectory)


def task_scenario(scenario: sc.Scenario) -> sc.Scenario:
    """What the task draws (model and start); sensing and delay stay on the policy side."""
    return dataclasses.replace(scenario, encoder=0, delay=0.0)


@dataclasses.dataclass(frozen=True)
class Episode:
    """One episode: its index k, seed, controller and outcome, and what was drawn for it
    (the model factors, the hook friction in N m s, the start offsets in rad and rad/s)."""

    index: int
    seed: int
    controller: str
    status: str
    time_s: float | None
    impact_speed_mps: float | None
    tip_distance_m: float | None
    message: str
    draw: dict[str, Any]

    @property
    def grasped(self) -> bool:
        """Whether the episode ended in a grasp."""
        return self.status == "grasped"

    def to_dict(self) -> dict[str, Any]:
        """The episode as a dict of field name to value."""
        return dataclasses.asdict(self)


_ENVS: dict[Any, Any] = {}


def new_env(drawn: sc.Scenario, seed: int, plant: Plant | None = None):
    """A new ``swing_grasp`` environment whose task draws ``drawn`` (a task scenario:
    :func:`task_scenario`) with the seed ``seed`` and simulates ``plant`` (None: the paper's)."""
    from brachiation_mj import suite

    kwargs: dict[str, Any] = {"random": check_seed("seed", seed), "randomize": drawn}
    if plant is not None:
        kwargs["params"] = plant
    return suite.load("brachiation", "swing_grasp", task_kwargs=kwargs)


def process_env(drawn: sc.Scenario, plant: Plant | None = None):
    """The ``swing_grasp`` environment of this process for a task scenario (``drawn``, what the
    task draws: :func:`task_scenario`) and ``plant``: built once, reseeded per episode."""
    key = drawn if plant is None else (drawn, plant)
    if key not in _ENVS:
        _ENVS[key] = new_env(drawn, 0, plant)
    return _ENVS[key]


def sensed_policy(env, controller, scenario: sc.Scenario, sensing: dict[str, Any]) -> SensedPolicy:
    """``controller`` on ``env`` behind the sensing of ``scenario`` (its encoder counts and
    actuation delay, at the env's control step) and ``sensing`` (the other keywords of
    :class:`~brachiation_mj.sim.sensing.SensedPolicy`: :meth:`RobustnessOptions.sensing`)."""
    return SensedPolicy(
        env.physics,
        controller,
        counts=scenario.encoder,
        delay=scenario.delay,
        control_timestep=env.control_timestep(),
        **sensing,
    )


def _episode(env, policy, controller: str, index: int, seed: int, fast=None) -> Episode:
    """Episode (index, seed) on the reused ``env``: dm_control's loop under ``policy`` (the
    reference), or with ``fast`` (a :class:`~brachiation_mj.studies.lean.LeanPolicy`) the lean
    loop, which gives the same outcome."""
    env.task.reseed(seed)
    time_step = env.reset()
    q0 = env.physics.angles() - np.asarray(INITIAL_POSTURE)
    qd0 = env.physics.velocities()
    if fast is not None and not lean.run(env, fast):  # a MuJoCo warning: the reference plays it
        env.task.reseed(seed)
        time_step = env.reset()
        fast = None
    if fast is None:
        while not time_step.last():
            time_step = env.step(policy(time_step))
    o = env.task.outcome
    d = env.task.draw
    draw = {
        "draw_seed": env.task.draw_seed,
        "body_factors": d.body_factors.tolist(),
        "body_factor_columns": ["mass", "com", "inertia"],
        "bodies": list(sc.BODIES),
        "motor_factors": d.motor_factors.tolist(),
        "motor_factor_columns": ["resistance", "torque_constant"],
        "mu1_nms": d.mu1,
        "start_offset_rad": q0.tolist(),
        "start_rate_radps": qd0.tolist(),
    }
    env.task.restore_model(env.physics)
    return Episode(index, seed, controller, o.status, o.time_s, o.impact_speed_mps, o.tip_distance_m, o.message, draw)


def run_chunk(unit: tuple, fast: bool = True) -> list[Episode]:
    """A work unit: (trajectory, controller name, scenario, [(index, seed), ...], sensing
    kwargs[, plant]) -> its episodes, in order. One environment and one controller for the
    chunk; the lean loop (:mod:`brachiation_mj.studies.lean`) unless ``fast=False``
    (dm_control's loop, the reference; the same episodes). ``plant``: the robot simulated
    (None or left out: the paper's)."""
    trajectory, name, scenario, items, sensing = unit[:5]
    plant = unit[5] if len(unit) > 5 else None
    env = process_env(task_scenario(scenario), plant)
    policy = sensed_policy(env, _make(name, trajectory), scenario, sensing)
    lean_policy = lean.lean_policy(policy) if fast and lean.supported(env) else None
    return [_episode(env, policy, name, k, s, lean_policy) for k, s in items]


def run_episode(controller, scenario: sc.Scenario, seed: int, **sensing):
    """One episode of ``controller`` (an object) with seed ``seed``; returns ``env.task.outcome``
    (the environment is built fresh: the reference of what a reused one must give)."""
    env = new_env(task_scenario(scenario), seed)
    policy = sensed_policy(env, controller, scenario, sensing)
    time_step = env.reset()
    try:
        while not time_step.last():
            time_step = env.step(policy(time_step))
    finally:
        env.task.restore_model(env.physics)
    return env.task.outcome


def _stats(values: Sequence[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "std": None, "min": None, "max": None}
    return {
        "mean": statistics.fmean(values),
        "std": statistics.pstdev(values) if len(values) > 1 else 0.0,
        "min": min(values),
        "max": max(values),
    }


@dataclasses.dataclass(frozen=True)
class Result:
    """Episodes of one controller under one scenario, in index order."""

    controller: str
    scenario: str
    levels: sc.Scenario
    seed: int
    episodes: tuple[Episode, ...]

    @property
    def n(self) -> int:
        """The number of episodes."""
        return len(self.episodes)

    @property
    def successes(self) -> int:
        """The number of episodes that grasped."""
        return sum(e.grasped for e in self.episodes)

    @property
    def success_rate(self) -> float:
        """The fraction of episodes that grasped (0 for none)."""
        return self.successes / max(1, self.n)

    def failures(self) -> dict[str, int]:
        """Failed episodes by outcome status."""
        out: dict[str, int] = {}
        for e in self.episodes:
            if not e.grasped:
                out[e.status] = out.get(e.status, 0) + 1
        return dict(sorted(out.items()))

    @property
    def grasp_times_s(self) -> list[float]:
        """The grasp time (s) of each episode that grasped."""
        return [float(e.time_s) for e in self.episodes if e.grasped and e.time_s is not None]

    @property
    def impact_speeds_mps(self) -> list[float]:
        """The hand's impact speed (m/s) of each episode that grasped."""
        return [float(e.impact_speed_mps) for e in self.episodes if e.grasped and e.impact_speed_mps is not None]

    def to_dict(self) -> dict[str, Any]:
        """The result as JSON-ready values: the controller, scenario and its levels, seeds, success
        rate, failures by status, grasp time and impact speed statistics and the failed episodes."""
        return {
            "controller": self.controller,
            "scenario": self.scenario,
            "levels": levels_dict(self.levels),
            "seed": self.seed,
            "episodes": self.n,
            "seeds": [self.seed, self.seed + self.n - 1],
            "successes": self.successes,
            "success_rate": self.success_rate,
            "failures": self.failures(),
            "grasp_time_s": _stats(self.grasp_times_s),
            "impact_speed_mps": _stats(self.impact_speeds_mps),
            "failed_episodes": [e.to_dict() for e in self.episodes if not e.grasped],
        }


def chunk_size(episodes: int, workers: int) -> int:
    """Episodes per work unit: about :data:`CHUNKS_PER_WORKER` units per worker (balance and
    progress), at most :data:`MAX_CHUNK` (a lost unit is cheap to redo), at least 1."""
    return max(1, min(MAX_CHUNK, math.ceil(episodes / (CHUNKS_PER_WORKER * max(1, workers)))))


def check_controllers(controllers) -> tuple[str, ...]:
    """The controllers of a study: ``"both"`` (every one of :data:`CONTROLLERS`), one name or a
    sequence of names; ParameterError names a bad one."""
    if isinstance(controllers, str):
        if controllers == "both":
            controllers = CONTROLLERS
        else:  # one name: the error lists "both" too, which a string may say
            return (check_choice("controller", controllers, (*CONTROLLERS, "both")),)
    return check_choices("controller", controllers, CONTROLLERS)


@dataclasses.dataclass(frozen=True)
class RobustnessOptions:
    """How a study's episodes run (:func:`evaluate_many`, :func:`sweep`, :func:`replay`).

    Where: on ``scheduler`` (a dask address such as ``tcp://host:8786``; None: a LocalCluster
    of ``workers``, None: one per core, 0: serially in this process). What is simulated:
    ``plant`` (a :class:`~brachiation_mj.sysid.plant.Plant`; None: the paper's robot). The
    sensing of :class:`~brachiation_mj.sim.sensing.SensedPolicy`: the velocity filter's time
    constant ``tau`` (s), velocities estimated relative to the plan (``plan_relative``), and the
    ``supply`` voltage (V) the command is a fraction of (None: the controller motor's rated
    voltage). A replay with the same options gives the same episode. Checked on construction.
    """

    workers: int | None = None
    scheduler: str | None = None
    plant: Plant | None = None
    tau: float = VELOCITY_FILTER_TAU
    plan_relative: bool = True
    supply: float | None = None

    def __post_init__(self) -> None:
        set_field = object.__setattr__
        if self.plant is not None and not isinstance(self.plant, Plant):
            raise ParameterError(f"plant must be a Plant or None, got {self.plant!r}")
        if self.workers is not None:
            set_field(self, "workers", check_int("workers", self.workers, low=0))
        if self.scheduler is not None and not isinstance(self.scheduler, str):
            raise ParameterError(f"scheduler must be an address (str) or None, got {self.scheduler!r}")
        set_field(self, "tau", check_positive("tau", self.tau))
        if not isinstance(self.plan_relative, bool):
            raise ParameterError(f"plan_relative must be True or False, got {self.plan_relative!r}")
        if self.supply is not None:
            set_field(self, "supply", check_positive("supply", self.supply))

    def sensing(self) -> dict[str, Any]:
        """The keyword arguments of :class:`~brachiation_mj.sim.sensing.SensedPolicy` these
        options set (``tau``, ``plan_relative``, ``supply``)."""
        return {"tau": self.tau, "plan_relative": self.plan_relative, "supply": self.supply}


def evaluate_many(
    trajectory: Trajectory,
    jobs: Sequence[tuple[str, str, sc.Scenario]],
    episodes: int,
    seed: int = 0,
    options: RobustnessOptions | None = None,
    *,
    progress: Progress | None = None,
    **overrides: Any,
) -> tuple[list[Result], dict[str, Any]]:
    """Run ``episodes`` episodes (seeds seed .. seed + episodes - 1) of every job
    (controller, scenario label, Scenario); returns the results (in job order) and where they
    ran (engine info, chunk size, wall time).

    ``options`` a :class:`RobustnessOptions` (where the episodes run, the robot simulated, the
    sensing), ``overrides`` its field names (``workers=0``: in this process).
    ``progress(done, total, "episodes")`` counts finished episodes.
    """
    o = with_overrides(RobustnessOptions, options, overrides)
    if not isinstance(trajectory, Trajectory):
        raise ParameterError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    from brachiation_mj.planning.gaps import check_swing_task_gap

    check_swing_task_gap(trajectory, "the robustness study")
    episodes = check_int("episodes", episodes, low=1)
    seed = check_seed("seed", seed)
    jobs = list(jobs)
    if not jobs:
        raise ParameterError("jobs is empty: give at least one (controller, label, Scenario)")
    for c, _label, s in jobs:
        check_choice("controller", c, CONTROLLERS)
        if not isinstance(s, sc.Scenario):
            raise ParameterError(f"scenario must be a Scenario, got {s!r}")
    start = time.perf_counter()
    got: dict[int, list[Episode]] = {j: [] for j in range(len(jobs))}

    def units(n_workers: int) -> tuple[list, int]:
        size = chunk_size(episodes, n_workers)
        out = []
        for j, (c, _label, s) in enumerate(jobs):
            for a in range(0, episodes, size):
                items = [(k, seed + k) for k in range(a, min(episodes, a + size))]
                out.append((j, (trajectory, c, s, items, o.sensing(), o.plant)))
        return out, size

    def on_result(unit, eps):
        got[unit[0]].extend(eps)

    from brachiation_mj.studies import engine

    info, size = engine.run_units(
        _run_unit,
        units,
        workers=o.workers,
        scheduler=o.scheduler,
        on_result=on_result,
        weight=lambda u: len(u[1][3]),
        progress=progress,
        what="episodes",
    )
    results = [
        Result(c, label, s, seed, tuple(sorted(got[j], key=lambda e: e.index))) for j, (c, label, s) in enumerate(jobs)
    ]
    info |= {"chunk_size": size, "wall_time_s": time.perf_counter() - start}
    return results, info


def _run_unit(unit):
    return run_chunk(unit[1])


def replay(
    trajectory: Trajectory,
    controller: str,
    scenario: sc.Scenario,
    seed: int,
    index: int,
    episodes: int,
    options: RobustnessOptions | None = None,
    **overrides: Any,
) -> Episode:
    """Episode ``index`` (0 .. episodes - 1) of a run with ``seed``, alone, in this process.

    ``options`` (a :class:`RobustnessOptions`, ``overrides`` its field names) as the run's:
    its ``plant`` and sensing; where the run ran does not matter.
    """
    o = with_overrides(RobustnessOptions, options, overrides)
    from brachiation_mj.planning.gaps import check_swing_task_gap

    check_swing_task_gap(trajectory, "the robustness study")
    episodes = check_int("episodes", episodes, low=1)
    index = check_int("replay episode", index)
    if not 0 <= index < episodes:
        raise ParameterError(f"replay episode {index} does not exist: the run has episodes 0..{episodes - 1}")
    seed = check_seed("seed", seed)
    return run_chunk(
        (
            trajectory,
            check_choice("controller", controller, CONTROLLERS),
            scenario,
            [(index, seed + index)],
            o.sensing(),
            o.plant,
        )
    )[0]


def sweep(
    trajectory: Trajectory,
    base: sc.Scenario,
    factor: str,
    levels: Sequence[float],
    controllers=CONTROLLERS,
    episodes: int = 100,
    seed: int = 0,
    **kw: Any,
) -> tuple[dict, list[Result], dict]:
    """Success rate against the level of one factor (the others as in ``base``), per controller.

    ``levels`` of ``factor`` (a key of :data:`SWEEP_FACTORS`), ``controllers`` as
    :func:`check_controllers` takes them, ``episodes`` per controller and level, every level
    with the seeds seed .. seed + episodes - 1. ``kw``: :func:`evaluate_many`'s keywords
    (``options``, a :class:`RobustnessOptions`; ``progress``; or the options' field names).
    Returns the table (success rates and failures per controller and level), the results
    (controller-major) and where they ran.
    """
    check_choice("factor", factor, SWEEP_FACTORS)
    levels = tuple(levels)
    if not levels:
        raise ParameterError(f"the sweep of {factor} has no levels")
    scens = [with_level(base, factor, v) for v in levels]
    controllers = check_controllers(controllers)
    jobs = [(c, f"{factor}={v:g}", s) for c in controllers for v, s in zip(levels, scens)]
    results, info = evaluate_many(trajectory, jobs, episodes, seed, **kw)
    table: dict[str, Any] = {
        "factor": factor,
        "meaning": SWEEP_FACTORS[factor],
        "levels": list(levels),
        "episodes": episodes,
        "seed": seed,
        "success_rate": {},
        "failures": {},
    }
    for i, c in enumerate(controllers):
        rs = results[i * len(levels) : (i + 1) * len(levels)]
        table["success_rate"][c] = [r.success_rate for r in rs]
        table["failures"][c] = [r.failures() for r in rs]
    return table, results, info


__all__ = [
    "CONTROLLERS",
    "DEFAULT_CONTROLLER",
    "Episode",
    "Result",
    "RobustnessOptions",
    "check_controllers",
    "chunk_size",
    "evaluate_many",
    "make_controller",
    "new_env",
    "process_env",
    "replay",
    "run_chunk",
    "run_episode",
    "sensed_policy",
    "sweep",
    "task_scenario",
]
