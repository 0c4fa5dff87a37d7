"""The whole protocol: every criterion's episodes for each controller, on the Dask layer, scored.

Episode seeds: the episode (criterion c, parameter p, level i, repetition r) of a run with
seed S draws its noise and its pulse profile from ``numpy.random.default_rng`` of
``SeedSequence((S, c, p, i, r))`` (indices into :data:`~.criteria.CRITERIA`,
:data:`~.criteria.PARAMETERS` (0 for the other criteria), the levels and the repetitions):
any episode can be played again alone (:func:`episode_specs` then :func:`play`). The pulse
window is the plan's swing, [0, T].

Controllers by name (:data:`CONTROLLERS`): ``pd`` and ``tvlqr``
(:mod:`brachiation_mj.control.choice`) and ``tvlqr-predictor``: TVLQR behind
:class:`~brachiation_mj.control.predictor.DelayPredictor`, told the delay of the episode (a
delay measured once on the robot: the criterion's level) and ``tvlqr-estimator``: the same
predictor not told the delay, estimating it from its log (up to 40 ms); ``tvlqr-retry``: the
predictor (told the delay) in front of :class:`~brachiation_mj.control.retry.RetryController`,
which swings back and tries again after a miss; ``tvlqr-pump``: the same with the pumping hold
(``pump_gain`` :data:`~brachiation_mj.control.retry.PUMP_GAIN`), which works the swing's energy
back toward the plan's between attempts; ``tvlqr-recover``: the predictor (told the delay) in
front of :class:`~brachiation_mj.control.recovery.RecoveryController`, which aborts an approach
predicted to hit a bar, swings back in a launch shape and launches the plan again from rest.

**A trained policy** (``Config.policy``: a Stable-Baselines3 run directory) is scored beside
the controllers under the label :data:`~.policy.POLICY` (:class:`~.policy.PolicyController`:
the swing task's observation of the perturbed state); the RL extra is imported only then.

**Retries** (``Config.max_attempts`` > 1, with a longer time limit, e.g. 5 s): the task's
``max_attempts`` (:mod:`brachiation_mj.suite.swing`); each record keeps the attempt its episode
ended in. The criteria's scores count first-attempt grasps only (the benchmark's success);
:meth:`Result.with_retry` is the share of a criterion's episodes that grasp in any attempt.

Work units are chunks of episodes of one controller
(:func:`brachiation_mj.studies.robustness.chunk_size`); a worker keeps one environment per time
limit and attempt count (:func:`.episode.environment`).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from brachiation_mj.checks import Progress, check_choice, check_choices, check_int, check_number, check_seed
from brachiation_mj.errors import ParameterError
from brachiation_mj.planning.trajectory import Trajectory
from brachiation_mj.studies.realaigym import episode as ep
from brachiation_mj.studies.realaigym import scoring
from brachiation_mj.studies.realaigym.criteria import (
    CRITERIA,
    LEVELS,
    PARAMETERS,
    check_criteria,
    default_criteria,
    model_value,
)
from brachiation_mj.studies.realaigym.perturbation import Perturbation, random_profile
from brachiation_mj.studies.realaigym.policy import POLICY

#: Controller names the protocol knows, in the order it reports them.
CONTROLLERS: tuple[str, ...] = (
    "pd",
    "tvlqr",
    "tvlqr-predictor",
    "tvlqr-estimator",
    "tvlqr-retry",
    "tvlqr-pump",
    "tvlqr-recover",
)
#: The swing task's time limit (s) on the first attempt.
TIME_LIMIT_S: float = 1.5
#: The time limit (s) of an episode with retries.
RETRY_TIME_LIMIT_S: float = 5.0


def check_controllers(names) -> tuple[str, ...]:
    """Controller names (one or several), each one of :data:`CONTROLLERS`."""
    return check_choices("controller", names, CONTROLLERS)


def make_controller(
    name: str, trajectory: Trajectory, perturbation: Perturbation, policy: str | None = None, time_limit: float = 0.0
):
    """Controller ``name`` on ``trajectory`` for an episode under ``perturbation``; ``name``
    :data:`~.policy.POLICY`: the run directory ``policy``'s policy in episodes of ``time_limit`` s."""
    from brachiation_mj.control import choice

    if name == POLICY and policy is not None:
        from brachiation_mj.studies.realaigym.policy import PolicyController

        return PolicyController(policy, time_limit)
    check_choice("controller", name, CONTROLLERS)
    if name == "tvlqr-predictor":
        from brachiation_mj.control.predictor import DelayPredictor

        return DelayPredictor(choice.make("tvlqr", trajectory), perturbation.delay)
    if name == "tvlqr-estimator":
        from brachiation_mj.control.predictor import DelayPredictor

        return DelayPredictor(choice.make("tvlqr", trajectory), None)
    if name in ("tvlqr-retry", "tvlqr-pump"):
        from brachiation_mj.control.predictor import DelayPredictor
        from brachiation_mj.control.retry import PUMP_GAIN, RetryController

        gain = PUMP_GAIN if name == "tvlqr-pump" else 0.0
        return DelayPredictor(RetryController(choice.make("tvlqr", trajectory), pump_gain=gain), perturbation.delay)
    if name == "tvlqr-recover":
        from brachiation_mj.control.predictor import DelayPredictor
        from brachiation_mj.control.recovery import RecoveryController

        return DelayPredictor(RecoveryController(choice.make("tvlqr", trajectory)), perturbation.delay)
    return choice.make(name, trajectory)


@dataclasses.dataclass(frozen=True)
class Config:
    """A protocol run: controllers, criteria (None = all six), the run's seed, levels per
    criterion (the benchmark's 21), the task's time limit (s; None: :data:`TIME_LIMIT_S`, or
    :data:`RETRY_TIME_LIMIT_S` with retries), the swings allowed (``max_attempts``, the task's)
    and where to run (``workers``: local processes, 0 = serial here; ``scheduler``: a dask
    address); ``policy``: a run directory whose policy is scored too (label
    :data:`~.policy.POLICY`, after the controllers)."""

    controllers: tuple[str, ...] = ("tvlqr",)
    criteria: tuple[str, ...] | None = None
    seed: int = 0
    levels: int = LEVELS
    time_limit: float | None = None
    workers: int | None = None
    scheduler: str | None = None
    max_attempts: int = 1
    policy: str | None = None

    def __post_init__(self) -> None:
        names = (self.controllers,) if isinstance(self.controllers, str) else tuple(self.controllers)
        if self.policy is None:
            object.__setattr__(self, "controllers", check_controllers(names))
        else:
            from brachiation_mj.studies.realaigym.policy import check_run

            object.__setattr__(self, "policy", check_run(self.policy))
            names = tuple(c for c in names if c != POLICY)
            object.__setattr__(self, "controllers", (check_controllers(names) if names else ()) + (POLICY,))
        object.__setattr__(self, "criteria", check_criteria(self.criteria))
        check_seed("seed", self.seed)
        check_int("levels", self.levels, low=1)
        check_int("max_attempts", self.max_attempts, low=1)
        if self.time_limit is None:
            object.__setattr__(self, "time_limit", TIME_LIMIT_S if self.max_attempts == 1 else RETRY_TIME_LIMIT_S)
        object.__setattr__(self, "time_limit", check_number("time_limit", self.time_limit, low=0.0, low_open=True))
        if self.workers is not None:
            check_int("workers", self.workers, low=0 if self.scheduler is None else 1)


@dataclasses.dataclass(frozen=True)
class EpisodeSpec:
    """One episode of the protocol: where it sits (criterion, parameter, level index and value,
    repetition) and its perturbation."""

    criterion: str
    parameter: str | None
    level_index: int
    level: float
    repetition: int
    perturbation: Perturbation


@dataclasses.dataclass(frozen=True)
class EpisodeRecord:
    """An episode's place and outcome (the task's status, its time in s)."""

    controller: str
    criterion: str
    parameter: str | None
    level_index: int
    level: float
    repetition: int
    seed: int
    status: str
    time_s: float | None
    attempt: int = 1

    @property
    def grasped(self) -> bool:
        """Grasped in any attempt."""
        return self.status == "grasped"

    @property
    def first_attempt(self) -> bool:
        """Grasped on the first attempt (the criteria's success)."""
        return self.grasped and self.attempt == 1


def episode_seed(seed: int, criterion: str, parameter: str | None, level_index: int, repetition: int) -> int:
    """The seed of one episode's draws (module docstring)."""
    c = CRITERIA.index(criterion)
    p = PARAMETERS.index(parameter) if parameter is not None else 0
    ss = np.random.SeedSequence((seed, c, p, level_index, repetition))
    return int(ss.generate_state(1)[0])


def episode_specs(criterion: str, seed: int, window_s: float, levels: int = LEVELS) -> list[EpisodeSpec]:
    """Every episode of ``criterion`` in a run with ``seed``; pulses over ``[0, window_s]``."""
    crit = default_criteria(levels)[check_choice("criterion", criterion, CRITERIA)]
    out = []
    params = crit.parameters or (None,)
    for p in params:
        for i, level in enumerate(crit.levels):
            for r in range(crit.repetitions):
                s = episode_seed(seed, criterion, p, i, r)
                if criterion == "model":
                    assert p is not None  # the model criterion's parameters are named
                    value = model_value(p, level)
                    pert = Perturbation(parameter=p, value=value, seed=s)
                    level = value
                elif criterion == "velocity":
                    pert = Perturbation(velocity_noise=level, seed=s)
                elif criterion == "torque":
                    pert = Perturbation(torque_noise=level, seed=s)
                elif criterion == "response":
                    pert = Perturbation(response=level, seed=s)
                elif criterion == "delay":
                    pert = Perturbation(delay=level, seed=s)
                else:
                    pert = Perturbation(pulses=random_profile(np.random.default_rng(s), window_s), seed=s)
                out.append(EpisodeSpec(criterion, p, i, float(level), r, pert))
    return out


def play(
    trajectory: Trajectory,
    controller: str,
    spec: EpisodeSpec,
    time_limit: float = TIME_LIMIT_S,
    max_attempts: int = 1,
    policy: str | None = None,
) -> EpisodeRecord:
    """Play one episode here (a fresh controller, this process's environment); ``policy``: the
    run directory of the controller :data:`~.policy.POLICY`."""
    env = ep.environment(time_limit, max_attempts)
    ctrl = make_controller(controller, trajectory, spec.perturbation, policy, time_limit)
    o = ep.run(env, ctrl, spec.perturbation)
    return EpisodeRecord(
        controller,
        spec.criterion,
        spec.parameter,
        spec.level_index,
        spec.level,
        spec.repetition,
        spec.perturbation.seed,
        o.status,
        o.time_s,
        o.attempt,
    )


def run_unit(unit: tuple) -> list[EpisodeRecord]:
    """A work unit (trajectory, controller, time limit, max attempts, [EpisodeSpec, ...],
    policy run directory or None) -> its records."""
    trajectory, controller, time_limit, max_attempts, specs, policy = unit
    return [play(trajectory, controller, s, time_limit, max_attempts, policy) for s in specs]


@dataclasses.dataclass(frozen=True)
class Result:
    """The records of a run, their scores per controller and where it ran."""

    config: Config
    records: tuple[EpisodeRecord, ...]
    engine: dict[str, Any]

    def scores(self, controller: str) -> dict[str, float]:
        """Each criterion's score of ``controller`` (:mod:`.scoring`)."""
        recs = [r for r in self.records if r.controller == controller]
        return {
            c: scoring.criterion_score(c, scoring.successes_by_level(recs, c, "first_attempt"))
            for c in check_criteria(self.config.criteria)
        }

    def with_retry(self, controller: str, criterion: str) -> float:
        """The share of ``criterion``'s episodes of ``controller`` that grasp in any attempt."""
        recs = [r for r in self.records if r.controller == controller and r.criterion == criterion]
        if not recs:
            raise ParameterError(f"no episodes of {controller!r} for criterion {criterion!r}")
        return float(np.mean([r.grasped for r in recs]))

    def first_attempt(self, controller: str, criterion: str) -> float:
        """The share of ``criterion``'s episodes of ``controller`` that grasp on the first attempt."""
        recs = [r for r in self.records if r.controller == controller and r.criterion == criterion]
        if not recs:
            raise ParameterError(f"no episodes of {controller!r} for criterion {criterion!r}")
        return float(np.mean([r.first_attempt for r in recs]))

    def overall(self, controller: str) -> float:
        """The overall score of ``controller`` over its criteria (:func:`.scoring.overall`)."""
        return scoring.overall(self.scores(controller))

    def failures(self, controller: str, criterion: str) -> list[EpisodeRecord]:
        """The records of ``controller`` under ``criterion`` that did not succeed at the first attempt."""
        return [
            r for r in self.records if r.controller == controller and r.criterion == criterion and not r.first_attempt
        ]

    def to_dict(self) -> dict[str, Any]:
        """The run as JSON-ready values: the protocol's configuration, where it ran, and per controller
        its scores, overall score, first-attempt and with-retry figures and failed records."""
        out: dict[str, Any] = {
            "protocol": "realaigym",
            "seed": self.config.seed,
            "levels": self.config.levels,
            "time_limit_s": self.config.time_limit,
            "max_attempts": self.config.max_attempts,
            "policy": self.config.policy,
            "criteria": list(check_criteria(self.config.criteria)),
            "engine": self.engine,
            "controllers": {},
        }
        for c in self.config.controllers:
            recs = [r for r in self.records if r.controller == c]
            out["controllers"][c] = {
                "scores": self.scores(c),
                "overall": self.overall(c),
                "episodes": len(recs),
                "first_attempt": {k: self.first_attempt(c, k) for k in check_criteria(self.config.criteria)},
                "with_retry": {k: self.with_retry(c, k) for k in check_criteria(self.config.criteria)},
                "failed": [dataclasses.asdict(r) for r in recs if not r.first_attempt],
            }
        return out


def run(trajectory: Trajectory, config: Config, progress: Progress | None = None) -> Result:
    """Every episode of ``config`` (the criteria, for each controller) on the Dask layer."""
    from brachiation_mj.planning.gaps import check_swing_task_gap
    from brachiation_mj.studies import engine
    from brachiation_mj.studies.robustness import chunk_size

    if not isinstance(trajectory, Trajectory):
        raise ParameterError(f"trajectory must be a Trajectory, got {type(trajectory).__name__}")
    if not isinstance(config, Config):
        raise ParameterError(f"config must be a Config, got {config!r}")
    check_swing_task_gap(trajectory, "the RealAIGym protocol")
    start = time.perf_counter()
    window = float(trajectory.t[-1])
    specs = [s for c in check_criteria(config.criteria) for s in episode_specs(c, config.seed, window, config.levels)]
    got: list[EpisodeRecord] = []

    def units(n_workers: int) -> tuple[list, int]:
        size = chunk_size(len(specs), n_workers)
        return [
            (trajectory, c, config.time_limit, config.max_attempts, specs[a : a + size], config.policy)
            for c in config.controllers
            for a in range(0, len(specs), size)
        ], size

    info, size = engine.run_units(
        run_unit,
        units,
        workers=config.workers,
        scheduler=config.scheduler,
        on_result=lambda unit, recs: got.extend(recs),
        weight=lambda u: len(u[4]),
        progress=progress,
        what="episodes",
    )
    order = {c: i for i, c in enumerate(config.controllers)}
    key = {(s.criterion, s.parameter, s.level_index, s.repetition): i for i, s in enumerate(specs)}
    got.sort(key=lambda r: (order[r.controller], key[(r.criterion, r.parameter, r.level_index, r.repetition)]))
    info |= {"chunk_size": size, "wall_time_s": time.perf_counter() - start, "episodes": len(got)}
    return Result(config, tuple(got), info)


def episodes_per_controller(criteria: Sequence[str] | None = None, levels: int = LEVELS) -> int:
    """How many episodes a run plays per controller."""
    crits = default_criteria(levels)
    return sum(crits[c].episodes for c in check_criteria(criteria))


__all__ = [
    "CONTROLLERS",
    "Config",
    "EpisodeRecord",
    "EpisodeSpec",
    "RETRY_TIME_LIMIT_S",
    "Result",
    "TIME_LIMIT_S",
    "check_controllers",
    "episode_seed",
    "episode_specs",
    "episodes_per_controller",
    "make_controller",
    "play",
    "run",
    "run_unit",
]
